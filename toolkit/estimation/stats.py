"""Cost, information matrix and Cramér-Rao bounds: the one place where they are assembled.

Maximum-likelihood cost with R estimated (book Sec. 4.4): R̂ = diag((1/N) Σ e_k e_kᵀ) (Eq. 4.15), J = det R̂.
Gauss-Newton normal equations (Eqs. 4.29-4.33, 5.59-5.60): M = Σ S_kᵀ R⁻¹ S_k, G = −Σ S_kᵀ R⁻¹ e_k with
S_k = ∂y_k/∂θ. A prior term (a priori weighting) belongs in ``normal_equations``; nowhere else builds M.

A priori weighting (Maine & Iliff, *Application of Parameter Estimation to Aircraft Stability and Control:
The Output-Error Approach*, NASA RP-1168, 1986, the chapter on a priori information; Jategaonkar 2015, Ch. 4;
section numbers not verified against the books): with θp and σp per parameter the negative
log-likelihood gains ½ Σ_j ((θ_j − θp_j)/σp_j)². With R relaxed to R̂(θ) (Eq. 4.15) the concentrated cost is
L(θ) = (N/2) ln det R̂ + ½ Σ ((θ − θp)/σp)² + const, N the number of samples, so the iterations minimise
ln det R̂ + (1/N) Σ ((θ − θp)/σp)² (``Merit``; without a prior it is det R̂ itself), and the Gauss-Newton
system at fixed R becomes M += diag(1/σp²), G += (θ − θp)/σp² (``normal_equations``). The Cramér-Rao bound
is then the posterior one, (M_data + diag(1/σp²))⁻¹.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.errors import IdentifiabilityError, ToolkitWarning

CORRELATION_WARN = 0.95  # |ρ| above this is reported by name (issue 2)
SINGULAR_RCOND = 1e-13  # reciprocal condition of the scaled M below this: parameters cannot be told apart
ILL_RCOND = 1e-9  # below this: warn, the bounds are unreliable


def residual_covariance(residuals: Sequence[np.ndarray]) -> np.ndarray:
    """Diagonal of R̂ = (1/N) Σ e eᵀ over all maneuvers (Eq. 4.15); residuals (N_k, ny) each."""
    e = np.concatenate([np.asarray(r) for r in residuals], axis=0)
    return np.mean(e * e, axis=0)


EXACT_FIT = 1e-12  # residual rms below this fraction of the output's magnitude: rounding level, a perfect fit


def exact_fit(R: np.ndarray, measured: Sequence[np.ndarray]) -> bool:
    """True when every output's residual rms is at rounding level (noise-free data fitted exactly)."""
    scale = np.max(np.abs(np.concatenate([np.asarray(z) for z in measured], axis=0)), axis=0) + 1e-300
    return bool(np.all(np.sqrt(R) <= EXACT_FIT * scale))


def cost_det(R: np.ndarray) -> float:
    """J = det R̂ for a diagonal R̂ given by its diagonal (Eq. 4.17)."""
    return float(np.prod(R))


@dataclass(frozen=True)
class NormalEquations:
    M: np.ndarray  # information matrix (p, p)
    G: np.ndarray  # gradient of the cost (p,)


@dataclass(frozen=True)
class Prior:
    """A priori values and weights over the free parameters (weight 1/σp², 0 where there is no prior)."""

    value: np.ndarray
    weight: np.ndarray

    def penalty(self, theta: np.ndarray) -> float:
        """½ Σ ((θ − θp)/σp)² over the free parameters ``theta``."""
        d = np.asarray(theta, float) - self.value
        return 0.5 * float(np.sum(self.weight * d * d))


def prior_of(problem: object) -> Prior | None:
    """The problem's prior over its free entries, or None (``Problem.prior_terms``)."""
    terms = problem.prior_terms()  # type: ignore[attr-defined]
    return None if terms is None else Prior(*terms)


