"""Residual-corrected (coloured-residual, Morelli & Klein 1997) bounds of the exact-likelihood filter error, constant
gain (``formulation = "exact"``) and extended Kalman filter (``"ekf"``): the innovations and sensitivities of the
filter the estimate came from (``validation.sensitivity.likelihood_terms``).

Analytic cases on the short-period model of ``test_est_fem_exact`` (data made by the model itself, process noise on
w): with white measurement noise the plain bound is the estimator's own CRB and the correction is near 1; with AR(1)
measurement noise (ρ = 0.9) the CRB is 2-4× too small and the corrected σ is the Monte Carlo σ of the estimates.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from test_est_fem_exact import SP_NOISE, SP_TRUE, _sp_data, _sp_problem

from toolkit.estimation import FEMOptions, filter_error
from toolkit.estimation.validation.residuals import corrected_bounds

# the plain bound is √diag of the same information matrix at the same point as the estimator's: equal to rounding
# and the difference quotients' repetition (measured 1e-9 relative)
TOL_PLAIN = 1e-6
# white innovations: corrected/plain per parameter; measured 0.94-1.13 on seeds 11, 12 (600 samples, lags up to
# 3× the decorrelation lag: the estimate of the middle matrix scatters 5-8 % a record, 30 draws)
WHITE_RATIO = (0.8, 1.25)
# AR(1) measurement noise: Monte Carlo σ over the rms corrected σ; measured 0.83-1.19 (26 converged draws of 30: σ_emp
# itself is uncertain by ±14 % at 1σ); the band the study's honesty check asks for (0.7-1.5), and the plain CRB
# must be outside it (measured 2.2-3.8)
COLOURED_BAND = (0.7, 1.5)
AR_RHO, AR_SCALE, DRAWS, MIN_CONVERGED = 0.9, 3.0, 30, 20


def _fit(problem, formulation: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return filter_error(problem, FEMOptions(riccati="discrete", formulation=formulation))


@pytest.mark.parametrize("formulation", ["ekf", "exact"])
def test_white_innovations_give_the_crb(model_sde: Callable[..., np.ndarray], formulation: str) -> None:
    prob = _sp_problem(_sp_data(model_sde, 12))
    res = _fit(prob, formulation)
    assert res.converged, res.stop_reason
    b = corrected_bounds(res, prob)
    assert b is not None and b.names == prob.free_names  # θ and F; the measurement noise marginalised
    std = np.array([res.sigma(n) for n in b.names])
    np.testing.assert_allclose(b.plain, std, rtol=TOL_PLAIN)
    theta = [b.names.index(n) for n in SP_TRUE]
    assert np.all((b.ratio[theta] > WHITE_RATIO[0]) & (b.ratio[theta] < WHITE_RATIO[1])), b.ratio


def _ar1(rng: np.random.Generator, n: int, sigma: np.ndarray, rho: float) -> np.ndarray:
    w = rng.standard_normal((n, sigma.size)) * sigma * np.sqrt(1.0 - rho**2)
    v = np.empty_like(w)
    v[0] = w[0] / np.sqrt(1.0 - rho**2)
    for k in range(1, n):
        v[k] = rho * v[k - 1] + w[k]
    return v


def test_coloured_measurement_noise_corrected_sigma_is_the_monte_carlo_sigma(
        model_sde: Callable[..., np.ndarray]) -> None:
    est, plain, coloured = [], [], []
    for draw in range(DRAWS):
        man = _sp_data(model_sde, 100 + draw, noise=np.zeros(3))
        man = replace(man, z=man.z + _ar1(np.random.default_rng(1000 + draw), man.z.shape[0], AR_SCALE * SP_NOISE,
                                          AR_RHO))
        prob = _sp_problem(man)
        res = _fit(prob, "exact")
        if not res.converged:
            continue
        b = corrected_bounds(res, prob)
        assert b is not None
        idx = [b.names.index(n) for n in SP_TRUE]
        est.append([res.value(n) for n in SP_TRUE])
        plain.append(b.plain[idx])
        coloured.append(b.coloured[idx])
    assert len(est) >= MIN_CONVERGED
    emp = np.std(np.array(est), axis=0, ddof=1)
    over_plain = emp / np.sqrt(np.mean(np.array(plain) ** 2, axis=0))
    over_coloured = emp / np.sqrt(np.mean(np.array(coloured) ** 2, axis=0))
    assert np.all(over_plain > COLOURED_BAND[1]), over_plain  # the case is one where the CRB is wrong
    assert np.all((over_coloured > COLOURED_BAND[0]) & (over_coloured < COLOURED_BAND[1])), over_coloured


def test_measurement_noise_on_its_bound_counts_as_known(model_sde: Callable[..., np.ndarray]) -> None:
    """w measured without noise: its G sits on the lower bound (``measurement_noise_held``) and is known in the
    estimator's CRB; the plain bound leaves it out as well (with it, the marginal σ would differ)."""
    prob = _sp_problem(_sp_data(model_sde, 5, noise=np.array([0.03, 0.0, 0.002])))
    res = _fit(prob, "exact")
    assert res.converged and res.settings["measurement_noise_held"] == ["w"]
    b = corrected_bounds(res, prob)
    assert b is not None
    np.testing.assert_allclose(b.plain, [res.sigma(n) for n in b.names], rtol=TOL_PLAIN)
