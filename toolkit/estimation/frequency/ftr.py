"""Fourier-transform regression (``fd-eem``): equation error in the frequency domain, batch and recursive.

Every state must be measured (an output of the same name). On the band, for each state equation i and each output
that is not a state (Morelli & Klein, Aircraft System Identification, 2nd ed., 2016, Ch. 7, Fourier-transform
regression; SIDPAC ``fdlsq``):

    jω x̃_i + x_i(T) e^{−jωT} − x_i(0) = (A x̃ + B ũ + bx 1̃)_i        (the transform of ẋ, by parts)
    z̃_o = (C x̃ + D ũ + by 1̃)_o

with x̃ the transforms of the measured states and the measured first and last samples. The model side is affine in
the parameters (exactly for a linear model, iterated for a linearised one); θ̂ minimises Σ_e w_e Σ_k |r_ek|², the
complex least squares solved on the stacked real and imaginary parts, with the weights w_e = 2/σ̂_e², σ̂_e² the
mean |r_e|² of equation e re-estimated each pass (the 2: each complex residual holds two real parts of variance
σ̂²/2). Bounds corrected for the residual spectrum (M&K 2016, Ch. 7, coloured residuals; the frequency-domain
form of Morelli & Klein, J. Guid. Control Dyn. 20(1), 1997): the residuals at different frequencies are nearly
uncorrelated but their power varies with frequency, so

    Cov θ̂ = H⁻¹ [Σ_k Re(J_kᴴ W (Ŝ_k/2) W J_k)] H⁻¹,   H = Σ_k Re(J_kᴴ W J_k)

with Ŝ_k the residual power smoothed over neighbouring frequencies (``common.smoothed_power``); white residuals
give Cov = H⁻¹. The recursive form (M&K 2016, Ch. 7 and Morelli, J. Aircraft 37(3), 2000, real-time
parameter estimation in the frequency domain) updates the transforms sample by sample on a fixed frequency grid
(``RunningTransform``: the running chirp sum plus the cubic end corrections of the newest samples, so at the end
of the record it equals the batch transform) and re-solves the small regression whenever asked.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import stats
from toolkit.estimation.accel.blas import single_threaded
from toolkit.estimation.frequency.common import (
    FDOptions,
    fix,
    held,
    informative,
    input_interpolation,
    interpolation_setting,
    smoothed_power,
)
from toolkit.estimation.frequency.fourier import (
    MIN_SAMPLES,
    Spectra,
    filon_coefficients,
    fourier_transform,
    harmonic_band,
    spectra,
)
from toolkit.estimation.frequency.system import THETA_STEP, SystemForm
from toolkit.estimation.model import Model
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult, make_result


@dataclass(frozen=True)
class Regression:
    values: np.ndarray  # full vector of the problem
    cov: np.ndarray  # corrected covariance over the estimated entries
    cov_white: np.ndarray  # H⁻¹ (white residuals)
    estimated: np.ndarray  # indices of the estimated entries
    weights: np.ndarray  # w_e per equation
    residuals: list[np.ndarray]  # per maneuver (nf, n_eq)
    equations: list[str]
    iterations: int
    converged: bool
    not_estimated: list[str]


def _layout(problem: Problem) -> tuple[list[int], np.ndarray, list[str]]:
    model = problem.model
    missing = [s for s in model.states if s not in model.outputs]
    if missing:
        raise InputError(f"Fourier-transform regression needs every state measured; model '{model.name}' has no "
                         f"output channel for {', '.join(missing)}")
    si = [model.outputs.index(s) for s in model.states]
    cols = np.array([j for j, o in enumerate(model.outputs) if o not in model.states], int)
    return si, cols, [f"d{s}/dt" for s in model.states] + [model.outputs[j] for j in cols]


def equations(problem: Problem, system: SystemForm | None, data: list[Spectra], values: np.ndarray,
              records: list[tuple[np.ndarray, np.ndarray]] | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Residuals r (nf, n_eq) and ∂(model side)/∂θ over the full vector (nf, n_eq, n) per maneuver.

    A linear model (``system``) uses its matrices on the transforms. A nonlinear model (``system`` None) uses
    the transforms of its regressor time histories instead: f(t, x_meas, u, θ) and g(...) along the measured
    states and their θ-derivatives (forward differences, ``THETA_STEP``), each transformed like the data
    (M&K 2016, Ch. 7: the regressors of a nonlinear model are transformed as time series); ``records``
    holds (u, z) of each maneuver for that.
    """
    si, cols, _ = _layout(problem)
    R, J = [], []
    for k, d in enumerate(data):
        th = values[problem.sys_index[k]]
        X = d.z[:, si]
        lhs_s = 1j * d.omega[:, None] * X + d.end_phase[:, None] * d.z_end[si] - d.z_start[si]
        if system is not None:
            m, dm = system.matrices(th), system.derivatives(th)
            mod_s = X @ m.A.T + d.u @ m.B.T + d.one[:, None] * m.bx[None]
            mod_o = (X @ m.C.T + d.u_feed @ m.D.T + d.one[:, None] * m.by[None])[:, cols]
            js = (np.einsum("kx,jyx->kyj", X, dm.A) + np.einsum("ku,jyu->kyj", d.u, dm.B)
                  + d.one[:, None, None] * dm.bx.T[None])
            jo = (np.einsum("kx,jyx->kyj", X, dm.C) + np.einsum("ku,jyu->kyj", d.u_feed, dm.D)
                  + d.one[:, None, None] * dm.by.T[None])[:, cols]
        else:
            assert records is not None
            mod_s, mod_o, js, jo = _regressor_transforms(problem.model, records[k], si, cols, th, d)
        R.append(np.concatenate([lhs_s - mod_s, d.z[:, cols] - mod_o], axis=1))
        full = np.zeros((d.omega.size, js.shape[1] + cols.size, values.size), complex)
        full[:, :, problem.sys_index[k]] += np.concatenate([js, jo], axis=1)  # one column per model parameter
        J.append(full)
    return R, J


