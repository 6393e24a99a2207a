"""``python -m toolkit ingest LOG [--aircraft NAME] [--segment T0:T1 | --list-segments] --out FILE``."""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import TYPE_CHECKING

from toolkit.errors import InputError, ToolkitWarning

if TYPE_CHECKING:
    from toolkit.io.logdata import LogData

VERB = "ingest"
HELP = "read an ArduPilot DataFlash .bin or .tlog into a time-history record (or list its excitation segments)"
DESCRIPTION = (
    "Read an ArduPilot log through pymavlink, align all streams on the log's own time stamps, resample to a "
    "uniform rate (linear for sensors, zero-order hold for servo outputs) and write a SI time-history record "
    "with canonical channels (.npz, .csv, .mat or a numeric .asc matrix by the suffix of --out). With "
    "--aircraft NAME servo PWM becomes surface deflection through aircraft_models/NAME/servos.toml; without it "
    "surfaces stay in PWM."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG", help="DataFlash .bin or telemetry .tlog")
    p.add_argument("--aircraft", metavar="NAME", default=None,
                   help="servo calibration aircraft_models/NAME/servos.toml")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--segment", metavar="T0:T1|N|id:ID[/PASS]", default=None,
                   help="time window in seconds since boot, a segment number from --list-segments, or the pass a "
                        "card script logged for maneuver ID (SIDX)")
    g.add_argument("--list-segments", action="store_true", help="print message rates and excitation segments")
    p.add_argument("--switch", metavar="N:US", default=None,
                   help="segments from the pilot's trigger: RCIN channel N above US µs (e.g. 6:1700)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="output record: .npz (lossless), .csv, .mat, or .asc/.txt (numeric matrix for case files)")
    p.add_argument("--rate", metavar="HZ", type=float, default=None, help="grid rate (default: the IMU rate)")
    p.add_argument("--inputs", choices=("rcou", "aetr"), default="rcou",
                   help="surface source: servo outputs RCOU (default) or the pre-mixer AETR demands")
    p.add_argument("--servo-template", metavar="FILE", default=None,
                   help="also write a servos.toml skeleton with the log's SERVOn settings (deflections to measure)")
    p.add_argument("--no-airspeed", action="store_true",
                   help="ingest a log without airspeed (V, qbar, alpha, beta left out) instead of failing")


def run(args: argparse.Namespace) -> dict:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToolkitWarning)
        result = _run(args)
    for w in caught:
        if issubclass(w.category, ToolkitWarning):
            print(f"warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    result["warnings"] = [str(w.message) for w in caught if issubclass(w.category, ToolkitWarning)]
    return result


def _run(args: argparse.Namespace) -> dict:
    from toolkit import limits
    from toolkit.atomic import check_writable
    from toolkit.io import format_listing, ingest, list_segments, parse_segment, parse_switch, read_log, save_record

    switch = parse_switch(args.switch) if args.switch else None
    if args.out is None and not (args.list_segments or args.servo_template):
        raise InputError("ingest: give --out FILE (or --list-segments, or --servo-template FILE)")
    for option, path in (("--out", args.out), ("--servo-template", args.servo_template)):
        if path is not None:
            check_writable(path, option)
    if args.rate is not None:
        limits.rate(args.rate, "--rate")
    result: dict = {}
    if args.list_segments:
        log, segs = list_segments(args.log, switch)
        print(format_listing(log, segs))
        result.update(log=log.summary(), segments=[s.as_dict() for s in segs])
    if args.servo_template:
        _template(log if args.list_segments else read_log(args.log), args.servo_template, result)
    if args.out is not None and not args.list_segments:
        seg = parse_segment(args.segment) if args.segment else None
        th = ingest(args.log, args.aircraft, seg, rate_hz=args.rate, require_airspeed=not args.no_airspeed,
                    input_source=args.inputs, switch=switch)
        path = save_record(th, args.out)
        print(f"wrote {path}: {th.n} samples at {th.meta['resampled']['rate_hz']:.4g} Hz, "
              f"{th.time[0]:.3f}..{th.time[-1]:.3f} s, channels {' '.join(th.names)}")
        result.update(out=str(path), n=th.n, t0_s=th.time[0], t1_s=th.time[-1], channels=th.names,
                      units=dict(th.units), sources=th.meta.get("sources", {}), lost=th.meta.get("lost"))
    return result


def _template(log: LogData, path: str, result: dict) -> None:
    from toolkit.atomic import write_text
    from toolkit.io.servos import servo_template

    write_text(path, servo_template(log.params, str(log.path)), "--servo-template")
    print(f"wrote servo calibration skeleton {path} (fill in the measured deflections)")
    result["servo_template"] = str(path)
