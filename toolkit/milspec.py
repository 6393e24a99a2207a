"""MIL-F-8785C Dryden turbulence below 1000 ft: the handbook formulas the simulator and the model structures share.

MIL-F-8785C, *Flying Qualities of Piloted Airplanes* (1980), Sect. 3.7.2.3, Figs. 10-11 (h in ft, clipped to
10-1000 ft here; JSBSim's FGWinds takes the same forms with the height above sea level):

    Lw = h,  Lu = Lv = h / (0.177 + 0.000823 h)^1.2,  σw = 0.1 W20,  σu = σv = σw / (0.177 + 0.000823 h)^0.4

Above 1000 ft the specification has other forms; callers refuse those heights with their own message.
"""

from __future__ import annotations

from toolkit.units import FT

LOW_ALTITUDE_FT = 1000.0  # upper end of the low-altitude model


def _k(h_m: float) -> tuple[float, float]:
    h_ft = min(max(h_m / FT, 10.0), LOW_ALTITUDE_FT)
    return h_ft, 0.177 + 0.000823 * h_ft


def low_altitude_scale_lengths(h_m: float) -> tuple[float, float]:
    """(Lu = Lv, Lw) [m] at height h [m] (Fig. 10)."""
    h_ft, k = _k(h_m)
    return h_ft / k**1.2 * FT, h_ft * FT


def low_altitude_sigmas(h_m: float, w20_mps: float) -> tuple[float, float]:
    """(σu = σv, σw) [m/s] at height h [m] for the wind speed W20 at 20 ft [m/s] (Fig. 11)."""
    _, k = _k(h_m)
    sw = 0.1 * w20_mps
    return sw / k**0.4, sw
