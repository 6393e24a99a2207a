"""``simulate``: fly a manoeuvre from trim (surface inputs, turbulence, sensors) and write a time history."""

from __future__ import annotations

import argparse
from pathlib import Path

from toolkit.commands.trim import add_condition, condition, trim_at
from toolkit.errors import InputError

VERB = "simulate"
HELP = "simulate from trim with surface inputs, Dryden turbulence and sensor models; writes a time history"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_condition(p)
    p.add_argument("--inputs", type=Path, help="CSV of surface increments over trim: time[s],de[deg],da[deg],...")
    p.add_argument("--doublet", action="append", default=[], metavar="SURFACE:AMPLITUDE_DEG:STEP_S",
                   help="quick doublet, e.g. elevator:3:0.4 (starts at 1 s; repeatable)")
    p.add_argument("--turbulence", metavar="SEVERITY", help="light | moderate | severe | 1..7 (MIL-F-8785C)")
    p.add_argument("--w20-kts", type=float, help="turbulence wind speed at 20 ft [kt] (low altitude)")
    p.add_argument("--turbulence-model", choices=("milspec", "tustin", "dryden"), default="milspec",
                   help="JSBSim milspec/tustin (with rotary gusts) or numpy dryden (translational only, h <= 1000 ft)")
    p.add_argument("--servo", action="store_true",
                   help="model servo dynamics (trainer: lag 25 /s, rate limit 10.5 rad/s; fcs/servo/* properties)")
    p.add_argument("--sensors", default=None, help="sensor suite name (ideal, hobby, fti) or TOML file")
    p.add_argument("--seed", type=int, default=0, help="turbulence seed (JSBSim)")
    p.add_argument("--sensor-seed", type=int, default=None, help="sensor-noise seed (numpy; default: from --seed)")
    p.add_argument("--duration", type=float, default=20.0, help="seconds")
    p.add_argument("--record-hz", type=float, default=None, help="true-record rate (default: largest rate/n <= 120 Hz)")
    p.add_argument("--out", type=Path, required=True, help="output time history (.npz lossless, .csv, .mat)")


RECORD_CHANNELS = 40  # channels of a true record with sensors (33 true + measured copies): the memory estimate


def check_options(args: argparse.Namespace) -> None:
    """Range, limit and file checks of the options, before JSBSim starts or anything is written."""
    from toolkit import limits
    from toolkit.atomic import check_writable

    check_writable(args.out, "--out")
    limits.duration(args.duration, "--duration")
    if args.rate_hz is not None:
        limits.rate(args.rate_hz, "--rate-hz")
    if args.record_hz is not None:
        limits.rate(args.record_hz, "--record-hz")
        if args.rate_hz is not None and args.record_hz > args.rate_hz:
            raise InputError(f"--record-hz {args.record_hz:g}: above the integration rate --rate-hz {args.rate_hz:g}")
        if args.rate_hz is None:  # issue 23: without --rate-hz the aircraft's own rate is the bound
            from toolkit.aircraft import find_aircraft

            own = find_aircraft(args.aircraft).rate_hz
            if args.record_hz > own:
                raise InputError(f"--record-hz {args.record_hz:g}: above the integration rate {own:g} Hz of "
                                 f"aircraft '{args.aircraft}' (raise it with --rate-hz)")
    if args.w20_kts is not None:
        limits.non_negative(args.w20_kts, "--w20-kts", "kt (a wind speed)")
    for opt in ("speed_kts", "altitude_ft", "gamma_deg"):
        if getattr(args, opt) is not None:
            limits.finite(getattr(args, opt), f"--{opt.replace('_', '-')}", opt.rsplit("_", 1)[1])
    if args.inputs is not None and not args.inputs.is_file():
        raise InputError(f"--inputs {args.inputs}: no such file")
    record_hz = args.record_hz or DEFAULT_RECORD_RATE_HZ
    limits.record_memory(args.duration * record_hz, RECORD_CHANNELS, "--duration/--record-hz", "the record")


DEFAULT_RECORD_RATE_HZ = 120.0  # the simulator's default record rate (largest rate/n <= 120 Hz): the estimate


def run(args: argparse.Namespace) -> dict:
    import numpy as np

    from toolkit.sensors import measure
    from toolkit.simulate import simulate
    from toolkit.simulate.quick import csv_inputs, doublet_inputs, parse_turbulence

    if args.inputs and args.doublet:
        raise InputError("give either --inputs or --doublet, not both")
    if args.out.suffix.lower() not in (".npz", ".csv", ".mat"):
        raise InputError(f"--out {args.out}: use .npz, .csv or .mat")
    check_options(args)
    ac, v, h, g = condition(args)
    inputs = csv_inputs(args.inputs) if args.inputs else (
        doublet_inputs(args.doublet, args.duration) if args.doublet else None)
    turb = parse_turbulence(args.turbulence, args.w20_kts, args.turbulence_model)
    params = {"fcs/servo/enabled": 1.0} if args.servo else None
    tp = trim_at(args, ac, v, h, g, parameters=params)
    rec = simulate(tp, inputs, args.duration, turbulence=turb, seed=args.seed, record_hz=args.record_hz)
    if args.sensors:
        sseed = args.sensor_seed if args.sensor_seed is not None else None
        rng = np.random.default_rng(sseed if sseed is not None else [args.seed, 0x5E45])
        rec = measure(rec, args.sensors, rng)
        seeds = dict(rec.meta.get("seeds", {}))
        seeds["sensors"] = sseed if sseed is not None else f"numpy default_rng([{args.seed}, 0x5E45])"
        rec = rec.with_meta(seeds=seeds)
    rec.save(args.out)
    print(f"wrote {args.out}: {rec.n} samples x {len(rec.names)} channels, {rec.duration:g} s")
    return {"out": str(args.out), "samples": rec.n, "channels": rec.names, "duration_s": rec.duration,
            "meta": rec.meta}
