"""Residuals and their sensitivities at the estimate, for the coloured-residual bounds (one more Gauss-Newton
evaluation with the estimator's own code: output error open loop, filter error with its gains at R̂)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from toolkit.estimation.fem_options import FEMOptions
from toolkit.estimation.fem_relaxation import FilterError
from toolkit.estimation.oem import oem_outputs, oem_sensitivities
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult

OEM_STEP = 1e-6  # the output-error default (book Sec. 4.10) when the result does not record its step


def sensitivities(result: EstimationResult, problem: Problem) -> tuple[list[np.ndarray], list[np.ndarray],
                                                                       np.ndarray]:
    """(S per maneuver (N, ny, p), residuals per maneuver (N, ny), R⁻¹ (ny,)) at the estimates.

    ``problem`` in the layout of ``result`` (``metrics.result_problem``). For filter error the residuals are
    the innovations and S their negated sensitivities ∂y/∂θ, with the gains at R = R̂ of the result.
    """
    values = np.asarray(result.values, float)
    RI = 1.0 / np.asarray(result.R, float)
    if not result.method.startswith("fem"):
        Y = [y[0] for y in oem_outputs(problem, values[None])]
        S = oem_sensitivities(problem, values, Y, float(result.settings.get("step", OEM_STEP)))
        return S, [m.z - y for m, y in zip(problem.maneuvers, Y, strict=True)], RI
    known = {f.name for f in fields(FEMOptions)}
    given: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in result.settings.items()
                             if k in known}
    opt = FEMOptions(**given)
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
