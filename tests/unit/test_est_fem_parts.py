"""Pieces of the filter error: the diag(KC) ≤ 1 projection, the F compensation, Levenberg-Marquardt."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.estimation import Maneuver, OEMOptions, build_problem, linear_model, output_error
from toolkit.estimation.fem_relaxation import compensate_noise, constrain_kc
from toolkit.estimation.simulate import simulate_outputs


def test_kc_projection_meets_the_violated_constraints() -> None:
    """Book Eqs. 5.35-5.39: after the correction the linearised diag(KC) equals 1 on the violated rows."""
    rng = np.random.default_rng(4)
    p = 5
    A = rng.normal(size=(p, p))
    M = A @ A.T + p * np.eye(p)
    delta = rng.normal(size=p)
    kc = np.array([0.9, 0.5, 0.99])
    grad = rng.normal(size=(3, p))
    s = kc + grad @ delta - 1.0
    out = constrain_kc(delta, M, kc, grad)
    s_new = kc + grad @ out - 1.0
    viol = s > 0
    assert viol.any() and not viol.all()
    np.testing.assert_allclose(s_new[viol], 0.0, atol=1e-12)
    ok = np.flatnonzero(~viol)
    assert np.all(s_new[ok] < 0.5)  # rows that were satisfied are moved, but stay feasible here
    assert np.array_equal(constrain_kc(delta, M, kc - 5.0, grad), delta)  # nothing violated: unchanged


def test_f_compensation_keeps_f_over_sqrt_r() -> None:
    """Eq. 5.41: when every R doubles, every free F grows by √2 (the gain depends on F/√R); fixed F stay."""
    C = np.array([[1.0, 0.2], [0.0, 1.0], [0.5, 0.0]])
    RI = np.array([4.0, 9.0, 1.0])
    F = np.array([0.1, 0.02])
    out = compensate_noise(F, np.array([True, False]), C, RI, RI / 2.0)
    np.testing.assert_allclose(out, [0.1 * np.sqrt(2.0), 0.02])
    np.testing.assert_allclose(compensate_noise(F, np.array([True, True]), C, RI, RI), F)


def test_levenberg_marquardt_reaches_the_gauss_newton_optimum() -> None:
    m = linear_model("sp", ["w", "q"], ["de"], ["az", "w", "q"], {
        "A": {"w": ["Zw", 40.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde"], "q": ["Mde"]},
        "C": {"az": ["Zw", 0], "w": [1, 0], "q": [0, 1]}, "D": {"az": ["Zde"]}})
    t = np.arange(200) * 0.05
    u = (0.04 * (((t > 0.5) & (t < 1.2)) * 1.0 - ((t > 1.2) & (t < 1.9)) * 1.0))[:, None]
    truth = {"Zw": -1.2, "Mw": -0.05, "Mq": -2.5, "Zde": -4.0, "Mde": -12.0}
    y = simulate_outputs(m, t, u, np.zeros((1, 2)), np.array([[truth[p] for p in m.parameters]]))[0]
    z = y + np.random.default_rng(2).normal(size=y.shape) * [0.03, 0.01, 0.002]
    prob = build_problem(m, [Maneuver("m", t, u, z, [0, 0])], {k: 0.7 * v for k, v in truth.items()})
    gn = output_error(prob, OEMOptions(tolerance=1e-8))
    lm = output_error(prob, OEMOptions(tolerance=1e-8, optimizer="levenberg-marquardt"))
    assert gn.converged and lm.converged
    for name in truth:
        assert lm.value(name) == pytest.approx(gn.value(name), abs=0.01 * gn.sigma(name))


def test_diverging_simulation_at_the_start_is_one_clear_error() -> None:
    from toolkit.errors import ConvergenceError

    m = linear_model("div", ["w"], ["de"], ["w"], {"A": {"w": ["Zw"]}, "B": {"w": ["Zde"]}, "C": {"w": [1]}})
    t = np.arange(400) * 0.05
    z = np.zeros((400, 1))
    prob = build_problem(m, [Maneuver("m", t, np.ones((400, 1)), z, [1.0])], {"Zw": 40.0, "Zde": 1.0})
    with np.errstate(all="ignore"), pytest.raises(ConvergenceError, match="diverges at the start values"):
        output_error(prob)
