"""Data compatibility: are the measured rates and attitudes kinematically consistent? (flight-path
reconstruction of the attitude, Jategaonkar 2015, Sect. 10.2-10.3; Morelli & Klein 2016, Sect. 10.2).

The Euler-angle kinematics (body rates p, q, r → bank φ and pitch θ)
    φ̇ = (p − Δp) + tan θ [(q − Δq) sin φ + (r − Δr) cos φ],     θ̇ = (q − Δq) cos φ − (r − Δr) sin φ
are integrated with constant rate-gyro biases Δp, Δq, Δr and the initial attitude φ0, θ0 as unknowns, fitted by
Gauss-Newton to the measured φ and θ (output error on the kinematic model, finite-difference sensitivities, the
Cramér-Rao bounds from the residual variance; the attitude measurements' own biases are left out: a bias in φ or
θ is a constant the kinematics cannot tell from the initial value). What is left after the fit — the rms
mismatch against the attitude noise — says whether the record is consistent: a residual far above the noise
means a scale factor, a time shift between channels, a wrong sign or a wrong unit. Pure numpy; SI (rad, rad/s, s).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError

GN_ITERATIONS = 8  # the model is linear in the unknowns to first order: a few Gauss-Newton steps converge
BIAS_STEP = 1e-6  # [rad/s, rad] finite-difference step of the sensitivities
REQUIRED = ("p", "q", "r", "phi", "theta")


@dataclass(frozen=True)
class CompatibilityCheck:
    """Result of the attitude reconstruction of one record."""

    biases: Mapping[str, float]  # fitted rate biases Δp, Δq, Δr [rad/s]
    bias_std: Mapping[str, float]  # their Cramér-Rao bounds [rad/s]
    rms: Mapping[str, float]  # rms of measured − reconstructed φ, θ after the fit [rad]
    rms_before: Mapping[str, float]  # the same with zero biases [rad]
    samples: int

    def consistent(self, tolerance_rad: float) -> bool:
        """True when both attitude residuals are below ``tolerance_rad`` (e.g. 3 × the attitude noise σ)."""
        return all(v <= tolerance_rad for v in self.rms.values())

    def to_dict(self) -> dict[str, object]:
        return {"biases": dict(self.biases), "bias_std": dict(self.bias_std), "rms": dict(self.rms),
                "rms_before": dict(self.rms_before),
                "samples": self.samples}


def _integrate(t: np.ndarray, rates: np.ndarray, att0: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """φ, θ from the rates minus the biases: RK4 with rates linear between samples (the textbook input rule)."""
    def f(a: np.ndarray, w: np.ndarray) -> np.ndarray:
        phi, th = a
        p, q, r = w - bias
        return np.array([p + np.tan(th) * (q * np.sin(phi) + r * np.cos(phi)), q * np.cos(phi) - r * np.sin(phi)])

    out = np.empty((t.size, 2))
    a = np.asarray(att0, dtype=float).copy()
    out[0] = a
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        w0, w1 = rates[k], rates[k + 1]
        wm = 0.5 * (w0 + w1)
        k1 = f(a, w0)
        k2 = f(a + 0.5 * h * k1, wm)
        k3 = f(a + 0.5 * h * k2, wm)
        k4 = f(a + h * k3, w1)
        a = a + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = a
    return out


def attitude_compatibility(time: np.ndarray, channels: Mapping[str, np.ndarray]) -> CompatibilityCheck:
    """Fit the rate biases that make the measured rates reproduce the measured attitude; the residual after it.

    ``channels`` must hold p, q, r [rad/s] and phi, theta [rad] on ``time`` [s] (e.g. a TimeHistory)."""
    missing = [c for c in REQUIRED if c not in channels]
    if missing:
        raise InputError(f"attitude compatibility needs the channel(s) {', '.join(missing)}")
    t = np.asarray(time, dtype=float)
    if t.size < 3 or not np.all(np.diff(t) > 0):
        raise InputError("attitude compatibility needs at least 3 samples on increasing time")
    rates = np.column_stack([np.asarray(channels[c], dtype=float) for c in ("p", "q", "r")])
    z = np.column_stack([np.asarray(channels[c], dtype=float) for c in ("phi", "theta")])
    z[:, 0] = np.unwrap(z[:, 0])
    theta = np.concatenate([np.zeros(3), z[0]])  # Δp, Δq, Δr, φ0, θ0

    def model(th: np.ndarray) -> np.ndarray:
        return _integrate(t, rates, th[3:], th[:3])

    before = np.sqrt(np.mean((z - model(theta)) ** 2, axis=0))
    J = np.empty((z.size, theta.size))
    for _ in range(GN_ITERATIONS):
        y = model(theta)
        e = (z - y).ravel()
        for j in range(theta.size):
            d = np.zeros(theta.size)
            d[j] = BIAS_STEP
            J[:, j] = ((model(theta + d) - y) / BIAS_STEP).ravel()
        step, *_ = np.linalg.lstsq(J, e, rcond=None)
        theta = theta + step
        if np.max(np.abs(step)) < 1e-10:
            break
    res = z - model(theta)
    after = np.sqrt(np.mean(res ** 2, axis=0))
    # Gauss-Newton information with each attitude channel weighted by its own residual variance
    w = np.repeat((1.0 / np.maximum(np.mean(res ** 2, axis=0), 1e-30))[None], t.size, axis=0).ravel()
    cov = np.linalg.pinv(J.T @ (J * w[:, None]))
    std = np.sqrt(np.diag(cov))
    return CompatibilityCheck({"p": float(theta[0]), "q": float(theta[1]), "r": float(theta[2])},
                              {"p": float(std[0]), "q": float(std[1]), "r": float(std[2])},
                              {"phi": float(after[0]), "theta": float(after[1])},
                              {"phi": float(before[0]), "theta": float(before[1])}, int(t.size))
