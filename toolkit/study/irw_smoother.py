"""A noisy surface reading smoothed once before estimation: the fixed-interval (Rauch-Tung-Striebel) smoother of an
integrated random walk, its intensity from the reading's own likelihood (issue 20, acceptance 3; docs/inputs.md,
"The aileron reading smoothed by the RTS smoother (session 14)").

The non-causal counterpart of ``surface_states`` (the surface a filter state, the reading a filter output): the
surface u is modelled as the same 2-state integrated random walk (IRW), u̇ = ρ, ρ̇ = w with white w of intensity q,
the reading z_k = u(t_k) + n_k with white n of variance R. The smoother gives the posterior mean of u given the
whole reading (Rauch, Tung & Striebel 1965, "Maximum likelihood estimates of linear dynamic systems", AIAA J. 3(8);
Särkkä 2013, *Bayesian Filtering and Smoothing*, Sect. 8.2): a cubic smoothing spline (Wahba 1978; Wecker & Ansley
1983) whose smoothing λ = R/q is set by the noise, not by hand: R the sensor's σ², q the maximum of the reading's
likelihood (prediction-error decomposition of the Kalman filter, Särkkä 2013 Sect. 12.3.1), a 1-D search on log q.
The estimator then takes the smoothed surface as a plain input (with the study's cubic rule between samples).
Measured against the state approach and not the default (``structures.RTS_SURFACES`` empty): cheaper, better on the
trainer multisine's Lδa, worse on its Lp and on the doublets' Lδa, where the rule between samples at the servo's
kinks sets the bias of any plain aileron input. ``rts_smooth(kinks=True)`` lets the jerk intensity jump at a kink.

Exact discretisation of the IRW over a sample interval Δt: Φ = [[1, Δt], [0, 1]], Qd = q·[[Δt³/3, Δt²/2],
[Δt²/2, Δt]]. The recursions run on Python floats (2 states, 3 covariance entries: a few µs per sample).
Initialisation: a diffuse prior (the first reading, zero rate, variances κ·R and κ·R/Δt², κ = 1e6); the first two
innovations, which only fix that prior, are left out of the likelihood.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

DIFFUSE = 1.0e6  # the prior's variances in units of R (and R/Δt²)
# Search range of log10(q·Δt³/R): from a smoothing length of several times the record (N⁴ samples⁴) to well below
# one sample; the maximum is interior on any surface that moves at all.
LOG_RATIO_HI = 3.0
KINK_SIGMAS = 3.0  # a rate jump beyond this many σ of the IRW's is a kink (0.3 % of Gaussian intervals exceed it)
KINK_PASSES = 4
LOG_TOL = 0.02  # in log10 q: q to within ≈ 5 %, far below what moves the smoothed surface


def _filter(z: np.ndarray, dt: float, q: float, r: float, keep: bool,
            scale: np.ndarray | None = None) -> tuple[float, list[tuple[float, ...]]]:
    """The Kalman filter of the IRW over ``z``: the log-likelihood (without its first two, diffuse innovations) and,
    with ``keep``, per sample (a_p, b_p, p11_p, p12_p, p22_p, a_f, b_f, p11_f, p12_f, p22_f). ``scale``: per
    sample k the factor on q over the interval k − 1 → k (a kink: ``rts_smooth``)."""
    a, b = float(z[0]), 0.0
    p11, p12, p22 = DIFFUSE * r, 0.0, DIFFUSE * r / (dt * dt)
    ll = 0.0
    out: list[tuple[float, ...]] = []
    factors = [1.0] * z.size if scale is None else scale.tolist()
    for k, (zk, m) in enumerate(zip(z.tolist(), factors, strict=True)):
        if k:  # predict
            qk = q * m
            a, p11, p12 = (a + dt * b, p11 + 2.0 * dt * p12 + dt * dt * p22 + qk * dt ** 3 / 3.0,
                           p12 + dt * p22 + qk * dt * dt / 2.0)
            p22 += qk * dt
        ap, bp, c11, c12, c22 = a, b, p11, p12, p22
        s = p11 + r
        e = zk - a
        if k >= 2:
            ll -= 0.5 * (math.log(2.0 * math.pi * s) + e * e / s)
        k1, k2 = p11 / s, p12 / s
        a, b = a + k1 * e, b + k2 * e
        p11, p12, p22 = p11 * r / s, p12 * r / s, p22 - p12 * p12 / s  # (I − KH)P, cancellation-free where it can be
        if keep:
            out.append((ap, bp, c11, c12, c22, a, b, p11, p12, p22))
    return ll, out


def log_likelihood(z: np.ndarray, dt: float, q: float, r: float, scale: np.ndarray | None = None) -> float:
    """The log-likelihood of the reading ``z`` under the IRW of intensity ``q`` (times ``scale`` per interval) read
    with noise variance ``r``."""
    return _filter(np.asarray(z, float), dt, q, r, keep=False, scale=scale)[0]


def ml_intensity(z: np.ndarray, dt: float, r: float, scale: np.ndarray | None = None) -> float:
    """The IRW intensity q that maximises the reading's likelihood (1-D bounded search on log10 q)."""
    z = np.asarray(z, float)
    base = math.log10(r / dt ** 3)
    lo = base - 4.0 * math.log10(max(z.size, 10)) - 3.0
    res = minimize_scalar(lambda lq: -log_likelihood(z, dt, 10.0 ** lq, r, scale), bounds=(lo, base + LOG_RATIO_HI),
                          method="bounded", options={"xatol": LOG_TOL})
    return float(10.0 ** res.x)


