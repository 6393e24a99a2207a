"""Output-error maximum likelihood (book Ch. 4; textbook routine ``ml_oem2``).

Relaxation: R̂ = diag((1/N) Σ e eᵀ) explicit, then one Gauss-Newton step in θ with R fixed (Eqs. 4.29-4.33);
forward-difference sensitivities (step 1e-6·θ, 1e-6 when θ = 0), all perturbed runs in one batched
simulation; on a cost increase the step is halved (at most 10 times) or, with Levenberg-Marquardt, the
damping raised (Sec. 4.13); converged when |ΔJ/J| < tol.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from toolkit.errors import ConvergenceError
from toolkit.estimation import delays, identifiability, settings, stats
from toolkit.estimation.accel.blas import single_threaded
from toolkit.estimation.problem import Maneuver, Problem
from toolkit.estimation.result import EstimationResult, make_result
from toolkit.estimation.simulate import simulate_outputs


@dataclass(frozen=True)
class OEMOptions:
    """Textbook defaults of ``ml_oem2``."""

    max_iterations: int = 50
    tolerance: float = 1e-4  # relative change of det R
    step: float = 1e-6  # relative perturbation for forward-difference sensitivities
    max_halvings: int = 10
    optimizer: Literal["gauss-newton", "levenberg-marquardt"] = "gauss-newton"
    lm_lambda: float = 1e-3

    def __post_init__(self) -> None:
        settings.validate(self)  # issue 23: types and ranges of the settings


def perturbations(values: np.ndarray, idx: np.ndarray, step: float) -> np.ndarray:
    """δ_j = step·θ_j, or step when θ_j = 0 (book Sec. 4.10)."""
    d = step * values[idx]
    d[d == 0] = step
    return d


def oem_outputs(problem: Problem, full: np.ndarray) -> list[np.ndarray]:
    """Model outputs per maneuver for rows of full parameter vectors: list of (B, N_k, ny)."""
    out = []
    for k, m in enumerate(problem.maneuvers):
        theta, _, x0 = problem.split(full, k)

        def run(sel: np.ndarray, u: np.ndarray, um: np.ndarray, m: Maneuver = m, theta: np.ndarray = theta,
                x0: np.ndarray = x0) -> np.ndarray:
            return simulate_outputs(problem.model, m.time, u, x0[sel], theta[sel], um)

        out.append(delays.per_input(problem, full, k, run))  # inputs shifted by any tau_<input> (delays)
    return out


def oem_sensitivities(problem: Problem, values: np.ndarray, Y: list[np.ndarray],
                      step: float) -> list[np.ndarray]:
    """∂y/∂θ_free per maneuver, (N_k, ny, p), by forward differences in one batched run."""
    idx = problem.free_index
    d = perturbations(values, idx, step)
    rows = np.repeat(values[None, :], idx.size, axis=0)
    rows[np.arange(idx.size), idx] += d
    Yp = oem_outputs(problem, rows)
    return [np.moveaxis((yp - y[None]) / d[:, None, None], 0, -1) for yp, y in zip(Yp, Y, strict=True)]


def _clip(problem: Problem, values: np.ndarray) -> np.ndarray:
    return np.clip(values, problem.lower, problem.upper)


@single_threaded
def output_error(problem: Problem, options: OEMOptions | None = None) -> EstimationResult:
    """Estimate the free parameters of ``problem`` by output error; process-noise entries are dropped."""
    opt = options or OEMOptions()
    problem = problem.without_noise()
    values = problem.values
    idx = problem.free_index
    names = problem.free_names
    prior = stats.prior_of(problem)
    merit = stats.Merit(prior, sum(m.n for m in problem.maneuvers))
    it, khalf, prev = 0, 0, 0.0
    old = values.copy()
    lam = opt.lm_lambda
    M = None
    G = np.zeros(idx.size)
    hist_v: list = []
    hist_c: list = []
    converged, reason = False, ""
    while True:
        Y = [y[0] for y in oem_outputs(problem, values[None])]
        E = [m.z - y for m, y in zip(problem.maneuvers, Y, strict=True)]
        R = stats.residual_covariance(E)
        cost = merit.cost(R, values[idx])
        if not np.isfinite(cost):
            if it == 0:
                raise ConvergenceError("output error: the simulation diverges at the start values (cost not "
                                       "finite); check the start values, or use filter error for unstable models")
            cost = np.inf  # a diverging trial step counts as a cost increase: halve it
        rel = merit.relative_change(cost, prev)  # 0: exact fit
        if it == 0 or cost < prev or rel < opt.tolerance:
            hist_v.append(values.copy())
            hist_c.append(merit.as_det(cost))
        if it > 0 and stats.exact_fit(R, [m.z for m in problem.maneuvers]):
            converged, reason = True, "exact fit: residuals at rounding level"
            break
        if it > 0 and rel < opt.tolerance:
            converged, reason = True, f"relative change of the cost {rel:.2e} < {opt.tolerance:g}"
            break
        if it > 0 and cost > prev:
            if khalf == opt.max_halvings:
                values = old
                reason = f"no improvement after {opt.max_halvings} step halvings"
                break
            khalf += 1
            if opt.optimizer == "levenberg-marquardt":
                lam *= 10.0
                values = old.copy()
                values[idx] += _lm_step(M, G, lam, names)
                values = _clip(problem, values)
            else:
                values = 0.5 * (values + old)
            continue
        if it == opt.max_iterations:
            reason = f"maximum number of iterations ({opt.max_iterations}) reached"
            break
        if idx.size == 0:
            converged, reason = True, "no free parameter"
            break
        S = oem_sensitivities(problem, values, Y, opt.step)
        ne = stats.normal_equations(S, E, 1.0 / R, prior, values[idx])
        M, G = ne.M, ne.G
        if opt.optimizer == "levenberg-marquardt":
            lam = max(lam / 10.0, 1e-12)
            delta = _lm_step(M, G, lam, names)
        else:
            delta = stats.solve_step(M, G, names)
        old = values.copy()
        values = values.copy()
        values[idx] += delta
        values = _clip(problem, values)
        prev = cost
        it += 1
        khalf = 0
    Y = [y[0] for y in oem_outputs(problem, values[None])]
    R = stats.residual_covariance([m.z - y for m, y in zip(problem.maneuvers, Y, strict=True)])
    identifiability.check(lambda rows: oem_outputs(problem, rows), problem, values, "oem", 1.0 / R)  # issue 23
    return make_result(problem, "oem", values, M, cost=stats.cost_det(R), iterations=it, converged=converged,
                       stop_reason=reason, history_values=hist_v, history_cost=hist_c, outputs=Y, R=R,
                       settings=asdict(opt))


def _lm_step(M: np.ndarray | None, G: np.ndarray, lam: float, names: tuple[str, ...]) -> np.ndarray:
    """Levenberg-Marquardt step (M + λ diag M) Δθ = −G (book Sec. 4.13); M and G include the prior."""
    assert M is not None
    return stats.solve_step(M + lam * np.diag(np.diag(M)), G, names)
