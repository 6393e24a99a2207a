"""MIL-F-8785C Dryden turbulence: the handbook facts the simulator and the model structures share, written once.

MIL-F-8785C, *Flying Qualities of Piloted Airplanes* (1980), Sect. 3.7.2.1 (wind speed at 20 ft of the named
low-altitude levels), Sect. 3.7.2.3, Figs. 10-11 (h in ft, clipped at 10 ft; JSBSim's FGWinds takes the same forms
with the height above sea level, ../shared/notes/jsbsim.md):

    Lw = h,  Lu = Lv = h / (0.177 + 0.000823 h)^1.2,  σw = 0.1 W20,  σu = σv = σw / (0.177 + 0.000823 h)^0.4

below 1000 ft. Medium/high altitude (above 2000 ft, Sect. 3.7.2.2, Fig. 7): Lu = Lw = 1750 ft and σu = σv = σw from
the probability-of-exceedance curves (``exceedance_sigma``); between 1000 and 2000 ft both scale lengths and both
intensities are linear in h from their 1000 ft values to the 2000 ft ones. This is what JSBSim flies
(src/models/atmosphere/FGWinds.cpp, ``FGWinds::Turbulence``, JSBSim master 0b688c8, read 2026-12-24), for both
``atmosphere/turb-type`` 3 "Milspec" and 4 "Tustin" (the same σ and L; the type only changes the filters):
- type 3 Milspec (the study's): MIL-STD-1797A first-order forms by Euler, ug with τu = Lu/V, vg with Lu/(2V), wg with
  Lw/(2V), pg with τp = Lp/V, qg, rg the lagged derivatives of wg, vg (Yeager 1998 Eqs. 30-35). Above 2000 ft the
  v and w filters therefore take Lw/2 = 875 ft as their time length: MIL-F-8785C's "Lu = 2Lv = 2Lw = 1750 ft" of the
  Dryden form is JSBSim's Lu = Lw = 1750 ft with the factor 2 in the filter.
- type 4 Tustin: ug, pg first order, vg, wg the second-order Dryden filters with ω = V/Lu, V/Lw (Yeager Eqs. 18-26).
  The study's gust-state structures (``toolkit.study.lon_gust``, ``lat_gust``) carry the type-3 forms.
- the severity index (``atmosphere/turbulence/milspec/severity``, 1-7; 0 switches the model off at every height)
  picks the exceedance curve: the named levels are light 3 (10⁻² probability of exceedance), moderate 4 (10⁻³),
  severe 6 (10⁻⁵) (``SEVERITY_INDEX``); W20 (``windspeed_at_20ft_AGL-fps``) is read below 2000 ft only.
- the height is the altitude above sea level (FGWinds::Turbulence(in.AltitudeASL)), clipped at 10 ft.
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
# Probability-of-exceedance curve index of the named levels above 2000 ft (MIL-F-8785C Fig. 7: light 10⁻², moderate
# 10⁻³, severe 10⁻⁵), the pairing JSBSim's property documentation gives and ``toolkit.simulate`` flies.
SEVERITY_INDEX = {"light": 3, "moderate": 4, "severe": 6}
# MIL-F-8785C Fig. 7 as JSBSim tabulates it (FGWinds.cpp, POE_Table): σ [ft/s] of curves 1-7 at these heights [ft];
# linear in h between the columns, the end columns held beyond them (FGTable::GetValue).
EXCEEDANCE_HEIGHTS_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                         75000.0, 80000.0)
EXCEEDANCE_SIGMA_FPS = (
    (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
)
__all__ = ["EXCEEDANCE_HEIGHTS_FT", "EXCEEDANCE_SIGMA_FPS", "KT", "LOW_ALTITUDE_FT", "SEVERITY_INDEX",
           "TURBULENCE_LEVELS", "TURBULENCE_W20_KT", "exceedance_sigma", "gust_intensities",
           "low_altitude_scale_lengths", "low_altitude_sigmas", "pitch_gust_wavenumber", "roll_gust_scale_length",
           "roll_gust_time_constant", "scale_lengths", "severity_index", "vertical_scale_length", "w20_mps",
           "yaw_gust_length", "yaw_gust_wavenumber"]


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


def severity_index(level: str) -> int:
    """The probability-of-exceedance curve (1-7) of a named turbulence level; 0 for "none" (JSBSim: no turbulence)."""
    if level == "none":
        return 0
    if level not in SEVERITY_INDEX:
        raise ValueError(f"turbulence level '{level}' is not one of {', '.join(TURBULENCE_LEVELS)}")
    return SEVERITY_INDEX[level]


def exceedance_sigma(h_m: float, index: int) -> float:
    """σ [m/s] of the medium/high-altitude turbulence at height h [m] on probability-of-exceedance curve ``index``
    (1-7; MIL-F-8785C Fig. 7, JSBSim's table): linear in h between the tabulated heights, the end values beyond."""
    if not 1 <= index <= len(EXCEEDANCE_SIGMA_FPS):
        raise ValueError(f"turbulence severity index must be 1..{len(EXCEEDANCE_SIGMA_FPS)}, got {index}")
    row = EXCEEDANCE_SIGMA_FPS[index - 1]
    return float(_interp(h_m / FT, EXCEEDANCE_HEIGHTS_FT, row)) * FT


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    if x <= xs[0]:
        return ys[0]
    for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:], strict=False):
        if x <= x1:
            return y0 + (x - x0) / (x1 - x0) * (y1 - y0)
    return ys[-1]


def _blend(h_ft: float) -> float:
    """0 at or below 1000 ft, 1 at or above 2000 ft, linear between (FGWinds' medium-altitude transition)."""
    return min(max((h_ft - LOW_ALTITUDE_FT) / (MEDIUM_ALTITUDE_FT - LOW_ALTITUDE_FT), 0.0), 1.0)


def scale_lengths(h_m: float) -> tuple[float, float]:
    """(Lu = Lv, Lw) [m] at any height h [m] (ASL, clipped at 10 ft) as JSBSim's Milspec/Tustin take them: the
    low-altitude forms below 1000 ft, 1750 ft for both above 2000 ft, linear between (module docstring)."""
    h_ft = max(h_m / FT, MIN_HEIGHT_FT)
    if h_ft <= LOW_ALTITUDE_FT:
        return low_altitude_scale_lengths(h_m)
    return _lw_ft(h_ft) * FT, _lw_ft(h_ft) * FT


def gust_intensities(h_m: float, w20_mps: float, index: int) -> tuple[float, float]:
    """(σu = σv, σw) [m/s] at any height h [m] (ASL): the low-altitude forms of W20 below 1000 ft, the exceedance
    curve ``index`` above 2000 ft (σu = σw), linear between from 0.1·W20 (module docstring; FGWinds.cpp)."""
    h_ft = max(h_m / FT, MIN_HEIGHT_FT)
    if h_ft <= LOW_ALTITUDE_FT:
        return low_altitude_sigmas(h_m, w20_mps)
    low = 0.1 * w20_mps
    s = low + _blend(h_ft) * (exceedance_sigma(h_m, index) - low)
    return s, s
