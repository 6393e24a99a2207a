"""The discrete steady-state gain of the filter error (``riccati.discrete_gain``, FEMOptions.riccati = "discrete").

Analytic solution: the scalar random walk x_{k+1} = x_k + w_k, z_k = x_k + v_k (E w² = Q, E v² = Rm) has the
steady a-priori variance P = (Q + √(Q² + 4 Q Rm))/2 and the gain K = P/(P + Rm) (Anderson & Moore 1979,
Optimal Filtering, Sect. 4.4); its innovation covariance is B = P + Rm. ``discrete_gain`` takes B — what the
filter error estimates from the residuals — and must return that K. Invariants: 0 ≤ eig(KC) < 1 however strong
the process noise; for weak process noise (KC ≪ 1) the textbook gain of Eq. 5.14 is the same gain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from toolkit.estimation.riccati import discrete_gain, steady_gain

TOL_ANALYTIC = 1e-9  # closed-form comparison; the fixed point on Rm stops at a relative change of 1e-9
# The textbook form K = P Cᵀ R⁻¹ with the continuous Riccati equation is the first-order (KC ≪ 1) form of the
# discrete filter: with KC ≈ 0.01 they agree to O(KC) plus the O(AΔt) of the continuous-time prediction.
TOL_WEAK_NOISE = 0.05


@pytest.mark.parametrize(("q", "rm"), [(0.04, 0.01), (1e-4, 1.0), (4.0, 0.01)])
def test_scalar_random_walk_gain(q: float, rm: float) -> None:
    dt = 0.01
    P = 0.5 * (q + math.sqrt(q * q + 4.0 * q * rm))
    B = P + rm
    K = discrete_gain(np.zeros((1, 1, 1)), np.ones((1, 1, 1)), np.array([[math.sqrt(q / dt)]]), np.array([1.0 / B]),
                      dt)
    assert K.shape == (1, 1, 1)
    assert abs(K[0, 0, 0] - P / B) < TOL_ANALYTIC


def _system(seed: int, n: int = 4, ny: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 2.0 * np.eye(n)
    C = rng.normal(size=(ny, n))
    return A, C


def _kalman(A: np.ndarray, C: np.ndarray, F: np.ndarray, rm: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(gain, innovation covariance B) of the discrete filter with measurement noise diag(rm), from scipy's DARE
    (the reference; Qd by a fine Riemann sum of e^{Aτ} F Fᵀ e^{Aᵀτ})."""
    phi = scipy.linalg.expm(A * dt)
    taus = (np.arange(2000) + 0.5) * dt / 2000
    qd = sum(scipy.linalg.expm(A * t) @ np.diag(F * F) @ scipy.linalg.expm(A * t).T for t in taus) * dt / 2000
    P = scipy.linalg.solve_discrete_are(phi.T, C.T, qd, np.diag(rm))
    B = C @ P @ C.T + np.diag(rm)
    return P @ C.T @ np.linalg.inv(B), B


TOL_REFERENCE = 1e-5  # the reference's Riemann-sum Qd is accurate to about 1e-7 relative


@pytest.mark.parametrize("scale", [1.0, 30.0, 300.0])
def test_strong_process_noise_gain_is_the_kalman_gain(scale: float) -> None:
    """Process noise up to 300× what the textbook form tolerates, on decoupled states (so the innovation
    covariance is diagonal, as the filter error's R): the gain given that covariance is the Kalman gain and
    0 ≤ eig(KC) < 1; the textbook gain K = P Cᵀ R⁻¹ with R the measurement noise overshoots (an eigenvalue of KC
    above 1: its filter diverges) for the strong noise."""
    A = np.diag([-1.0, -2.0, -3.0, -0.5])
    C = np.eye(4)[:3] * np.array([[1.0], [2.0], [0.5]])
    F = np.array([0.3, 0.2, 0.5, 0.1]) * scale
    dt = 0.01
    rm = np.array([0.05, 0.02, 0.1]) ** 2
    K_ref, B = _kalman(A, C, F, rm, dt)
    assert np.allclose(B, np.diag(np.diag(B)), rtol=0, atol=1e-15)
    RI = 1.0 / np.diag(B)
    K = discrete_gain(A[None], C[None], F[None], RI, dt)[0]
    np.testing.assert_allclose(K, K_ref, rtol=TOL_REFERENCE, atol=TOL_REFERENCE * np.abs(K_ref).max())
    eig = np.linalg.eigvals(K @ C).real
    assert np.all(eig > -1e-12) and np.all(eig < 1.0)
    if scale >= 30.0:  # the textbook gain with its R the measurement noise
        textbook = steady_gain(A[None], C[None], F[None], 1.0 / rm, dt)[0]
        assert np.max(np.linalg.eigvals(textbook @ C).real) > 1.0


def test_too_much_process_noise_for_the_innovations() -> None:
    """An F whose predicted output variance C P Cᵀ exceeds the innovation covariance cannot be: KC then has an
    eigenvalue at or above 1 (the filter error's cost rises there), while a feasible F beside it has all below."""
    A, C = _system(0)
    RI = np.full(3, 1.0 / 0.05**2)
    K = discrete_gain(np.stack([A, A]), np.stack([C, C]), np.array([[3.0] * 4, [0.01] * 4]), RI, 0.01)
    assert np.all(np.isfinite(K))
    assert np.max(np.abs(np.linalg.eigvals(K[0] @ C))) >= 1.0 - 1e-9
    assert np.max(np.abs(np.linalg.eigvals(K[1] @ C))) < 1.0


@pytest.mark.parametrize("seed", range(5))
def test_weak_process_noise_equals_the_textbook_gain(seed: int) -> None:
    A, C = _system(seed)
    F = np.full(4, 0.005)
    dt = 0.01
    _, B = _kalman(A, C, F, np.full(3, 0.05**2), dt)
    RI = 1.0 / np.diag(B)
    K = discrete_gain(A[None], C[None], F[None], RI, dt)[0]
    textbook = steady_gain(A[None], C[None], F[None], RI, dt, method="potter")[0]
    assert np.max(np.abs(np.linalg.eigvals(K @ C))) < 0.05  # the regime the comparison is about
    assert np.linalg.norm(K - textbook) < TOL_WEAK_NOISE * np.linalg.norm(textbook)


def test_batched_rows_are_independent() -> None:
    A, C = _system(0)
    _, B = _kalman(A, C, np.full(4, 2.0), np.full(3, 0.1**2), 0.02)
    RI = 1.0 / np.diag(B)
    F = np.array([[0.5] * 4, [1.0] * 4])
    both = discrete_gain(np.stack([A, A]), np.stack([C, C]), F, RI, 0.02)
    for b in range(2):
        one = discrete_gain(A[None], C[None], F[b:b + 1], RI, 0.02)[0]
        np.testing.assert_allclose(both[b], one, rtol=1e-12, atol=1e-14)
