"""Filter-error maximum likelihood, combined formulation, nonlinear models (book Sec. 5.5; ``ml_fem2``).

ẋ = f(x, u, θ) + F w,  z_k = g(x_k, u_k, θ) + v_k. θ holds the system parameters and diag F; R is not in
θ but estimated in closed form from the innovations. One cost evaluation: linearise A, C at x0 and u(1)
(central differences), steady-state gain from the Riccati equation (``riccati``), one constant-gain filter
pass, R̂ and J = det R̂. A Gauss-Newton step uses forward-difference sensitivities, each perturbed
parameter with its own perturbed gain, all in one batched filter pass (Eqs. 5.53-5.60), then the
linearised constraint diag(KC) ≤ 1 (Eqs. 5.35-5.39). R is frozen until iteration ``r_update_from`` and then
updated every iteration with the heuristic F compensation (Eq. 5.41).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from toolkit.errors import ConvergenceError, InputError
from toolkit.estimation import identifiability, settings, stats
from toolkit.estimation.blas import single_threaded_blas
from toolkit.estimation.oem import perturbations
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult, make_result
from toolkit.estimation.riccati import linearise, steady_gain
from toolkit.estimation.simulate import filter_pass

FORMULATIONS = ("relaxation", "exact", "ekf")  # FEMOptions.formulation (its comment)


@dataclass(frozen=True)
class FEMOptions:
    """Textbook defaults of ``ml_fem2``."""

    max_iterations: int = 15
    tolerance: float = 1e-4  # relative change of det R
    step: float = 1e-4  # relative perturbation for forward-difference sensitivities
    max_halvings: int = 10
    r_update_from: int = 3  # R frozen until this iteration (iterFupR), then updated with F compensation
    riccati: str = "potter"  # "potter" | "care" (textbook K = P Cᵀ R⁻¹) | "discrete" (riccati.discrete_gain)
    linearisation_step: float = 1e-4
    initial_R_std: tuple[float, ...] | None = None  # None: initial R from a run with K = 0
    constrain_kc: bool = True
    # "relaxation": the textbook iteration only; "exact": then the exact likelihood with the measurement noise G
    # estimated and a full innovation covariance (``fem_exact``), started from the textbook result; "ekf": the same
    # likelihood along the time-varying extended Kalman filter instead of the constant gain (``fem_ekf``)
    formulation: str = "relaxation"

    def __post_init__(self) -> None:
        settings.validate(self)  # issue 23: types and ranges of the settings


@dataclass
class _Eval:
    cost: float
    R: np.ndarray
    Y: list[np.ndarray]
    E: list[np.ndarray]
    K: list[np.ndarray]
    C: list[np.ndarray]


class FilterError:
    """Cost evaluations and Gauss-Newton systems of the nonlinear filter error (the batched kernels)."""

    def __init__(self, problem: Problem, opt: FEMOptions) -> None:
        if problem.noise_index is None:
            raise InputError("filter error needs process-noise entries F_<state> (section [process_noise])")
        self.p = problem
        self.opt = opt
        self.prior = stats.prior_of(problem)

    def gains(self, rows: np.ndarray, RI: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        m = self.p.maneuvers[k]
        theta, F, x0 = self.p.split(rows, k)
        A, C = linearise(self.p.model, x0, m.u[0], theta, float(m.time[0]), self.opt.linearisation_step)
        return steady_gain(A, C, F, RI, m.dt, self.opt.riccati), C

    def outputs(self, rows: np.ndarray, K: list[np.ndarray]) -> list[np.ndarray]:
        out = []
        for k, m in enumerate(self.p.maneuvers):
            theta, _, x0 = self.p.split(rows, k)
            out.append(filter_pass(self.p.model, m.time, m.u, m.z, x0, theta, K[k]))
        return out

    def _perturbed(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = self.p.free_index
        d = perturbations(values, idx, self.opt.step)
        rows = np.repeat(values[None, :], idx.size, axis=0)
        rows[np.arange(idx.size), idx] += d
        return rows, d

    def _one_sided(self, values: np.ndarray, RI: np.ndarray, d: np.ndarray, Kc: list[np.ndarray],
                   Cc: list[np.ndarray], Yp: list[np.ndarray]) -> tuple:
        """Forward differences whose perturbed filter diverged (a point next to the stability edge of the gain) are
        taken backwards instead; a parameter whose filter diverges both ways is a ConvergenceError naming it (it
        used to reach the eigen-solver of the next step as NaN: "Eigenvalues did not converge")."""
        ok = np.ones(d.size, bool)
        for k in range(len(Yp)):
            ok &= np.all(np.isfinite(Yp[k]), axis=(1, 2)) & np.all(np.isfinite(Kc[k]), axis=(1, 2))
        if ok.all():
            return d, Kc, Cc, Yp
        bad = np.flatnonzero(~ok)
        d = d.copy()
        d[bad] = -d[bad]
        rows = np.repeat(values[None, :], bad.size, axis=0)
        rows[np.arange(bad.size), self.p.free_index[bad]] += d[bad]
        KC = [self.gains(rows, RI, k) for k in range(len(self.p.maneuvers))]
        Yb = self.outputs(rows, [kc[0] for kc in KC])
        Kc, Cc, Yp = [x.copy() for x in Kc], [x.copy() for x in Cc], [x.copy() for x in Yp]
        for k in range(len(Yp)):
            Kc[k][bad], Cc[k][bad], Yp[k][bad] = KC[k][0], KC[k][1], Yb[k]
        still = [self.p.free_names[j] for i, j in enumerate(bad)
                 if not all(np.all(np.isfinite(Yb[k][i])) for k in range(len(Yb)))]
        if still:
            raise ConvergenceError(f"filter error: the filter diverges when {', '.join(still)} is perturbed either "
                                   f"way (relative step {self.opt.step:g}): no sensitivity there")
        return d, Kc, Cc, Yp

    def evaluate(self, values: np.ndarray, RI: np.ndarray | None, with_gradient: bool = False) -> _Eval:
        """One cost evaluation; RI None means K = 0 (the output-error pass for the initial R).

        ``with_gradient``: run the perturbed-parameter passes of the next Gauss-Newton step in the same
        batch (speculatively; they are used only if the step from ``values`` is taken with this RI).
        """
        nm = len(self.p.maneuvers)
        self._cache = None
        if with_gradient and RI is not None and self.p.free_index.size:
            prow, d = self._perturbed(values)
            rows = np.vstack([values[None], prow])
            KC = [self.gains(rows, RI, k) for k in range(nm)]
            Yall = self.outputs(rows, [kc[0] for kc in KC])
            self._cache = (values.copy(), RI.copy(), d, [kc[0][1:] for kc in KC], [kc[1][1:] for kc in KC],
                           [y[1:] for y in Yall])
            Y = [y[0] for y in Yall]
            E = [m.z - y for m, y in zip(self.p.maneuvers, Y, strict=True)]
            R = stats.residual_covariance(E)
            return _Eval(stats.cost_det(R), R, Y, E, [kc[0][0] for kc in KC], [kc[1][0] for kc in KC])
        rows = values[None]
        if RI is None:
            K = [np.zeros((1, self.p.model.nx, self.p.model.ny))] * nm
            C = [np.zeros((1, self.p.model.ny, self.p.model.nx))] * nm
        else:
            KC = [self.gains(rows, RI, k) for k in range(nm)]
            K, C = [kc[0] for kc in KC], [kc[1] for kc in KC]
        Y = [y[0] for y in self.outputs(rows, K)]
        E = [m.z - y for m, y in zip(self.p.maneuvers, Y, strict=True)]
        R = stats.residual_covariance(E)
        return _Eval(stats.cost_det(R), R, Y, E, [k[0] for k in K], [c[0] for c in C])

    def gauss_newton(self, values: np.ndarray, ev: _Eval, RI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constrained Gauss-Newton step Δθ and information matrix M at ``values``."""
        cache = getattr(self, "_cache", None)
        if cache is not None and np.array_equal(cache[0], values) and np.array_equal(cache[1], RI):
            d, Kc, Cc, Yp = cache[2], cache[3], cache[4], cache[5]
        else:
            rows, d = self._perturbed(values)
            KC = [self.gains(rows, RI, k) for k in range(len(self.p.maneuvers))]
            Kc, Cc = [kc[0] for kc in KC], [kc[1] for kc in KC]
            Yp = self.outputs(rows, Kc)
        d, Kc, Cc, Yp = self._one_sided(values, RI, d, Kc, Cc, Yp)
        gradKC, kc0 = [], []
        for k in range(len(self.p.maneuvers)):
            K, C = Kc[k], Cc[k]
            diag_p = np.einsum("bij,bji->bi", K, C)  # diag(K C) per perturbed row (B, nx)
            diag0 = np.einsum("ij,ji->i", ev.K[k], ev.C[k])
            gradKC.append(((diag_p - diag0) / d[:, None]).T)  # (nx, p)
            kc0.append(diag0)
        S = [np.moveaxis((yp - y[None]) / d[:, None, None], 0, -1) for yp, y in zip(Yp, ev.Y, strict=True)]
        ne = stats.normal_equations(S, ev.E, RI, self.prior, values[self.p.free_index])
        idx = self.p.free_index  # bounded-variable step: an F on its bound 0 is held, not clipped
        delta, _ = stats.bounded_step(ne.M, ne.G, self.p.free_names, values[idx], self.p.lower[idx],
                                      self.p.upper[idx])
        if self.opt.constrain_kc:
            delta = constrain_kc(delta, ne.M, np.concatenate(kc0), np.concatenate(gradKC, axis=0))
        return delta, ne.M


