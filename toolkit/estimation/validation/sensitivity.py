"""Residuals and their sensitivities at the estimate, for the coloured-residual bounds: one more sensitivity
evaluation with the estimator's own code, so that the innovations and sensitivities are those of the filter the
estimate came from.

- output error: the open-loop residuals and output sensitivities;
- filter error, textbook formulation (``relaxation``): the constant-gain filter with its gains at R = R̂;
- filter error with the measurement noise estimated (``exact``: constant gain, ``ekf``: the time-varying extended
  Kalman filter): the filter of ``fem_exact`` / ``fem_ekf`` at (θ̂, F̂, σ̂_G), whose likelihood has an innovation
  covariance B_k that depends on the parameters. There the Gauss-Newton quantities are whitened by B_k = L_k L_kᵀ:
  w_k = L_k⁻¹ e_k, T_k = L_k⁻¹ ∂e_k/∂v over v = (free θ and F, σ_G² off their bound), and the information is
  M = Σ T_kᵀ T_k + ½ Σ_k tr(B_k⁻¹ ∂B_k/∂v_i B_k⁻¹ ∂B_k/∂v_j) (``fem_exact``'s, prior included). The
  coloured-residual correction acts on the first part with the correlation of the whitened innovations, which a
  right model makes white with unit covariance; the covariance part enters as information only (its score is
  quadratic in the innovations: its spread would need their fourth moments), like a prior.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from toolkit.errors import ConvergenceError
from toolkit.estimation.accel import jit
from toolkit.estimation.fem_ekf import EKFFilterError
from toolkit.estimation.fem_exact import ExactFilterError
from toolkit.estimation.fem_options import FEMOptions
from toolkit.estimation.fem_relaxation import FilterError
from toolkit.estimation.oem import oem_outputs, oem_sensitivities
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult

OEM_STEP = 1e-6  # the output-error default (book Sec. 4.10) when the result does not record its step
LIKELIHOOD_FORMULATIONS = ("exact", "ekf")  # FEMOptions.formulation values whose filter carries B_k(θ)


def fem_options(result: EstimationResult) -> FEMOptions:
    """The FEMOptions a filter-error result was estimated with (its settings)."""
    known = {f.name for f in fields(FEMOptions)}
    given: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in result.settings.items()
                             if k in known}
    return FEMOptions(**given)


def uses_likelihood(result: EstimationResult) -> bool:
    """A filter-error result of the exact-likelihood formulations (measurement noise estimated, B_k(θ))."""
    return result.method == "fem" and result.settings.get("formulation") in LIKELIHOOD_FORMULATIONS \
        and "measurement_noise_std" in result.settings


def sensitivities(result: EstimationResult, problem: Problem) -> tuple[list[np.ndarray], list[np.ndarray],
                                                                       np.ndarray]:
    """(S per maneuver (N, ny, p), residuals per maneuver (N, ny), R⁻¹ (ny,)) at the estimates.

    ``problem`` in the layout of ``result`` (``metrics.result_problem``). For the textbook filter error the
    residuals are the innovations and S their negated sensitivities ∂y/∂θ, with the gains at R = R̂ of the result;
    the exact-likelihood formulations have their own (``likelihood_terms``).
    """
    values = np.asarray(result.values, float)
    RI = 1.0 / np.asarray(result.R, float)
    if not result.method.startswith("fem"):
        Y = [y[0] for y in oem_outputs(problem, values[None])]
        S = oem_sensitivities(problem, values, Y, float(result.settings.get("step", OEM_STEP)))
        return S, [m.z - y for m, y in zip(problem.maneuvers, Y, strict=True)], RI
    opt = fem_options(result)
    if result.method == "fem-linear":
        from toolkit.estimation.fem_linear import LinearFilterError

        lfe = LinearFilterError(problem, opt)
        ev = lfe.evaluate(values, RI)
        S = [lfe.sensitivities(values, ev, RI, k)[0] for k in range(len(problem.maneuvers))]
        return S, ev.E, RI
    fe = FilterError(problem, opt)
    ev = fe.evaluate(values, RI)
    rows, d = fe._perturbed(values)
    K = [fe.gains(rows, RI, k)[0] for k in range(len(problem.maneuvers))]
    Yp = fe.outputs(rows, K)
    S = [np.moveaxis((yp - y[None]) / d[:, None, None], 0, -1) for yp, y in zip(Yp, ev.Y, strict=True)]
    return S, ev.E, RI


@dataclass(frozen=True)
class LikelihoodTerms:
    """Whitened innovations and sensitivities of an exact-likelihood filter error at its estimate (module
    docstring). The parameters are the free entries (θ, F, x0 in ``Problem.free_names`` order) and then the
    measurement-noise variances off their bound; ``n_free`` counts the former."""

    names: tuple[str, ...]
    T: list[np.ndarray]  # per maneuver (N, ny, p): L_k⁻¹ ∂e_k/∂v
    w: list[np.ndarray]  # per maneuver (N, ny): L_k⁻¹ e_k
    covariance_information: np.ndarray  # (p, p): ½ Σ_k tr(B_k⁻¹ ∂B_k/∂v_i B_k⁻¹ ∂B_k/∂v_j)
    prior_weight: np.ndarray  # (p,): 1/σp² of the free entries, 0 elsewhere
    n_free: int


def likelihood_terms(result: EstimationResult, problem: Problem) -> LikelihoodTerms:
    """``LikelihoodTerms`` of an ``exact`` or ``ekf`` filter-error ``result`` of ``problem`` (in its layout): one
    evaluation of that filter with its perturbed rows (p + ny + 1 filter passes, as one Fisher-scoring step).

    The measurement-noise σ listed in the settings' ``measurement_noise_held`` sat on their lower bound and count as
    known, as in the estimator's Cramér-Rao bounds (a result without that entry: none held)."""
    opt = fem_options(result)
    cls = EKFFilterError if opt.formulation == "ekf" else ExactFilterError
    fe = cls(problem, opt.step, opt.linearisation_step)
    outputs = problem.model.outputs
    sigma = np.array([float(result.settings["measurement_noise_std"][o]) for o in outputs])
    base = np.asarray(result.values, float)
    v = np.concatenate([base[fe.idx], sigma**2])
    with jit.for_problem(sum(int(m.time.size) for m in problem.maneuvers)):  # numba as the estimate had it
        ev = fe.evaluate(v, base, with_gradient=True)
    if not np.isfinite(ev.cost) or ev.diverged or ev.d is None or ev.Ep is None or ev.Bp is None:
        raise ConvergenceError("coloured-residual bounds: the estimator's filter diverges at the estimate or when "
                               f"{', '.join(ev.diverged) or 'a parameter'} is perturbed")
    held = set(result.settings.get("measurement_noise_held", ()))
    keep = np.concatenate([np.arange(fe.idx.size), fe.idx.size + np.array(
        [j for j, o in enumerate(outputs) if o not in held], int)])
    d = ev.d[keep]
    T, W = [], []
    info = np.zeros((keep.size, keep.size))
    for e, B, ep, bp in zip(ev.E, ev.B, ev.Ep, ev.Bp, strict=True):
        n = e.shape[0]
        Bk = np.broadcast_to(B, (n, *B.shape[-2:]))  # the constant-gain filter's one B for every sample
        Li = np.linalg.inv(np.linalg.cholesky(Bk))
        S = (ep[keep] - e[None]) / d[:, None, None]  # ∂e_k/∂v (p, N, ny)
        T.append(np.einsum("kab,ikb->kai", Li, S))
        W.append(np.einsum("kab,kb->ka", Li, e))
        dB = (bp[keep] - B[None]) / d.reshape(-1, *([1] * B.ndim))  # (p, [N,] ny, ny)
        if B.ndim == 2:  # one B: ½ N tr(B⁻¹∂B_i B⁻¹∂B_j)
            Gc = Li[0][None] @ dB @ Li[0].T[None]
            info += 0.5 * n * Gc.reshape(d.size, -1) @ Gc.reshape(d.size, -1).T
        else:
            Gt = (Li[None] @ dB @ np.swapaxes(Li, 1, 2)[None]).reshape(d.size, -1)
            info += 0.5 * Gt @ Gt.T
    prior = np.zeros(keep.size)
    if fe.prior is not None:
        prior[: fe.idx.size] = fe.prior.weight
    names = tuple(problem.free_names) + tuple(f"G_{outputs[j - fe.idx.size]}" for j in keep[fe.idx.size:])
    return LikelihoodTerms(names, T, W, 0.5 * (info + info.T), prior, int(fe.idx.size))
