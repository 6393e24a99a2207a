"""Frequency responses of input-output pairs from a record, with coherence, and low-order transfer-function fits.

Spectral estimates (Welch: segments of ``segment_s`` with a window and overlap, averaged periodograms;
``scipy.signal.csd``): G_uu (nu × nu), G_uy (nu × ny), G_yy per frequency. The frequency response is the
multiple-input H1 estimate Ĥ(f) = G_yu G_uu⁻¹ (Bendat & Piersol, Random Data, 4th ed., 2010, Ch. 7; with one
input Ĥ = G_uy/G_uu), which removes the contribution of the other, uncorrelated inputs (orthogonal multisines);
the ordinary coherence γ² = |G_uy|²/(G_uu G_yy) of each pair (Bendat & Piersol 2010; Tischler &
Remple, Aircraft and Rotorcraft System Identification, 2nd ed., 2012, Ch. 7) says where it can be trusted.

Transfer-function fit (Tischler & Remple 2012, Ch. 11, the coherence-weighted frequency-response cost):
    J = (20/n) Σ_k W_γ,k [ (|Ĥ|_dB − |T|_dB)² + W_p (∠Ĥ − ∠T)²_deg ],  W_γ = [1.58 (1 − e^{−γ²})]²,
    W_p = 0.01745
for T(s) = (b_m s^m + … + b_0) / (s^n + a_{n−1} s^{n−1} + … + a_0) · e^{−sτ}, started from Levy's linear least
squares (Levy, IRE Trans. Automatic Control 4(1), 1959) on Ĥ·A(jω) = B(jω) with the same weights.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import csd, get_window

from toolkit.errors import InputError

DEFAULT_SEGMENT_S = 20.0  # Welch segment: ≥ 2 periods of the lowest frequency of interest (0.1 Hz)
DEFAULT_OVERLAP = 0.5  # 50 % overlap with a Hann window: the usual Welch choice (variance near its minimum)
PHASE_WEIGHT = 0.01745  # W_p of the cost: 1 dB of magnitude counts as much as 7.57 deg of phase (T&R 2012)
COHERENCE_MIN = 0.6  # frequencies below this coherence are left out of the fit (T&R 2012, Ch. 11 practice)


@dataclass(frozen=True)
class FrequencyResponse:
    """Ĥ (nf, ny, nu), coherence (nf, ny, nu) and multiple coherence (nf, ny) on ``f_hz``."""

    f_hz: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    H: np.ndarray
    coherence: np.ndarray
    multiple_coherence: np.ndarray
    settings: dict = field(default_factory=dict)

    def pair(self, output: str, inp: str) -> tuple[np.ndarray, np.ndarray]:
        """(Ĥ, γ²) of one pair, by channel name."""
        if output not in self.outputs or inp not in self.inputs:
            raise InputError(f"no response {output}/{inp} (outputs {', '.join(self.outputs)}; inputs "
                             f"{', '.join(self.inputs)})")
        i, j = self.outputs.index(output), self.inputs.index(inp)
        return self.H[:, i, j], self.coherence[:, i, j]

    def to_dict(self) -> dict:
        out = {"f_hz": self.f_hz.tolist(), "settings": dict(self.settings), "pairs": []}
        for i, y in enumerate(self.outputs):
            for j, u in enumerate(self.inputs):
                h = self.H[:, i, j]
                out["pairs"].append({"output": y, "input": u, "magnitude_db": magnitude_db(h).tolist(),
                                     "phase_deg": phase_deg(h).tolist(),
                                     "coherence": self.coherence[:, i, j].tolist()})
        return out


def magnitude_db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))


def phase_deg(h: np.ndarray) -> np.ndarray:
    """Unwrapped phase in degrees along the frequency axis."""
    return np.degrees(np.unwrap(np.angle(h), axis=0))


def frequency_responses(u: np.ndarray, y: np.ndarray, dt: float, inputs: tuple[str, ...], outputs: tuple[str, ...],
                        *, segment_s: float = DEFAULT_SEGMENT_S, overlap: float = DEFAULT_OVERLAP,
                        window: str = "hann", band_hz: tuple[float, float] | None = None) -> FrequencyResponse:
    """Welch estimates of every input-output pair of one record: u (N, nu), y (N, ny)."""
    u, y = np.atleast_2d(np.asarray(u, float).T).T, np.atleast_2d(np.asarray(y, float).T).T
    n = u.shape[0]
    if y.shape[0] != n:
        raise InputError(f"inputs have {n} samples, outputs {y.shape[0]}")
    if u.shape[1] != len(inputs) or y.shape[1] != len(outputs):
        raise InputError("channel names do not match the columns")
    nper = round(segment_s / dt)
    if nper > n:
        raise InputError(f"Welch segment of {segment_s:g} s is longer than the {n * dt:g} s record")
    if not 0.0 <= overlap < 1.0:
        raise InputError(f"overlap must be in [0, 1), got {overlap}")
    try:
        get_window(window, nper)
    except ValueError as exc:
        raise InputError(f"window '{window}': {exc}") from None
    kw: dict[str, Any] = dict(fs=1.0 / dt, window=window, nperseg=nper, noverlap=int(overlap * nper),
                              detrend="constant")
    f, _ = csd(u[:, 0], u[:, 0], **kw)
    nu, ny = u.shape[1], y.shape[1]
    Guu = np.empty((f.size, nu, nu), complex)
    Guy = np.empty((f.size, nu, ny), complex)
    Gyy = np.empty((f.size, ny))
    for a in range(nu):
        for b in range(nu):
            Guu[:, a, b] = csd(u[:, a], u[:, b], **kw)[1]
        for b in range(ny):
            Guy[:, a, b] = csd(u[:, a], y[:, b], **kw)[1]
    for b in range(ny):
        Gyy[:, b] = csd(y[:, b], y[:, b], **kw)[1].real
    keep = f > 0
    if band_hz is not None:
        keep &= (f >= band_hz[0]) & (f <= band_hz[1])
    f, Guu, Guy, Gyy = f[keep], Guu[keep], Guy[keep], Gyy[keep]
    # scipy's csd(x, y) = E[conj(X) Y]: G_uy = G_uu Hᵀ, so Hᵀ = G_uu⁻¹ G_uy
    H = np.transpose(np.linalg.solve(Guu, Guy), (0, 2, 1))  # (nf, ny, nu)
    auto = np.real(np.einsum("kaa->ka", Guu))
    coh = np.abs(Guy) ** 2 / (auto[:, :, None] * Gyy[:, None, :])
    # multiple coherence: the fraction of G_yy explained by all inputs together, Σ_a conj(H_ya) G_uy,a / G_yy
    mult = np.real(np.einsum("kya,kay->ky", H.conj(), Guy)) / Gyy
    return FrequencyResponse(f, tuple(inputs), tuple(outputs), H, np.transpose(coh, (0, 2, 1)),
                             np.clip(mult, 0.0, 1.0), {"segment_s": segment_s, "overlap": overlap, "window": window,
                                                       "dt": dt, "samples": n})


def state_space_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, f_hz: np.ndarray,
                         delays_s: np.ndarray | None = None) -> np.ndarray:
    """C (jωI − A)⁻¹ B + D with e^{−jωτ_i} on input i: (nf, ny, nu)."""
    s = 2j * np.pi * np.asarray(f_hz, float)
    nx = A.shape[0]
    X = np.linalg.solve(s[:, None, None] * np.eye(nx)[None] - A[None], np.broadcast_to(B, (s.size, *B.shape)))
    H = C[None] @ X + D[None]
    if delays_s is not None:
        H = H * np.exp(-s[:, None, None] * np.asarray(delays_s, float)[None, None, :])
    return H


@dataclass(frozen=True)
class TransferFunction:
    """T(s) = num(s)/den(s)·e^{−sτ}; coefficients highest power first, den monic."""

    num: np.ndarray
    den: np.ndarray
    delay_s: float
    cost: float

    def __call__(self, f_hz: np.ndarray) -> np.ndarray:
        s = 2j * np.pi * np.asarray(f_hz, float)
        return np.polyval(self.num, s) / np.polyval(self.den, s) * np.exp(-s * self.delay_s)

    @property
    def poles(self) -> np.ndarray:
        return np.roots(self.den)


def coherence_weight(gamma2: np.ndarray) -> np.ndarray:
    """W_γ = [1.58 (1 − e^{−γ²})]² (Tischler & Remple 2012, Ch. 11)."""
    return (1.58 * (1.0 - np.exp(-np.asarray(gamma2, float)))) ** 2


def fit_cost(h: np.ndarray, t: np.ndarray, w: np.ndarray) -> float:
    """J = (20/n) Σ W_γ [(ΔdB)² + W_p (Δdeg)²]."""
    dm = magnitude_db(h) - magnitude_db(t)
    dp = np.degrees(np.angle(h / t))
    return float(20.0 / h.size * np.sum(w * (dm**2 + PHASE_WEIGHT * dp**2)))


def fit_transfer_function(f_hz: np.ndarray, h: np.ndarray, gamma2: np.ndarray, n_num: int, n_den: int, *,
                          delay: bool = False, coherence_min: float = COHERENCE_MIN) -> TransferFunction:
    """Fit T(s) of numerator order ``n_num`` and denominator order ``n_den`` to Ĥ where γ² ≥ ``coherence_min``."""
    keep = np.asarray(gamma2) >= coherence_min
    npar = n_num + 1 + n_den + int(delay)
    if keep.sum() * 2 < npar + 1:
        raise InputError(f"transfer-function fit: {int(keep.sum())} frequencies with coherence ≥ {coherence_min} "
                         f"for {npar} coefficients")
    f, hk, w = np.asarray(f_hz)[keep], np.asarray(h)[keep], coherence_weight(np.asarray(gamma2)[keep])
    s = 2j * np.pi * f
    # Levy: H·(s^n + a s^(n-1) + ...) = b s^m + ...  -> linear in (b, a)
    cols = [s ** (n_num - i) for i in range(n_num + 1)] + [-hk * s ** (n_den - 1 - i) for i in range(n_den)]
    X = np.column_stack(cols) * np.sqrt(w)[:, None]
    rhs = hk * s**n_den * np.sqrt(w)
    x0 = np.linalg.lstsq(np.vstack([X.real, X.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None)[0]
    if delay:
        x0 = np.append(x0, 0.0)

    def model(x: np.ndarray) -> np.ndarray:
        num, den = x[:n_num + 1], np.concatenate([[1.0], x[n_num + 1:n_num + 1 + n_den]])
        tau = x[-1] if delay else 0.0
        return np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * tau)

    def resid(x: np.ndarray) -> np.ndarray:
        t = model(x)
        dm = magnitude_db(hk) - magnitude_db(t)
        dp = np.degrees(np.angle(hk / t))
        root = np.sqrt(20.0 / f.size * w)
        return np.concatenate([root * dm, root * np.sqrt(PHASE_WEIGHT) * dp])

    sol = least_squares(resid, x0, method="lm")
    x = sol.x
    return TransferFunction(x[:n_num + 1].copy(), np.concatenate([[1.0], x[n_num + 1:n_num + 1 + n_den]]),
                            float(x[-1]) if delay else 0.0, fit_cost(hk, model(x), w))
