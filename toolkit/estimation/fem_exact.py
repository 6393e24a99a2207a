"""Filter error with the measurement noise among the parameters: the exact Gaussian likelihood.

The textbook filter error (``fem_relaxation``, book Sec. 5.5) estimates R — a *diagonal* innovation covariance — in
closed form and relaxes it against the Gauss-Newton steps in θ and F; its gain takes R for the measurement noise (or,
with ``riccati="discrete"``, for the innovation covariance). When one process noise moves several outputs within
one sample (a vertical gust through α, az and q: innovation correlations above 0.9), the diagonal R misweights the
outputs and its implied measurement noise diag(R) − C P Cᵀ has large spurious correlations; on data made by the
model itself the textbook iteration then halves F and biases the derivatives by 1-2 σ.

Here the measurement noise is a diagonal G Gᵀ of its own, G among the parameters (the F and G of Maine & Iliff,
*Identification of Dynamic Systems: Theory and Formulation*, NASA RP-1138, 1985, process-noise chapters). For every
θ, F, G: Φ = e^{AΔt} and Qd (``riccati.discretise``; A and C linearised at x0, u(1) as the textbook), the
a-priori steady-state covariance P of the discrete Kalman filter (all rows at once by doubling,
``riccati_batch.steady_covariance``; scipy.linalg.solve_discrete_are row by row is its reference), the
innovation covariance B = C P Cᵀ + G Gᵀ (a full matrix) and the gain K = P Cᵀ B⁻¹. One constant-gain filter
pass gives the innovations e_k, and the negative log-likelihood

    L = ½ Σ_k e_kᵀ B⁻¹ e_k + ½ N ln det B    (+ the prior penalty ½ Σ ((θ − θp)/σp)², when a prior is given)

is minimised by Fisher scoring: with forward-difference sensitivities ∂e/∂θ_j and ∂B/∂θ_j (each perturbed
parameter with its own gain and B, all in one batched pass),

    ∇_j = Σ e_kᵀ B⁻¹ ∂e_k/∂θ_j + ½ tr(B⁻¹ ∂B/∂θ_j (N I − B⁻¹ Σ e eᵀ)),
    M_ij = Σ ∂e_kᵀ/∂θ_i B⁻¹ ∂e_k/∂θ_j + ½ N tr(B⁻¹ ∂B/∂θ_i B⁻¹ ∂B/∂θ_j)

(the Fisher information of Gaussian innovations whose covariance depends on θ; Gupta & Mehra, IEEE Trans.
Automatic Control 19(6), 1974). G is carried as the variances σ_j² (bounded below): for a pure measurement noise
one scoring step in the variance is the exact minimiser, where steps in ln σ overshoot from a small start and crawl
from a large one (measured: 15 iterations against 27 on a JSBSim record). The Cramér-Rao bounds of θ and F are
those of the full information matrix with G marginalised (its Schur complement). Started from the textbook
filter error's estimate; converged when the last step moved no parameter by more than ``EXACT_STEP_SIGMA`` of its
standard deviation, or when the next scoring step would not (then that step is not evaluated: the point is within the
same tolerance of the minimum, and the batch of perturbed rows of the step is saved).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

import numpy as np

from toolkit.errors import ConvergenceError
from toolkit.estimation import delays, riccati_batch, stats
from toolkit.estimation.fem_options import FEMOptions
from toolkit.estimation.oem import perturbations
from toolkit.estimation.problem import Maneuver, Problem
from toolkit.estimation.result import EstimationResult, make_result
from toolkit.estimation.riccati import discretise, linearise
from toolkit.estimation.simulate import filter_pass

# Converged when max_j |Δ_j| / σ_j of the last accepted step is below this: 1 % of a standard deviation moves no
# Monte Carlo mean by a visible amount (the acceptance tests ask for biases below 0.3 σ).
EXACT_STEP_SIGMA = 0.01
# Iteration limit of the exact pass (its own: Fisher scoring in the noise parameters converges linearly; with the
# textbook's 15 it stopped at the limit on 43 of 100 JSBSim Monte Carlo records; with 30, and the stiffer roll hold
# of the trainer, on none of 100)
EXACT_MAX_ITERATIONS = 30
# Floor of a measurement-noise σ at the start, as a fraction of the innovation σ of its output: the textbook estimate
# can leave less than nothing for the measurement noise (diag R < diag C P Cᵀ).
START_G_FLOOR = 0.05
# Lower bound of a measurement-noise σ, as a fraction of the innovation σ of its output: when the process noise
# explains an output's innovations wholly, its G tends to 0 and the likelihood no longer depends on it; there it is
# held on the bound (the bounded-variable step), and counted as known in the Cramér-Rao bounds.
G_LOWER = 1e-3
# The parabolic step of ``_halved_step`` is tried when the parabola's minimum λ* lies in (PARABOLA_MIN, PARABOLA_MAX):
# below, the parabola is no model of a cost that the full step lowered; above, λ* and 1 differ by less than the
# step's own convergence test resolves near the minimum (a tenth of the step).
PARABOLA_MIN, PARABOLA_MAX = 0.1, 0.9


@dataclass
class _Eval:
    cost: float  # negative log-likelihood + prior penalty
    det: float  # det of the full residual covariance (the number the textbook reports)
    E: list[np.ndarray]  # innovations per maneuver (N, ny)
    B: list[np.ndarray]  # innovation covariance per maneuver (ny, ny); fem_ekf: one per sample (N, ny, ny)
    Y: list[np.ndarray]
    K: list[np.ndarray]  # the gain; fem_ekf: its time mean
    # perturbed rows (when asked): their steps (p,), innovations (p, N, ny) and B (p, ny, ny) per maneuver (fem_ekf:
    # (p, N, ny, ny))
    d: np.ndarray | None = None
    Ep: list[np.ndarray] | None = None
    Bp: list[np.ndarray] | None = None
    diverged: tuple[str, ...] = ()  # parameters whose perturbed filter diverges both ways (no sensitivity)


def steady_covariance(A: np.ndarray, C: np.ndarray, F: np.ndarray, sigma: np.ndarray, dt: float) -> np.ndarray:
    """A-priori steady-state covariance P (B, nx, nx) of the discrete Kalman filter (scipy's DARE with Φ, Qd of
    ``riccati.discretise``, row by row: the reference of ``riccati_batch.steady_covariance``, which the filter uses);
    arguments as ``exact_gains``. NaN rows where there is no stabilising solution."""
    import scipy.linalg

    nb, _, nx = C.shape
    P = np.full((nb, nx, nx), np.nan)
    for b in range(nb):
        try:
            phi, qd = discretise(A[b], F[b], dt)
            P[b] = scipy.linalg.solve_discrete_are(phi.T, C[b].T, qd, np.diag(sigma[b] ** 2))
        except (np.linalg.LinAlgError, ValueError):
            continue
    return P


def exact_gains(A: np.ndarray, C: np.ndarray, F: np.ndarray, sigma: np.ndarray,
                dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state gains K (B, nx, ny) and innovation covariances (B, ny, ny) of the discrete Kalman filter.

    A (B, nx, nx), C (B, ny, nx), F (B, nx) process-noise σ (continuous, unit white noise), sigma (B, ny)
    measurement-noise σ. A row without a stabilising Riccati solution is NaN (the caller's cost is then infinite).
    """
    P = riccati_batch.steady_covariance(A, C, F, sigma, dt)  # all rows at once (scipy's QZ: 1.5-3 ms a row)
    Bm = C @ P @ np.swapaxes(C, 1, 2) + (sigma**2)[:, :, None] * np.eye(C.shape[1])
    Bm = 0.5 * (Bm + np.swapaxes(Bm, 1, 2))
    K = np.full((C.shape[0], C.shape[2], C.shape[1]), np.nan)
    ok = np.all(np.isfinite(P), axis=(1, 2))
    if ok.any():
        K[ok] = np.swapaxes(np.linalg.solve(Bm[ok], C[ok] @ P[ok]), 1, 2)  # P Cᵀ B⁻¹ (P, B symmetric)
    return K, Bm


