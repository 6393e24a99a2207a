"""Residual analysis on the estimation maneuvers: autocorrelation, whiteness, coloured-residual bounds.

Whiteness test: Ljung-Box portmanteau statistic per output (G. M. Ljung, G. E. P. Box, "On a measure of lack
of fit in time series models", Biometrika 65(2), 1978, 297-303), Q = N(N+2) Σ_{k=1}^{h} r_k²/(N−k) with
r_k the sample autocorrelation of the mean-removed residual, compared with the χ²(h) quantile at
``WHITENESS_ALPHA``; with several maneuvers the per-maneuver Q add (independent segments, χ² with the
degrees of freedom summed). Beside it the fraction of lags 1..h outside the ±1.96/√N band (Box & Jenkins,
*Time Series Analysis*, 1970) is reported for information; the verdict is the Ljung-Box test.

Coloured-residual correction of the Cramér-Rao bounds (E. A. Morelli, V. Klein, "Accuracy of aerodynamic
model parameters estimated from flight test data", J. Guid. Control Dyn. 20(1), 1997; Morelli & Klein,
*Aircraft System Identification*, AIAA 2006, Ch. 5 and 6): with G = Σ_i S_iᵀ R⁻¹ v_i,
    Cov θ̂ ≈ M⁻¹ [Σ_i Σ_j S_iᵀ R⁻¹ R_vv(j − i) R⁻¹ S_j] M⁻¹,
R_vv(k) = (1/(N−k)) Σ_i v_i v_{i+k}ᵀ the unbiased residual auto/cross-correlation (residuals not
mean-removed: a bias is a coloured error too), summed over maneuvers. With a prior the prior information
diag(1/σp²) enters both M and the middle matrix.

Lags: Morelli's SIDPAC routine sums over all lags |j − i| < N. That estimate is biased low and noisy: with all
lags and sensitivities constant in time the middle matrix is (Σ A v)² = 0 at the optimum. The default here
(``max_lag="auto"``) truncates the sum at L = ``AUTO_LAG_FACTOR``·k₀, k₀ the first lag at which every output's
residual autocorrelation lies inside the ±1.96/√N band. On y = k u with AR(1) noise (ρ = 0.8, N = 400, 40
draws) the truncated bound averaged 0.97 of the Monte Carlo σ of k̂ (spread 0.21), the all-lag one 0.77
(spread 0.31); ``max_lag=None`` gives the all-lag form.

Cross-correlation between outputs is kept (``cross=True``, as Morelli's routine): where the estimator assumes a
diagonal R but the residuals of different outputs are correlated (DHC-2 filter error: ṗ and p innovations
−0.96), the correction changes the bounds already at lag 0, white residuals or not. ``cross=False`` keeps the
diagonal of R_vv(k) only (the estimator's own noise assumption).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.errors import IdentifiabilityError, InputError
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult
from toolkit.estimation.validation.metrics import result_problem
from toolkit.estimation.validation.sensitivity import likelihood_terms, sensitivities, uses_likelihood

WHITENESS_LAGS = 20  # h: lags in the Ljung-Box statistic (a common choice for records of a few hundred samples)
WHITENESS_ALPHA = 0.05  # significance level of the whiteness test
BAND_Z = 1.959963984540054  # two-sided 95 % normal quantile for the ±z/√N autocorrelation band
AUTO_LAG_FACTOR = 3  # coloured bounds: sum the lags up to 3× the decorrelation lag (module docstring)


def autocorrelation(v: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation r_k = c_k / c_0, k = 0..max_lag, of the mean-removed series (biased c_k)."""
    x = np.asarray(v, float) - np.mean(v)
    n = x.size
    c0 = float(x @ x)
    if c0 == 0:
        return np.zeros(max_lag + 1)
    return np.array([float(x[: n - k] @ x[k:]) / c0 for k in range(max_lag + 1)])


def ljung_box(r: np.ndarray, n: int, h: int) -> float:
    """Q = n(n+2) Σ_{k=1}^{h} r_k²/(n−k) (Ljung & Box 1978)."""
    k = np.arange(1, h + 1)
    return float(n * (n + 2) * np.sum(r[1:h + 1] ** 2 / (n - k)))


