"""Ingest a flight log into a TimeHistory, list its excitation segments, export records as logs.

The one entry point per use: :func:`read_log` (DataFlash or tlog by suffix), :func:`ingest` (log → uniform
SI TimeHistory, optionally one segment), :func:`list_segments`, :func:`export_record`.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from toolkit.errors import InputError, LogError
from toolkit.io.build import to_timehistory
from toolkit.io.logdata import LogData
from toolkit.io.segments import Segment, find_segments, segment_of_maneuver
from toolkit.io.servos import ServoSet, servos_for
from toolkit.timehistory import TimeHistory

DATAFLASH_SUFFIXES = (".bin", ".px4log")
TLOG_SUFFIXES = (".tlog",)
EXPORT_FORMATS = ("dataflash", "tlog", "csv", "mat", "npz", "asc")
MATRIX_SUFFIXES = (".asc", ".txt")


def write_matrix(th: TimeHistory, path: str | Path) -> Path:
    """A plain numeric matrix (one row per sample, time first) with ``#`` comment lines naming every column
    (1-based) and its unit: the data-file form the estimation case files read (``[data.columns]``)."""
    from toolkit.atomic import write_text

    p = Path(path)
    head = [f"# sysid-toolkit record ({th.meta.get('source', 'record')}); SI units; one row per sample",
            "# column 1: time [s]"]
    head += [f"# column {k}: {n} [{th.units[n]}]" for k, n in enumerate(th.names, start=2)]
    rows = np.column_stack([th.time, th.matrix(th.names)])
    body = "\n".join(" ".join(repr(float(x)) for x in r) for r in rows)
    write_text(p, "\n".join(head) + "\n" + body + "\n")
    return p


def save_record(th: TimeHistory, path: str | Path) -> Path:
    """Save by suffix: .npz (lossless), .csv, .mat (TimeHistory.save) or .asc/.txt (:func:`write_matrix`)."""
    p = Path(path)
    if p.suffix.lower() in MATRIX_SUFFIXES:
        return write_matrix(th, p)
    return th.save(p)


def read_log(path: str | Path) -> LogData:
    """Read a DataFlash ``.bin`` or a telemetry ``.tlog`` (chosen by the file suffix)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in DATAFLASH_SUFFIXES:
        from toolkit.io.dataflash import read_dataflash

        return read_dataflash(p)
    if suffix in TLOG_SUFFIXES:
        from toolkit.io.tlog import read_tlog

        return read_tlog(p)
    raise InputError(f"{p}: unknown log type '{suffix}' (use a DataFlash .bin or a telemetry .tlog)")


def parse_segment(text: str) -> tuple[float, float] | int | tuple[str, int, int | None]:
    """``T0:T1`` (seconds since boot), ``N`` (a number from the segment listing) or ``id:ID[/PASS]`` (the segment
    a card script logged for maneuver ID, its first pass or pass PASS)."""
    m = re.fullmatch(r"\s*id\s*:\s*(\d+)\s*(?:/\s*(\d+)\s*)?", text, flags=re.IGNORECASE)
    if m:
        return "id", int(m.group(1)), int(m.group(2)) if m.group(2) else None
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*:\s*([-+0-9.eE]+)\s*", text)
    if m:
        try:
            return float(m.group(1)), float(m.group(2))
        except ValueError:
            pass
    if re.fullmatch(r"\s*\d+\s*", text):
        return int(text)
    raise InputError(f"--segment '{text}': expected T0:T1 in seconds (e.g. 120.5:141), a segment number or "
                     "id:ID[/PASS] (a card script's maneuver id)")


def parse_switch(text: str) -> tuple[int, float]:
    """``N:US`` → (RC channel N, threshold in µs), e.g. ``6:1700`` for "RC6 above 1700 µs"."""
    m = re.fullmatch(r"\s*(?:RC)?(\d+)\s*:\s*(\d+(?:\.\d*)?)\s*", text, flags=re.IGNORECASE)
    if not m or not 1 <= int(m.group(1)) <= 14:
        raise InputError(f"--switch '{text}': expected CHANNEL:MICROSECONDS with channel 1..14, e.g. 6:1700")
    return int(m.group(1)), float(m.group(2))


