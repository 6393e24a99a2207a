"""MIL-F-8785C Dryden turbulence: the handbook facts the simulator and the model structures share, written once.

MIL-F-8785C, *Flying Qualities of Piloted Airplanes* (1980), Sect. 3.7.2.1 (wind speed at 20 ft of the named
low-altitude levels), Sect. 3.7.2.3, Figs. 10-11 (h in ft, clipped at 10 ft; JSBSim's FGWinds takes the same forms
with the height above sea level, ../shared/notes/jsbsim.md):

    Lw = h,  Lu = Lv = h / (0.177 + 0.000823 h)^1.2,  σw = 0.1 W20,  σu = σv = σw / (0.177 + 0.000823 h)^0.4

below 1000 ft; Lw = 1750 ft above 2000 ft, linear between (the medium-altitude value, MIL-F-8785C Sect. 3.7.2.2).
The rotary gusts of JSBSim's "Milspec" model are the MIL-STD-1797A forms of Yeager 1998 (NASA CR-206937),
Eqs. 9-10 and 33-35: τp = Lp/V with Lp = √(Lw·b)/2.6, τq = 4b/(πV), τr = 3b/(πV).
This module imports nothing of the toolkit but ``units``: ``simulate`` and ``study`` both sit above it.
"""

from __future__ import annotations

import math

from toolkit.units import FT, KT

LOW_ALTITUDE_FT = 1000.0  # upper end of the low-altitude model
MEDIUM_ALTITUDE_FT = 2000.0  # from here up Lw = MEDIUM_LW_FT
MEDIUM_LW_FT = 1750.0
MIN_HEIGHT_FT = 10.0  # the figures start at 10 ft
# Sect. 3.7.2.1: wind speed at 20 ft [kt] (× KT for m/s) of the named low-altitude turbulence levels ("none": calm)
TURBULENCE_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
TURBULENCE_LEVELS = ("none", *TURBULENCE_W20_KT)
__all__ = ["KT", "LOW_ALTITUDE_FT", "TURBULENCE_LEVELS", "TURBULENCE_W20_KT", "low_altitude_scale_lengths",
           "low_altitude_sigmas", "pitch_gust_wavenumber", "roll_gust_scale_length", "roll_gust_time_constant",
           "vertical_scale_length", "w20_mps", "yaw_gust_length", "yaw_gust_wavenumber"]


def w20_mps(level: str, override_mps: float | None = None) -> float:
    """The wind speed at 20 ft [m/s] of a turbulence level (0 for "none"); ``override_mps`` wins when given."""
    if override_mps is not None:
        return float(override_mps)
    return 0.0 if level == "none" else TURBULENCE_W20_KT[level] * KT


def _k(h_m: float) -> tuple[float, float]:
    h_ft = min(max(h_m / FT, MIN_HEIGHT_FT), LOW_ALTITUDE_FT)
    return h_ft, 0.177 + 0.000823 * h_ft


def _lw_ft(h_ft: float) -> float:
    if h_ft <= LOW_ALTITUDE_FT:
        return h_ft
    if h_ft >= MEDIUM_ALTITUDE_FT:
        return MEDIUM_LW_FT
    slope = (MEDIUM_LW_FT - LOW_ALTITUDE_FT) / (MEDIUM_ALTITUDE_FT - LOW_ALTITUDE_FT)
    return LOW_ALTITUDE_FT + slope * (h_ft - LOW_ALTITUDE_FT)


def vertical_scale_length(h_m: float) -> float:
    """Lw [m] at height h [m]: h below 1000 ft (Fig. 10), 1750 ft above 2000 ft, linear between."""
    return _lw_ft(max(h_m / FT, MIN_HEIGHT_FT)) * FT


def low_altitude_scale_lengths(h_m: float) -> tuple[float, float]:
    """(Lu = Lv, Lw) [m] at height h [m] (Fig. 10), h clipped to 10-1000 ft."""
    h_ft, k = _k(h_m)
    return h_ft / k**1.2 * FT, _lw_ft(h_ft) * FT


def low_altitude_sigmas(h_m: float, w20_mps: float) -> tuple[float, float]:
    """(σu = σv, σw) [m/s] at height h [m] for the wind speed W20 at 20 ft [m/s] (Fig. 11)."""
    _, k = _k(h_m)
    sw = 0.1 * w20_mps
    return sw / k**0.4, sw


def roll_gust_scale_length(b_m: float, h_m: float) -> float:
    """Lp = √(Lw·b)/2.6 [m] of the roll gust (Yeager 1998, Eqs. 9-10) for the span b [m] at height h [m]."""
    return math.sqrt(vertical_scale_length(h_m) * b_m) / 2.6


def roll_gust_time_constant(b_m: float, h_m: float, V: float) -> float:
    """τp = Lp/V [s] of the roll gust p_g of JSBSim's "Milspec" turbulence (Yeager 1998, Eq. 33). (The MIL-F-8785C
    Dryden filter has 4b/(πV) instead: 0.11 s for the trainer, where the simulator's p_g decorrelates in
    0.2-0.27 s.)"""
    return roll_gust_scale_length(b_m, h_m) / V


def pitch_gust_wavenumber(b_m: float) -> float:
    """1/(V·τq) = π/(4b) [1/m] of the pitch gust, τq = 4b/(πV) (Yeager 1998, Eq. 34)."""
    return math.pi / (4.0 * b_m)


def yaw_gust_wavenumber(b_m: float) -> float:
    """1/(V·τr) = π/(3b) [1/m] of the yaw gust, τr = 3b/(πV) (Yeager 1998, Eq. 35)."""
    return math.pi / (3.0 * b_m)


def yaw_gust_length(b_m: float) -> float:
    """V·τr = 3b/π [m] of the yaw gust (Yeager 1998, Eq. 35)."""
    return 3.0 * b_m / math.pi
