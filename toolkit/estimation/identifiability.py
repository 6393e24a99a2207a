"""Identifiability of the free model parameters, checked the same way by every method before it reports.

Issue 23 defect 1: a case where ``Zw`` and a new ``Zx`` enter only as their sum made filter error report
"converged", Zw −1378.75 ± 0.00068 and Zx +1377.32 ± 0.00076, with only a correlation warning, while output
error, equation error and the linear filter error refused it. The filter error's own information matrix is
built from forward differences with steps of the parameters' sign and size (book Sec. 4.10, δ_j = 1e-4·θ_j):
two parameters that act only as a sum get sensitivities that differ by the second-order term f''·(δ_1 − δ_2),
a few per cent once they have run off to ±800, and the exact singularity is hidden (reciprocal condition
2.7e-4 instead of 0).

Here the information matrix M = Σ Sᵀ W S of the method's own predicted outputs is formed with **central**
differences (the second-order term cancels; the error is O(δ²)), with a common relative step, and its scaled
conditioning is judged by :func:`toolkit.estimation.stats.check_identifiable`, which names the parameters of
the weakest eigenvector (Jategaonkar 2015, 2nd ed., Sec. 4.17 and Eq. 4.87: M⁻¹ is the Cramér-Rao bound; a
singular M means no unique estimate). Only model and initial-state parameters are judged: process-noise
entries act on the gain, not on the predictions with the gain held.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from toolkit.estimation import stats
from toolkit.estimation.problem import Problem

CENTRAL_STEP = 1e-5  # relative central-difference step: truncation O(step²) ~ 1e-10 of the sensitivity, far
#                      below the 1e-13 singular level's square root (1e-6.5) yet well above rounding (1e-16/step)
Outputs = Callable[[np.ndarray], Sequence[np.ndarray]]  # rows of full parameter vectors -> per maneuver (B, N, ny)


def judged(problem: Problem) -> np.ndarray:
    """Indices (into the full vector) of the free parameters whose identifiability is judged here."""
    return np.array([i for i, p in enumerate(problem.parameters) if p.free and p.kind != "noise"], dtype=int)


def information(outputs: Outputs, values: np.ndarray, idx: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """M = Σ_k Σ_t S_tᵀ diag(weights) S_t of the parameters ``idx`` by central differences of ``outputs``."""
    d = CENTRAL_STEP * np.abs(values[idx])
    d[d == 0] = CENTRAL_STEP
    rows = np.repeat(values[None, :], 2 * idx.size, axis=0)
    rows[np.arange(idx.size), idx] += d
    rows[idx.size + np.arange(idx.size), idx] -= d
    p = idx.size
    M = np.zeros((p, p))
    for y in outputs(rows):
        S = (y[:p] - y[p:]) / (2.0 * d[:, None, None])  # (p, N, ny)
        S2 = np.moveaxis(S, 0, -1).reshape(-1, p)  # rows (t, output), columns parameters
        W = np.tile(weights, S.shape[1])
        M += S2.T @ (S2 * W[:, None])
    return 0.5 * (M + M.T)


def check(outputs: Outputs, problem: Problem, values: np.ndarray, method: str,
          weights: np.ndarray | None = None) -> None:
    """Raise IdentifiabilityError when the judged free parameters cannot be told apart at ``values``.

    ``outputs`` evaluates the method's predicted outputs for rows of full parameter vectors (output error: the
    simulation; filter error: the filter pass with its gain held). ``weights``: inverse residual variances per
    output (default ones; the scaled conditioning does not depend on parameter units).
    """
    idx = judged(problem)
    if idx.size < 1:
        return
    ny = len(problem.model.outputs)
    w = np.ones(ny) if weights is None else np.asarray(weights, float)
    M = information(outputs, np.asarray(values, float), idx, w)
    if not np.all(np.isfinite(M)):
        return  # the predictions overflow at a perturbed point: the method's own iteration reports that
    prior = stats.prior_of(problem)
    if prior is not None:  # a priori information adds diag(1/σp²) (Jategaonkar 2015, Sect. 4.17): a parameter the
        pos = {int(j): k for k, j in enumerate(problem.free_index)}  # data cannot see is fixed by its prior
        M = M + np.diag([prior.weight[pos[int(i)]] for i in idx])
    names = [problem.parameters[i].name for i in idx]
    stats.check_identifiable(M, names, context=f"{method}, model outputs at the estimates", warn=False)
