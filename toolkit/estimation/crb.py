"""Fisher information and Cramér-Rao bounds of a model along a noise-free response (book Sec. 4.5.3).

Used before flight to rank input designs: M = Σ_k S_kᵀ R⁻¹ S_k with S_k = ∂y_k/∂θ of the simulated
response (output-error information, no process noise), σ_CRB,j = √[M⁻¹]_jj (Eq. 4.87). No noise
realisation is drawn; the measured outputs of the maneuvers are not used.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation.accel.blas import single_threaded
from toolkit.estimation.model import Model
from toolkit.estimation.oem import oem_outputs, oem_sensitivities
from toolkit.estimation.problem import Maneuver, build_problem
from toolkit.estimation.stats import check_identifiable, normal_equations


def input_maneuver(name: str, time: np.ndarray, u: np.ndarray, x0: np.ndarray, ny: int) -> Maneuver:
    """A maneuver for CRB evaluation: inputs and initial state, measured outputs zero (unused)."""
    return Maneuver(name, time, u, np.zeros((np.asarray(time).size, ny)), x0)


@single_threaded
def cramer_rao(model: Model, maneuvers: Sequence[Maneuver], theta: Mapping[str, float],
               R: np.ndarray | Sequence[float], *, free: Sequence[str] | None = None,
               step: float = 1e-6, prior_std: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Information matrix M (p, p) and CRB standard deviations (p,) of the parameters ``free``.

    ``theta``: value of every model parameter; ``R``: measurement-noise variances per output (ny,) or a
    diagonal (ny, ny) matrix; ``free``: the parameters whose bounds are wanted, in this order (default all
    model parameters); ``prior_std``: a priori σ of some of them — M then is the posterior information
    M + diag(1/σp²) (a priori weighting, ``stats``). Raises IdentifiabilityError naming parameters when M is
    singular.
    """
    Rv = np.asarray(R, float)
    if Rv.ndim == 2:
        Rv = np.diag(Rv)
    if Rv.shape != (model.ny,) or np.any(Rv <= 0):
        raise InputError(f"R needs {model.ny} positive variances (outputs {', '.join(model.outputs)})")
    names = tuple(model.parameters if free is None else free)
    bad = [n for n in names if n not in model.parameters]
    if bad:
        raise InputError(f"parameter '{bad[0]}' is not used by model '{model.name}'")
    spec = {n: {"start": float(theta[n]), "free": n in names} for n in model.parameters if n in theta}
    problem = build_problem(model, maneuvers, spec)
    order = [problem.free_names.index(n) for n in names]
    values = problem.values
    Y = [y[0] for y in oem_outputs(problem, values[None])]
    S = oem_sensitivities(problem, values, Y, step)
    E = [np.zeros_like(y) for y in Y]
    M = normal_equations(S, E, 1.0 / Rv).M[np.ix_(order, order)]
    if prior_std:
        bad = [n for n in prior_std if n not in names]
        if bad:
            raise InputError(f"prior_std: '{bad[0]}' is not one of the free parameters ({', '.join(names)})")
        w = np.array([1.0 / float(prior_std[n]) ** 2 if n in prior_std else 0.0 for n in names])
        if np.any(~np.isfinite(w)) or any(float(v) <= 0 for v in prior_std.values()):
            raise InputError("prior_std: every σ must be a positive number")
        M = M + np.diag(w)
    check_identifiable(M, names, context="Cramér-Rao bound")
    return M, np.sqrt(np.diag(np.linalg.inv(M)))
