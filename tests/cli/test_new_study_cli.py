"""Issue 21, acceptance 3 (the spec half): ``new-study`` writes a valid study spec for a stock aircraft, timed
from the truth's modes, with amplitudes inside the linear range in calm air, standing above the gusts in turbulence
(brief 3 of session 3: the J3Cub's 1.2 deg elevator 3-2-1-1 was 1.1x the gust-driven alpha rms in light turbulence
and identified Cmalpha -0.03 against -1.55), and a comment on every derived number."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from toolkit.cli import main
from toolkit.inputs import OMEGA_DT
from toolkit.simulate import trim, truth, truth_modes
from toolkit.study.spec import load_study_spec
from toolkit.study.template import (
    LINEAR_FRACTION,
    MONTE_CARLO_RUNS,
    RESPONSE_CHANNEL,
    SIGNAL_TO_TURBULENCE,
    TURBULENCE_TRAVEL_FRACTION,
    raise_above_turbulence,
)

pytestmark = pytest.mark.jsbsim

STEP_ABS = 1e-3  # step_s is written with three decimals
# the written amplitude has one decimal and the response is only nearly linear in it: a ratio a few per cent below
# the target (or an amplitude 0.05 deg below the travel bound) is the rounding, not a miss
RATIO_ROUNDING = 0.9


@pytest.fixture(scope="module")
def j3cub_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The calm-air spec: amplitudes from the linear range and the briefing limits alone."""
    out = tmp_path_factory.mktemp("new_study") / "J3Cub.toml"
    assert main(["new-study", "--aircraft", "J3Cub", "--turbulence", "none", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def j3cub_light(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default spec (light turbulence): amplitudes raised above the gusts."""
    out = tmp_path_factory.mktemp("new_study_light") / "J3Cub.toml"
    assert main(["new-study", "--aircraft", "J3Cub", "--out", str(out)]) == 0
    return out


def test_spec_validates_and_flies_inside_the_envelope(j3cub_spec: Path) -> None:
    spec = load_study_spec(j3cub_spec)
    cond = spec.conditions[0]
    br = spec.briefing
    assert spec.aircraft == "J3Cub"
    assert br.airspeed_min_mps < cond.airspeed_mps < br.airspeed_max_mps
    trim("J3Cub", cond.airspeed_mps, cond.altitude_m)  # the written cruise trims
    assert {m.surface for m in spec.maneuvers} == {"elevator", "aileron", "rudder"}
    assert {m.use for m in spec.maneuvers} == {"estimation", "validation"}


def test_timing_from_the_truths_modes(j3cub_spec: Path) -> None:
    spec = load_study_spec(j3cub_spec)
    cond = spec.conditions[0]
    modes = truth_modes(truth(trim("J3Cub", cond.airspeed_mps, cond.altitude_m)))
    for m in spec.maneuvers:
        if m.target_mode in modes:
            want = OMEGA_DT[m.design] / modes[m.target_mode].omega_n
            assert m.step_s == pytest.approx(want, abs=STEP_ABS), m.name


def test_every_derived_number_says_where_it_came_from(j3cub_spec: Path) -> None:
    lines = j3cub_spec.read_text().splitlines()
    for key in ("airspeed_mps", "amplitude_deg", "step_s", "airspeed_min_mps", "airspeed_max_mps", "master"):
        for line in (x for x in lines if x.startswith(f"{key} =")):
            assert "#" in line, line
    doc = tomllib.loads(j3cub_spec.read_text())
    for m in doc["maneuvers"]:
        line = next(x for x in lines if x.startswith(f"amplitude_deg = {m['amplitude_deg']:.1f}"))
        assert "linear range" in line and "flown in calm air" in line


def test_amplitudes_keep_alpha_in_the_linear_range(j3cub_spec: Path) -> None:
    """Every elevator maneuver, built by the study's own input design (all repeats) and flown in calm air, keeps
    Δα within the linear lift range of the model at the cruise."""
    import numpy as np

    from toolkit.simulate import simulate
    from toolkit.study import stages as study_stages
    from toolkit.study.template import linear_alpha_range

    spec = load_study_spec(j3cub_spec)
    cond = spec.conditions[0]
    tp = trim("J3Cub", cond.airspeed_mps, cond.altitude_m)
    limit = linear_alpha_range(tp)
    for m in (x for x in spec.maneuvers if x.surface == "elevator"):
        d, _ = study_stages.design(m, [], spec.sensor_rate_hz)
        inputs = study_stages.full_input(d, m)
        rec = simulate(tp, inputs, inputs.duration)
        assert float(np.max(np.abs(rec["alpha"] - tp.state["alpha"]))) <= limit, m.name
    assert 0 < LINEAR_FRACTION < 1


def test_never_overwrites(j3cub_spec: Path) -> None:
    before = j3cub_spec.read_text()
    assert main(["new-study", "--aircraft", "J3Cub", "--out", str(j3cub_spec)]) == 2
    assert j3cub_spec.read_text() == before


def test_raise_above_turbulence_rule() -> None:
    # peak 0.6 at 1.2 deg against a gust rms of 0.5: 3 x 0.5 / 0.6 x 1.2 = 3.0 deg; capped by the ceiling; kept
    # when the input already stands out or nothing responds
    assert raise_above_turbulence(1.2, 0.6, 0.5, 10.0) == pytest.approx(3.0)
    assert raise_above_turbulence(1.2, 0.6, 0.5, 2.0) == pytest.approx(2.0)
    assert raise_above_turbulence(1.2, 2.0, 0.5, 10.0) == 1.2
    assert raise_above_turbulence(1.2, 0.0, 0.5, 10.0) == 1.2


def test_light_turbulence_inputs_stand_above_the_gusts(j3cub_light: Path) -> None:
    """Each maneuver of the light-turbulence spec, one repeat flown in calm air, peaks at SIGNAL_TO_TURBULENCE x the
    gust-driven rms of its response channel (the rehearsal without input), or uses the travel the rule allows."""
    import numpy as np

    from toolkit.simulate import simulate
    from toolkit.study import stages as study_stages
    from toolkit.study.template import gust_response_rms

    spec = load_study_spec(j3cub_light)
    doc = tomllib.loads(j3cub_light.read_text())
    assert doc["turbulence"]["level"] == "light"
    throw = doc["briefing"]["surface_throw_deg"]
    cond = spec.conditions[0]
    tp = trim("J3Cub", cond.airspeed_mps, cond.altitude_m)
    for line in (x for x in j3cub_light.read_text().splitlines() if x.startswith("amplitude_deg")):
        assert "turbulence:" in line, line  # each amplitude says how it stands against the gusts
    for m in (x for x in spec.maneuvers if x.use == "estimation"):
        d, _ = study_stages.design(m, [], spec.sensor_rate_hz)
        inputs = study_stages.full_input(d, m)
        one = inputs.duration / m.repeats
        rec = simulate(tp, inputs, one)
        ch = RESPONSE_CHANNEL[m.surface]
        ref = tp.state[ch] if ch in ("alpha", "beta") else 0.0
        peak = float(np.max(np.abs(rec[ch] - ref)))
        gust = gust_response_rms(tp, "light", round(one, 1))[ch]
        at_travel = math.degrees(m.amplitude_rad) >= TURBULENCE_TRAVEL_FRACTION * throw[m.surface] - 0.05
        assert peak >= RATIO_ROUNDING * SIGNAL_TO_TURBULENCE * gust or at_travel, (m.name, peak, gust)


def test_light_turbulence_spec_carries_what_identifies(j3cub_light: Path) -> None:
    """Brief 3 of session 11: in turbulence the J3Cub's lon_nonlinear alone missed Cmalpha by 15 sigma; the spec
    now lets the model-structure check choose among the gust-state and (the J3Cub has a propeller) power-effect
    structures, as the c172p's does, and flies the shipped specs' Monte Carlo."""
    doc = tomllib.loads(j3cub_light.read_text())
    lon = next(m for m in doc["models"] if m["name"] == "longitudinal")
    lat = next(m for m in doc["models"] if m["name"] == "lateral")
    assert lon["structure"] == "lon_nonlinear"
    assert set(lon["candidates"]) == {"lon_slipstream", "lon_power", "lon_gust", "lon_gust_power", "lon_gust6_power"}
    assert lat["structure"] == "lat_gust"
    assert doc["monte_carlo"]["runs"] == MONTE_CARLO_RUNS > 0
    lines = j3cub_light.read_text().splitlines()
    for key in ("candidates", "runs"):
        at = next(i for i, x in enumerate(lines) if x.startswith(f"{key} ="))
        assert "#" in lines[at] or lines[at + 1].lstrip().startswith("#"), lines[at]  # says where it comes from


def test_calm_spec_checks_the_power_effects_only(j3cub_spec: Path) -> None:
    doc = tomllib.loads(j3cub_spec.read_text())
    lon = next(m for m in doc["models"] if m["name"] == "longitudinal")
    # no gust states without turbulence; the elevator's drag alone besides the power effects
    assert lon["candidates"] == ["lon_drag", "lon_slipstream", "lon_power"]
    lat = next(m for m in doc["models"] if m["name"] == "lateral")
    assert (lat["structure"], lat["candidates"]) == ("lat_linear", ["lat_gust"])  # the check picks by BIC


def test_priors_carry_the_predictions_measured_error(j3cub_spec: Path) -> None:
    """The α̇ and q lift/moment priors at PREDICTION_PRIOR_REL_STD of the prediction: short-period data tell CLα and
    Cmα from the α̇ terms only through k·Zα, so a prior narrower than the prediction's error sets them (J3Cub)."""
    from toolkit.study.template import PREDICTION_PRIOR_REL_STD

    lon = next(m for m in tomllib.loads(j3cub_spec.read_text())["models"] if m["name"] == "longitudinal")
    assert lon["priors"] == {n: {"source": "prediction", "rel_std": PREDICTION_PRIOR_REL_STD}
                             for n in ("CLq", "CLadot", "Cmadot")}


def test_candidates_follow_the_propeller_and_the_air() -> None:
    """Generic, not per aircraft: the list depends on whether the model has a propeller (the t6texan2's thruster
    is 'direct': no slipstream to model) and on the spec's turbulence."""
    from toolkit.study.propulsion import propellers
    from toolkit.study.template import lon_candidates

    assert not propellers("t6texan2") and propellers("J3Cub")
    assert lon_candidates(False, "light") == ("lon_gust",)
    assert lon_candidates(False, "none") == ("lon_drag",)
    assert lon_candidates(True, "none") == ("lon_drag", "lon_slipstream", "lon_power")
    assert lon_candidates(True, "moderate") == ("lon_slipstream", "lon_power", "lon_gust", "lon_gust_power",
                                                "lon_gust6_power")  # the c172p spec's list


def test_cruise_avoids_the_pitch_tables_breakpoint(j3cub_light: Path) -> None:
    """The J3Cub's propwash pitching moment (CT qbar S b f(alpha), its table 0 below alpha = -0.01 rad) breaks 0.7 deg
    above the trim at the envelope's middle (63 KTAS): Cm leaves a line by 7.8 % at +-1 deg, so the linear range there
    is +-0.5 deg where CL alone gave +-1.0; new-study moves the cruise to a speed of the envelope with +-2 deg."""
    from toolkit.study.template import LINEAR_ENOUGH_DEG, linear_alpha_range
    from toolkit.units import DEG, FT, KT

    cond = load_study_spec(j3cub_light).conditions[0]
    assert linear_alpha_range(trim("J3Cub", 63 * KT, 3000 * FT)) == pytest.approx(0.5 * DEG)
    assert linear_alpha_range(trim("J3Cub", cond.airspeed_mps, cond.altitude_m)) >= LINEAR_ENOUGH_DEG * DEG - 1e-12
    line = next(x for x in j3cub_light.read_text().splitlines() if x.startswith("airspeed_mps ="))
    assert "63 KTAS" in line and "+-0.5 deg only" in line, line