def _smooth(z: np.ndarray, dt: float, q: float, r: float, scale: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The RTS pass: the smoothed surface and rate at every sample."""
    _, rows = _filter(z, dt, q, r, keep=True, scale=scale)
    pos, rate = np.empty_like(z), np.empty_like(z)
    a_s, b_s = rows[-1][5], rows[-1][6]
    pos[-1], rate[-1] = a_s, b_s
    for k in range(z.size - 2, -1, -1):
        _, _, _, _, _, af, bf, f11, f12, f22 = rows[k]
        ap, bp, c11, c12, c22 = rows[k + 1][:5]
        # C = P_f Φᵀ P_p⁻¹ (Rauch, Tung & Striebel 1965), Φᵀ = [[1, 0], [Δt, 1]]
        m11, m12, m21, m22 = f11 + dt * f12, f12, f12 + dt * f22, f22
        det = c11 * c22 - c12 * c12
        i11, i12, i22 = c22 / det, -c12 / det, c11 / det
        da, db = a_s - ap, b_s - bp
        a_s = af + (m11 * i11 + m12 * i12) * da + (m11 * i12 + m12 * i22) * db
        b_s = bf + (m21 * i11 + m22 * i12) * da + (m21 * i12 + m22 * i22) * db
        pos[k], rate[k] = a_s, b_s
    return pos, rate


def rts_smooth(z: np.ndarray, dt: float, noise_std: float, q: float | None = None,
               kinks: bool = False) -> tuple[np.ndarray, float]:
    """The RTS-smoothed surface (the posterior mean of u at every sample given all of ``z``) and the intensity q it
    used: ``q`` if given, else the reading's maximum-likelihood one (``ml_intensity``). ``noise_std`` 0 or a
    record shorter than 3 samples: ``z`` unchanged.

    ``kinks``: a servo's kink (a jump of the surface rate at a step command) is an outlier of the Gaussian jerk;
    the intensity of every interval whose smoothed rate jump exceeds KINK_SIGMAS of its prior σ (√(qΔt)) is raised
    to that jump² / Δt (a scale mixture, estimated by KINK_PASSES fixed-point passes, the base q re-estimated with
    those intervals held)."""
    z = np.asarray(z, float)
    if noise_std <= 0.0 or z.size < 3:
        return z.copy(), math.inf
    r = noise_std * noise_std
    estimate = q is None
    q = ml_intensity(z, dt, r) if q is None else float(q)
    scale = None
    if kinks:
        scale = np.ones(z.size)
        for n in range(KINK_PASSES):
            _, rate = _smooth(z, dt, q, r, scale)
            ratio = np.diff(rate) ** 2 / (q * dt)
            scale[1:] = np.where(ratio > KINK_SIGMAS ** 2, ratio, 1.0)
            if n == 0 and estimate:
                q = ml_intensity(z, dt, r, scale)
    return _smooth(z, dt, q, r, scale)[0], q
