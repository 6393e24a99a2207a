"""``truth``: the simulator's stability and control derivatives at a trim point."""

from __future__ import annotations

import argparse
import math

from toolkit.commands.trim import add_condition, condition, trim_at
from toolkit.errors import InputError

VERB = "truth"
MAX_STEP = 0.1  # rad (6 deg) or 0.1 in a non-dimensional rate: central differences beyond it leave the linear range
HELP = "derivatives at a trim point by central differences of the aero model about the actual c.g."


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_condition(p)
    p.add_argument("--step", type=float, default=None, help="finite-difference step (rad / non-dim rate), 1e-3")
    p.add_argument("--modes", action="store_true", help="also compare modes with jsbsim.FGLinearization")


def run(args: argparse.Namespace) -> dict:
    from toolkit.simulate import linearization_modes, truth, truth_modes

    if args.step is not None and not (math.isfinite(args.step) and 0.0 < args.step <= MAX_STEP):
        raise InputError(f"--step {args.step!r}: must be positive and at most {MAX_STEP:g} [rad, non-dim. rate]")
    ac, v, h, g = condition(args)
    tp = trim_at(args, ac, v, h, g)
    t = truth(tp, step=args.step)
    for k, val in t.nondimensional.items():
        print(f"{k:10s} {val: .6g}")
    out = t.to_dict()
    if args.modes:
        mt, ml = truth_modes(t), linearization_modes(tp)
        out["modes"] = {}
        for name in mt:
            a, b = mt[name], ml.get(name)
            line = {"truth": {"omega_n": a.omega_n, "zeta": a.zeta}}
            if b is not None:
                line["fglinearization"] = {"omega_n": b.omega_n, "zeta": b.zeta}
            out["modes"][name] = line
            print(f"{name:13s} truth wn {a.omega_n:.4f} zeta {a.zeta:.4f}"
                  + (f" | FGLinearization wn {b.omega_n:.4f} zeta {b.zeta:.4f}" if b else ""))
    return out