def _regressor_transforms(model: Model, record: tuple[np.ndarray, np.ndarray], si: list[int], cols: np.ndarray,
                          th: np.ndarray, d: Spectra) -> tuple[np.ndarray, ...]:
    """Transforms of f, g (non-state outputs) along the measured states and of their θ-derivatives."""
    u, z = record
    x = z[:, si]
    h = THETA_STEP * np.maximum(np.abs(th), 1.0)
    rows = np.repeat(th[None], th.size + 1, axis=0)
    rows[1 + np.arange(th.size), np.arange(th.size)] += h
    t = np.zeros((1, u.shape[0]))
    f = np.asarray(model.f(t, x[None], u[None], rows[:, None, :]), float)  # (np+1, N, nx)
    g = np.asarray(model.g(t, x[None], u[None], rows[:, None, :]), float)[..., cols]
    both = np.concatenate([f, g], axis=-1)
    dt = d.duration_s / (u.shape[0] - 1)
    base = fourier_transform(both[0], dt, d.omega)  # (nf, n_eq)
    der = (both[1:] - both[0][None]) / h[:, None, None]  # (np, N, n_eq)
    dtr = fourier_transform(np.moveaxis(der, 0, -1).reshape(u.shape[0], -1), dt, d.omega)
    dtr = dtr.reshape(d.omega.size, both.shape[-1], th.size)
    nx = f.shape[-1]
    return base[:, :nx], base[:, nx:], dtr[:, :nx], dtr[:, nx:]


