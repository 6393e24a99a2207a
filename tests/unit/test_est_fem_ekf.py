"""The filter error along the time-varying extended Kalman filter (``FEMOptions.formulation = "ekf"``, ``fem_ekf``).

Analytic solution: on a linear time-invariant model the extended Kalman filter started at the steady-state
covariance stays there, so its innovations, covariances and likelihood are the constant-gain filter's (``fem_exact``)
to the accuracy of its 4th-order transition matrix. The scoring gradient against central differences of its own
likelihood; truth recovery within 3σ of its CRB on data made by the model.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from test_est_fem_exact import F_W, SP_NOISE, SP_TRUE, _sp_data, _sp_problem, check_scoring_gradient

from toolkit.estimation import FEMOptions, filter_error
from toolkit.estimation.fem_ekf import EKFFilterError
from toolkit.estimation.fem_exact import ExactFilterError

# Φ is e^{AΔt} to 4th order and Qd Simpson's rule (fem_ekf docstring), O((‖A‖Δt)⁴) from the exact discretisation
# whose steady state the constant gain uses: measured innovations 3.6e-6 of their rms, B 3.3e-7, cost 1e-6
# (relative); the bound leaves room for models with ‖A‖Δt up to ≈ 0.5
TOL_LTI = 1e-4


def test_linear_model_gives_the_constant_gain_filter(model_sde: Callable[..., np.ndarray]) -> None:
    prob = _sp_problem(_sp_data(model_sde, 0))
    base = prob.values
    v = np.concatenate([base[ExactFilterError(prob, 1e-4, 1e-4).idx], SP_NOISE**2])
    const = ExactFilterError(prob, 1e-4, 1e-4).evaluate(v, base, with_gradient=False)
    ekf = EKFFilterError(prob, 1e-4, 1e-4).evaluate(v, base, with_gradient=False)
    e0, e1 = const.E[0], ekf.E[0]
    assert np.max(np.abs(e1 - e0)) < TOL_LTI * np.sqrt(np.mean(e0**2))
    B1 = ekf.B[0]  # one covariance per sample
    assert B1.shape == (e1.shape[0], *const.B[0].shape)
    assert np.max(np.abs(B1 - const.B[0][None])) < TOL_LTI * np.max(np.abs(const.B[0]))
    assert abs(ekf.cost - const.cost) < TOL_LTI * abs(const.cost)


def test_scoring_gradient_is_the_likelihood_gradient(model_sde: Callable[..., np.ndarray]) -> None:
    check_scoring_gradient(EKFFilterError, model_sde)


def test_single_record_recovers_derivatives_and_process_noise(model_sde: Callable[..., np.ndarray]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = filter_error(_sp_problem(_sp_data(model_sde, 11)), FEMOptions(riccati="discrete", formulation="ekf"))
    assert res.converged, res.stop_reason
    for name, true in {**SP_TRUE, "F_w": F_W}.items():
        assert abs(res.value(name) - true) < 3.0 * res.sigma(name), name  # 3σ of the CRB


def _scoring_inputs(rng: np.random.Generator, n: int = 200, ny: int = 3, p: int = 5) -> tuple[np.ndarray, ...]:
    """Innovations, per-sample covariances B_k (symmetric positive definite) and perturbed rows with their steps."""
    a = rng.standard_normal((n, ny, ny))
    B = a @ np.swapaxes(a, 1, 2) + 0.5 * np.eye(ny)
    e = rng.standard_normal((n, ny))
    d = 1e-4 * (1.0 + rng.random(p))
    ep = e[None] + d[:, None, None] * rng.standard_normal((p, n, ny))
    s = rng.standard_normal((p, n, ny, ny))
    bp = B[None] + d[:, None, None, None] * (s + np.swapaxes(s, 2, 3))
    return e, B, ep, bp, d


def test_whitened_scoring_terms_equal_the_inverse_ones() -> None:
    """``terms`` (Cholesky: whitened products, no transposed copies) against ``_terms_inverse`` (B_k⁻¹), and an
    indefinite B_k falls back to the inverse: the same sums to rounding."""
    fe = EKFFilterError.__new__(EKFFilterError)
    e, B, ep, bp, d = _scoring_inputs(np.random.default_rng(3))
    g, M = fe.terms(e, B, ep, bp, d)
    g0, M0 = fe._terms_inverse(e, B, ep, bp, d)
    scale = np.sqrt(np.outer(np.diag(M0), np.diag(M0)))
    assert np.max(np.abs(M - M0) / scale) < 1e-12
    assert np.max(np.abs(g - g0)) < 1e-12 * np.max(np.abs(g0))
    B[7] = np.diag([1.0, -0.5, 2.0])  # indefinite (no Cholesky), still invertible
    bp[:, 7] = B[7] + 1e-4
    g, M = fe.terms(e, B, ep, bp, d)
    g0, M0 = fe._terms_inverse(e, B, ep, bp, d)
    assert np.array_equal(g, g0) and np.array_equal(M, M0)


def test_transition_polynomial_is_the_4th_order_taylor_series() -> None:
    """``_taylor4`` (two products, Paterson-Stockmeyer) is I + M + M²/2 + M³/6 + M⁴/24 to rounding."""
    from toolkit.estimation.fem_ekf import _taylor4

    M = 0.3 * np.random.default_rng(4).standard_normal((2, 5, 5))
    M2 = M @ M
    ref = np.eye(5) + M + M2 / 2.0 + M2 @ M / 6.0 + M2 @ M2 / 24.0
    assert np.max(np.abs(_taylor4(M) - ref)) < 1e-14
