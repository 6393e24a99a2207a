"""Spec priors flow into the study's model structures (issue 8): the parameter table handed to build_problem
carries the spec's a priori values and σ; without [models.priors] the structure's defaults, bit for bit."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import pytest

from toolkit.study.blocks import LON_PARAMETERS
from toolkit.study.priors import PriorSpec
from toolkit.study.registry import PRIOR_REL_STD
from toolkit.study.spec import load_study_spec
from toolkit.study.structures import LON_PRIORS, LonNonlinear

ROOT = Path(__file__).resolve().parents[2]
# A trim point as the simulator returns it (the numbers of the trainer at cruise, rounded; only the constants
# of the structure are read, no JSBSim needed).
TRIM = SimpleNamespace(mass_kg=2.3, inertia_kgm2={"Iyy": 0.22}, state={"alpha": 0.05, "V": 17.9},
                       geometry={"S_m2": 0.54, "cbar_m": 0.3}, rho_kgm3=1.213)
PREDICTION = {"CLq": 5.44, "CLadot": 1.44, "Cmadot": -3.79, "Cmde": -1.2, "Cmq": -11.0}


@pytest.fixture(scope="module")
def spec():
    return load_study_spec(ROOT / "maneuvers" / "trainer.toml")


def _starts() -> dict[str, float]:
    return {n: 0.1 * (i + 1) for i, n in enumerate(LON_PARAMETERS)}


def test_spec_priors_give_the_default_table(spec) -> None:
    base = LonNonlinear(TRIM, spec.scenario()).build()
    stated = base.with_priors(spec.models[0].priors)
    assert base.with_priors(None) is base
    table = stated.parameter_table(_starts(), PREDICTION)
    assert table == base.parameter_table(_starts(), PREDICTION)  # exact: same floats, same keys
    for n in LON_PRIORS:
        want = {"start": _starts()[n], "prior": PREDICTION[n], "prior_std": PRIOR_REL_STD * abs(PREDICTION[n])}
        assert table[n] == want
    assert all(isinstance(table[n], float) for n in LON_PARAMETERS if n not in LON_PRIORS)


def test_typed_priors_none_and_missing_predictions(spec) -> None:
    st = LonNonlinear(TRIM, spec.scenario()).build().with_priors((PriorSpec("Cmde", "value", -1.1, 0.2),
                                               PriorSpec("Cmq", "prediction", std=2.0),
                                               PriorSpec("CD0", "prediction", rel_std=0.3)))
    table = st.parameter_table(_starts(), PREDICTION)
    assert table["Cmde"] == {"start": _starts()["Cmde"], "prior": -1.1, "prior_std": 0.2}
    assert table["Cmq"] == {"start": _starts()["Cmq"], "prior": -11.0, "prior_std": 2.0}
    assert isinstance(table["CD0"], float)  # no predicted CD0: no prior
    assert all(isinstance(table[n], float) for n in LON_PRIORS)  # the spec's table replaces the defaults
    assert st.parameter_table(_starts()) == _starts()  # the equation-error start: no priors
    none = LonNonlinear(TRIM, spec.scenario()).build().with_priors(())
    assert none.a_priori() == () and none.prior_values(PREDICTION) == {}
    held = replace(st, fixed=("Cmde",))
    assert held.parameter_table(_starts(), PREDICTION)["Cmde"] == {"start": _starts()["Cmde"], "free": False}


def test_fit_settings_name_the_priors(spec) -> None:
    st = LonNonlinear(TRIM, spec.scenario()).build().with_priors((PriorSpec("Cmde", "value", -1.1, 0.2),
                                               PriorSpec("CLq", "prediction", rel_std=0.3)))
    assert [p.describe() for p in st.a_priori()] == ["-1.1, σ 0.2", "prediction, σ 30 %"]
