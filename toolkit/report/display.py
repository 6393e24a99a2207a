"""Display units for the report: radians become degrees here and nowhere else in the report layer."""

from __future__ import annotations

from toolkit.units import rad_to_deg

_DISPLAY = {"rad": ("deg", rad_to_deg(1.0)), "rad/s": ("deg/s", rad_to_deg(1.0)),
            "rad/s^2": ("deg/s²", rad_to_deg(1.0)), "m/s^2": ("m/s²", 1.0)}


def display_unit(unit: str) -> tuple[str, float]:
    """(display unit, factor from SI) for a channel unit."""
    return _DISPLAY.get(unit, (unit, 1.0))


def deg(x: float) -> float:
    return rad_to_deg(x)


def fmt(x: float | None, digits: int = 4) -> str:
    """Number for a table cell: significant digits, '—' for missing."""
    if x is None:
        return "—"
    if x != x:  # nan
        return "nan"
    if x in (float("inf"), float("-inf")):
        return "∞"
    return f"{x:.{digits}g}"


# Dimensional derivatives (CONVENTIONS.md): the first letter says what is differentiated — X, Y, Z a specific force
# [m/s²], L, M, N an angular acceleration [rad/s²] — the rest by what: u, v, w a velocity [m/s]; p, q, r a rate
# [rad/s]; surfaces, alpha, beta an angle [rad]; wdot, alphadot a rate of change.
_DIM_OF = {"X": "m/s²", "Y": "m/s²", "Z": "m/s²", "L": "rad/s²", "M": "rad/s²", "N": "rad/s²"}
_PER = {"u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s", "da": "rad", "de": "rad",
        "dr": "rad", "alpha": "rad", "beta": "rad", "wdot": "m/s²", "alphadot": "rad/s", "adot": "rad/s"}


def derivative_unit(name: str) -> str:
    """Unit of a derivative as the report shows it: non-dimensional coefficients per rad (of the angle, the
    surface or the non-dimensional rate q c̄/2V, p b/2V ...; "-" for the zero-α terms), dimensional ones as
    "(what)/(by)"; "" for a name of neither form (biases, process noise)."""
    base = name.split("@")[0]
    if base.startswith("C") and len(base) > 2:
        return "-" if base.endswith("0") else "1/rad"
    head, tail = base[:1], base[1:]
    if head in _DIM_OF and tail in _PER:
        return f"({_DIM_OF[head]})/({_PER[tail]})"
    return ""
