"""Flight logs in and out: ArduPilot DataFlash ``.bin`` and telemetry ``.tlog`` (the only home of pymavlink).

Public API (docs/logs.md): ``read_log``, ``ingest``, ``list_segments``, ``export_record``, ``find_segments``,
``to_timehistory``, ``load_servos``, ``servos_for``, ``logging_advice``.
"""

from toolkit.io.advice import check_logging, logging_advice, logging_parameters
from toolkit.io.build import to_timehistory
from toolkit.io.ingest import (
    export_record,
    ingest,
    list_segments,
    parse_segment,
    parse_switch,
    read_log,
    save_record,
    through_log,
    write_matrix,
)
from toolkit.io.logdata import LogData, LostSpan, Stream
from toolkit.io.segments import Segment, find_segments, format_listing
from toolkit.io.servos import Servo, ServoSet, load_servos, servos_for

__all__ = [
    "LogData", "LostSpan", "Segment", "Servo", "ServoSet", "Stream", "check_logging", "export_record", "find_segments",
    "format_listing", "ingest", "list_segments", "load_servos", "logging_advice", "logging_parameters",
    "parse_segment", "parse_switch", "read_log", "save_record", "servos_for", "through_log", "to_timehistory",
    "write_matrix",
]
