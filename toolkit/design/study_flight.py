"""One Monte Carlo flight of a study plant: the study's ``experiment.fly`` for its single maneuver, with the
integration settings of the plant, and the estimation of the one model (no report objects, no validation).

``fly`` draws exactly the seeds of ``toolkit.study.experiment.fly`` (one child of the run's SeedSequence for the one
maneuver, spawned into the JSBSim turbulence seed and the sensor Generator), so with the study's own integration
rate (``integration_hz=None``) a record is bit-identical to the study's. A lower rate and other JSBSim integrators
(``FlightSettings``) trade simulator integration error for speed: docs/inputs.md, "Monte Carlo speed".
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolkit.errors import InputError, ToolkitError
from toolkit.study import experiment as ex
from toolkit.study import stages
from toolkit.study.estimate import estimate
from toolkit.study.priors import PriorSpec

# Where a comparison run's a priori values sit (``comparison_priors``): the study's prediction, the simulator truth
# with a per-run draw of the prior's own σ, or no a priori information at all.
PRIOR_SOURCES = ("prediction", "truth", "none")
# Spawn-key word of a run's prior draw ("PR"), apart from the flight's children (its SeedSequence spawns 1 per
# maneuver), so the draw changes neither the turbulence nor the sensor noise of the run.
PRIOR_STREAM = 0x5052


@dataclass(frozen=True)
class FlightSettings:
    """How JSBSim flies a Monte Carlo run. ``integration_hz`` None: the study's rate
    (``study.stages.integration_rate``, 4800 Hz for the trainer); else a multiple of the sensor rate.
    ``integrators``: JSBSim integration methods ``((kind, method), ...)`` (``toolkit.simulate.run``)."""

    integration_hz: float | None = None
    integrators: tuple[tuple[str, str], ...] = ()

    def rate(self, spec: Any, trim: Any) -> float:
        if self.integration_hz is None:
            return stages.integration_rate(trim.rate_hz, spec.sensor_rate_hz)
        ratio = self.integration_hz / spec.sensor_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise InputError(f"plant.integration_hz {self.integration_hz:g} must be a multiple of the sensor rate "
                             f"{spec.sensor_rate_hz:g} Hz (the input steps lie on the sensor grid)")
        return float(self.integration_hz)


# Lower bound of a free process-noise entry in the linear filter error, relative to its start value: its analytic
# sensitivity ∂(FFᵀ)/∂F = 2F vanishes on F = 0, which makes the information matrix singular once a Gauss-Newton
# step puts F on a zero bound (the nonlinear filter error's finite differences do not have this).
F_FLOOR = 1e-3


def _noise_floor(noise: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for state, entry in noise.items():
        e = dict(entry) if isinstance(entry, Mapping) else {"start": float(entry)}
        if e.get("free", True) and e.get("start", 0.0) > 0:
            e["lower"] = max(float(e.get("lower", 0.0)), F_FLOOR * float(e["start"]))
        out[state] = e
    return out


@functools.lru_cache(maxsize=8)
def _delays(suite: str) -> tuple[tuple[str, stages.Acquisition], ...]:
    return tuple(stages.channel_delays(suite).items())


def fly(spec: Any, ctx: Any, seed: int | np.random.SeedSequence, settings: FlightSettings) -> Any:
    """Simulate and measure the spec's single maneuver for one seed: an ``experiment.FlightRecord``."""
    if len(spec.maneuvers) != 1:
        raise InputError(f"a Monte Carlo flight has one maneuver, the spec has {len(spec.maneuvers)}")
    m = spec.maneuvers[0]
    return ex.fly_maneuver(spec, ctx, m, ex.maneuver_seeds(seed, 1)[0], dict(_delays(spec.sensor_suite)),
                           settings.rate(spec, ctx.trims[m.condition]), dict(settings.integrators) or None)


def comparison_priors(structure: Any, prediction: Mapping[str, float], truth: Mapping[str, float], source: str,
                      seed: np.random.SeedSequence) -> Any:
    """The structure with the a priori information of one comparison run.

    ``source`` "prediction": the study's own (the spec's ``[models.priors]`` at the DATCOM-style prediction);
    "none": no a priori information; "truth": every prior keeps the σ the study gives it (resolved at the
    prediction), and its value is the simulator truth plus one draw of that σ from the run's own stream
    (``PRIOR_STREAM``). A prior is information from outside the flight with a stated σ: drawn about the truth it is
    the consistent a priori information of that σ (the ensemble of runs is unbiased and scatters as the a posteriori
    bound, data and prior together, Jategaonkar 2015, Sect. 4.17), so the comparison scores the input, not how far
    the prediction missed (docs/inputs.md, "The trainer's longitudinal biases"). A parameter without a truth keeps its
    prediction prior."""
    if source not in PRIOR_SOURCES:
        raise InputError(f"priors '{source}' is not one of {', '.join(PRIOR_SOURCES)}")
    if source == "prediction":
        return structure
    if source == "none":
        return structure.with_priors(())
    resolved = structure.prior_values(prediction)
    rng = np.random.default_rng(np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, PRIOR_STREAM)))
    specs = []
    for p in structure.a_priori():  # the spec's order: one draw per prior, whatever the truth holds
        xi = float(rng.standard_normal())
        if p.name in resolved and p.name in truth:
            sd = resolved[p.name][1]
            specs.append(PriorSpec(p.name, "value", value=float(truth[p.name]) + sd * xi, std=sd))
        else:
            specs.append(p)
    return structure.with_priors(tuple(specs))