class Merit:
    """The number the iterations compare: det R̂ without a prior, ln det R̂ + 2·penalty/N with one.

    The log form keeps a tight prior far from the start finite; the relative change |ΔJ/J| of the
    penalised det R̂·exp(2·penalty/N) is then |expm1(ln J_prev − ln J)|. Without a prior every number is
    exactly the textbook one (the reference results are unchanged).
    """

    def __init__(self, prior: Prior | None, n_samples: int) -> None:
        self.prior = prior
        self.n = int(n_samples)

    def cost(self, R: np.ndarray, theta_free: np.ndarray) -> float:
        if self.prior is None:
            return cost_det(R)
        with np.errstate(divide="ignore", invalid="ignore"):
            logdet = float(np.sum(np.log(np.maximum(R, 1e-300))))
        return logdet + 2.0 * self.prior.penalty(theta_free) / self.n

    def relative_change(self, cost: float, prev: float) -> float:
        """|ΔJ/J| of the (penalised) det R̂; 0 for an exact fit, 1 for a non-finite cost."""
        if self.prior is None:
            return abs((cost - prev) / cost) if 0 < cost < np.inf else (0.0 if cost == 0 else 1.0)
        if not np.isfinite(cost) or not np.isfinite(prev):
            return 1.0
        with np.errstate(over="ignore"):
            return abs(float(np.expm1(prev - cost)))

    def as_det(self, cost: float) -> float:
        """The penalised det R̂·exp(2·penalty/N) for a history entry (the merit itself without a prior)."""
        if self.prior is None:
            return cost
        with np.errstate(over="ignore"):
            return float(np.exp(cost))


def normal_equations(S: Sequence[np.ndarray], E: Sequence[np.ndarray], RI: np.ndarray,
                     prior: Prior | None = None, theta: np.ndarray | None = None) -> NormalEquations:
    """M = Σ Sᵀ R⁻¹ S and G = −Σ Sᵀ R⁻¹ e over maneuvers; S (N, ny, p), E (N, ny), RI (ny,) diagonal.

    With a prior (and ``theta``, the free parameters now): M += diag(1/σp²), G += (θ − θp)/σp² (a priori
    weighting, module docstring).
    """
    p = S[0].shape[-1]
    M = np.zeros((p, p))
    G = np.zeros(p)
    for s, e in zip(S, E, strict=True):
        w = s * RI[None, :, None]
        s2 = s.reshape(-1, p)
        w2 = w.reshape(-1, p)
        M += s2.T @ w2
        G -= w2.T @ np.asarray(e).reshape(-1)
    M = 0.5 * (M + M.T)
    if prior is not None:
        if theta is None:
            raise ValueError("normal_equations: a prior needs the current parameter values")
        M = M + np.diag(prior.weight)
        G = G + prior.weight * (np.asarray(theta, float) - prior.value)
    return NormalEquations(M, G)


def check_identifiable(M: np.ndarray, names: Sequence[str], *, context: str = "", warn: bool = True) -> None:
    """Raise IdentifiabilityError (singular) or warn (ill-conditioned), naming the parameters involved."""
    d = np.sqrt(np.abs(np.diag(M)))
    zero = [names[int(i)] for i in np.flatnonzero(d == 0)]
    where = f" ({context})" if context else ""
    if zero:
        raise IdentifiabilityError(
            f"information matrix is singular{where}: the outputs do not depend on {', '.join(zero)}")
    Ms = M / np.outer(d, d)
    w, V = np.linalg.eigh(Ms)
    rcond = w[0] / w[-1] if w[-1] > 0 else 0.0
    if rcond < ILL_RCOND:
        v = np.abs(V[:, 0])
        involved = [names[int(i)] for i in np.flatnonzero(v > 0.2 * v.max())]
        msg = (f"information matrix is {'singular' if rcond < SINGULAR_RCOND else 'ill-conditioned'}{where} "
               f"(reciprocal condition {rcond:.2e}): parameters {', '.join(involved)} cannot be told apart")
        if rcond < SINGULAR_RCOND:
            raise IdentifiabilityError(msg)
        if warn:
            warnings.warn(msg, ToolkitWarning, stacklevel=3)


