"""The RTS smoother of the integrated random walk (``toolkit.study.irw_smoother``; docs/inputs.md, "The aileron
reading smoothed by the RTS smoother"), against analytic answers: a noise-free ramp (the IRW's own mean path) passes
unchanged; on white noise about a constant the maximum-likelihood intensity goes to the bottom of its range and the
smoother becomes the least-squares line (mean square error 2σ²/N); in the interior of a long record a sine's gain is
the Wiener smoother's 1 / (1 + R·Δt·ω⁴/q) (the cubic smoothing spline's); the ML smoother keeps a 2.7 Hz sine (the
trainer multisine's rms frequency) read with the fti aileron noise and removes part of the noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.study.irw_smoother import log_likelihood, ml_intensity, rts_smooth

DT, SIGMA = 0.01, 5e-4  # the fti aileron potentiometer: 100 Hz, σ 0.5 mrad
N = 3001
# Residual of the diffuse prior (variances 1e6 R): the ramp's first samples move by ~1e-9 of its 1e-1 level.
RAMP_TOL = 1e-8


def _t(n: int = N) -> np.ndarray:
    return np.arange(n) * DT


@pytest.mark.parametrize("q", [1e-3, 1.0, 1e3])
def test_noise_free_ramp_passes_unchanged(q: float) -> None:
    z = 0.1 + 0.3 * _t()
    s, used = rts_smooth(z, DT, SIGMA, q=q)
    assert used == q
    assert np.max(np.abs(s - z)) < RAMP_TOL


def test_white_noise_on_a_constant_becomes_the_line_fit() -> None:
    rng = np.random.default_rng(3)
    errs, qs = [], []
    for _ in range(8):
        z = 0.02 + rng.normal(0.0, SIGMA, N)
        s, q = rts_smooth(z, DT, SIGMA)
        errs.append(np.mean((s - 0.02) ** 2))
        qs.append(q * DT ** 3 / SIGMA ** 2)
    assert max(qs) < 1e-9  # no motion in the reading: the intensity at the bottom of the search
    # least squares on 2 parameters: E mean square error = 2σ²/N; the mean of 8 within a factor 2 of it
    assert 0.5 < np.mean(errs) / (2 * SIGMA ** 2 / N) < 2.0


@pytest.mark.parametrize(("q", "f"), [(1.0, 5.0), (1.0, 10.0), (3.2e-4, 3.0), (3.2e-4, 1.5)])
def test_sine_gain_is_the_wiener_smoothers(q: float, f: float) -> None:
    t = _t(6001)
    w = 2 * math.pi * f
    x = np.sin(w * t)
    s, _ = rts_smooth(x, DT, SIGMA, q=q)
    mid = slice(1000, -1000)  # away from the ends
    gain = np.dot(s[mid], x[mid]) / np.dot(x[mid], x[mid])
    expected = 1.0 / (1.0 + SIGMA ** 2 * DT * w ** 4 / q)
    assert gain == pytest.approx(expected, abs=2e-3 * (1.0 - expected) + 1e-9)


def test_ml_smoother_keeps_a_sine_and_removes_noise() -> None:
    t = _t()
    x = 0.035 * np.sin(2 * math.pi * 2.7 * t)
    rng = np.random.default_rng(0)
    z = x + rng.normal(0.0, SIGMA, N)
    s, q = rts_smooth(z, DT, SIGMA)
    signal = rts_smooth(x, DT, SIGMA, q=q)[0]  # the smoother is linear: its part from the sine alone
    assert np.dot(signal, x) / np.dot(x, x) == pytest.approx(1.0, abs=5e-4)
    assert np.std(s - x) < 0.75 * np.std(z - x)
    # the ML intensity is a maximum of the likelihood
    ll = log_likelihood(z, DT, q, SIGMA ** 2)
    assert ll >= max(log_likelihood(z, DT, q * k, SIGMA ** 2) for k in (0.5, 2.0))
    assert ml_intensity(z, DT, SIGMA ** 2) == pytest.approx(q)


def test_no_noise_or_short_record_is_returned_unchanged() -> None:
    z = np.array([0.0, 1.0, 0.0, 2.0])
    assert np.array_equal(rts_smooth(z, DT, 0.0)[0], z)
    assert np.array_equal(rts_smooth(z[:2], DT, SIGMA)[0], z[:2])


def test_kinks_keep_a_servo_step_sharp() -> None:
    """A doublet behind a 50 ms first-order servo (rate jumps at its steps) read with the fti noise: allowing kinks
    cuts the smoothed error near the steps by more than 30 % and lowers it elsewhere (the base intensity no longer
    set by them)."""
    t = _t()
    cmd = 0.015 * ((t >= 5.0) & (t < 6.0)) - 0.015 * ((t >= 6.0) & (t < 7.0))
    x = np.zeros_like(t)
    a = math.exp(-DT / 0.05)
    for k in range(1, t.size):  # exact zero-order-hold response: the rate jumps at each step
        x[k] = a * x[k - 1] + (1.0 - a) * cmd[k - 1]
    near = (np.abs(t - 5.0) < 0.1) | (np.abs(t - 6.0) < 0.1) | (np.abs(t - 7.0) < 0.1)
    rng = np.random.default_rng(1)
    rms: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    for _ in range(4):
        z = x + rng.normal(0.0, SIGMA, N)
        for kinks in (False, True):
            e = rts_smooth(z, DT, SIGMA, kinks=kinks)[0] - x
            rms[kinks].append((float(np.sqrt(np.mean(e[near] ** 2))), float(np.sqrt(np.mean(e[~near] ** 2)))))
    gauss, kinked = np.mean(rms[False], axis=0), np.mean(rms[True], axis=0)
    assert kinked[0] < 0.7 * gauss[0]
    assert kinked[1] < gauss[1]
