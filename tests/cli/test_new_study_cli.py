"""Issue 21, acceptance 3 (the spec half): ``new-study`` writes a valid study spec for a stock aircraft, timed
from the truth's modes, with amplitudes inside the linear range and a comment on every derived number."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from toolkit.cli import main
from toolkit.inputs import OMEGA_DT
from toolkit.simulate import trim, truth, truth_modes
from toolkit.study.spec import load_study_spec
from toolkit.study.template import LINEAR_FRACTION

pytestmark = pytest.mark.jsbsim

STEP_ABS = 1e-3  # step_s is written with three decimals


@pytest.fixture(scope="module")
def j3cub_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("new_study") / "J3Cub.toml"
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
