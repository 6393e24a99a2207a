"""The frequency-domain model response of one maneuver, its residuals and analytic sensitivities (the equations of
``toolkit.estimation.frequency.fdoem``'s docstring; Morelli & Klein 2016, Ch. 7), shared by fd-oem and its
process-noise variant (``fdnoise``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from toolkit.estimation.frequency.common import FDOptions, FDProblem, interpolation_setting
from toolkit.estimation.frequency.fourier import Spectra
from toolkit.estimation.result import EstimationResult, make_result


@dataclass(frozen=True)
class Response:
    """Model response and residuals of one maneuver, with sensitivities (nf, ny, n_full) when asked."""

    y: np.ndarray
    nu: np.ndarray
    S: np.ndarray | None

    @property
    def sens(self) -> np.ndarray:
        if self.S is None:
            raise ValueError("response computed without sensitivities")
        return self.S


def response(fd: FDProblem, values: np.ndarray, k: int, sens: bool = True) -> Response:
    """ỹ(ω), ν = z̃ − ỹ and ∂ỹ/∂θ over the full vector for maneuver k."""
    d: Spectra = fd.data[k]
    th = fd.theta(values, k)
    mats = fd.system.matrices(th)
    w = d.omega
    s = 1j * w
    nx = mats.A.shape[0]
    tau = values[fd.delay_index]
    phase = np.exp(-1j * w[:, None] * tau[None, :])
    Ud, Uf = d.u * phase, d.u_feed * phase  # the dynamics' input and the feedthrough's (``Spectra.u_feed``)
    dx = values[fd.dx_index[k]]
    rhs = Ud @ mats.B.T + d.one[:, None] * mats.bx[None] + dx[None]
    G = np.linalg.inv(s[:, None, None] * np.eye(nx)[None] - mats.A[None])  # (nf, nx, nx)
    X = np.einsum("kxy,ky->kx", G, rhs)
    Y = X @ mats.C.T + Uf @ mats.D.T + d.one[:, None] * mats.by[None]
    nu = d.z - Y
    if not sens:
        return Response(Y, nu, None)
    dm = fd.system.derivatives(th)
    dW = (np.einsum("kx,jyx->kjy", X, dm.A) + np.einsum("ku,jyu->kjy", Ud, dm.B)
          + d.one[:, None, None] * dm.bx[None])
    dX = np.einsum("kyx,kjx->kjy", G, dW)
    dY = (np.einsum("kjx,yx->kyj", dX, mats.C) + np.einsum("kx,jyx->kyj", X, dm.C)
          + np.einsum("ku,jyu->kyj", Uf, dm.D) + d.one[:, None, None] * dm.by.T[None])
    S = np.zeros((w.size, Y.shape[1], values.size), complex)
    S[:, :, fd.problem.sys_index[k]] += dY  # one column per model parameter within a maneuver
    CG = np.einsum("yx,kxz->kyz", mats.C, G)  # (nf, ny, nx)
    S[:, :, fd.delay_index] = ((CG @ mats.B) * (-s[:, None] * Ud)[:, None, :]
                               + mats.D[None] * (-s[:, None] * Uf)[:, None, :])
    S[:, :, fd.dx_index[k]] = CG
    return Response(Y, nu, S)


def spectral_power(nu: list[np.ndarray]) -> np.ndarray:
    """Diagonal of S_vv = (1/n_f) Σ_k ν_k ν_kᴴ over all maneuvers."""
    r = np.concatenate(nu)
    return np.mean(np.abs(r) ** 2, axis=0)


def _result(fd: FDProblem, method: str, values: np.ndarray, M: np.ndarray, cost: float, it: int, converged: bool,
            reason: str, hist_v: list, hist_c: list, Svv: np.ndarray, opt: FDOptions, dropped: list[str],
            extra: dict) -> EstimationResult:
    """The EstimationResult: time-domain outputs from the model's own simulation (delays as input shifts)."""
    from toolkit.estimation.input_rule import midpoints
    from toolkit.estimation.simulate import simulate_outputs

    prob = fd.problem
    outputs = []
    tau = values[fd.delay_index]
    for k, m in enumerate(prob.maneuvers):
        u = np.column_stack([np.interp(m.time - tau[i], m.time, m.u[:, i]) for i in range(m.u.shape[1])])
        with np.errstate(all="ignore"):
            y = simulate_outputs(prob.model, m.time, u, m.x0[None], fd.theta(values, k)[None],
                                 midpoints(u, m.input_rule))[0]
        outputs.append(y)
    bands = [(float(d.omega[0] / (2 * np.pi)), float(d.omega[-1] / (2 * np.pi)), int(d.omega.size))
             for d in fd.data]
    settings = {**asdict(opt), **interpolation_setting(opt, prob.maneuvers), "frequencies": [list(b) for b in bands],
                "spectral_power": Svv.tolist(),
                "not_estimated": dropped, **extra}
    return make_result(prob, method, values, M, cost=cost, iterations=it, converged=converged, stop_reason=reason,
                       history_values=hist_v, history_cost=hist_c, outputs=outputs, R=Svv, settings=settings)


__all__ = ["Response", "response", "spectral_power"]