@dataclass(frozen=True)
class Whiteness:
    """Residual autocorrelation and the whiteness verdict for one output."""

    output: str
    lags: np.ndarray  # 0..L of the first maneuver's autocorrelation
    acf: tuple[np.ndarray, ...]  # per maneuver, r_0..r_L
    band: tuple[float, ...]  # per maneuver ±1.96/√N
    q: float  # Ljung-Box statistic summed over maneuvers
    dof: int
    p_value: float
    fraction_outside: float  # of lags 1..h outside the band, all maneuvers
    white: bool

    def to_dict(self) -> dict:
        return {"output": self.output, "ljung_box_q": self.q, "dof": self.dof, "p_value": self.p_value,
                "fraction_outside_band": self.fraction_outside, "white": self.white}


def whiteness(names: Sequence[str], residuals: Sequence[np.ndarray], *, lags: int = WHITENESS_LAGS,
              alpha: float = WHITENESS_ALPHA, plot_lags: int = 50) -> tuple[Whiteness, ...]:
    """Ljung-Box whiteness test per output over the residuals of every maneuver (module docstring)."""
    from scipy.special import gammaincc  # χ² survival function Q(k/2, q/2); scipy.stats costs 1 s to import

    out = []
    for j, name in enumerate(names):
        acfs, bands, q, dof, outside, count = [], [], 0.0, 0, 0, 0
        for e in residuals:
            v = np.asarray(e)[:, j]
            n = v.size
            h = min(lags, n - 1)
            r = autocorrelation(v, max(h, min(plot_lags, n - 1)))
            acfs.append(r)
            band = BAND_Z / np.sqrt(n)
            bands.append(float(band))
            q += ljung_box(r, n, h)
            dof += h
            outside += int(np.sum(np.abs(r[1:h + 1]) > band))
            count += h
        p = float(gammaincc(0.5 * dof, 0.5 * q))
        out.append(Whiteness(name, np.arange(acfs[0].size), tuple(acfs), tuple(bands), q, dof, p,
                             outside / max(count, 1), p >= alpha))
    return tuple(out)


def decorrelation_lag(v: np.ndarray) -> int:
    """First lag at which the autocorrelation of every column of v (N, ny) is inside ±1.96/√N."""
    n = v.shape[0]
    band = BAND_Z / np.sqrt(n)
    x = v - v.mean(axis=0)
    nfft = 1 << (2 * n).bit_length()
    c = np.fft.irfft(np.abs(np.fft.rfft(x, nfft, axis=0)) ** 2, nfft, axis=0)[:n].T  # (ny, N) biased c_k·N
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(c[:, :1] > 0, c / c[:, :1], 0.0)  # as ``autocorrelation`` (FFT: equal to rounding)
    inside = np.all(np.abs(r) <= band, axis=0)
    inside[0] = False
    hits = np.flatnonzero(inside)
    return int(hits[0]) if hits.size else n - 1


def lag_limit(v: np.ndarray, max_lag: int | str | None) -> int:
    n = v.shape[0]
    if max_lag is None:
        return n - 1
    if max_lag == "auto":
        return min(n - 1, AUTO_LAG_FACTOR * decorrelation_lag(v))
    return min(n - 1, int(max_lag))


def coloured_middle(S: np.ndarray, v: np.ndarray, RI: np.ndarray, max_lag: int | str | None = "auto",
                    cross: bool = True) -> np.ndarray:
    """Σ_i Σ_j A_iᵀ E[v_i v_jᵀ] A_j over |j − i| ≤ L, A_i = R⁻¹ S_i, one maneuver; S (N, ny, p), v (N, ny).

    E[v_i v_{i+m}ᵀ] = R_vv(m) (unbiased, m ≥ 0) and R_vv(−m)ᵀ; the inner sum over j is a convolution of the
    sensitivities with the two-sided correlation sequence, done by FFT (zero-padded to N + L, no wrap-around):
    O(ny² p N log N) instead of O(N L ny p²) for the direct double sum.
    """
    A = S * RI[None, :, None]
    n, ny, _ = A.shape
    L = lag_limit(v, max_lag)
    nfft = 1 << (n + L).bit_length()
    Vf = np.fft.rfft(v, nfft, axis=0)  # (F, ny)
    # Σ_t v_{t,a} v_{t+m,b} for m = 0..L (cross-correlation by FFT), unbiased: / (N − m)
    raw = np.fft.irfft(np.conj(Vf)[:, :, None] * Vf[:, None, :], nfft, axis=0)[: L + 1]
    Rm = raw / (n - np.arange(L + 1))[:, None, None]  # R_ab(m) = E[v_{i,a} v_{i+m,b}]
    if not cross:
        Rm = Rm * np.eye(ny)[None]
    # Y_{i,a} = Σ_j c_ab(j − i) A_{j,b} = Σ_j h_ab(i − j) A_{j,b}, h_ab(d) = R_ba(d) (d ≥ 0), R_ab(−d) (d < 0)
    H = np.zeros((nfft, ny, ny))
    H[: L + 1] = np.swapaxes(Rm, 1, 2)
    if L > 0:
        H[nfft - L:] = Rm[1:][::-1]
    Y = np.fft.irfft(np.einsum("fab,fbp->fap", np.fft.rfft(H, axis=0), np.fft.rfft(A, nfft, axis=0)), nfft,
                     axis=0)[:n]
    B = np.einsum("iap,iaq->pq", A, Y)
    return 0.5 * (B + B.T)


