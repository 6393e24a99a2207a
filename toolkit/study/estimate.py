"""The one estimation path of the study layer: a model structure's segments, start values and one method in, an
``EstimationResult`` out. The study (``experiment.identify``), the Monte Carlo plant (``design.study_flight``) and
anything else that estimates a study structure call ``estimate``.

Filter error (``fem``): the structure's process noise and FEMOptions (``Structure.fem_options``), the linear code
path when the model has a linear form, the inputs of ``Structure.sensed`` as states with their readings as outputs
(``toolkit.study.surface_states``); output error (``oem``): at least 30 iterations (the spec's
``max_iterations`` when larger). Frequency domain (``fd-oem``, ``fd-eem``; docs/frequency.md): the same problem
without process noise on the band ``fd_band_hz``; a nonlinear structure is linearised about the mean of its
measured states and inputs. A priori information from ``prior`` (the prediction) as the structure states it.
"""

from __future__ import annotations

import re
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
from toolkit.estimation.accel import jit
from toolkit.estimation.frequency import (
    DEFAULT_BAND_HZ,
    FDOptions,
    fourier_regression,
    frequency_output_error,
    model_part,
)
from toolkit.study import surface_states
from toolkit.study.registry import Structure

METHODS = ("fem", "oem", "fd-oem", "fd-eem")
FD_METHODS = ("fd-oem", "fd-eem")
FD_OFFSETS = ("bx_", "by_", "b_")  # bias prefixes of the study structures
TRIM_LEVEL = re.compile(r"C[A-Za-z]{1,2}0")  # CD0, CL0, Cm0, CY0, Cl0, Cn0
OEM_MIN_ITERATIONS = 30  # output error from equation-error starts needs more steps than the spec's FE budget


def zero_frequency(names: Sequence[str]) -> tuple[str, ...]:
    """The parameters that act only at zero frequency, held at their start values in the frequency domain: biases
    (``bx_``, ``by_``, ``b_``) and the trim-level coefficients (CD0, CL0, Cm0, ...). Off the zero frequency they
    have no response; a linearised model's Jacobians still move with them (the point of linearisation), which makes
    them collinear with the derivatives (measured on the trainer study: by_ay, by_r ran to ±1.3e9 together)."""
    return tuple(n for n in names if n.startswith(FD_OFFSETS) or TRIM_LEVEL.fullmatch(n))


def method_label(method: str) -> str:
    """The study's name of an estimator's method: "fem-linear" is the filter error "fem"; "fd-oem", "fd-eem" stay."""
    return method if method in FD_METHODS else method.split("-")[0]


@dataclass(frozen=True)
class Estimate:
    result: EstimationResult
    problem: Problem
    warnings: tuple[str, ...] = ()  # the estimator's own ToolkitWarnings, as text


def estimate(structure: Structure, segments: Sequence[Maneuver], starts: Mapping[str, float], method: str,
             max_iterations: int, tolerance: float, prior: Mapping[str, float] | None = None, *,
             model: Any = None, process_noise: Mapping[str, Any] | None = None, fem_formulation: str | None = None,
             oem_iterations: int | None = None, nonlinear_fem: Callable[..., EstimationResult] | None = None,
             fd_band_hz: tuple[float, float] | None = None, fd_residual: str = "white") -> Estimate:
    """One method on a structure's segments from ``starts``.

    ``model``: the model to estimate (default ``structure.model``; e.g. a linearised one, whose parameters are a
    subset); ``process_noise``: replaces the structure's; ``fem_formulation``: replaces the structure's
    FEMOptions.formulation; ``oem_iterations``: replaces the output-error budget; ``nonlinear_fem``: replaces the
    nonlinear filter error (a compiled kernel with the same signature); ``fd_band_hz``: the frequency-domain
    methods' band (default ``DEFAULT_BAND_HZ``); ``fd_residual``: fd-oem's residual spectrum ("white", "process").
    """
    if method not in METHODS:
        raise ValueError(f"method '{method}' is not one of {', '.join(METHODS)}")
    m = structure.model if model is None else model
    table = structure.parameter_table(starts, prior)
    table = {n: table[n] for n in m.parameters}
    samples = sum(int(s.time.size) for s in segments)  # numba for the problem as a whole (accel.jit.for_problem)
    with warnings.catch_warnings(record=True) as caught, jit.for_problem(samples):
        warnings.simplefilter("always")
        if method == "fem":
            noise = structure.process_noise if process_noise is None else process_noise
            if m is structure.model:  # noisy readings as measurements (Structure.sensed, surface_states)
                m, segments, noise = surface_states.for_filter_error(structure, segments, noise)
            problem = build_problem(m, list(segments), table, process_noise=noise)
            form = {"formulation": fem_formulation} if fem_formulation else {}
            opts = FEMOptions(max_iterations=max_iterations, tolerance=tolerance, **{**structure.fem_options, **form})
            fe = filter_error_linear if m.linear is not None else (nonlinear_fem or filter_error)
            res = fe(problem, opts)
        elif method in FD_METHODS:
            problem = build_problem(m, list(segments), table)
            fd = FDOptions(band_hz=fd_band_hz or DEFAULT_BAND_HZ, fixed=zero_frequency(m.parameters),
                           residual=fd_residual, max_iterations=max(max_iterations, OEM_MIN_ITERATIONS))
            full = (frequency_output_error if method == "fd-oem" else fourier_regression)(problem, fd)
            res = model_part(full, problem.without_noise().names)  # the study's layout: no tau_, dx_ entries
        else:
            problem = build_problem(m, list(segments), table)
            its = oem_iterations if oem_iterations is not None else max(max_iterations, OEM_MIN_ITERATIONS)
            res = output_error(problem, OEMOptions(max_iterations=its, tolerance=tolerance))
    texts = tuple(dict.fromkeys(str(w.message) for w in caught if issubclass(w.category, ToolkitWarning)))
    return Estimate(res, problem, texts)