def regression(problem: Problem, system: SystemForm | None, data: list[Spectra], options: FDOptions,
               records: list[tuple[np.ndarray, np.ndarray]] | None = None) -> Regression:
    """The weighted complex least squares with re-estimated equation weights and the corrected covariance;
    ``system`` None: a nonlinear model's regressors from ``records`` (``equations``)."""
    _, _, eq_names = _layout(problem)
    values = problem.values.copy()
    idx = problem.free_index
    R, J = equations(problem, system, data, values, records)
    Jc = np.concatenate(J)
    used_p = informative(Jc[..., idx], values[idx])
    used_eq = np.any(np.abs(Jc[..., idx[used_p]]) > 0, axis=(0, 2))
    not_est = [problem.names[i] for i, u in zip(idx, used_p, strict=True) if not u]
    idx = idx[used_p]
    if idx.size == 0:
        raise InputError(f"Fourier-transform regression: no free parameter of model '{problem.model.name}' enters "
                         f"an equation on the band")
    w = 2.0 / np.maximum(np.mean(np.abs(np.concatenate(R)[:, used_eq]) ** 2, axis=0), 1e-300)
    converged, it = False, 0
    for it in range(1, options.max_iterations + 1):  # noqa: B007 - the count is reported after the loop
        H = np.zeros((idx.size, idx.size))
        g = np.zeros(idx.size)
        for r, jj in zip(R, J, strict=True):
            jf = jj[:, used_eq][:, :, idx]
            wj = jf * w[None, :, None]
            H += np.einsum("kei,kej->ij", jf.conj(), wj).real
            g += np.einsum("kei,ke->i", wj.conj(), r[:, used_eq]).real
        H = 0.5 * (H + H.T)
        stats.check_identifiable(H, [problem.names[i] for i in idx], context="fd-eem", warn=False)
        delta = np.linalg.solve(H, g)
        values = values.copy()
        values[idx] += delta
        R, J = equations(problem, system, data, values, records)
        rc = np.concatenate(R)[:, used_eq]
        dof = max(2 * rc.shape[0] - idx.size, 1) / (2 * rc.shape[0])
        w = 2.0 / np.maximum(np.mean(np.abs(rc) ** 2, axis=0) / dof, 1e-300)
        if np.max(np.abs(delta) / np.maximum(np.abs(values[idx]), 1e-12)) < options.tolerance:
            converged = True
            break
    H = np.zeros((idx.size, idx.size))
    mid = np.zeros_like(H)
    for r, jj in zip(R, J, strict=True):
        jf = jj[:, used_eq][:, :, idx]
        H += np.einsum("kei,kej->ij", jf.conj(), jf * w[None, :, None]).real
        p = smoothed_power(r[:, used_eq], options.smooth_bins) / 2.0
        mid += np.einsum("kei,kej->ij", jf.conj(), jf * (w * w)[None, :, None] * p[:, :, None]).real
    H = 0.5 * (H + H.T)
    Hi = np.linalg.inv(H)
    cov = Hi @ mid @ Hi
    return Regression(values, 0.5 * (cov + cov.T), Hi, idx, w, [r[:, used_eq] for r in R],
                      [e for e, u in zip(eq_names, used_eq, strict=True) if u], it, converged, not_est)


@single_threaded
def fourier_regression(problem: Problem, options: FDOptions | None = None) -> EstimationResult:
    """fd-eem on the harmonic band of each maneuver; σ corrected for the residual spectrum."""
    opt = options or FDOptions()
    base = held(problem, opt)
    data = []
    for m in base.maneuvers:
        omega = harmonic_band(*opt.band_hz, m.dt * (m.n - 1), m.dt, opt.harmonic_step)
        data.append(spectra(m.u, m.z, m.dt, omega, input_interpolation(opt, m)))
    linear = base.model.linear is not None
    reg = regression(base, SystemForm(base.model) if linear else None, data, opt,
                     None if linear else [(m.u, m.z) for m in base.maneuvers])
    sub = fix(base, set(reg.not_estimated))
    M = np.linalg.inv(reg.cov)
    white = dict(zip([base.names[i] for i in reg.estimated], np.sqrt(np.diag(reg.cov_white)).tolist(), strict=True))
    reason = "parameter change below tolerance" if reg.converged else "maximum number of iterations reached"
    if reg.not_estimated:
        reason += f"; not estimated (enter no equation on the band): {', '.join(reg.not_estimated)}"
    outputs = [m.z.copy() for m in base.maneuvers]  # regression has no simulated response; see fd-oem for one
    sigma2 = 2.0 / reg.weights
    return make_result(sub, "fd-eem", reg.values, M, cost=float(np.prod(sigma2)), iterations=reg.iterations,
                       converged=reg.converged, stop_reason=reason, history_values=[base.values, reg.values],
                       history_cost=[np.nan, float(np.prod(sigma2))], outputs=outputs,
                       R=np.full(base.model.ny, np.nan),
                       settings={**asdict(opt), **interpolation_setting(opt, base.maneuvers),
                                 "equations": reg.equations, "equation_power": sigma2.tolist(),
                                 "frequencies": [[float(d.omega[0] / (2 * np.pi)), float(d.omega[-1] / (2 * np.pi)),
                                                  int(d.omega.size)] for d in data],
                                 "std_white": white, "not_estimated": reg.not_estimated})