@dataclass(frozen=True)
class ColouredBounds:
    names: tuple[str, ...]
    plain: np.ndarray  # √diag M⁻¹ (the bounds the estimator reports, posterior with priors)
    coloured: np.ndarray  # √diag of M⁻¹ B M⁻¹

    @property
    def ratio(self) -> np.ndarray:
        return self.coloured / self.plain

    def to_dict(self) -> dict:
        return {n: {"crb": float(a), "crb_coloured": float(b), "ratio": float(b / a)}
                for n, a, b in zip(self.names, self.plain, self.coloured, strict=True)}


def coloured_bounds(names: Sequence[str], S: Sequence[np.ndarray], V: Sequence[np.ndarray], RI: np.ndarray,
                    prior_weight: np.ndarray | None = None,
                    max_lag: int | str | None = "auto", cross: bool = True, *,
                    information: np.ndarray | None = None, report: int | None = None) -> ColouredBounds:
    """Plain and coloured-residual Cramér-Rao standard deviations (module docstring).

    ``information``: a further information matrix (p, p) that enters M and the middle matrix alike, as the prior
    (the innovation covariance's share of an exact-likelihood filter error: ``sensitivity.likelihood_terms``);
    ``report``: bounds of the first ``report`` parameters only, the others marginalised (their rows and columns
    of the full M⁻¹ and M⁻¹ B M⁻¹ dropped)."""
    p = S[0].shape[-1]
    M = np.zeros((p, p))
    B = np.zeros((p, p))
    for s, v in zip(S, V, strict=True):
        w = s * RI[None, :, None]
        M += s.reshape(-1, p).T @ w.reshape(-1, p)
        B += coloured_middle(s, np.asarray(v), RI, max_lag, cross)
    M = 0.5 * (M + M.T)
    if prior_weight is not None:
        M = M + np.diag(prior_weight)
        B = B + np.diag(prior_weight)
    if information is not None:
        M = M + information
        B = B + information
    try:
        Mi = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        raise IdentifiabilityError(f"coloured bounds: singular information matrix ({', '.join(names)})") from None
    cov = Mi @ B @ Mi
    k = len(names) if report is None else report
    return ColouredBounds(tuple(names)[:k], np.sqrt(np.abs(np.diag(Mi)))[:k], np.sqrt(np.abs(np.diag(cov)))[:k])


def corrected_bounds(result: EstimationResult, problem: Problem, max_lag: int | str | None = "auto",
                     cross: bool = True) -> ColouredBounds | None:
    """Plain and coloured-residual bounds of an output-error or filter-error ``result`` of ``problem`` (the problem
    it was estimated on), from one more sensitivity evaluation at the estimates with the filter the estimate came
    from (``sensitivity`` module docstring; the exact-likelihood formulations whitened by their B_k, the
    measurement-noise σ marginalised); None without free parameters.
    The one method behind ``validate``'s and ``estimate``'s corrected σ."""
    if result.method == "eem":
        raise InputError("coloured-residual bounds: equation error has no output sensitivities (use oem or fem)")
    p = result_problem(result, problem)
    if not p.free_index.size:
        return None
    if uses_likelihood(result):
        lt = likelihood_terms(result, p)
        return coloured_bounds(lt.names, lt.T, lt.w, np.ones(p.model.ny), lt.prior_weight, max_lag, cross,
                               information=lt.covariance_information, report=lt.n_free)
    S, V, RI = sensitivities(result, p)
    terms = p.prior_terms()
    return coloured_bounds(p.free_names, S, V, RI, None if terms is None else terms[1], max_lag, cross)
