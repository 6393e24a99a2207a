"""Proof of match on the HFB-320 flight data (issue 8, acceptance 1): estimate on the first 40 s, validate on
the remaining 20 s.

The stored Theil coefficients were computed once, independently of ``toolkit.estimation.validation``: the
estimates of ``output_error``/``filter_error`` on rows 1-400, the model run with
``toolkit.estimation.simulate.simulate_outputs`` (open loop) and ``filter_pass`` (with the identified K) on
rows 401-601 from the measured states at row 401, and U = rms(z − y)/(rms z + rms y) written out in numpy per
output column. They are printed to 5 significant digits.
"""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.cases import load_case
from toolkit.errors import ToolkitWarning
from toolkit.estimation import Maneuver, build_problem, filter_error, output_error
from toolkit.estimation.validation import validate
from toolkit.paths import project_root

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "hfb320_lon.toml"
N_EST = 400  # 40 s at dt = 0.1 s; validation on the remaining 201 samples (20 s)
THEIL = {  # computed by hand once (module docstring)
    ("oem", "open-loop"): {"V": 0.0019639, "alpha": 0.0053592, "theta": 0.016807, "q": 0.092152, "qdot": 0.35129,
                           "ax": 0.015007, "az": 0.0054941},
    ("fem", "open-loop"): {"V": 0.0013748, "alpha": 0.0049688, "theta": 0.0084779, "q": 0.077667, "qdot": 0.35492,
                           "ax": 0.0099626, "az": 0.005974},
    ("fem", "filter"): {"V": 0.00058505, "alpha": 0.0030492, "theta": 0.0015448, "q": 0.032692, "qdot": 0.30859,
                        "ax": 0.0083193, "az": 0.0049477},
}
TOL_THEIL = 2e-4  # relative: 5 significant digits stored (rounding ≤ 5e-5 relative), plus headroom for BLAS
# rounding differences between machines in the estimates (bit-identical on one platform)


@pytest.fixture(scope="module")
def split():
    from tests.conftest import require_shared

    require_shared("flight_test/hfb320_lon/hfb320_1_10.asc")
    case = load_case(CASE)
    m = case.problem.maneuvers[0]
    model = case.model
    est = Maneuver("first40", m.time[:N_EST], m.u[:N_EST], m.z[:N_EST], m.x0)
    x0 = [m.z[N_EST, model.outputs.index(s)] for s in model.states]
    val = Maneuver("last20", m.time[N_EST:] - m.time[N_EST], m.u[N_EST:], m.z[N_EST:], x0)
    params = {p.name: p.value for p in case.problem.parameters if p.kind == "model"}
    noise = {p.name: p.value for p in case.problem.parameters if p.kind == "noise"}
    return build_problem(model, [est], params, process_noise=noise), val


@pytest.fixture(scope="module")
def reports(split):
    problem, val = split
    with pytest.warns(ToolkitWarning, match="correlation"):
        oem = output_error(problem)
    with pytest.warns(ToolkitWarning, match="correlation"):
        fem = filter_error(problem)
    return {"oem": (oem, validate(oem, problem, [val])), "fem": (fem, validate(fem, problem, [val]))}


def test_both_estimators_converge_on_40_s(reports) -> None:
    """Regression: the filter error used to stop on step halving at iteration 6 here, because re-evaluating the
    restored iterate after a rejected F compensation differed from its cost in the last digits."""
    for method in ("oem", "fem"):
        assert reports[method][0].converged, reports[method][0].stop_reason


@pytest.mark.parametrize(("method", "mode"), list(THEIL))
def test_theil_coefficients_match_the_hand_computed_values(reports, method: str, mode: str) -> None:
    got = reports[method][1].theil("last20", mode)
    for name, ref in THEIL[(method, mode)].items():
        assert got[name] == pytest.approx(ref, rel=TOL_THEIL), name


@pytest.mark.parametrize("method", ["oem", "fem"])
def test_metrics_are_the_formulas_on_the_records(reports, method: str) -> None:
    for rec in reports[method][1].matches:
        z, y = rec.measured, rec.predicted
        theil = np.sqrt(np.mean((z - y) ** 2, 0)) / (np.sqrt(np.mean(z**2, 0)) + np.sqrt(np.mean(y**2, 0)))
        r2 = 1 - np.sum((z - y) ** 2, 0) / np.sum((z - z.mean(0)) ** 2, 0)
        np.testing.assert_allclose([f.theil for f in rec.fits], theil, rtol=1e-12)
        np.testing.assert_allclose([f.r2 for f in rec.fits], r2, rtol=1e-12)
        assert rec.time.size == 201


def test_filter_predicts_better_than_open_loop(reports) -> None:
    """The filter's one-step predictions use the measurements: a smaller error on every output (invariant)."""
    rep = reports["fem"][1]
    open_, filt = rep.theil("last20", "open-loop"), rep.theil("last20", "filter")
    assert all(filt[n] < open_[n] for n in open_)


@pytest.mark.parametrize("method", ["oem", "fem"])
def test_hfb320_modes_and_signs_are_plausible(reports, method: str) -> None:
    rep = reports[method][1]
    modes = {m.name: m for m in rep.modes}
    assert set(modes) == {"short_period", "phugoid"}
    assert all(m.eigenvalue.real < 0 for m in rep.modes)  # the business jet is stable
    assert modes["short_period"].omega_n > 5 * modes["phugoid"].omega_n
    assert not rep.wrong_signs
    assert {s.name for s in rep.signs} >= {"CLalpha", "Cmalpha", "Cmq", "Cmde"}


def test_verdict_and_dict(reports) -> None:
    rep = reports["fem"][1]
    d = rep.to_dict()
    assert d["method"] == "fem" and d["verdict"].startswith("fem:")
    assert {m["mode"] for m in d["matches"]} == {"open-loop", "filter"}
    assert len(d["whiteness"]) == 7 and set(d["bounds"]) == set(reports["fem"][0].free_names)


def test_recomputed_gain_for_the_validation_maneuver(reports, split) -> None:
    """The gain recomputed at the validation segment's x0 and first input differs a little from the identified
    one (another linearisation point: V 112 vs 106 m/s) and predicts about as well (U within 10 % on every
    output; measured 0.98-1.04)."""
    problem, val = split
    fem = reports["fem"][0]
    rec = validate(fem, problem, [val], gain="recomputed", coloured=False)
    a, b = rec.theil("last20", "filter"), reports["fem"][1].theil("last20", "filter")
    assert a != b
    assert all(abs(a[n] / b[n] - 1) < 0.1 for n in a)