@dataclass(frozen=True)
class EstimationSettings:
    """How a Monte Carlo run estimates. FE starts from the study's equation-error values, or from the simulator truth
    (``start = "truth"``: the design Monte Carlo's standard practice, Morelli & Klein 2016, Sec. 9.5 — it scores the
    information of the input, not the start-value procedure, and saves the iterations from a distant start; the
    start-value procedure is the study's, scored there). Output error, the contrast, may start from the truth ×
    ``oem_start_factor`` (``oem_start = "truth"``) with at most ``oem_iterations`` iterations (None: the study's
    max(max_iterations, 30)): its bias in turbulence is what the comparison shows, not its convergence from a poor
    start. ``start = "truth"`` starts both methods from the truth itself (and skips the equation error)."""

    oem_start: str = "eem"  # "eem" | "truth"
    oem_start_factor: float = 0.9
    oem_iterations: int | None = None
    kernel: str = "numpy"  # "numba": the nonlinear FE's filter passes compiled (toolkit.design.kernels)
    fem_formulation: str | None = None  # None: the structure's; else FEMOptions.formulation (e.g. "ekf")
    start: str = "eem"  # "eem": the study's start values; "truth": FE and OE from the simulator truth


def identify(spec: Any, ctx: Any, record: Any, methods: Sequence[str], structure: Any, model: Any = None,
             settings: EstimationSettings | None = None, truth: Mapping[str, float] | None = None) -> dict[str, Any]:
    """Equation-error start values, then each method on the one model: {method: EstimationResult | error text}.

    ``model``: the model to estimate (default ``structure.model``, the study's; a linear one from
    ``toolkit.design.linearised`` is estimated by the linear filter error). With the defaults this is
    ``experiment.identify`` for the one model, without its validation report.
    """
    opt = settings or EstimationSettings()
    m = structure.model if model is None else model
    model_spec = spec.models[0]
    trim = ctx.trims[spec.maneuver(model_spec.maneuvers[0]).condition]
    notes: list[str] = []
    out: dict[str, Any] = {}
    try:
        est = [structure.segment(record, trim, spec.estimation.input_rule)]
    except ToolkitError as exc:
        return {k: f"{type(exc).__name__}: {exc}" for k in methods}
    if opt.start == "truth":
        if truth is None:
            raise InputError("start = 'truth' needs the truth")
        starts = {**structure.start_values(ctx.prediction), **{n: float(v) for n, v in truth.items()
                                                                  if n in m.parameters and v != 0.0}}
        if any(v == 0.0 for n, v in truth.items() if n in m.parameters):
            # a derivative the simulator does not have (the c172p's Yδa = 0): the estimators' relative
            # perturbation step is zero there, so it starts from the study's own start value instead
            eem = ex.structure_starts(structure, est, [(record, trim)], ctx, spec, notes)
            starts.update({n: eem[n] for n, v in truth.items() if n in m.parameters and v == 0.0 and n in eem})
    else:
        starts = ex.structure_starts(structure, est, [(record, trim)], ctx, spec, notes)
    e = spec.estimation
    compiled: Callable[..., Any] | None = None
    if m.linear is None and opt.kernel == "numba":
        from toolkit.design.kernels import filter_error_compiled as compiled
    for method in methods:
        s = dict(starts)
        if method == "oem" and opt.oem_start == "truth":
            if truth is None:
                raise InputError("oem_start = 'truth' needs the truth")
            s.update({n: opt.oem_start_factor * float(v) for n, v in truth.items() if n in s})
        noise = None if m.linear is None else _noise_floor(structure.process_noise)
        try:
            res = estimate(structure, est, s, method, e.max_iterations, e.tolerance, ctx.prediction, model=m,
                           process_noise=noise, fem_formulation=opt.fem_formulation,
                           oem_iterations=opt.oem_iterations, nonlinear_fem=compiled,
                           fd_band_hz=e.fd_band_hz, fd_residual=e.fd_residual).result
        except (ToolkitError, ArithmeticError, np.linalg.LinAlgError) as exc:
            out[method] = f"estimation failed ({type(exc).__name__}: {exc})"
            continue
        if not math.isfinite(res.cost):  # as experiment.identify: kept, marked not converged
            res = replace(res, converged=False, stop_reason=f"cost is not finite ({res.stop_reason})")
        out[method] = res
    return out
