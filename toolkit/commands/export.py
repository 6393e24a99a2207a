"""``python -m toolkit export RECORD --format dataflash|tlog|csv|mat --out FILE``."""

from __future__ import annotations

import argparse
import math

RATE_TOL = 1e-6  # relative: a record's rate from 1/dt carries rounding of its time stamps

VERB = "export"
HELP = "write a time-history record as an ArduPilot DataFlash .bin, a .tlog, CSV or MATLAB .mat"
DESCRIPTION = (
    "Write a (simulated) record as the log an ArduPlane would have written: DataFlash with FMT/FMTU/UNIT/MULT, "
    "IMU, ATT, ARSP, BARO, GPS, XKF1/2, RCOU, RCIN, AETR, CTUN, AOA at ArduPlane's rates, or a MAVLink "
    "telemetry log; surfaces become servo PWM through aircraft_models/NAME/servos.toml (NAME from --aircraft "
    "or the record's metadata)."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("record", metavar="RECORD", help="time-history record (.npz or .csv)")
    p.add_argument("--format", required=True, choices=("dataflash", "tlog", "csv", "mat", "npz", "asc"))
    p.add_argument("--out", required=True, metavar="FILE", help="output file")
    p.add_argument("--aircraft", metavar="NAME", default=None, help="servo calibration (default: record meta)")
    p.add_argument("--rate", metavar="MSG=HZ", action="append", default=[],
                   help="logging rate of one message type, repeatable (e.g. IMU=400 ATT=100 RCOU=50; "
                        "'all=100' sets every data message)")


def parse_rates(items: list[str], fmt: str, record_hz: float | None = None) -> dict[str, float] | None:
    """``MSG=HZ`` items; a rate must be positive and not above the record's own sample rate ``record_hz`` (a
    logger cannot write samples the record does not have: it would silently log at the record's rate)."""
    from toolkit.errors import InputError, LimitError
    from toolkit.io.dfwrite import RATES_HZ
    from toolkit.io.tlog import TLOG_RATES_HZ

    known = RATES_HZ if fmt == "dataflash" else TLOG_RATES_HZ
    out: dict[str, float] = {}
    for item in items:
        name, _, value = item.partition("=")
        try:
            hz = float(value)
        except ValueError:
            hz = float("nan")
        if not (hz > 0 and math.isfinite(hz)):
            raise InputError(f"--rate '{item}': expected MSG=HZ with a positive rate")
        if record_hz is not None and hz > record_hz * (1 + RATE_TOL):
            raise LimitError(f"--rate '{item}': above the record's sample rate ({record_hz:.6g} Hz)")
        if name == "all":
            out.update(dict.fromkeys(known, hz))
        elif name in known:
            out[name] = hz
        else:
            raise InputError(f"--rate '{item}': {fmt} messages are {', '.join(known)} (or all)")
    return out or None


def run(args: argparse.Namespace) -> dict:
    import numpy as np

    from toolkit.atomic import check_writable
    from toolkit.io import export_record
    from toolkit.timehistory import TimeHistory

    check_writable(args.out, "--out")
    th = TimeHistory.load(args.record)
    step = float(np.median(np.diff(th.time))) if th.n > 1 else 0.0
    rates = parse_rates(args.rate, args.format, 1.0 / step if step > 0 else None)
    path = export_record(th, args.format, args.out, aircraft=args.aircraft, rates=rates)
    size = path.stat().st_size
    print(f"wrote {path} ({args.format}, {size} bytes, {th.duration:.3f} s of record)")
    return {"out": str(path), "format": args.format, "bytes": size, "duration_s": th.duration}
