"""The heading is continuous wherever a model takes it (issue 4: JSBSim's psi-rad is modulo 2π, and a heading held
at north jumped between 0 and 2π; interpolated between samples as a model input, the midpoint π turned the north
gust round in lon_gust's gust rotation — docs/notes/2026-12-study.md, item 13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.study.blocks import pick
from toolkit.study.records import FlightRecord
from toolkit.timehistory import TimeHistory

# A heading step between two samples of a continuous heading: the rates of an aircraft stay below ~3 rad/s, so at
# 100-500 Hz a real change is below 0.03 rad; a 2π wrap is 6.28.
MAX_STEP_RAD = 0.5


def test_models_take_the_heading_unwrapped() -> None:
    t = np.arange(6) * 0.01
    psi = np.array([0.002, 2 * math.pi - 0.001, 0.001, 2 * math.pi - 0.003, 0.0, 0.004])
    th = TimeHistory(t, {"psi": psi, "theta": psi}, {"psi": "rad", "theta": "rad"}, {})
    rec = FlightRecord("m", th, th, {})
    got = pick(rec, "psi")
    assert np.max(np.abs(np.diff(got))) < 0.01
    np.testing.assert_allclose(np.cos(got), np.cos(psi), atol=1e-12)
    assert np.array_equal(pick(rec, "theta"), psi)  # only the circular channels are unwrapped


@pytest.mark.jsbsim
def test_simulated_heading_is_continuous_across_north() -> None:
    pytest.importorskip("jsbsim")
    from toolkit.simulate import Turbulence, simulate, trim

    tp = trim("trainer", 17.9, 100.0, parameters={"fcs/servo/enabled": 1})
    rec = simulate(tp, None, 6.0, turbulence=Turbulence(severity="moderate"), seed=3, wings_level=True)
    psi = rec["psi"]
    near_north = np.all(np.cos(psi) > 0.9)
    assert near_north and np.any(np.sin(psi) < 0) and np.any(np.sin(psi) > 0), "the flight did not cross north"
    assert np.max(np.abs(np.diff(psi))) < MAX_STEP_RAD
