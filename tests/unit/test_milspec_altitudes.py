"""MIL-F-8785C turbulence at every altitude as JSBSim's FGWinds takes it (``toolkit.milspec``; issue 19): by-hand
values of the low, transition and medium/high-altitude forms, the exceedance table's interpolation, and the
study's scenario and simulation stage reading the same severity curve.
"""

from __future__ import annotations

import math

import pytest

from toolkit import milspec
from toolkit.study.scenario import Scenario, Turbulence
from toolkit.study.stages import turbulence_of
from toolkit.units import FT, KT

# Rounding level of double-precision evaluations compared with values computed by hand.
ROUND_TOL = 1e-12


def test_low_altitude_forms_below_1000_ft() -> None:
    h = 300.0 * FT
    lu, lw = milspec.scale_lengths(h)
    k = 0.177 + 0.000823 * 300.0
    assert lw == pytest.approx(h, rel=ROUND_TOL)
    assert lu == pytest.approx(300.0 / k**1.2 * FT, rel=ROUND_TOL)
    su, sw = milspec.gust_intensities(h, 15.0 * KT, 3)  # light: W20 = 15 kt; the curve is not read here
    assert sw == pytest.approx(1.5 * KT, rel=ROUND_TOL)
    assert su == pytest.approx(1.5 * KT / k**0.4, rel=ROUND_TOL)
    assert milspec.gust_intensities(h, 15.0 * KT, 7) == (su, sw)


def test_medium_high_altitude_forms_above_2000_ft() -> None:
    """Lu = Lw = 1750 ft; σ of curve 3 at 5000 ft, between the 3750 and 7500 ft columns:
    7.4 + (5000 − 3750)/3750·(6.7 − 7.4) = 7.1667 ft/s (by hand)."""
    h = 5000.0 * FT
    assert milspec.scale_lengths(h) == pytest.approx((1750.0 * FT, 1750.0 * FT), rel=ROUND_TOL)
    su, sw = milspec.gust_intensities(h, 15.0 * KT, 3)
    assert su == sw == pytest.approx((7.4 + 1250.0 / 3750.0 * (6.7 - 7.4)) * FT, rel=ROUND_TOL)
    # the W20 is not read above 2000 ft; the severity is
    assert milspec.gust_intensities(h, 99.0, 3) == (su, sw)
    assert milspec.gust_intensities(h, 15.0 * KT, 6)[1] == pytest.approx((23.0 + 1250.0 / 3750.0 * 0.6) * FT)
    # end columns held: below 500 ft and above 80 000 ft
    assert milspec.exceedance_sigma(100.0 * FT, 4) == pytest.approx(8.6 * FT, rel=ROUND_TOL)
    assert milspec.exceedance_sigma(90000.0 * FT, 7) == pytest.approx(7.2 * FT, rel=ROUND_TOL)


def test_transition_is_linear_between_1000_and_2000_ft() -> None:
    """At 1500 ft: L = 1000 + 0.5·750 = 1375 ft; σ = 0.1 W20 + 0.5·(σ_curve(1500 ft) − 0.1 W20) with curve 3 at
    1500 ft 6.6 + 1000/1250·(6.9 − 6.6) = 6.84 ft/s (by hand); continuous at both ends."""
    w20 = 25.0 * FT  # 25 ft/s, JSBSim's "light" pairing
    lu, lw = milspec.scale_lengths(1500.0 * FT)
    assert lu == lw == pytest.approx(1375.0 * FT, rel=ROUND_TOL)
    su, sw = milspec.gust_intensities(1500.0 * FT, w20, 3)
    assert su == sw == pytest.approx((2.5 + 0.5 * (6.84 - 2.5)) * FT, rel=1e-9)
    for h_ft in (1000.0, 2000.0):
        lo = milspec.gust_intensities((h_ft - 1e-6) * FT, w20, 3)
        hi = milspec.gust_intensities((h_ft + 1e-6) * FT, w20, 3)
        assert lo == pytest.approx(hi, rel=1e-6)
        assert milspec.scale_lengths((h_ft - 1e-6) * FT) == pytest.approx(milspec.scale_lengths((h_ft + 1e-6) * FT))
    # the roll gust's scale length takes the same Lw
    assert milspec.roll_gust_scale_length(11.0, 1500.0 * FT) == pytest.approx(math.sqrt(lw * 11.0) / 2.6)


def test_bad_severity_is_refused() -> None:
    with pytest.raises(ValueError, match=r"1\.\.7"):
        milspec.exceedance_sigma(1000.0, 0)
    with pytest.raises(ValueError, match="gusty"):
        milspec.severity_index("gusty")


@pytest.mark.parametrize(("level", "override"), [("light", None), ("moderate", None), ("severe", 4.0),
                                                 ("moderate", 2.0)])
def test_scenario_and_simulation_stage_read_the_same_curve(level: str, override: float | None) -> None:
    """The structures' σ above 2000 ft and JSBSim's come from one severity index, with or without a W20 override
    (before, an override flew curve 3 whatever the level)."""
    tu = Turbulence.resolve(level, override)
    sim = turbulence_of(Scenario("c172p", 1524.0, tu, "fti")).resolved()
    assert sim == (tu.severity_index, pytest.approx(tu.w20_mps))
    assert tu.severity_index == milspec.SEVERITY_INDEX[level]
    assert tu.intensities(1524.0) == milspec.gust_intensities(1524.0, tu.w20_mps, tu.severity_index)
