"""Validation numbers against analytic values: fit metrics, autocorrelation, Ljung-Box calibration,
coloured-residual bounds (identity at lag 0, AR(1) noise against Monte Carlo), mode naming, sign table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.estimation.validation import (
    check_signs,
    coefficient_of_determination,
    coloured_bounds,
    expected_signs,
    name_modes,
    normalised_rms_error,
    theil_inequality,
    whiteness,
)
from toolkit.estimation.validation.residuals import autocorrelation, ljung_box

EXACT = 1e-12  # closed-form values, rounding only


def test_theil_limits_and_a_scaled_prediction() -> None:
    z = np.sin(np.linspace(0, 6, 300))
    assert theil_inequality(z, z) == 0.0
    assert theil_inequality(z, -z) == pytest.approx(1.0, abs=EXACT)
    assert theil_inequality(z, np.zeros_like(z)) == pytest.approx(1.0, abs=EXACT)
    assert theil_inequality(z, 2 * z) == pytest.approx(1 / 3, abs=EXACT)  # rms z / (rms z + 2 rms z)


def test_nrmse_and_r2() -> None:
    z = np.linspace(-1.0, 3.0, 101)  # range 4
    assert normalised_rms_error(z, z + 0.2) == pytest.approx(0.05, abs=EXACT)
    assert coefficient_of_determination(z, z) == 1.0
    assert coefficient_of_determination(z, np.full_like(z, z.mean())) == pytest.approx(0.0, abs=EXACT)
    assert math.isnan(normalised_rms_error(np.ones(5), np.zeros(5)))


def test_autocorrelation_of_a_known_sequence() -> None:
    x = np.array([1.0, -1.0, 1.0, -1.0])  # mean 0: c0 = 4, c1 = −3, c2 = 2
    np.testing.assert_allclose(autocorrelation(x, 2), [1.0, -0.75, 0.5], atol=EXACT)
    r = np.array([1.0, 0.5, 0.25])
    assert ljung_box(r, 10, 2) == pytest.approx(10 * 12 * (0.25 / 9 + 0.0625 / 8), rel=EXACT)


REPEATS = 300
ALPHA = 0.05
REJECT_BAND = 3 * math.sqrt(ALPHA * (1 - ALPHA) / REPEATS)  # binomial 3σ on the false-rejection fraction


def _ar1(rng: np.random.Generator, n: int, rho: float) -> np.ndarray:
    """x_k = ρ x_{k-1} + e_k, x_0 = 0, e white unit Gaussian."""
    e = rng.normal(size=n)
    x = np.zeros_like(e)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


def test_ljung_box_false_rejection_rate_is_alpha() -> None:
    """On white Gaussian noise the test rejects a fraction α of the series (calibration, 3σ binomial band)."""
    rng = np.random.default_rng(11)
    rejected = sum(not whiteness(["y"], [rng.normal(size=(400, 1))])[0].white for _ in range(REPEATS))
    assert abs(rejected / REPEATS - ALPHA) < REJECT_BAND


def test_ljung_box_rejects_ar1() -> None:
    x = _ar1(np.random.default_rng(12), 600, 0.5)
    (w,) = whiteness(["y"], [x[:, None]])
    assert not w.white and w.p_value < 1e-6 and w.fraction_outside > 0.05


def _static_case(rng: np.random.Generator, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.arange(noise.size) * 0.05
    u = np.sin(0.7 * t) + 0.5 * np.sin(2.1 * t)
    z = 2.0 * u + noise
    k = float(u @ z / (u @ u))
    res = z - k * u
    return u, res, float(np.mean(res**2))


def test_coloured_bound_at_lag_zero_is_the_plain_bound() -> None:
    """Only lag 0 and R = mean v²: M⁻¹ (Σ Sᵀ R⁻¹ R̂ R⁻¹ S) M⁻¹ = M⁻¹ exactly for one output (identity)."""
    rng = np.random.default_rng(5)
    u, res, R = _static_case(rng, 0.1 * rng.normal(size=300))
    b = coloured_bounds(["k"], [u[:, None, None]], [res[:, None]], np.array([1 / R]), max_lag=0)
    assert b.ratio[0] == pytest.approx(1.0, rel=1e-10)
    assert b.plain[0] == pytest.approx(math.sqrt(R / float(u @ u)), rel=1e-10)


RHO = 0.8
MC_DRAWS = 400
BOUND_DRAWS = 40
TOL_COLOURED = 0.15  # mean coloured σ within 15 % of the Monte Carlo σ: the per-draw spread is about 20 %, so
# the mean of 40 draws has about 3 %, the Monte Carlo σ of 400 draws about 3.5 %; the truncation bias ~3 %


def test_coloured_bound_matches_monte_carlo_for_ar1_noise() -> None:
    """y = k u with AR(1) residuals (ρ = 0.8): the plain bound is far too small, the coloured one is right."""
    rng = np.random.default_rng(6)

    def ar1(n: int) -> np.ndarray:
        e = rng.normal(size=n + 200)
        x = np.zeros_like(e)
        for i in range(1, e.size):
            x[i] = RHO * x[i - 1] + e[i]
        return 0.1 * math.sqrt(1 - RHO**2) * x[200:]

    noises = [ar1(400) for _ in range(MC_DRAWS)]
    t = np.arange(400) * 0.05
    u = np.sin(0.7 * t) + 0.5 * np.sin(2.1 * t)
    k_hat = [2.0 + float(u @ v / (u @ u)) for v in noises]
    sigma_mc = float(np.std(k_hat))
    col, plain = [], []
    for v in noises[:BOUND_DRAWS]:
        u_, res, R = _static_case(rng, v)
        b = coloured_bounds(["k"], [u_[:, None, None]], [res[:, None]], np.array([1 / R]))
        col.append(b.coloured[0])
        plain.append(b.plain[0])
    assert np.mean(col) == pytest.approx(sigma_mc, rel=TOL_COLOURED)
    assert np.mean(plain) < 0.5 * sigma_mc  # theory: √((1−ρ)/(1+ρ)) = 0.33 for slowly varying u


def test_modes_of_known_matrices() -> None:
    # longitudinal: block-diagonal short period (ωn 3, ζ 0.5) and phugoid (ωn 0.2, ζ 0.05)
    def pair(wn: float, z: float) -> np.ndarray:
        return np.array([[0.0, 1.0], [-wn * wn, -2 * z * wn]])

    A = np.zeros((4, 4))
    A[:2, :2] = pair(0.2, 0.05)
    A[2:, 2:] = pair(3.0, 0.5)
    modes = {m.name: m for m in name_modes(A, ["V", "theta", "alpha", "q"])}
    assert modes["short_period"].omega_n == pytest.approx(3.0, rel=EXACT)
    assert modes["short_period"].zeta == pytest.approx(0.5, rel=1e-10)
    assert modes["phugoid"].omega_n == pytest.approx(0.2, rel=1e-10)
    # lateral: dutch roll pair, roll −4, spiral −0.02
    L = np.zeros((4, 4))
    L[:2, :2] = pair(2.0, 0.1)
    L[2, 2], L[3, 3] = -4.0, -0.02
    lat = {m.name: m for m in name_modes(L, ["v", "r", "p", "phi"])}
    assert set(lat) == {"dutch_roll", "roll", "spiral"}
    assert lat["roll"].eigenvalue == pytest.approx(-4.0) and lat["spiral"].eigenvalue == pytest.approx(-0.02)


def test_shaping_filter_poles_are_not_aircraft_modes() -> None:
    """A gust filter that drives the aircraft (block-triangular A) keeps its poles out of the aircraft modes, even
    when it is faster than the roll subsidence and its right eigenvector has a large p component."""
    def pair(wn: float, z: float) -> np.ndarray:
        return np.array([[0.0, 1.0], [-wn * wn, -2 * z * wn]])

    A = np.zeros((6, 6))  # (v, r, p, phi, pg, rg)
    A[:2, :2] = pair(2.0, 0.1)
    A[2, 2], A[3, 3] = -4.0, -0.02
    A[3, 2] = 1.0  # phi' = p
    A[4, 4], A[5, 5] = -11.9, -11.9 * 0.8  # rotary-gust filters pi V/(3b) style
    A[2, 4], A[1, 5], A[0, 5] = 40.0, 2.0, -3.0  # the gusts drive p, r and v
    modes = {m.name: m for m in name_modes(A, ["v", "r", "p", "phi", "pg", "rg"])}
    assert set(modes) == {"dutch_roll", "roll", "spiral"}
    assert modes["roll"].eigenvalue == pytest.approx(-4.0)
    assert modes["spiral"].eigenvalue == pytest.approx(-0.02)
    assert modes["dutch_roll"].omega_n == pytest.approx(2.0)
    # the same filter poles named by the right eigenvector alone would have made the −11.9 pole the "roll"
    lam, vec = np.linalg.eig(A)
    k = int(np.argmin(np.abs(lam + 11.9)))
    assert np.sum(np.abs(vec[:4, k]) ** 2) > np.sum(np.abs(vec[4:, k]) ** 2)


def test_sign_table_and_a_bad_table(tmp_path) -> None:
    table = expected_signs()
    assert table["Cmalpha"][0] == "-" and table["Cnbeta"][0] == "+"
    checks = {c.name: c.ok for c in check_signs(["Cmalpha", "Cmq@m2", "X"], [0.1, -3.0, 1.0], table)}
    assert checks == {"Cmalpha": False, "Cmq@m2": True}
    bad = tmp_path / "signs.csv"
    bad.write_text("name,sign,reason\nCmq,?,oops\n")
    with pytest.raises(InputError, match="row 1"):
        expected_signs(bad)


def test_coloured_middle_is_the_double_sum() -> None:
    """The FFT form equals Σ_i Σ_j A_iᵀ E[v_i v_jᵀ] A_j written out (unbiased correlations, |j − i| ≤ L)."""
    from toolkit.estimation.validation.residuals import coloured_middle

    rng = np.random.default_rng(9)
    n, ny, p, L = 40, 3, 2, 7
    S = rng.normal(size=(n, ny, p))
    v = rng.normal(size=(n, ny)) + 0.5 * np.roll(rng.normal(size=(n, ny)), 1, axis=0)
    RI = np.array([1.0, 2.0, 0.5])
    A = S * RI[None, :, None]

    def E(i: int, j: int) -> np.ndarray:  # E[v_i v_jᵀ] from the unbiased sample correlations
        m = abs(j - i)
        Rm = v[: n - m].T @ v[m:] / (n - m)  # Σ_t v_t v_{t+m}ᵀ / (n − m)
        return Rm if j >= i else Rm.T

    B = sum(A[i].T @ E(i, j) @ A[j] for i in range(n) for j in range(n) if abs(i - j) <= L)
    np.testing.assert_allclose(coloured_middle(S, v, RI, max_lag=L), B, rtol=1e-10, atol=1e-12 * np.abs(B).max())
    Bd = sum(A[i].T @ np.diag(np.diag(E(i, j))) @ A[j] for i in range(n) for j in range(n) if abs(i - j) <= L)
    np.testing.assert_allclose(coloured_middle(S, v, RI, max_lag=L, cross=False), Bd, rtol=1e-10,
                               atol=1e-12 * np.abs(Bd).max())


def test_decorrelation_lag_of_ar1() -> None:
    """AR(1) with ρ = 0.8: r_k = 0.8^k falls inside 1.96/√N (N = 4000: 0.031) near k = ln(0.031)/ln(0.8) ≈ 15."""
    from toolkit.estimation.validation.residuals import decorrelation_lag

    x = _ar1(np.random.default_rng(21), 4000, 0.8)
    assert 10 <= decorrelation_lag(x[:, None]) <= 22  # sampling spread of r_k about 1/√N = 0.016


def test_ljung_box_p_value_is_the_chi2_tail() -> None:
    """With h = 2 lags the χ²(2) survival function is exp(−Q/2) (closed form)."""
    rng = np.random.default_rng(4)
    (w,) = whiteness(["y"], [rng.normal(size=(300, 1))], lags=2)
    assert w.dof == 2 and w.p_value == pytest.approx(math.exp(-w.q / 2), rel=1e-12)
