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

import enum
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from toolkit.errors import ConvergenceError, InputError
from toolkit.estimation import delays, identifiability, stats
from toolkit.estimation.fem_options import FEMOptions
from toolkit.estimation.oem import perturbations
from toolkit.estimation.problem import Maneuver, Problem
from toolkit.estimation.result import EstimationResult, make_result
from toolkit.estimation.riccati import linearise, steady_gain
from toolkit.estimation.simulate import filter_pass


@dataclass
class Evaluation:
    """One cost evaluation of the textbook filter error: cost, R̂, outputs, innovations, gains and C per maneuver."""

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
        assert F is not None  # __init__ refused a problem without process noise

        def gain(sel: np.ndarray, u: np.ndarray, um: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            A, C = linearise(self.p.model, x0[sel], u[0], theta[sel], float(m.time[0]), self.opt.linearisation_step)
            return steady_gain(A, C, F[sel], RI, m.dt, self.opt.riccati), C

        return delays.per_input(self.p, rows, k, gain)

    def outputs(self, rows: np.ndarray, K: list[np.ndarray]) -> list[np.ndarray]:
        out = []
        for k, m in enumerate(self.p.maneuvers):
            theta, _, x0 = self.p.split(rows, k)

            def run(sel: np.ndarray, u: np.ndarray, um: np.ndarray, m: Maneuver = m, theta: np.ndarray = theta,
                    x0: np.ndarray = x0, Kk: np.ndarray = K[k]) -> np.ndarray:
                return filter_pass(self.p.model, m.time, u, m.z, x0[sel], theta[sel], Kk[sel], um)

            out.append(delays.per_input(self.p, rows, k, run))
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

    def evaluate(self, values: np.ndarray, RI: np.ndarray | None) -> Evaluation:
        """One cost evaluation on the one row ``values``; RI None means K = 0 (the output-error pass for the initial
        R). The perturbed rows of a Gauss-Newton step are run by ``gauss_newton``, only at the point it steps from
        (they used to run speculatively with every evaluation: on the lateral trainer runs more than half of the
        pass's rows were those of trial points the step halving or the F compensation then rejected)."""
        nm = len(self.p.maneuvers)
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
        return Evaluation(stats.cost_det(R), R, Y, E, [k[0] for k in K], [c[0] for c in C])

    def gauss_newton(self, values: np.ndarray, ev: Evaluation, RI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constrained Gauss-Newton step Δθ and information matrix M at ``values``."""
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
            delta = constrain_kc(delta, ne.M, *binding_rows(delta, kc0, gradKC))
        return delta, ne.M


def binding_rows(delta: np.ndarray, kc: list[np.ndarray], grad: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """One diag(KC) ≤ 1 row per state: of the maneuvers' rows (each maneuver has its own gain) the one with the
    largest linearised value at ``delta``. The maneuvers' rows of one state are nearly equal, and projecting onto
    all of them at once solves a near-singular system (cond 1e4-2e6 on the HFB-320 record split in two): a
    step several times the Gauss-Newton step that left the run in a point with diag(KC) > 1 (issue 22)."""
    if len(kc) == 1:
        return kc[0], grad[0]
    K, G = np.stack(kc), np.stack(grad)  # (nm, nx), (nm, nx, p)
    worst = np.argmax(K + G @ delta, axis=0)
    cols = np.arange(K.shape[1])
    return K[worst, cols], G[worst, cols]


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




KC_SHRINK = 0.99  # F of a state with diag(KC) > 1 after the compensation is scaled to put it about 1 % inside the bound
FEASIBLE_PASSES = 4  # scalings of that F at most (each one filter pass): diag(KC) is nearly proportional to F there


class _Step(enum.Enum):
    """What a phase of the textbook iteration asks for next."""

    ON = "on to the next phase of this iteration"
    AGAIN = "back to the evaluation at the loop top"
    STOP = "the iteration ends"


class _Relaxation:
    """The textbook iteration (``ml_fem2``) as named phases over its state (``run_filter_error``).

    One pass of ``_iterate``: evaluate (undoing an F compensation that raised the cost), rescue a start gain that
    diverges, record the history, then the stopping tests (exact fit, the R-frozen phase, the iteration limit, a
    cost increase to halve, nothing free), the Gauss-Newton step, and from iteration ``r_update_from`` on the full
    step's evaluation with halving and the R update with F compensation.
    """

    ev: Evaluation  # the evaluation at the current values (set by the first phase of every pass)

    def __init__(self, problem: Problem, opt: FEMOptions, fe: FilterError,
                 progress: Callable[[int, float], None] | None) -> None:
        nidx = problem.noise_index
        assert nidx is not None
        self.p, self.opt, self.fe, self.progress = problem, opt, fe, progress
        self.nidx = nidx
        self.nfree = problem.free[nidx]
        self.idx = problem.free_index
        self.merit = stats.Merit(fe.prior, sum(m.n for m in problem.maneuvers))
        self.values = problem.values
        self.RI = self._initial_weight()
        self.it, self.prev, self.khalf, self.khalf_start = 0, 0.0, 0, 0
        self.r_from = opt.r_update_from  # first iteration with R updates; brought forward when R-frozen steps stall
        self.old = self.values.copy()
        self.comp_pending = False  # an F compensation with a new R awaits evaluation
        self.F_old: np.ndarray | None = None
        self.RI_old: np.ndarray | None = None
        self.M: np.ndarray | None = None
        self.hist_v: list[np.ndarray] = []
        self.hist_c: list[float] = []
        self.converged, self.reason = False, ""

    def _initial_weight(self) -> np.ndarray:
        """R⁻¹ of the first iterations: from ``initial_R_std``, or from the output-error pass (K = 0)."""
        if self.opt.initial_R_std is not None:
            sd = np.asarray(self.opt.initial_R_std, float)
            if sd.size != self.p.model.ny or np.any(sd <= 0):
                raise InputError(f"initial_R_std needs {self.p.model.ny} positive values")
            return 1.0 / sd**2
        return 1.0 / self.fe.evaluate(self.values, None).R

    def _evaluate(self, values: np.ndarray, RI: np.ndarray) -> Evaluation:
        ev = self.fe.evaluate(values, RI)
        if self.merit.prior is not None:  # penalised cost (stats.Merit); without a prior ev.cost is det R̂
            ev.cost = self.merit.cost(ev.R, values[self.idx])
        return ev

    def _stop(self, reason: str, converged: bool = False) -> _Step:
        self.converged, self.reason = converged, reason
        return _Step.STOP

    def _update_r(self) -> None:
        """R ← R̂ of the current evaluation with the F compensation (Eq. 5.41); the previous F and R⁻¹ are kept."""
        RI_new = 1.0 / self.ev.R
        new = self.values.copy()
        new[self.nidx] = compensate_noise(self.values[self.nidx], self.nfree, self.ev.C[0], self.RI, RI_new)
        self.F_old, self.RI_old = self.values[self.nidx].copy(), self.RI
        self.values, self.RI = new, RI_new
        self.comp_pending = True

    def _evaluate_after_compensation(self) -> bool:
        """Evaluate at the loop top; after an F compensation that raised the cost move F back (twice), then
        restore the old F and R⁻¹. True when restored: back at the accepted iterate whose cost is ``prev`` (its
        re-evaluation can differ from prev in the last digits, batched vs single pass: no cost increase)."""
        khalf_c = 0
        while True:
            self.ev = self._evaluate(self.values, self.RI)
            if self.comp_pending and self.opt.constrain_kc and khalf_c < 3:  # not the restored old F and R⁻¹
                self._feasible_noise()
            if not self.comp_pending or self.ev.cost <= self.prev:
                break
            khalf_c += 1
            assert self.F_old is not None and self.RI_old is not None
            if khalf_c < 3:
                self.values = self.values.copy()
                self.values[self.nidx] = 0.5 * (self.values[self.nidx] + self.F_old)
            elif khalf_c == 3:
                self.values = self.values.copy()
                self.values[self.nidx] = self.F_old
                self.RI = self.RI_old
            else:
                break
        restored = self.comp_pending and khalf_c >= 3
        self.comp_pending = False
        return restored

    def _feasible_noise(self) -> None:
        """Keep an F compensation inside diag(KC) ≤ 1 (Eqs. 5.35-5.39), which Eq. 5.41 ignores (issue 22): with the
        new, smaller R the compensated F can put diag(KC) of a state above 1 (1.36 on the large-amplitude
        benchmark), and every constrained Gauss-Newton step from there raises det R̂ (the infeasible side has the
        lower cost) until the halvings run out. A free F_i of a state with diag(KC)_i > 1 on some maneuver is scaled
        by KC_SHRINK / diag(KC)_i (diag(KC)_i grows about in proportion to F_i while the measurements dominate P)
        and the point evaluated again, at most FEASIBLE_PASSES times."""
        for _ in range(FEASIBLE_PASSES):
            kc = np.max([np.einsum("ij,ji->i", K, C) for K, C in zip(self.ev.K, self.ev.C, strict=True)], axis=0)
            viol = self.nfree & (kc > 1.0)
            if not np.any(viol):
                return
            self.values = self.values.copy()
            F = self.values[self.nidx]
            self.values[self.nidx] = np.where(viol, F * KC_SHRINK / np.where(viol, kc, 1.0), F)
            self.ev = self._evaluate(self.values, self.RI)

    def _start_diverged(self) -> bool:
        """A non-finite cost. At the start (the gain overshoots: too large an F for the initial R) halve the free F
        toward 0, the output-error pass that gave the initial R, and evaluate again (True); later it is a diverging
        trial step, which counts as a cost increase to halve."""
        if np.isfinite(self.ev.cost):
            return False
        if self.it == 0:
            if self.khalf_start < self.opt.max_halvings and np.any(self.nfree & (self.values[self.nidx] != 0)):
                self.values = self.values.copy()
                self.values[self.nidx] = np.where(self.nfree, 0.5 * self.values[self.nidx], self.values[self.nidx])
                self.khalf_start += 1
                return True
            raise ConvergenceError("filter error: the filter diverges at the start values (cost not finite)")
        self.ev.cost = np.inf
        return False

    def _record(self) -> None:
        if self.progress:
            self.progress(self.it, self.ev.cost)
        if self.khalf == 0:
            self.hist_v.append(self.values.copy())
            self.hist_c.append(self.merit.as_det(self.ev.cost))

    def _exact_fit(self) -> _Step:
        if self.it > 0 and stats.exact_fit(self.ev.R, [m.z for m in self.p.maneuvers]):
            return self._stop("exact fit: residuals at rounding level", converged=True)
        return _Step.ON

    def _frozen_r(self) -> _Step:
        """While R is frozen (the Gauss-Newton weight is the initial R⁻¹, not the R̂⁻¹ of det R̂) a stationary cost
        or an exhausted step halving means "R is stale", not "converged" or "stuck": the textbook never declares
        convergence before R is updated, so bring the R update forward."""
        if not 0 < self.it < self.r_from:
            return _Step.ON
        ev = self.ev
        small = self.merit.relative_change(ev.cost, self.prev) < self.opt.tolerance
        if self.r_from > self.opt.max_iterations:  # R frozen for good (user's choice): this is the only test
            if small:
                return self._stop("relative change of the cost below the tolerance (R frozen)", converged=True)
            return _Step.ON
        if not ((small and ev.cost <= self.prev) or (ev.cost > self.prev and self.khalf == self.opt.max_halvings)):
            return _Step.ON
        if ev.cost > self.prev:  # back to the last accepted iterate (the halvings did not find a decrease)
            self.values, self.it = self.old, self.it - 1
            self.ev = self._evaluate(self.values, self.RI)
        self.r_from, self.khalf = self.it, 0
        self.prev = self.ev.cost
        self._update_r()
        return _Step.AGAIN

    def _iteration_limit(self) -> _Step:
        if self.it == self.opt.max_iterations:
            return self._stop(f"maximum number of iterations ({self.opt.max_iterations}) reached")
        return _Step.ON

    def _halve_on_increase(self, restored: bool) -> _Step:
        if self.it > 0 and self.ev.cost > self.prev and not restored:
            if self.khalf == self.opt.max_halvings:
                return self._stop(f"no improvement after {self.opt.max_halvings} step halvings")
            self.values = 0.5 * (self.values + self.old)
            self.khalf += 1
            return _Step.AGAIN
        return _Step.ON

    def _gauss_newton_step(self) -> None:
        delta, self.M = self.fe.gauss_newton(self.values, self.ev, self.RI)
        self.old = self.values.copy()
        values = self.values.copy()
        values[self.idx] += delta
        self.values = np.clip(values, self.p.lower, self.p.upper)
        self.prev = self.ev.cost
        self.it += 1
        self.khalf = 0

    def _full_step(self) -> _Step:
        """From iteration ``r_update_from``: evaluate the full step with the current R, halve it on a cost
        increase; converged when the relative change is below the tolerance (no F compensation then)."""
        self.khalf = 1
        while True:
            ev = self.ev = self._evaluate(self.values, self.RI)
            if not np.isfinite(ev.cost):
                ev.cost = np.inf
            rel = self.merit.relative_change(ev.cost, self.prev)
            if rel < self.opt.tolerance:
                self.hist_v.append(self.values.copy())
                self.hist_c.append(self.merit.as_det(ev.cost))
                return self._stop(f"relative change of the cost {rel:.2e} < {self.opt.tolerance:g}", converged=True)
            if ev.cost <= self.prev:
                self.khalf = 0
                return _Step.ON
            if self.khalf == self.opt.max_halvings:
                self.values, self.it = self.old, self.it - 1
                self.ev = self._evaluate(self.values, self.RI)  # back at the last good iterate: its outputs and R
                return self._stop(f"no improvement after {self.opt.max_halvings} step halvings")
            self.values = 0.5 * (self.values + self.old)
            self.khalf += 1

    def _iterate(self) -> _Step:
        """One pass of the loop: AGAIN or STOP."""
        restored = self._evaluate_after_compensation()
        if self._start_diverged():
            return _Step.AGAIN
        self._record()
        for phase in (self._exact_fit, self._frozen_r, self._iteration_limit):
            step = phase()
            if step is not _Step.ON:
                return step
        step = self._halve_on_increase(restored)
        if step is not _Step.ON:
            return step
        if self.idx.size == 0:
            return self._stop("no free parameter", converged=True)
        self._gauss_newton_step()
        if self.it < self.r_from:
            return _Step.AGAIN
        if self._full_step() is _Step.STOP:
            return _Step.STOP
        self.prev = self.ev.cost
        self._update_r()
        return _Step.AGAIN

    def run(self, method: str) -> EstimationResult:
        while self._iterate() is not _Step.STOP:
            pass
        ev = self.ev
        cost = ev.cost if self.merit.prior is None else stats.cost_det(ev.R)  # reported: the textbook det R̂
        identifiability.check(lambda rows: self.fe.outputs(rows, [np.broadcast_to(k, (len(rows), *k.shape))
                                                                  for k in ev.K]),
                              self.p, self.values, method, self.RI)  # issue 23: predictions with the gain held
        return make_result(self.p, method, self.values, self.M, cost=cost, iterations=self.it,
                           converged=self.converged, stop_reason=self.reason, history_values=self.hist_v,
                           history_cost=self.hist_c, outputs=ev.Y, R=ev.R, F=self.values[self.nidx], K=ev.K,
                           settings=asdict(self.opt))


def run_filter_error(problem: Problem, opt: FEMOptions, fe: FilterError, method: str,
                     progress: Callable[[int, float], None] | None = None) -> EstimationResult:
    """The textbook iteration (``ml_fem2``): R schedule, step halving, F compensation, constraint (``_Relaxation``
    holds its phases). ``fe`` evaluates costs and Gauss-Newton systems (the nonlinear ``FilterError``, the linear
    ``fem_linear.LinearFilterError`` or a compiled one); ``method`` labels the result."""
    return _Relaxation(problem, opt, fe, progress).run(method)
