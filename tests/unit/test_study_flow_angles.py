"""The gust structures output the flow angle the suite measures (issue 20; docs/study.md, "Data systems").

A vane measures the aerodynamic α, β; a data system without vanes (``ardupilot``: AOA/SSA, the sensor sources
``alpha_inertial``, ``beta_inertial``) the flow angles of the inertial velocity. On a JSBSim true record in light
turbulence, the structures' outputs evaluated at the record's true states equal the sensor's derived inertial angle
(``toolkit.sensors.derived``) when the scenario says inertial, and the record's aerodynamic angle when it says vane.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from toolkit import milspec
from toolkit.sensors import derived
from toolkit.study import stages
from toolkit.study.lat_gust import LatGustNed, ned_to_body_rows, to_ned
from toolkit.study.lon_gust import GUST_STATES, LonGust
from toolkit.study.spec import load_study_spec
from toolkit.study.structures import LatGust
from toolkit.timehistory import TimeHistory

ROOT = Path(__file__).resolve().parents[2]
# Double-precision evaluation of the same angle along two algebraic paths (asin, atan2 of sums of ~20 m/s terms).
ANGLE_TOL = 1e-9


class _SixGusts(LonGust):
    """``lon_gust`` carrying all six gusts (as ``lon_gust6_power``), so the true record's gusts are its states."""

    carried_gusts = GUST_STATES


@functools.lru_cache(maxsize=1)
def _flight() -> tuple[Any, TimeHistory]:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    tp = stages.trim(spec.aircraft, spec.conditions[0])
    t = np.arange(0.0, 6.0, 0.01)
    step = np.where((t > 0.5) & (t < 1.5), 1.0, np.where((t >= 1.5) & (t < 2.5), -1.0, 0.0))
    inputs = TimeHistory(t, {"dr": 0.08 * step, "da": 0.04 * step}, {"dr": "rad", "da": "rad"})
    from toolkit.simulate.run import simulate

    true = simulate(tp, inputs, 6.0, turbulence=stages.turbulence_of(spec.scenario()), seed=11, rate_hz=100,
                    record_hz=100)
    return tp, true


def _scenario(suite: str) -> Any:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml").with_overrides("lateral", sensors=suite)
    return spec.scenario()


