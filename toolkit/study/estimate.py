"""The one estimation path of the study layer: a model structure's segments, start values and one method in, an
``EstimationResult`` out. The study (``experiment.identify``), the Monte Carlo plant (``design.study_flight``) and
anything else that estimates a study structure call ``estimate``.

Filter error (``fem``): the structure's process noise and FEMOptions (``Structure.fem_options``), the linear code
path when the model has a linear form; output error (``oem``): at least 30 iterations (the spec's
``max_iterations`` when larger). A priori information from ``prior`` (the prediction) as the structure states it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from toolkit.errors import ToolkitWarning
from toolkit.estimation import (
    EstimationResult,
    FEMOptions,
    Maneuver,
    OEMOptions,
    Problem,
    build_problem,
    filter_error,
    filter_error_linear,
    output_error,
)
from toolkit.study.registry import Structure

METHODS = ("fem", "oem")
OEM_MIN_ITERATIONS = 30  # output error from equation-error starts needs more steps than the spec's FE budget


@dataclass(frozen=True)
class Estimate:
    result: EstimationResult
    problem: Problem
    warnings: tuple[str, ...] = ()  # the estimator's own ToolkitWarnings, as text


def estimate(structure: Structure, segments: Sequence[Maneuver], starts: Mapping[str, float], method: str,
             max_iterations: int, tolerance: float, prior: Mapping[str, float] | None = None, *,
             model: Any = None, process_noise: Mapping[str, Any] | None = None, fem_formulation: str | None = None,
             oem_iterations: int | None = None, nonlinear_fem: Callable[..., EstimationResult] | None = None,
             ) -> Estimate:
    """One method on a structure's segments from ``starts``.

    ``model``: the model to estimate (default ``structure.model``; e.g. a linearised one, whose parameters are a
    subset); ``process_noise``: replaces the structure's; ``fem_formulation``: replaces the structure's
    FEMOptions.formulation; ``oem_iterations``: replaces the output-error budget; ``nonlinear_fem``: replaces the
    nonlinear filter error (a compiled kernel with the same signature).
    """
    if method not in METHODS:
        raise ValueError(f"method '{method}' is not one of {', '.join(METHODS)}")
    m = structure.model if model is None else model
    table = structure.parameter_table(starts, prior)
    table = {n: table[n] for n in m.parameters}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if method == "fem":
            noise = structure.process_noise if process_noise is None else process_noise
            problem = build_problem(m, list(segments), table, process_noise=noise)
            form = {"formulation": fem_formulation} if fem_formulation else {}
            opts = FEMOptions(max_iterations=max_iterations, tolerance=tolerance, **{**structure.fem_options, **form})
            fe = filter_error_linear if m.linear is not None else (nonlinear_fem or filter_error)
            res = fe(problem, opts)
        else:
            problem = build_problem(m, list(segments), table)
            its = oem_iterations if oem_iterations is not None else max(max_iterations, OEM_MIN_ITERATIONS)
            res = output_error(problem, OEMOptions(max_iterations=its, tolerance=tolerance))
    texts = tuple(dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, ToolkitWarning)))
    return Estimate(res, problem, texts)