def constrain_kc(delta: np.ndarray, M: np.ndarray, kc: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """Project Δθ so that the linearised diag(KC) ≤ 1 holds (book Eqs. 5.35-5.39)."""
    s = kc + grad @ delta - 1.0
    viol = s > 0
    if not np.any(viol):
        return delta
    Minv = np.linalg.inv(M)
    Mc = grad[viol]
    W = Mc @ Minv @ Mc.T
    return delta - Minv @ Mc.T @ np.linalg.lstsq(W, s[viol], rcond=None)[0]


def compensate_noise(F: np.ndarray, free: np.ndarray, C: np.ndarray, RI_old: np.ndarray,
                     RI_new: np.ndarray) -> np.ndarray:
    """Heuristic F correction after an R update (book Eq. 5.41), for the free entries only."""
    w = C * C  # (ny, nx)
    ratio = np.sqrt(RI_old / RI_new)
    num = w.T @ (RI_old * ratio)
    den = w.T @ RI_old
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(den > 0, num / den, 1.0)
    return np.where(free, F * factor, F)


def filter_error(problem: Problem, options: FEMOptions | None = None,
                 progress: Callable[[int, float], None] | None = None) -> EstimationResult:
    """Estimate the free parameters (system and F) by the nonlinear filter error method."""
    opt = options or FEMOptions()
    if opt.formulation not in FORMULATIONS:
        raise InputError(f"FEMOptions.formulation '{opt.formulation}': use one of {', '.join(FORMULATIONS)}")
    if opt.riccati in ("care", "discrete"):
        import scipy.linalg  # noqa: F401  (load scipy and its BLAS before limiting the BLAS threads)
    # a diverging trial step gives inf/nan, which the iteration detects and halves: numpy's warnings about it are noise
    with single_threaded_blas(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        res = run_filter_error(problem, opt, FilterError(problem, opt), "fem", progress)
        if opt.formulation == "exact":
            from toolkit.estimation.fem_exact import exact_pass

            res = exact_pass(problem, opt, res, progress)
        elif opt.formulation == "ekf":
            from toolkit.estimation.fem_ekf import EKFFilterError
            from toolkit.estimation.fem_exact import exact_pass

            res = exact_pass(problem, opt, res, progress, EKFFilterError)
        return res


def run_filter_error(problem: Problem, opt: FEMOptions, fe: FilterError, method: str,
                     progress: Callable[[int, float], None] | None = None) -> EstimationResult:
    """The textbook iteration (``ml_fem2``): R schedule, step halving, F compensation, constraint."""
    nidx = problem.noise_index
    assert nidx is not None
    nfree = problem.free[nidx]
    values = problem.values
    idx = problem.free_index
    merit = stats.Merit(fe.prior, sum(m.n for m in problem.maneuvers))

    def evaluate(values: np.ndarray, RI: np.ndarray, with_gradient: bool = False) -> _Eval:
        ev = fe.evaluate(values, RI, with_gradient)
        if merit.prior is not None:  # penalised cost (stats.Merit); without a prior ev.cost is det R̂
            ev.cost = merit.cost(ev.R, values[idx])
        return ev

    def update_r(values: np.ndarray, ev: _Eval, RI: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                          np.ndarray]:
        """R ← R̂ of ``ev`` with the F compensation (Eq. 5.41): (values, new R⁻¹, previous F, previous R⁻¹)."""
        RI_new = 1.0 / ev.R
        new = values.copy()
        new[nidx] = compensate_noise(values[nidx], nfree, ev.C[0], RI, RI_new)
        return new, RI_new, values[nidx].copy(), RI

    if opt.initial_R_std is not None:
        sd = np.asarray(opt.initial_R_std, float)
        if sd.size != problem.model.ny or np.any(sd <= 0):
            raise InputError(f"initial_R_std needs {problem.model.ny} positive values")
        RI = 1.0 / sd**2
    else:
        RI = 1.0 / fe.evaluate(values, None).R
    it, prev, khalf, khalf_start = 0, 0.0, 0, 0
    r_from = opt.r_update_from  # first iteration with R updates; brought forward when R-frozen steps stall
    old = values.copy()
    comp_pending = False  # an F compensation with a new R awaits evaluation
    F_old = RI_old = None
    M = None
    hist_v, hist_c = [], []
    converged, reason = False, ""
    ev = None
    while True:
        # --- evaluation at the loop top (with the F-compensation check when one is pending)
        khalf_c = 0
        while True:
            ev = evaluate(values, RI, with_gradient=it < opt.max_iterations)
            if not comp_pending or ev.cost <= prev:
                break
            khalf_c += 1  # local divergence after F compensation: move F back (twice), then restore
            if khalf_c < 3:
                values = values.copy()
                values[nidx] = 0.5 * (values[nidx] + F_old)
            elif khalf_c == 3:
                values = values.copy()
                values[nidx] = F_old
                RI = RI_old
            else:
                break
        # F and R restored (khalf_c ≥ 3): back at the accepted iterate whose cost is prev. Its re-evaluation can
        # differ from prev in the last digits (batched vs single pass), which must not count as a cost increase
        restored = comp_pending and khalf_c >= 3
        comp_pending = False
        if not np.isfinite(ev.cost):
            if it == 0:
                # the start gain overshoots (too large an F for the initial R): halve the free F toward 0, the
                # output-error pass that gave the initial R, instead of failing
                if khalf_start < opt.max_halvings and np.any(nfree & (values[nidx] != 0)):
                    values = values.copy()
                    values[nidx] = np.where(nfree, 0.5 * values[nidx], values[nidx])
                    khalf_start += 1
                    continue
                raise ConvergenceError("filter error: the filter diverges at the start values (cost not finite)")
            ev.cost = np.inf  # a diverging trial step counts as a cost increase: halve it
        if progress:
            progress(it, ev.cost)
        if khalf == 0:
            hist_v.append(values.copy())
            hist_c.append(merit.as_det(ev.cost))
        if it > 0 and stats.exact_fit(ev.R, [m.z for m in problem.maneuvers]):
            converged, reason = True, "exact fit: residuals at rounding level"
            break
        if 0 < it < r_from:
            # R still frozen (the Gauss-Newton weight is the initial R⁻¹, not the R̂⁻¹ of det R̂). A stationary
            # cost or an exhausted step halving here means "R is stale", not "converged" or "stuck": the
            # textbook never declares convergence before R is updated, so bring the R update forward.
            small = merit.relative_change(ev.cost, prev) < opt.tolerance
            if r_from > opt.max_iterations:  # R frozen for good (user's choice): this is the only test
                if small:
                    converged, reason = True, "relative change of the cost below the tolerance (R frozen)"
                    break
            elif (small and ev.cost <= prev) or (ev.cost > prev and khalf == opt.max_halvings):
                if ev.cost > prev:  # back to the last accepted iterate (the halvings did not find a decrease)
                    values, it = old, it - 1
                    ev = evaluate(values, RI)
                r_from, khalf = it, 0
                prev = ev.cost
                values, RI, F_old, RI_old = update_r(values, ev, RI)
                comp_pending = True
                continue
        if it == opt.max_iterations:
            reason = f"maximum number of iterations ({opt.max_iterations}) reached"
            break
        if it > 0 and ev.cost > prev and not restored:
            if khalf == opt.max_halvings:
                reason = f"no improvement after {opt.max_halvings} step halvings"
                break
            values = 0.5 * (values + old)
            khalf += 1
            continue
        if idx.size == 0:
            converged, reason = True, "no free parameter"
            break
        delta, M = fe.gauss_newton(values, ev, RI)
        old = values.copy()
        values = values.copy()
        values[idx] += delta
        values = np.clip(values, problem.lower, problem.upper)
        prev = ev.cost
        it += 1
        khalf = 0
        if it < r_from:
            continue
        # --- from iteration r_update_from: evaluate the full step with the current R, then update R
        khalf = 1
        stop = False
        while True:
            ev = evaluate(values, RI)
            if not np.isfinite(ev.cost):
                ev.cost = np.inf
            rel = merit.relative_change(ev.cost, prev)
            if rel < opt.tolerance:
                converged, reason, stop = True, f"relative change of the cost {rel:.2e} < {opt.tolerance:g}", True
                hist_v.append(values.copy())
                hist_c.append(merit.as_det(ev.cost))
                break
            if ev.cost > prev:
                if khalf == opt.max_halvings:
                    values, it, stop = old, it - 1, True
                    reason = f"no improvement after {opt.max_halvings} step halvings"
                    break
                values = 0.5 * (values + old)
                khalf += 1
            else:
                khalf = 0
                break
        if stop:
            if not converged:
                ev = evaluate(values, RI)  # back at the last good iterate: report its outputs and R
            break
        prev = ev.cost
        values, RI, F_old, RI_old = update_r(values, ev, RI)
        comp_pending = True
    assert ev is not None
    cost = ev.cost if merit.prior is None else stats.cost_det(ev.R)  # reported: the textbook det R̂
    identifiability.check(lambda rows: fe.outputs(rows, [np.broadcast_to(k, (len(rows), *k.shape)) for k in ev.K]),
                          problem, values, method, RI)  # issue 23: predictions with the gain held
    return make_result(problem, method, values, M, cost=cost, iterations=it, converged=converged,
                       stop_reason=reason, history_values=hist_v, history_cost=hist_c, outputs=ev.Y, R=ev.R,
                       F=values[nidx], K=ev.K, settings=asdict(opt))
