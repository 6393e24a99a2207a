"""Equation error: (weighted) linear least squares on the model equations, for start values (book Ch. 6).

Every state must be measured (an output channel of the same name). State derivatives are reconstructed by
central differences of the measured states; the equations are ẋ_meas = f(x_meas, u, θ) for each state and
z = g(x_meas, u, θ) for the outputs that are not states themselves. Equations that no free parameter enters
are dropped. θ̂ minimises Σ_i Σ_k r_ik² / σ_i² with σ_i² re-estimated from the residuals of equation i;
for models linear in θ each pass is the ordinary LS solution θ̂ = (XᵀWX)⁻¹XᵀWz (solved by lstsq), and
Cov θ̂ = (XᵀWX)⁻¹ with σ̂_i² = ε̂ᵢᵀε̂ᵢ/(N − p) (book Eq. 6.8). Parameters that enter no equation keep
their start values and are reported as not estimated.

A priori weighting (Jategaonkar 2015, Sect. 4.17; the same formulation as ``stats.normal_equations``): a free
parameter with a prior (θp, σp) adds the pseudo-observation θ = θp with weight 1/σp², i.e. the augmented least
squares  min Σ_i Σ_k r_ik²/σ_i² + Σ_j (θ_j − θp_j)²/σp_j²: each pass solves [√W·X; diag(1/σp)]·Δθ =
[√W·r; −(θ − θp)/σp] and Cov θ̂ = (XᵀWX + diag(1/σp²))⁻¹. A parameter that enters no equation but carries a
prior is estimated (at the prior, with σ = σp) instead of being dropped.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import settings, stats
from toolkit.estimation.accel.blas import single_threaded
from toolkit.estimation.oem import perturbations
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult, make_result


@dataclass(frozen=True)
class EEMOptions:
    max_iterations: int = 20
    tolerance: float = 1e-6  # relative change of the parameters
    step: float = 1e-6

    def __post_init__(self) -> None:
        settings.validate(self)  # issue 23: types and ranges of the settings


def _residuals(problem: Problem, rows: np.ndarray, Xm: list, Xd: list, cols: np.ndarray) -> np.ndarray:
    """Equation residuals (B, N_total, n_eq) for parameter rows (B, n)."""
    model = problem.model
    out = []
    for k, m in enumerate(problem.maneuvers):
        theta, _, _ = problem.split(rows, k)
        th = theta[:, None, :]
        x, u = Xm[k][None], m.u[None]
        shape = (rows.shape[0], m.n)  # a model function that ignores θ (g = lambda t, x, u, th: x) returns one row
        rf = np.broadcast_to(Xd[k][None] - model.f(m.time[None], x, u, th), (*shape, model.nx))
        rg = np.broadcast_to(m.z[None] - model.g(m.time[None], x, u, th), (*shape, model.ny))
        out.append(np.concatenate([rf, rg[..., cols]], axis=-1))
    return np.concatenate(out, axis=1)


def _augmented(A: np.ndarray, b: np.ndarray, prior: stats.Prior | None, theta: np.ndarray,
               ) -> tuple[np.ndarray, np.ndarray]:
    """The weighted LS system [A; diag(1/σp)] Δθ = [b; −(θ − θp)/σp] over the parameters with a prior."""
    if prior is None:
        return A, b
    j = np.flatnonzero(prior.weight > 0)
    root = np.sqrt(prior.weight[j])
    rows = np.zeros((j.size, A.shape[1]))
    rows[np.arange(j.size), j] = root
    return np.vstack([A, rows]), np.concatenate([b, -root * (theta[j] - prior.value[j])])


@single_threaded
def equation_error(problem: Problem, options: EEMOptions | None = None) -> EstimationResult:
    opt = options or EEMOptions()
    problem = problem.without_noise()
    model = problem.model
    missing = [s for s in model.states if s not in model.outputs]
    if missing:
        raise InputError(f"equation error needs every state measured; no output channel for {', '.join(missing)}")
    si = [model.outputs.index(s) for s in model.states]
    cols = np.array([j for j, o in enumerate(model.outputs) if o not in model.states], int)
    Xm = [m.z[:, si] for m in problem.maneuvers]
    Xd = [np.gradient(x, m.dt, axis=0) for x, m in zip(Xm, problem.maneuvers, strict=True)]
    eq_names = [f"d{s}/dt" for s in model.states] + [model.outputs[j] for j in cols]
    values = problem.values.copy()
    idx = problem.free_index
    free = problem.free.copy()
    # which free parameters enter any equation (Jacobian column non-zero)
    d = perturbations(values, idx, opt.step)
    rows = np.repeat(values[None], idx.size, axis=0)
    rows[np.arange(idx.size), idx] += d
    r0 = _residuals(problem, values[None], Xm, Xd, cols)[0]
    J = (r0[None] - _residuals(problem, rows, Xm, Xd, cols)) / d[:, None, None]  # ∂(−r)/∂θ (p, N, neq)
    with_prior = np.array([problem.parameters[i].has_prior for i in idx], bool)
    used_p = np.any(np.abs(J) > 0, axis=(1, 2)) | with_prior
    used_eq = np.any(np.abs(J) > 0, axis=(0, 1))
    not_estimated = [problem.names[i] for i, u in zip(idx, used_p, strict=True) if not u]
    free[idx[~used_p]] = False
    idx = idx[used_p]
    sub = Problem(model, problem.maneuvers,
                  tuple(p if f else type(p)(p.name, p.value, False, p.lower, p.upper, p.kind, p.unit)
                        for p, f in zip(problem.parameters, free, strict=True)),
                  problem.sys_index, None, problem.x0_index, problem.output_names)
    weights = 1.0 / np.maximum(np.var(r0[:, used_eq], axis=0), 1e-300)
    prior = stats.prior_of(sub)  # over sub's free entries, in the order of idx
    it, converged, reason = 0, False, ""
    hist_v, hist_c = [values.copy()], []
    for _ in range(opt.max_iterations):
        it += 1
        d = perturbations(values, idx, opt.step)
        rows = np.repeat(values[None], idx.size, axis=0)
        rows[np.arange(idx.size), idx] += d
        r0 = _residuals(sub, values[None], Xm, Xd, cols)[0][:, used_eq]
        J = (r0[None] - _residuals(sub, rows, Xm, Xd, cols)[..., used_eq]) / d[:, None, None]
        S = np.moveaxis(J, 0, -1)  # (N, neq, p): ∂(model side)/∂θ
        sw = np.sqrt(weights)
        A, b = _augmented((S * sw[None, :, None]).reshape(-1, idx.size), (r0 * sw).reshape(-1), prior, values[idx])
        delta = np.linalg.lstsq(A, b, rcond=None)[0]
        values = values.copy()
        values[idx] += delta
        r1 = _residuals(sub, values[None], Xm, Xd, cols)[0][:, used_eq]
        n_dof = max(r1.shape[0] - idx.size, 1)
        weights = 1.0 / np.maximum(np.sum(r1 * r1, axis=0) / n_dof, 1e-300)
        hist_v.append(values.copy())
        hist_c.append(float(np.sum(r1 * r1 * weights)) + (0.0 if prior is None else 2.0 * prior.penalty(values[idx])))
        scale = np.maximum(np.abs(values[idx]), 1e-12)
        if np.max(np.abs(delta) / scale) < opt.tolerance:
            converged, reason = True, f"parameter change below {opt.tolerance:g}"
            break
    else:
        reason = f"maximum number of iterations ({opt.max_iterations}) reached"
    if not_estimated:
        reason += f"; not estimated (enter no equation): {', '.join(not_estimated)}"
    # information matrix at the solution with the final weights
    d = perturbations(values, idx, opt.step)
    rows = np.repeat(values[None], idx.size, axis=0)
    rows[np.arange(idx.size), idx] += d
    r0 = _residuals(sub, values[None], Xm, Xd, cols)[0][:, used_eq]
    J = (r0[None] - _residuals(sub, rows, Xm, Xd, cols)[..., used_eq]) / d[:, None, None]
    M = stats.normal_equations([np.moveaxis(J, 0, -1)], [r0], weights, prior, values[idx]).M
    R = 1.0 / weights
    Y = [model.g(m.time[None], x[None], m.u[None], sub.split(values[None], k)[0][:, None, :])[0]
         for k, (m, x) in enumerate(zip(problem.maneuvers, Xm, strict=True))]
    res = make_result(sub, "eem", values, M, cost=float(np.prod(R)), iterations=it, converged=converged,
                      stop_reason=reason, history_values=hist_v, history_cost=[np.nan, *hist_c], outputs=Y,
                      R=stats.residual_covariance([m.z - y for m, y in zip(problem.maneuvers, Y, strict=True)]),
                      settings={**asdict(opt), "equations": [e for e, u in zip(eq_names, used_eq, strict=True) if u],
                                "equation_variance": R.tolist(), "not_estimated": not_estimated})
    return res
