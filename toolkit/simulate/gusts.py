"""Translational Dryden turbulence generated in numpy (an alternative to JSBSim's own turbulence models).

Why: JSBSim's Milspec/Tustin models also produce rotary gusts (p, q, r of the air), which for a small aircraft
are as large as its own rates, and draw from ``std::default_random_engine`` (reproducible per C++ library
only). This generator gives translational gusts only — the aerodynamics feels them through α, β and V — from
a ``numpy.random.Generator`` (bit-identical on every platform), started in its stationary distribution.

Model: MIL-F-8785C section 3.7.2 Dryden forms, low altitude (h ≤ 1000 ft; Figs 10–11):
    Lw = h, Lu = Lv = h / (0.177 + 0.000823 h)^1.2   [ft],  σw = 0.1 W20, σu = σv = σw / (0.177 + 0.000823 h)^0.4
    Hu(s) ∝ 1 / (1 + τu s),  Hv,w(s) ∝ (1 + √3 τ s) / (1 + τ s)²,  τ = L / V
(frozen turbulence at the trim airspeed V). Each filter is discretised exactly (zero-order hold of the state
equations, process-noise covariance by Van Loan's method: C. F. Van Loan, IEEE Trans. Automatic Control 23(3),
1978) and its output scaled to the exact stationary variance σ² of the discrete process.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from toolkit import milspec
from toolkit.errors import InputError
from toolkit.units import FT


def low_altitude_dryden(h_m: float, w20_mps: float) -> dict[str, float]:
    """σu = σv, σw [m/s] and Lu = Lv, Lw [m] of MIL-F-8785C at altitude h (``toolkit.milspec``; h ≤ 1000 ft)."""
    if h_m / FT > milspec.LOW_ALTITUDE_FT + 1e-9:
        raise InputError(f"numpy Dryden turbulence implements the low-altitude model only (h ≤ 1000 ft), "
                         f"got {h_m / FT:.0f} ft: use the JSBSim 'milspec' model above")
    su, sw = milspec.low_altitude_sigmas(h_m, w20_mps)
    lu, lw = milspec.low_altitude_scale_lengths(h_m)
    return {"sigma_u": su, "sigma_v": su, "sigma_w": sw, "L_u": lu, "L_v": lu, "L_w": lw}


def _discrete(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ = e^{A dt} and Qd = ∫0^dt e^{Aτ} B Bᵀ e^{Aᵀτ} dτ (Van Loan 1978)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = B @ B.T
    M[n:, n:] = A.T
    E = expm(M * dt)
    phi = E[n:, n:].T
    qd = phi @ E[:n, n:]
    return phi, 0.5 * (qd + qd.T)


def _filter(tau: float, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if order == 1:
        return np.array([[-1.0 / tau]]), np.array([[1.0]]), np.array([[1.0 / tau]])
    A = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    return A, np.array([[0.0], [1.0]]), np.array([[1.0 / tau**2, math.sqrt(3.0) / tau]])


@functools.lru_cache(maxsize=64)
def _discretised(tau: float, order: int, dt: float) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Φ, C, the output scale for unit stationary variance, chol(Qd) and chol(P∞) of one forming filter."""
    A, B, C = _filter(tau, order)
    phi, qd = _discrete(A, B, dt)
    p_inf = solve_discrete_lyapunov(phi, qd)
    scale1 = 1.0 / math.sqrt(float((C @ p_inf @ C.T)[0, 0]))
    return phi, C, scale1, np.linalg.cholesky(qd), np.linalg.cholesky(p_inf)


def dryden_series(n: int, dt: float, V: float, sigma: float, L: float, order: int,
                  rng: np.random.Generator) -> np.ndarray:
    """n samples of one Dryden gust component [m/s] (order 1: u; order 2: v, w), stationary from sample 0."""
    if sigma == 0.0:
        return np.zeros(n)
    phi, C, scale1, chol, chol_inf = _discretised(L / V, order, dt)
    scale = sigma * scale1
    x0 = chol_inf @ rng.standard_normal(order)
    w = rng.standard_normal((n, order)) @ chol.T
    out = np.empty(n)
    if order == 1:
        a, x = float(phi[0, 0]), float(x0[0])
        for k, wk in enumerate(w[:, 0].tolist()):
            out[k] = x
            x = a * x + wk
        return out * scale * float(C[0, 0])
    (f11, f12), (f21, f22) = phi.tolist()
    c1, c2 = float(C[0, 0]), float(C[0, 1])
    x1, x2 = float(x0[0]), float(x0[1])
    for k, (w1, w2) in enumerate(w.tolist()):
        out[k] = c1 * x1 + c2 * x2
        x1, x2 = f11 * x1 + f12 * x2 + w1, f21 * x1 + f22 * x2 + w2
    return out * scale


def translational_gusts(n: int, dt: float, V: float, h_m: float, w20_mps: float,
                        rng: np.random.Generator) -> tuple[np.ndarray, dict[str, float]]:
    """(n, 3) gust velocities [m/s] along the flight path (u), to the right (v) and down (w), and the parameters."""
    par = low_altitude_dryden(h_m, w20_mps)
    u = dryden_series(n, dt, V, par["sigma_u"], par["L_u"], 1, rng)
    v = dryden_series(n, dt, V, par["sigma_v"], par["L_v"], 2, rng)
    w = dryden_series(n, dt, V, par["sigma_w"], par["L_w"], 2, rng)
    return np.column_stack([u, v, w]), par
