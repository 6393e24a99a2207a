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
