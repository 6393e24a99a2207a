"""Data compatibility (attitude reconstruction): analytic rate-bias recovery and a detected scale-factor error."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.estimation.validation.compatibility import attitude_compatibility

DT = 0.01
ATT_NOISE = 1e-3  # rad: attitude noise of the synthetic record
K_SIGMA = 4.0  # truth recovery within 4 sigma (CRB): 99.99 % of a Gaussian estimate, three biases per record


def _record(rng: np.random.Generator, scale_q: float = 1.0):
    """A rolling and pitching flight: attitude given analytically, body rates from the inverse kinematics."""
    t = np.arange(0, 20, DT)
    phi = 0.4 * np.sin(0.7 * t)
    th = 0.05 + 0.15 * np.sin(0.45 * t + 0.3)
    dphi, dth = 0.28 * np.cos(0.7 * t), 0.0675 * np.cos(0.45 * t + 0.3)
    psi_dot = 0.05 * np.ones_like(t)
    # p = φ̇ − ψ̇ sin θ, q = θ̇ cos φ + ψ̇ cos θ sin φ, r = −θ̇ sin φ + ψ̇ cos θ cos φ (Etkin & Reid 1996, eq. 4.4,2)
    p = dphi - psi_dot * np.sin(th)
    q = dth * np.cos(phi) + psi_dot * np.cos(th) * np.sin(phi)
    r = -dth * np.sin(phi) + psi_dot * np.cos(th) * np.cos(phi)
    bias = np.array([0.01, -0.004, 0.006])
    return t, {"p": p + bias[0], "q": scale_q * q + bias[1], "r": r + bias[2],
               "phi": phi + rng.normal(0, ATT_NOISE, t.size), "theta": th + rng.normal(0, ATT_NOISE, t.size)}, bias


def test_rate_biases_recovered_and_residual_at_the_noise() -> None:
    t, ch, bias = _record(np.random.default_rng(3))
    chk = attitude_compatibility(t, ch)
    for k, b in zip("pqr", bias, strict=True):
        assert abs(chk.biases[k] - b) < K_SIGMA * chk.bias_std[k], (k, chk.biases[k], b, chk.bias_std[k])
    assert max(chk.bias_std.values()) < 2e-3  # the record does determine them
    assert chk.consistent(3 * ATT_NOISE)
    assert chk.rms_before["phi"] > 20 * chk.rms["phi"]  # the uncorrected bias drifts the bank far off


def test_a_scale_factor_error_is_not_consistent() -> None:
    t, ch, _ = _record(np.random.default_rng(4), scale_q=1.1)  # a 10 % pitch-gyro scale error
    chk = attitude_compatibility(t, ch)
    assert not chk.consistent(3 * ATT_NOISE)


def test_missing_channels_are_named() -> None:
    with pytest.raises(InputError, match="theta"):
        attitude_compatibility(np.arange(5.0), {"p": np.zeros(5), "q": np.zeros(5), "r": np.zeros(5),
                                                "phi": np.zeros(5)})