def solve_step(M: np.ndarray, G: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Δθ = −M⁻¹ G by Cholesky (book Eq. 4.29); a singular M raises IdentifiabilityError naming parameters."""
    check_identifiable(M, names, warn=False)  # singular: raise now; ill-conditioned: the result warns once
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise IdentifiabilityError(
            f"information matrix is not positive definite; parameters: {', '.join(names)}") from None
    y = np.linalg.solve(L, -G)
    return np.linalg.solve(L.T, y)


def bounded_step(M: np.ndarray, G: np.ndarray, names: Sequence[str], x: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, max_passes: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Bounded-variable Gauss-Newton step (Jategaonkar 2015, Chap. 4 "bounded-variable Gauss-Newton", after the
    active-set BVLS of Stark & Parker 1995) for the quadratic model q(Δ) = GᵀΔ + ½ΔᵀMΔ with x + Δ inside the
    bounds. Parameters on a bound start held there (Δ = 0, not in the solved system, so a bound parameter without
    information cannot make M singular); the free ones are solved (M_ff Δ_f = −G_f − M_fh Δ_h); a free one whose
    step would cross a bound is moved onto it and held; a held one is released when ∂q/∂θ_j at the step points into
    the feasible side. Returns (Δθ, held mask).

    Clipping the full step instead (np.clip after Δθ = −M⁻¹G) is not a descent direction in general: with a
    process-noise entry F on its lower bound 0 the Newton step of F is large and negative, and the clipped step
    raised the cost at every length (the filter error stalled with "no improvement after 10 step halvings").
    """
    n = G.size
    if np.all(np.isinf(lower)) and np.all(np.isinf(upper)):  # unbounded: the plain Newton step
        return solve_step(M, G, names), np.zeros(n, bool)
    held = (x <= lower) | (x >= upper)
    fixed = np.zeros(n)  # increments of the held parameters (onto their bound)
    fixed[held] = np.where(x[held] <= lower[held], lower[held], upper[held]) - x[held]
    d = fixed.copy()
    for _ in range(max_passes):
        f = ~held
        d = fixed.copy()
        if f.any():
            rhs = G[f] + M[np.ix_(f, held)] @ fixed[held]
            d[f] = solve_step(M[np.ix_(f, f)], rhs, [nm for nm, k in zip(names, f, strict=True) if k])
        t = x + d
        cross = f & ((t < lower) | (t > upper))
        if cross.any():  # the free parameter that crosses first goes onto its bound and is held
            with np.errstate(divide="ignore", invalid="ignore"):
                frac = np.where(t < lower, (lower - x) / d, np.where(t > upper, (upper - x) / d, np.inf))
            j = int(np.argmin(np.where(cross, frac, np.inf)))
            held[j] = True
            fixed[j] = (lower[j] if t[j] < lower[j] else upper[j]) - x[j]
            continue
        grad = G + M @ d  # ∂q/∂Δ at the step
        on_lo = held & (np.isclose(x + fixed, lower))
        on_hi = held & (np.isclose(x + fixed, upper))
        release = (on_lo & (grad < 0)) | (on_hi & (grad > 0))
        if not release.any():
            return d, held
        j = int(np.argmax(np.where(release, np.abs(grad), -np.inf)))
        held[j] = False
        fixed[j] = 0.0
    return np.clip(x + d, lower, upper) - x, held


def covariance(M: np.ndarray) -> np.ndarray:
    """Cramér-Rao lower bound of the parameter covariance, M⁻¹ (book Eq. 4.87)."""
    return np.linalg.inv(M)


def correlation(cov: np.ndarray) -> np.ndarray:
    s = np.sqrt(np.diag(cov))
    return cov / np.outer(s, s)


def correlated_pairs(corr: np.ndarray, names: Sequence[str],
                     limit: float = CORRELATION_WARN) -> list[tuple[str, str, float]]:
    out = []
    n = corr.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            if abs(corr[i, j]) > limit:
                out.append((names[i], names[j], float(corr[i, j])))
    return out


def warn_correlations(corr: np.ndarray, names: Sequence[str], method: str) -> list[tuple[str, str, float]]:
    pairs = correlated_pairs(corr, names)
    if pairs:
        text = ", ".join(f"({a}, {b}) {r:+.3f}" for a, b, r in pairs)
        warnings.warn(f"{method}: parameter pairs with |correlation| > {CORRELATION_WARN}: {text}",
                      ToolkitWarning, stacklevel=3)
    return pairs
