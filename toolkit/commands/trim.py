"""``trim``: trim an aircraft at a flight condition and print the trim state."""

from __future__ import annotations

import argparse
from typing import Any

from toolkit.errors import InputError, TrimError
from toolkit.units import DEG, FT, KT

VERB = "trim"
HELP = "trim an aircraft (JSBSim FULL trim) at airspeed, altitude and flight-path angle"


def add_condition(p: argparse.ArgumentParser) -> None:
    p.add_argument("--aircraft", default="trainer", help="our model under aircraft_models/ or a stock JSBSim name")
    p.add_argument("--speed-kts", type=float, default=None, help="true airspeed [kt] (default: trainer 35, else 100)")
    p.add_argument("--altitude-ft", type=float, default=None, help="altitude ASL [ft] (trainer 400, else 3000)")
    p.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle [deg]")
    p.add_argument("--rate-hz", type=float, default=None, help="integration rate (default: the aircraft's)")


MAX_GAMMA_DEG = 30.0  # the trim's own bound on the flight-path angle (toolkit.simulate.trim)


def check_condition(args: argparse.Namespace) -> None:
    """The condition options typed and ranged with their units, before JSBSim starts (issue 23: the trim's own
    messages named no option, 'trim speed is not finite: nan')."""
    from toolkit import limits

    if args.speed_kts is not None:
        limits.positive(args.speed_kts, "--speed-kts", "kt")
    if args.altitude_ft is not None:
        limits.finite(args.altitude_ft, "--altitude-ft", "ft")
    gamma = limits.finite(args.gamma_deg, "--gamma-deg", "deg")
    if abs(gamma) > MAX_GAMMA_DEG:
        raise InputError(f"--gamma-deg {gamma:g}: outside ±{MAX_GAMMA_DEG:g} deg")
    if args.rate_hz is not None:
        limits.rate(args.rate_hz, "--rate-hz")


def condition(args: argparse.Namespace) -> tuple[str, float, float, float]:
    check_condition(args)
    own = args.aircraft == "trainer"
    v = args.speed_kts if args.speed_kts is not None else (35.0 if own else 100.0)
    h = args.altitude_ft if args.altitude_ft is not None else (400.0 if own else 3000.0)
    return args.aircraft, v * KT, h * FT, args.gamma_deg * DEG


def trim_at(args: argparse.Namespace, ac: str, v: float, h: float, g: float, **kw: Any) -> Any:
    """``simulate.trim`` for the verbs' condition; a failure adds where the aircraft does trim (``envelope_hint``)."""
    from toolkit.simulate import trim

    try:
        return trim(ac, v, h, g, rate_hz=args.rate_hz, **kw)
    except TrimError as exc:
        raise TrimError(f"{exc}\n{envelope_hint(ac, v, h, str(exc), g)}") from exc


HINT_POINTS = 12  # speeds of the failure hint's ladder over the spec's 5-150 m/s: a factor 1.36 apart (coarse, cheap)


def envelope_hint(ac: str, v: float, h: float, message: str = "", gamma: float = 0.0) -> str:
    """Where the aircraft trims level at altitude ``h`` (``study.template.level_envelope`` on ``HINT_POINTS``
    speeds: seconds, more for an aircraft whose trims fail slowly) against the speed ``v`` that failed: a speed
    outside it is the likely cause (the verbs' default, 100 kt, is outside the envelope of a Cub or a jet). Not
    searched when the failed trim's ``message`` has an engine not running: that is its cause at any speed."""
    from toolkit.simulate.trim import ENGINE_STOPPED
    from toolkit.study.template import level_envelope

    if ENGINE_STOPPED in message:
        return "hint: an engine did not run at the failed trim (above): that fails the trim at any speed"
    print(f"{ac}: trim failed at {v / KT:.1f} kt; trimming {HINT_POINTS} speeds at {h / FT:.0f} ft to find where "
          "it flies level ...", flush=True)
    try:
        env = level_envelope(ac, h, HINT_POINTS)
    except TrimError:
        return (f"hint: {ac} trims level at none of {HINT_POINTS} speeds from 5 to 150 m/s at {h / FT:.0f} ft: the "
                "cause above is the aircraft's set-up, not the speed")
    lo, hi = env.span()
    where = f"{ac} trims level from {lo / KT:.0f} to {hi / KT:.0f} KTAS at {h / FT:.0f} ft " \
            f"({len(env.trimmed)} of {HINT_POINTS} speeds tried)"
    if gamma:
        where += f" (level flight: the failed trim asked a flight-path angle of {gamma / DEG:g} deg)"
    if lo <= v <= hi:
        alone = "alone " if gamma else ""
        return f"hint: {where}; {v / KT:.1f} kt is inside that, so the speed {alone}is not the cause"
    return (f"hint: {where}; {v / KT:.1f} kt is {'above' if v > hi else 'below'} it: try --speed-kts "
            f"{round((lo + hi) / 2 / KT):d}")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_condition(p)


def run(args: argparse.Namespace) -> dict:
    ac, v, h, g = condition(args)
    tp = trim_at(args, ac, v, h, g)
    s, c = tp.state, tp.controls
    print(f"{ac}: {v / KT:.1f} kt, {h / FT:.0f} ft, gamma {g / DEG:.2f} deg -> alpha {s['alpha'] / DEG:.3f} deg, "
          f"theta {s['theta'] / DEG:.3f} deg, de {c['de'] / DEG:.3f} deg, da {c['da'] / DEG:.3f} deg, "
          f"dr {c['dr'] / DEG:.3f} deg, throttle {c['throttle']:.3f}, thrust {tp.thrust_N:.2f} N")
    return tp.to_dict()