def _outputs(structure: Any, x: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    model = structure.model
    th = np.array([0.0 if n.startswith("b") else float(structure.defaults.get(n, 0.0)) for n in model.parameters])
    y = model.g(0.0, x, u, th)
    return {n: y[..., i] for i, n in enumerate(model.outputs)}


def test_the_scenario_says_which_flow_angles_the_suite_measures_inertially() -> None:
    assert _scenario("ardupilot").inertial_angles == frozenset({"alpha", "beta"})
    assert _scenario("fti").inertial_angles == frozenset()
    assert _scenario("ardupilot_vanes").inertial_angles == frozenset()


def test_lat_gust_outputs_the_inertial_beta_with_zr_and_the_vane_beta_without() -> None:
    tp, true = _flight()
    b = tp.geometry["b_m"]
    k = milspec.yaw_gust_length(b)
    V, rg, vg = true["V"], true["rg"], true["vg"]
    v_air = V * np.sin(true["beta"])
    v_in = np.sqrt((true["u"] + true["ug"]) ** 2 + (true["v"] + vg) ** 2 + (true["w"] + true["wg"]) ** 2)
    beta_in = derived(true, "beta_inertial")
    assert np.max(np.abs(beta_in - true["beta"])) > 0.01  # the gust is in the test (light turbulence)
    eta, zr = v_air + k * rg, rg - vg / k
    zeros = np.zeros_like(V)

    def inputs(speed: np.ndarray) -> np.ndarray:
        return np.stack([true["da"], true["dr"], speed, true["q"], true["phi"], true["theta"], true["alpha"]], -1)

    vane = LatGust(tp, _scenario("ardupilot_vanes")).build()
    assert vane.model.states == ("eta", "p", "r", "pg", "rg")
    x_vane = np.stack([eta, true["p"], true["r"], zeros, rg], -1)
    np.testing.assert_allclose(_outputs(vane, x_vane, inputs(V))["beta"], true["beta"], rtol=0, atol=ANGLE_TOL)

    ins = LatGust(tp, _scenario("ardupilot")).build()
    assert ins.model.states == ("eta", "p", "r", "pg", "rg", "zr")
    assert ins.process_noise["zr"] == {"start": 0.0, "free": False}
    x_in = np.stack([eta, true["p"], true["r"], zeros, rg, zr], -1)
    # divided by the inertial speed (the EKF's), the output is the sensor's angle to rounding
    np.testing.assert_allclose(_outputs(ins, x_in, inputs(v_in))["beta"], beta_in, rtol=0, atol=ANGLE_TOL)
    # divided by the measured airspeed (what the structure has): the mean-value bound of asin's two arguments
    got = _outputs(ins, x_in, inputs(V))["beta"]
    s_air, s_in = (v_air + vg) / V, (v_air + vg) / v_in
    bound = np.abs(s_air - s_in) / np.sqrt(1.0 - np.maximum(s_air ** 2, s_in ** 2))
    assert np.all(np.abs(got - beta_in) <= bound + ANGLE_TOL)
    # the exact yaw-gust law: vg = k·(rg − zr) decays with Milspec's side-gust time constant, ζ̇r = −rg/τr
    xdot = ins.model.f(0.0, x_in, inputs(V), np.zeros(len(ins.model.parameters)))
    vg_dot = k * (xdot[..., 4] - xdot[..., 5])
    lu = milspec.scale_lengths(_scenario("ardupilot").gust_height_m)[0]
    np.testing.assert_allclose(vg_dot, -(2.0 * tp.state["V"] / lu) * vg, rtol=1e-9, atol=1e-12)


def test_lat_gust_ned_outputs_beta_of_its_inertial_side_velocity() -> None:
    tp, true = _flight()
    rows = ned_to_body_rows(true["phi"], true["theta"], true["psi"])
    north, east, down = to_ned(rows, true["ug"], true["vg"], true["wg"])
    beta0 = tp.state.get("beta", 0.0)
    V = true["V"]
    v_in = true["v"] + true["vg"]
    zeros = np.zeros_like(V)
    u = np.stack([true["da"], true["dr"], V, true["q"], true["phi"], true["theta"], true["alpha"], true["psi"]], -1)
    for suite, want in (("ardupilot_vanes", true["beta"]), ("ardupilot", None)):
        s = LatGustNed(tp, _scenario(suite)).build()
        v_state = v_in - V * np.sin(beta0)  # about the trim: β = asin(sin β0 + v/V)
        x = np.stack([v_state, true["p"], true["r"], north, east, down, zeros, zeros, zeros], -1)
        got = _outputs(s, x, u)["beta"]
        expect = want if want is not None else np.arcsin(v_in / V)
        np.testing.assert_allclose(got, expect, rtol=0, atol=ANGLE_TOL)


@pytest.mark.parametrize("suite", ["ardupilot_vanes", "ardupilot"])
def test_lon_gust_outputs_the_alpha_the_suite_measures(suite: str) -> None:
    tp, true = _flight()
    scenario = _scenario(suite)
    s = _SixGusts(tp, scenario).build()
    assert s.model.states == ("u", "w", "theta", "q", *GUST_STATES)
    ui, wi = true["u"] + true["ug"], true["w"] + true["wg"]
    scale = np.sqrt(np.sqrt(ui * ui + wi * wi) / tp.state["V"])  # the states are the gusts at the trim's speed
    rows = ned_to_body_rows(true["phi"], true["theta"], true["psi"])
    north, east, down = to_ned(rows, true["ug"], true["vg"], true["wg"])
    zeros = np.zeros_like(ui)
    x = np.stack([ui, wi, true["theta"], true["q"], north / scale, east / scale, down / scale, zeros, zeros, zeros],
                 -1)
    inertial = scenario.inertial("alpha")
    beta = derived(true, "beta_inertial") if inertial else true["beta"]
    u = np.stack([true["de"], true["thrust"], true["phi"], true["psi"], true["p"], true["r"], beta], -1)
    y = _outputs(s, x, u)
    alpha = derived(true, "alpha_inertial") if inertial else true["alpha"]
    np.testing.assert_allclose(y["alpha"], alpha, rtol=0, atol=ANGLE_TOL)
    np.testing.assert_allclose(y["V"], true["V"], rtol=1e-9)  # the airspeed from the β the suite measures
