"""Forward differences whose perturbed filter diverges are taken backwards (fem and fem_exact); a parameter whose
filter diverges both ways is a ConvergenceError naming it. Three of 100 trainer Monte Carlo runs stopped with
"Eigenvalues did not converge" when such NaN sensitivities reached the next step."""

from __future__ import annotations

import numpy as np
import pytest
from test_est_fem_exact import SP_NOISE, _sp_data, _sp_problem

from toolkit.errors import ConvergenceError
from toolkit.estimation import FEMOptions
from toolkit.estimation.fem_exact import ExactFilterError
from toolkit.estimation.fem_relaxation import FilterError


def _poison(outputs, values, j, both: bool):
    """outputs() with the row of free parameter j's forward difference (step·θ_j, or both ways) diverging."""
    def run(self, rows, K):
        out = outputs(self, rows, K)
        col = self.p.free_index[j]
        fwd = np.sign(values[col]) or 1.0
        moved = rows[:, col] - values[col]
        hit = moved * fwd > 0 if not both else moved != 0
        for k in range(len(out)):
            out[k][hit] = np.nan
        return out
    return run


def test_textbook_step_takes_a_diverging_difference_backwards(model_sde, monkeypatch) -> None:
    prob = _sp_problem(_sp_data(model_sde, 0))
    opt = FEMOptions(riccati="discrete")
    fe = FilterError(prob, opt)
    values = prob.values
    RI = 1.0 / fe.evaluate(values, None).R  # the textbook's start: R of the output-error pass
    ev = fe.evaluate(values, RI)
    _clean, M0 = fe.gauss_newton(values, ev, RI)
    monkeypatch.setattr(FilterError, "outputs", _poison(FilterError.outputs, values, 2, both=False))
    delta, M = fe.gauss_newton(values, ev, RI)
    assert np.all(np.isfinite(M)) and np.all(np.isfinite(delta))
    # a backward difference of the same step: the same system to the differences' first order
    assert np.allclose(np.diag(M), np.diag(M0), rtol=1e-2)
    monkeypatch.setattr(FilterError, "outputs", _poison(FilterError.outputs, values, 2, both=True))
    with pytest.raises(ConvergenceError, match=prob.free_names[2]):
        fe.gauss_newton(values, ev, RI)


def test_exact_pass_takes_a_diverging_difference_backwards(model_sde, monkeypatch) -> None:
    prob = _sp_problem(_sp_data(model_sde, 0))
    fe = ExactFilterError(prob, 1e-4, 1e-4)
    base = prob.values
    v = np.concatenate([base[fe.idx], SP_NOISE**2])
    ref = fe.evaluate(v, base, with_gradient=True)
    _g0, M0 = fe.scoring(v, ref)
    rows_of = ExactFilterError._rows

    def poisoned(self, vv, b, both=False):
        out = rows_of(self, vv, b)
        moved = vv[:, 1] - v[1]
        hit = moved * (np.sign(v[1]) or 1.0) > 0 if not both else moved != 0
        return [(np.where(hit[:, None, None], np.nan, E), B, Y, K) for E, B, Y, K in out]

    monkeypatch.setattr(ExactFilterError, "_rows", poisoned)
    ev = fe.evaluate(v, base, with_gradient=True)
    _g, M = fe.scoring(v, ev)
    assert np.all(np.isfinite(M)) and np.allclose(np.diag(M), np.diag(M0), rtol=1e-2)
    monkeypatch.setattr(ExactFilterError, "_rows", lambda self, vv, b: poisoned(self, vv, b, both=True))
    ev = fe.evaluate(v, base, with_gradient=True)  # a trial point: no error (the halving may reject it)
    assert ev.diverged == (prob.free_names[1],)
    with pytest.raises(ConvergenceError, match=prob.free_names[1]):
        fe.scoring(v, ev)