def list_segments(path: str | Path, switch: tuple[int, float] | None = None) -> tuple[LogData, list[Segment]]:
    log = read_log(path)
    return log, find_segments(log, switch)


def ingest(path: str | Path, aircraft: str | None = None,
           segment: tuple[float, float] | int | tuple[str, int, int | None] | None = None,
           rate_hz: float | None = None, require_airspeed: bool = True,
           servos: ServoSet | None = None, input_source: str = "rcou",
           switch: tuple[int, float] | None = None) -> TimeHistory:
    """Log → TimeHistory in SI with canonical channels (surfaces in rad when ``aircraft`` has servos.toml).

    ``input_source``: "rcou" (servo outputs in µs: what the servos got, overrides included) or "aetr" (the
    pre-mixer demands, float in ArduPilot ≥ 4.1, mapped through the SERVOn parameters and the calibration).
    ``switch``: (RC channel, µs) trigger that defines the numbered segments (see ``find_segments``).
    """
    log = read_log(path)
    cal = servos if servos is not None else (servos_for(aircraft) if aircraft else None)
    window: tuple[float, float] | None = None
    if isinstance(segment, int):
        segs = find_segments(log, switch)
        if not 1 <= segment <= len(segs):
            raise LogError(f"{log.path}: segment {segment} does not exist (the log has {len(segs)} segment(s); "
                           "see --list-segments)")
        window = (segs[segment - 1].t0, segs[segment - 1].t1)
    elif segment is not None and segment[0] == "id":
        seg = segment_of_maneuver(find_segments(log, switch), int(segment[1]), segment[2])
        window = (seg.t0, seg.t1)
    elif segment is not None:
        window = (float(segment[0]), float(segment[1]))
    th = to_timehistory(log, cal, rate_hz=rate_hz, window=window, require_airspeed=require_airspeed,
                        input_source=input_source)
    return th.with_meta(aircraft=aircraft) if aircraft else th


def export_record(th: TimeHistory, fmt: str, out: str | Path, aircraft: str | None = None,
                  rates: dict[str, float] | None = None) -> Path:
    """Write a record as a DataFlash log, a tlog, CSV, MATLAB .mat or .npz (atomically)."""
    if fmt not in EXPORT_FORMATS:
        raise InputError(f"--format '{fmt}': use one of {', '.join(EXPORT_FORMATS)}")
    p = Path(out)
    if fmt in ("csv", "mat", "npz", "asc"):
        if p.suffix.lower() != f".{fmt}":
            raise InputError(f"{p}: a {fmt} export needs the suffix .{fmt}")
        return save_record(th, p)
    name = aircraft or th.meta.get("aircraft")
    cal = servos_for(str(name)) if name else None
    if fmt == "dataflash":
        from toolkit.io.dfwrite import write_dataflash

        return write_dataflash(th, p, cal, rates)
    from toolkit.io.tlog import write_tlog

    return write_tlog(th, p, cal, rates)


def through_log(th: TimeHistory, aircraft: str | None = None, fmt: str = "dataflash",
                rates: dict[str, float] | None = None, input_source: str = "rcou") -> TimeHistory:
    """The record as the estimator would see it after a flight: exported as a log (``fmt`` dataflash or tlog,
    ``rates`` as in :func:`export_record`), ingested again onto the record's own sample rate, with the
    record's channels only and its metadata (plus ``meta["through_log"]``). Use it to rehearse the logging
    quantization and rates on simulated flights."""
    import tempfile

    if fmt not in ("dataflash", "tlog"):
        raise InputError(f"through_log: format '{fmt}' is not a log format (use dataflash or tlog)")
    name = aircraft or th.meta.get("aircraft")
    with tempfile.TemporaryDirectory(prefix="sysid_log_") as d:
        path = export_record(th, fmt, Path(d) / ("record.bin" if fmt == "dataflash" else "record.tlog"),
                             aircraft=str(name) if name else None, rates=rates)
        back = ingest(path, str(name) if name else None, rate_hz=1.0 / th.dt, input_source=input_source)
    keep = [c for c in th.names if c in back]
    info = {"format": fmt, "rates_hz": back.meta.get("rates_hz"), "input_source": input_source,
            "missing": [c for c in th.names if c not in back]}
    return back.select(keep).with_meta(**{**th.meta, "through_log": info})