def _nll(E: np.ndarray, B: np.ndarray) -> float:
    """½ Σ eᵀ B⁻¹ e + ½ N ln det B of one maneuver, or ½ Σ_k (e_kᵀ B_k⁻¹ e_k + ln det B_k) with one B_k per sample
    (B of shape (N, ny, ny): ``fem_ekf``); inf for an invalid B or non-finite innovations."""
    if not (np.all(np.isfinite(B)) and np.all(np.isfinite(E))):
        return np.inf
    try:
        L = np.linalg.cholesky(B)
    except np.linalg.LinAlgError:
        return np.inf
    if B.ndim == 3:
        W = np.linalg.solve(L, E[:, :, None])[:, :, 0]
        logdet = float(np.sum(np.log(np.diagonal(L, axis1=1, axis2=2))))
    else:
        W = np.linalg.solve(L, E.T)
        logdet = E.shape[0] * float(np.sum(np.log(np.diag(L))))
    return 0.5 * float(np.sum(W * W)) + logdet


class ExactFilterError:
    """Cost evaluations and Fisher-scoring systems over v = (free entries of the full vector, σ_G²)."""

    def __init__(self, problem: Problem, step: float, linearisation_step: float) -> None:
        self.p = problem
        self.step = step
        self.dx = linearisation_step
        self.idx = problem.free_index
        self.ny = problem.model.ny
        self.prior = stats.prior_of(problem)

    def full(self, v: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows of v (B, p + ny) -> full parameter vectors (B, n) and measurement-noise σ (B, ny)."""
        v = np.atleast_2d(v)
        rows = np.repeat(base[None], v.shape[0], axis=0)
        rows[:, self.idx] = v[:, : self.idx.size]
        return rows, np.sqrt(np.maximum(v[:, self.idx.size:], 0.0))

    def _perturbed(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = perturbations(v, np.arange(v.size), self.step)
        rows = np.repeat(v[None], d.size, axis=0)
        rows[np.arange(d.size), np.arange(d.size)] += d
        return rows, d

    def evaluate(self, v: np.ndarray, base: np.ndarray, with_gradient: bool) -> _Eval:
        # a diverging trial point gives inf/nan, which the iteration takes for a cost increase: numpy's warnings about
        # it are noise
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._evaluate(v, base, with_gradient)

    def _rows(self, vv: np.ndarray, base: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """Per maneuver (E, B, Y, K) of the filter for the rows vv (B, p + ny)."""
        rows, sigma = self.full(vv, base)
        out = []
        for k, m in enumerate(self.p.maneuvers):
            theta, F, x0 = self.p.split(rows, k)
            assert F is not None

            def run(sel: np.ndarray, u: np.ndarray, _um: np.ndarray, m: Maneuver = m, theta: np.ndarray = theta,
                    F: np.ndarray = F, x0: np.ndarray = x0) -> tuple[np.ndarray, ...]:
                # a shifted maneuver's u_mid: its own rule on the shifted inputs (what per_input gave as _um)
                return self.filter(m if u is m.u else replace(m, u=u), theta[sel], F[sel], x0[sel], sigma[sel])

            out.append(delays.per_input(self.p, rows, k, run))
        return out

    def filter(self, m: Maneuver, theta: np.ndarray, F: np.ndarray, x0: np.ndarray,
               sigma: np.ndarray) -> tuple[np.ndarray, ...]:
        """Innovations (B, N, ny), innovation covariance (B, ny, ny), outputs (B, N, ny) and gain (B, nx, ny) of the
        constant-gain filter for the rows θ, F, x0, σ_G of one maneuver (NaN innovations where there is no gain)."""
        A, C = linearise(self.p.model, x0, m.u[0], theta, float(m.time[0]), self.dx)
        Kk, Bk = exact_gains(A, C, F, sigma, m.dt)
        bad = ~np.all(np.isfinite(Kk), axis=(1, 2))
        Kk[bad] = 0.0
        Yk = filter_pass(self.p.model, m.time, m.u, m.z, x0, theta, Kk, m.u_mid)
        Ek = m.z[None] - Yk
        Ek[bad] = np.nan
        return Ek, Bk, Yk, Kk

    def terms(self, e: np.ndarray, B: np.ndarray, ep: np.ndarray, bp: np.ndarray,
              d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One maneuver's share of ∇L and M (module docstring): innovations e (N, ny), B (ny, ny), and those of the
        perturbed rows ep (p, N, ny), bp (p, ny, ny) with their steps d (p,)."""
        n = e.shape[0]
        S = (ep - e[None]) / d[:, None, None]  # ∂e/∂v_j (p, N, ny)
        dB = (bp - B[None]) / d[:, None, None]  # (p, ny, ny)
        Bi = np.linalg.inv(B)
        SB = S @ Bi  # (p, N, ny)
        M = np.einsum("ika,jka->ij", SB, S)
        grad = np.einsum("ika,ka->i", SB, e)
        W = e.T @ e
        BidB = Bi[None] @ dB  # B⁻¹ ∂B (p, ny, ny)
        grad += 0.5 * np.einsum("iab,ba->i", BidB, n * np.eye(self.ny) - Bi @ W)
        M += 0.5 * n * np.einsum("iab,jba->ij", BidB, BidB)
        return grad, M

    def _evaluate(self, v: np.ndarray, base: np.ndarray, with_gradient: bool) -> _Eval:
        d = None
        vv = v[None]
        if with_gradient:
            prow, d = self._perturbed(v)
            vv = np.vstack([vv, prow])
        per = self._rows(vv, base)
        cost = sum(_nll(Ek[0], Bk[0]) for Ek, Bk, _, _ in per)
        diverged: tuple[str, ...] = ()
        if with_gradient and np.isfinite(cost):
            assert d is not None
            per, d, diverged = self._one_sided(v, base, per, d)
        E = [p[0][0] for p in per]
        ev = _Eval(cost, 0.0, E, [p[1][0] for p in per], [p[2][0] for p in per], [p[3][0] for p in per])
        if self.prior is not None:
            ev.cost += self.prior.penalty(v[: self.idx.size])
        resid = np.concatenate(E, axis=0)
        ev.det = float(np.linalg.det(resid.T @ resid / resid.shape[0])) if np.isfinite(ev.cost) else np.inf
        if with_gradient:
            ev.d, ev.Ep, ev.Bp = d, [p[0][1:] for p in per], [p[1][1:] for p in per]
            ev.diverged = diverged
        return ev

    def add_gradient(self, v: np.ndarray, base: np.ndarray, ev: _Eval) -> None:
        """The perturbed rows of ``ev``, an evaluation at ``v`` made without them (``exact_pass`` runs them only for
        the trial point it accepts: a rejected step cost the whole batch, 11 of 16 batches on a multisine run)."""
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            prow, d = self._perturbed(v)
            per = [(np.concatenate([e[None], Er]), np.concatenate([b[None], Br]), None, None)
                   for e, b, (Er, Br, _, _) in zip(ev.E, ev.B, self._rows(prow, base), strict=True)]
            per, d, ev.diverged = self._one_sided(v, base, per, d)
        ev.d, ev.Ep, ev.Bp = d, [p[0][1:] for p in per], [p[1][1:] for p in per]

    def _one_sided(self, v: np.ndarray, base: np.ndarray, per: list,
                   d: np.ndarray) -> tuple[list, np.ndarray, tuple[str, ...]]:
        """Perturbed rows whose filter diverged (next to the stability edge of the gain) are taken backwards; the
        parameters whose filter diverges both ways are returned (``scoring`` of an accepted point raises on them; a
        trial point that the step halving rejects anyway does not)."""
        ok = np.ones(d.size, bool)
        for Ek, Bk, _, _ in per:
            ok &= np.all(np.isfinite(Ek[1:]), axis=(1, 2)) & np.all(np.isfinite(Bk[1:]), axis=tuple(range(1, Bk.ndim)))
        if ok.all():
            return per, d, ()
        bad = np.flatnonzero(~ok)
        d = d.copy()
        d[bad] = -d[bad]
        rows = np.repeat(v[None], bad.size, axis=0)
        rows[np.arange(bad.size), bad] += d[bad]
        redo = self._rows(rows, base)
        out = []
        for (Ek, Bk, Yk, Kk), (Er, Br, _, _) in zip(per, redo, strict=True):
            Ek, Bk = Ek.copy(), Bk.copy()
            Ek[1 + bad], Bk[1 + bad] = Er, Br
            out.append((Ek, Bk, Yk, Kk))
        names = list(self.p.free_names) + [f"G_{o}" for o in self.p.model.outputs]
        still = tuple(names[j] for i, j in enumerate(bad) if not all(np.all(np.isfinite(r[0][i])) for r in redo))
        return out, d, still

    def scoring(self, v: np.ndarray, ev: _Eval) -> tuple[np.ndarray, np.ndarray]:
        """Gradient ∇L and Fisher information M over v (module docstring), prior included."""
        assert ev.d is not None and ev.Ep is not None and ev.Bp is not None
        if ev.diverged:
            raise ConvergenceError(f"filter error (exact likelihood): the filter diverges when "
                                   f"{', '.join(ev.diverged)} is perturbed either way (relative step {self.step:g}): "
                                   "no sensitivity there")
        d = ev.d
        p = d.size
        grad = np.zeros(p)
        M = np.zeros((p, p))
        for e, B, ep, bp in zip(ev.E, ev.B, ev.Ep, ev.Bp, strict=True):
            g_k, M_k = self.terms(e, B, ep, bp, d)
            grad += g_k
            M += M_k
        if self.prior is not None:
            nf = self.idx.size
            th = v[:nf]
            grad[:nf] += self.prior.weight * (th - self.prior.value)
            M[:nf, :nf] += np.diag(self.prior.weight)
        return grad, 0.5 * (M + M.T)


def _sigma(M: np.ndarray, held: np.ndarray) -> np.ndarray:
    """Standard deviations from M with the entries held on a bound counted as known (σ = inf there)."""
    sd = np.full(M.shape[0], np.inf)
    f = ~held
    if f.any():
        sd[f] = np.sqrt(np.abs(np.diag(stats.covariance(M[np.ix_(f, f)]))))
    return sd


def start_sigma(problem: Problem, first: EstimationResult, linearisation_step: float) -> np.ndarray:
    """Measurement-noise σ to start from: what the textbook estimate leaves of its innovation variance.

    Its gain is K = P Cᵀ B⁻¹ with B = diag R̂ (``riccati.discrete_gain``) or K = P Cᵀ R⁻¹ (Potter), so
    C P Cᵀ = C K R̂ in both; σ_j² = R̂_jj − (C K R̂)_jj, floored at ``START_G_FLOOR``² R̂_jj.
    """
    R = np.asarray(first.R, float)
    m = problem.maneuvers[0]
    theta, _, x0 = problem.split(first.values, 0)
    _, C = linearise(problem.model, x0, m.u[0], theta, float(m.time[0]), linearisation_step)
    explained = np.zeros_like(R)
    if first.K is not None and np.all(np.isfinite(first.K[0])):
        explained = np.diag(C[0] @ np.asarray(first.K[0]) * R[None, :])
    return np.sqrt(np.maximum(R - explained, START_G_FLOOR**2 * R))


def _halved_step(fe: ExactFilterError, v: np.ndarray, base: np.ndarray, delta: np.ndarray, cost: float,
                 lower: np.ndarray, upper: np.ndarray, max_halvings: int,
                 slope: float | None = None) -> tuple[float, tuple | None]:
    """(λ, (v + λΔ, its evaluation with the gradient)) for the first λ = 1, ½, ¼, … that does not raise the cost;
    (λ, None) when none of ``max_halvings`` + 1 does.

    ``slope``: ∂L/∂λ at λ = 0 (∇Lᵀ Δ). When the full step is accepted, the parabola through L(0), that slope and
    L(1) has its minimum at λ* = −slope / (2 (L(1) − L(0) − slope)); when that lies inside (0, 1) the step overshoots
    (Fisher scoring's expected information is less than the cost's curvature along Δ: measured on the trainer's
    lateral multisine, successive steps of F_eta and F_rg alternating in sign and shrinking by 0.87 each, 30
    iterations at 2-0.1 σ), and v + λ*Δ is taken when its cost is lower (one filter pass without the perturbed rows).
    """
    lam = 1.0
    for _ in range(max_halvings + 1):
        cand = np.clip(v + lam * delta, lower, upper)
        tev = fe.evaluate(cand, base, with_gradient=False)
        if tev.cost <= cost:
            if lam == 1.0 and slope is not None and slope < 0 and np.isfinite(tev.cost):
                curv = tev.cost - cost - slope
                best = -slope / (2.0 * curv) if curv > 0 else 1.0
                if PARABOLA_MIN < best < PARABOLA_MAX:
                    c2 = np.clip(v + best * delta, lower, upper)
                    ev2 = fe.evaluate(c2, base, with_gradient=False)
                    if ev2.cost < tev.cost:
                        lam, cand, tev = best, c2, ev2
            fe.add_gradient(cand, base, tev)
            return lam, (cand, tev)
        lam *= 0.5
    return lam, None


def exact_pass(problem: Problem, opt: FEMOptions, first: EstimationResult,
               progress: Callable[[int, float], None] | None = None,
               evaluator: type[ExactFilterError] = ExactFilterError) -> EstimationResult:
    """Refine ``first`` (a textbook filter-error result) by the exact likelihood with G estimated.

    ``opt`` is the caller's ``FEMOptions`` (step, linearisation_step, max_halvings; the iteration limit is
    ``EXACT_MAX_ITERATIONS`` or the caller's ``max_iterations`` when that is larger: a spec that raises its limit
    raises this pass's too — issue 19: the c172p gust structures need 17-32 iterations and stopped at 30). The
    result's iterations and history continue ``first``'s; its cost and history_cost
    are det of the full residual covariance (the textbook pass's entries: det of its diagonal R̂).
    """
    step, dx = opt.step, opt.linearisation_step
    max_it, max_halvings = max(EXACT_MAX_ITERATIONS, opt.max_iterations), opt.max_halvings
    fe = evaluator(problem, step, dx)  # the constant-gain filter, or fem_ekf's time-varying one
    idx = fe.idx
    base = np.asarray(first.values, float).copy()
    v = np.concatenate([base[idx], start_sigma(problem, first, dx) ** 2])
    names = list(problem.free_names) + [f"G_{o}" for o in problem.model.outputs]
    lower = np.concatenate([problem.lower[idx], G_LOWER**2 * np.asarray(first.R, float)])
    upper = np.concatenate([problem.upper[idx], np.full(fe.ny, np.inf)])
    ev = fe.evaluate(v, base, with_gradient=True)
    hist_v = [fe.full(v, base)[0][0]]
    hist_c = [ev.det]
    converged, reason, it = False, "", 0
    M = None
    if not np.isfinite(ev.cost):
        reason = "the exact-likelihood filter diverges at the textbook estimate"
    while np.isfinite(ev.cost):
        grad, M = fe.scoring(v, ev)
        if it == max_it:
            reason = f"maximum number of iterations ({max_it}) reached"
            break
        delta, held = stats.bounded_step(M, grad, names, v, lower, upper)
        sd = _sigma(M, held)
        z = np.abs(delta) / np.where(sd > 0, sd, np.inf)
        size = float(np.max(z))
        if size < EXACT_STEP_SIGMA:
            # the scoring step from here moves no parameter by EXACT_STEP_SIGMA of its σ: v is the minimum to the
            # tolerance the test after a step asks for, without evaluating that step and its perturbed rows (one
            # batch of p + ny rows, a sixth of the pass on lon_gust)
            converged, reason = True, f"next step {size:.2g} σ < {EXACT_STEP_SIGMA:g} σ"
            break
        lam, trial = _halved_step(fe, v, base, delta, ev.cost, lower, upper, max_halvings, float(grad @ delta))
        keep = np.arange(v.size)
        j = int(np.argmax(z))
        while trial is None and j >= idx.size and size >= EXACT_STEP_SIGMA:
            # the step's largest part is a measurement-noise G on which the cost is flat (its difference quotient
            # predicts a decrease the cost does not show: a G near its floor, its output explained by the process
            # noise): the step again with that G held, and so on while the largest part is a G
            keep = keep[keep != j]
            d_k, held_k = stats.bounded_step(M[np.ix_(keep, keep)], grad[keep], [names[i] for i in keep], v[keep],
                                             lower[keep], upper[keep])
            delta = np.zeros_like(v)
            delta[keep] = d_k
            sd_k = _sigma(M[np.ix_(keep, keep)], held_k)
            z_k = np.abs(d_k) / np.where(sd_k > 0, sd_k, np.inf)
            size, j = float(np.max(z_k)), int(keep[np.argmax(z_k)])
            lam, trial = _halved_step(fe, v, base, delta, ev.cost, lower, upper, max_halvings,
                                      float(grad @ delta))
        if trial is None:
            if size < EXACT_STEP_SIGMA:
                converged, reason = True, f"step {size:.2g} σ at the minimum (no decrease left)"
            else:
                reason = f"no improvement after {max_halvings} step halvings (step {size:.2g} σ in {names[j]})"
            break
        v, ev = trial
        it += 1
        hist_v.append(fe.full(v, base)[0][0])
        hist_c.append(ev.det)
        if progress:
            progress(it, ev.cost)
        if lam * size < EXACT_STEP_SIGMA:
            converged, reason = True, f"last step {lam * size:.2g} σ < {EXACT_STEP_SIGMA:g} σ"
            grad, M = fe.scoring(v, ev)
            break
    values, sigma = fe.full(v, base)
    values, sigma = values[0], sigma[0]
    info = None
    if M is not None and np.all(np.isfinite(M)):
        nf = idx.size
        g = nf + np.flatnonzero(v[nf:] > lower[nf:])  # the G off their bound (those on it count as known)
        Mtt, Mts, Mss = M[:nf, :nf], M[:nf, g], M[np.ix_(g, g)]
        info = Mtt - Mts @ np.linalg.solve(Mss, Mts.T)  # G marginalised (Schur complement)
        info = 0.5 * (info + info.T)
    R = np.mean(np.concatenate(ev.E, axis=0) ** 2, axis=0)
    nidx = problem.noise_index
    tv = ev.B[0].ndim == 3  # fem_ekf: B per sample, K its time mean
    settings = {**asdict(opt), "measurement_noise_std": dict(
        zip(problem.model.outputs, (float(s) for s in sigma), strict=True)),
        "innovation_covariance": [(b.mean(axis=0) if tv else b).tolist() for b in ev.B],
        "negative_log_likelihood": float(ev.cost),
        # the σ held on their lower bound, counted as known in the bounds (validation.sensitivity reads it)
        "measurement_noise_held": [o for o, a, b in zip(problem.model.outputs, v[idx.size:], lower[idx.size:],
                                                         strict=True) if not a > b]}
    if tv:
        settings["innovation_covariance_note"] = "time mean of the extended Kalman filter's B_k; K is its mean gain"
    kind = "time-varying EKF" if tv else "exact likelihood"
    return make_result(problem, "fem", values, info, cost=ev.det, iterations=first.iterations + it,
                       converged=converged, stop_reason=f"{reason} ({kind}, G estimated)",
                       history_values=list(first.history_values) + hist_v,
                       history_cost=list(first.history_cost) + hist_c,
                       outputs=ev.Y, R=R, F=None if nidx is None else values[nidx], K=ev.K, settings=settings)