class RunningTransform:
    """The high-accuracy finite Fourier transform of a growing record on a fixed grid (``fourier.py``)."""

    def __init__(self, omega: np.ndarray, dt: float, width: int, interpolation: str = "cubic") -> None:
        self.omega = np.asarray(omega, float)
        self.dt = float(dt)
        self.n = 0
        self.sum = np.zeros((self.omega.size, width), complex)
        self.first: list[np.ndarray] = []
        self.last: list[np.ndarray] = []
        self._rot = np.exp(-1j * self.omega * self.dt)  # e^{−jωΔt}: the phase advances one sample per update
        self._phase = np.ones(self.omega.size, complex)
        w, *alphas = filon_coefficients(-self.omega * self.dt, interpolation)
        self._w = w
        self._alphas = alphas

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, float)
        self.sum += self._phase[:, None] * x[None]
        self._phase = self._phase * self._rot
        if len(self.first) < 4:
            self.first.append(x.copy())
        self.last = [*self.last[-3:], x.copy()]
        self.n += 1

    def transform(self) -> np.ndarray:
        if self.n < MIN_SAMPLES:
            raise InputError(f"recursive transform needs at least {MIN_SAMPLES} samples, has {self.n}")
        a = self._alphas
        start = sum(a[i][:, None] * self.first[i][None] for i in range(4))
        end_phase = np.exp(-1j * self.omega * self.dt * (self.n - 1))[:, None]
        end = sum(np.conj(a[i])[:, None] * self.last[-1 - i][None] for i in range(4))
        return self.dt * (self._w[:, None] * self.sum + start + end_phase * end)


class RecursiveFourierRegression:
    """Fourier-transform regression updated as data arrive (one maneuver, a fixed frequency grid, linear model).

    ``update(u_k, z_k)`` adds one sample (inputs, outputs in the model's order); ``estimate()`` solves the
    regression on the transforms so far and returns (values over the problem's full vector, σ over the
    estimated entries, their names).
    """

    def __init__(self, problem: Problem, omega: np.ndarray, dt: float, options: FDOptions | None = None) -> None:
        self.options = options or FDOptions()
        self.problem = held(problem, self.options)
        _layout(self.problem)
        model = self.problem.model
        if model.linear is None:
            raise InputError(f"recursive Fourier-transform regression needs a linear model (named A, B, C, D "
                             f"entries); model '{model.name}' is nonlinear")
        self.dt = float(dt)
        interp = input_interpolation(self.options, self.problem.maneuvers[0])  # the template maneuver's rule
        self._u = RunningTransform(omega, dt, model.nu, interp)
        self._uf = None if interp == "cubic" else RunningTransform(omega, dt, model.nu)
        self._z = RunningTransform(omega, dt, model.ny)
        self._one = RunningTransform(omega, dt, 1)
        self._z0: np.ndarray | None = None
        self._zl: np.ndarray | None = None

    def update(self, u: np.ndarray, z: np.ndarray) -> None:
        u, z = np.asarray(u, float), np.asarray(z, float)
        self._u.update(u)
        if self._uf is not None:
            self._uf.update(u)
        self._z.update(z)
        self._one.update(np.ones(1))
        if self._z0 is None:
            self._z0 = z.copy()
        self._zl = z.copy()

    @property
    def samples(self) -> int:
        return self._z.n

    def spectra(self) -> Spectra:
        if self._z0 is None or self._zl is None:
            raise InputError("recursive Fourier-transform regression: no data yet")
        return Spectra(self._u.omega, self._u.transform(), self._z.transform(), self._one.transform()[:, 0],
                       self.dt * (self.samples - 1), self._z0, self._zl,
                       None if self._uf is None else self._uf.transform())

    def estimate(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        prob = self.problem
        reg = regression(prob, SystemForm(prob.model), [self.spectra()], self.options)
        return reg.values, np.sqrt(np.diag(reg.cov)), tuple(prob.names[i] for i in reg.estimated)
