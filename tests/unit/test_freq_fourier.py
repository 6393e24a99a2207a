"""The finite Fourier transform on a band (issue 25): analytic transforms, the chirp sum, the running form."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.estimation.frequency.fourier import (
    _filon_closed,
    _filon_series,
    _linear_closed,
    _linear_series,
    chirp_sum,
    fourier_transform,
    harmonic_band,
)
from toolkit.estimation.frequency.ftr import RunningTransform

DT = 0.02
N = 501
T = DT * (N - 1)
OMEGA = np.linspace(0.55, 30.0, 60)  # rad/s, up to ωΔt = 0.6
TOL_CUBIC = 1e-8  # cubic interpolation: error O(Δt⁴·x'''') ≈ 7e-10 measured for e^{-0.7t}; 10x margin
TOL_SINE = 5e-6  # cubic interpolation error of sin(ω0 t): ≤ (3/128)(ω0Δt)⁴·T = 4.4e-6 (measured 1.1e-6 at ω = ω0)
TOL_EULER = 1e-3  # the plain Euler sum misses by ~Δt/2·|x(0)| = 1e-2 here: the correction must matter
TOL_SERIES = 1e-9  # series and closed forms agree where both are valid (|θ| just above the switch, 0.05-0.1)
TOL_ROUND = 1e-11  # identities computed two ways (chirp z vs direct sum, running vs batch): rounding only


def _t() -> np.ndarray:
    return DT * np.arange(N)


def test_exponential_has_its_analytic_transform() -> None:
    a = 0.7
    exact = (1 - np.exp(-(a + 1j * OMEGA) * T)) / (a + 1j * OMEGA)
    x = np.exp(-a * _t())
    assert np.max(np.abs(fourier_transform(x, DT, OMEGA) - exact)) < TOL_CUBIC
    assert np.max(np.abs(fourier_transform(x, DT, OMEGA, accurate=False) - exact)) > TOL_EULER


def test_sinusoid_has_its_analytic_transform() -> None:
    w0 = 3.3  # not on the grid
    x = np.sin(w0 * _t())
    e = np.exp(-1j * OMEGA * T)
    exact = (w0 - e * (w0 * np.cos(w0 * T) + 1j * OMEGA * np.sin(w0 * T))) / (w0**2 - OMEGA**2)
    assert np.max(np.abs(fourier_transform(x, DT, OMEGA) - exact)) < TOL_SINE


@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
def test_a_ramp_is_exact_for_both_interpolations(interpolation: str) -> None:
    s = 1j * OMEGA
    exact = (1 - np.exp(-s * T) * (1 + s * T)) / s**2
    got = fourier_transform(_t(), DT, OMEGA, interpolation=interpolation)
    assert np.max(np.abs(got - exact)) < TOL_CUBIC


def test_linear_interpolation_is_exact_for_a_piecewise_linear_signal() -> None:
    """A triangle between samples 100 and 300: its transform, segment by segment, in closed form."""
    t = _t()
    x = np.interp(t, [0, t[100], t[200], t[300], T], [0, 0, 1, 0, 0])
    exact = np.zeros(OMEGA.size, complex)
    s = 1j * OMEGA
    for a, b in ((100, 200), (200, 300)):
        ta, tb, xa, xb = t[a], t[b], x[a], x[b]
        k = (xb - xa) / (tb - ta)
        # ∫ (xa + k (t − ta)) e^{−st} dt over [ta, tb]
        ea, eb = np.exp(-s * ta), np.exp(-s * tb)
        exact += xa * (ea - eb) / s + k * ((ea - eb) / s**2 - (tb - ta) * eb / s)
    assert np.max(np.abs(fourier_transform(x, DT, OMEGA, interpolation="linear") - exact)) < TOL_CUBIC


def test_series_and_closed_forms_agree() -> None:
    th = np.array([-0.09, -0.06, 0.06, 0.08, 0.1])
    for a, b in ((_filon_series(th), _filon_closed(th)), (_linear_series(th), _linear_closed(th))):
        for sa, sb in zip(a, b, strict=True):
            assert np.max(np.abs(sa - sb)) < TOL_SERIES


def test_chirp_sum_is_the_direct_sum() -> None:
    x = np.random.default_rng(0).normal(size=(N, 2))
    direct = np.exp(-1j * OMEGA[:, None] * DT * np.arange(N)[None]) @ x
    assert np.max(np.abs(chirp_sum(x, OMEGA, DT) - direct)) < TOL_ROUND * N


def test_running_transform_equals_the_batch_transform() -> None:
    x = np.random.default_rng(1).normal(size=(N, 3))
    run = RunningTransform(OMEGA, DT, 3)
    for row in x:
        run.update(row)
    assert np.max(np.abs(run.transform() - fourier_transform(x, DT, OMEGA))) < TOL_ROUND * N


def test_harmonic_band_and_its_errors() -> None:
    w = harmonic_band(0.1, 1.5, 10.0, 0.05)
    np.testing.assert_allclose(w / (2 * np.pi) * 10.0, np.arange(1, 16))
    with pytest.raises(InputError, match="Nyquist"):
        harmonic_band(0.1, 12.0, 10.0, 0.05)
    with pytest.raises(InputError, match="fewer than two harmonics"):
        harmonic_band(0.11, 0.15, 10.0, 0.05)
    with pytest.raises(InputError, match="at least"):
        fourier_transform(np.ones(4), DT, OMEGA)
