"""One synthetic experiment: fly every maneuver of a study in the simulator, measure it, identify the models.

``prepare(spec)`` does the deterministic part once (trim, prediction, truth, input designs): a picklable
``StudyContext``. ``run_experiment(spec, seed, context=...)`` is one rehearsal flight for one seed: simulate
(turbulence seeded) → sensors (own numpy Generator) → equation error for start values → filter error and output
error per model structure, maneuvers estimated jointly → Fits and validation records. The study (``pipeline``)
and the Monte Carlo comparison (``design``) both call it; a Monte Carlo run is a study run with another seed.

Seeds: the master seed (an int or a SeedSequence) spawns one child per maneuver, in spec order; each child gives
the JSBSim turbulence seed and the sensor Generator, so a maneuver's data do not depend on the other maneuvers.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError, ToolkitWarning
from toolkit.estimation import (
    EEMOptions,
    EstimationResult,
    Maneuver,
    build_problem,
    equation_error,
    validation,
)
from toolkit.estimation.simulate import simulate_outputs
from toolkit.study import catalog, stages, surface_states
from toolkit.study.engine import ENGINE_PARAMETERS
from toolkit.study.estimate import estimate, method_label
from toolkit.study.records import FlightRecord
from toolkit.study.registry import Structure
from toolkit.study.scoring import Fit, ValidationRecord
from toolkit.study.spec import ModelSpec, StudySpec

Progress = Callable[[str], None]


@dataclass(frozen=True)
class StudyContext:
    """The deterministic part of a study: trim points, truth, prediction, modes and the designed inputs."""

    trims: Mapping[str, Any]  # condition name -> simulate.TrimPoint
    truth: Mapping[str, float]  # condition-0 truth, non-dimensional and dimensional names
    prediction: Mapping[str, float]
    modes: tuple[Any, ...]  # report.content.Mode-like: name, omega_n, zeta, source
    designs: Mapping[str, Any]  # maneuver name -> inputs.InputDesign (one repeat, perturbation from trim)
    timing: Mapping[str, tuple[float, float, str]]  # maneuver -> (step_s, omega_n, rule text)
    notes: tuple[str, ...] = ()
    truth_modes: tuple[Any, ...] = ()  # modes of the simulator truth's linear model (report only)


@dataclass(frozen=True)
class ExperimentResult:
    records: Mapping[str, FlightRecord]
    results: Mapping[tuple[str, str], EstimationResult]  # (model, method) -> result
    fits: tuple[Fit, ...]
    validations: tuple[ValidationRecord, ...]
    starts: Mapping[str, Mapping[str, float]]  # model -> start values used
    notes: tuple[str, ...] = field(default=())
    # (model, method) -> estimation.validation.ValidationReport: proof of match open loop and through the filter,
    # residual whiteness, coloured-residual bounds, identified modes vs truth and prediction, expected signs
    checks: Mapping[tuple[str, str], Any] = field(default_factory=dict)
    # model -> structure_check.StructureCheck, for models with candidates (the winner is the model estimated)
    structure_checks: Mapping[str, Any] = field(default_factory=dict)


def maneuver_seeds(seed: int | np.random.SeedSequence, n: int) -> list[np.random.SeedSequence]:
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return root.spawn(n)


def prepare(spec: StudySpec, progress: Progress | None = None) -> StudyContext:
    """Trim every condition, predict, compute the truth, design every maneuver (no random draw here)."""
    say = progress or (lambda _m: None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToolkitWarning)
        trims = {c.name: stages.trim(spec.aircraft, c) for c in spec.conditions}
        say("trim")
        first = trims[spec.conditions[0].name]
        prediction, modes, pnotes = stages.predict(spec.aircraft, first)
        say("prediction")
        truth, truth_modes = stages.truth(spec.aircraft, first)
        say("truth")
        designs, timing = {}, {}
        for m in spec.maneuvers:
            designs[m.name], timing[m.name] = stages.design(m, modes, spec.sensor_rate_hz)
        say("input design")
    notes = pnotes + _toolkit_warnings(caught, "preparation")
    act = stages.actuator_note(spec, first)
    notes += [act] if act else []
    return StudyContext(trims, truth, prediction, tuple(modes), designs, timing, tuple(notes), tuple(truth_modes))


def fly(spec: StudySpec, ctx: StudyContext, seed: int | np.random.SeedSequence) -> dict[str, FlightRecord]:
    """Simulate and measure every maneuver (repeats included) for one master seed."""
    delays = stages.channel_delays(spec.sensor_suite)
    return {m.name: fly_maneuver(spec, ctx, m, ss, delays)
            for m, ss in zip(spec.maneuvers, maneuver_seeds(seed, len(spec.maneuvers)), strict=True)}


def fly_maneuver(spec: StudySpec, ctx: StudyContext, m: Any, ss: np.random.SeedSequence,
                 delays: Mapping[str, float | stages.Acquisition], rate_hz: float | None = None,
                 integrators: Mapping[str, str] | None = None) -> FlightRecord:
    """One maneuver for its child seed ``ss``: the JSBSim turbulence seed and the sensor Generator spawned from it,
    simulate, measure, align. ``rate_hz``/``integrators``: as ``study.stages.simulate`` (the Monte Carlo plant)."""
    turb_seed, sensor_ss = ss.spawn(2)
    jsb_seed = int(turb_seed.generate_state(1, np.uint32)[0] & 0x7FFFFFFF)
    rng = np.random.default_rng(sensor_ss)
    true = stages.simulate(spec, ctx.trims[m.condition], ctx.designs[m.name], m, jsb_seed, rate_hz, integrators)
    measured = stages.measure(spec, true, rng)
    lags, limits = stages.servo_model(_servo_lags(spec.sensor_suite), true.meta.get("actuator"))
    aligned = stages.surfaces_from_commands(stages.align(measured, delays), lags, limits)
    aligned = stages.matched_surfaces(aligned, lags, delays)
    return FlightRecord(m.name, true, measured, {"turbulence": jsb_seed}, aligned)


@functools.lru_cache(maxsize=8)
def _servo_lag_items(suite: str) -> tuple[tuple[str, float], ...]:
    return tuple(stages.servo_lags(suite).items())


def _servo_lags(suite: str) -> dict[str, float]:
    """The suite's logged servo commands and their servo lag (the surfaces are reconstructed through it)."""
    return dict(_servo_lag_items(suite))


def _estimate(structure: Structure, mans: list[Maneuver], starts: Mapping[str, float], method: str,
              spec: StudySpec, notes: list[str], prior: Mapping[str, float] | None = None,
              process_noise: Mapping[str, Any] | None = None) -> tuple[EstimationResult, Any]:
    est = spec.estimation
    out = estimate(structure, mans, starts, method, est.max_iterations, est.tolerance, prior,
                   process_noise=process_noise, fd_band_hz=est.fd_band_hz, fd_residual=est.fd_residual)
    notes.extend(f"{structure.model.name} {method}: {w}" for w in out.warnings)
    return out.result, out.problem


def _toolkit_warnings(caught: list, label: str) -> list[str]:
    """Our own warnings become report notes; numpy's floating-point chatter from rejected trial steps does not."""
    return list(dict.fromkeys(f"{label}: {w.message}" for w in caught if issubclass(w.category, ToolkitWarning)))


def start_values(structure: Structure, mans: list[Maneuver], ctx: StudyContext, spec: StudySpec,
                 notes: list[str]) -> dict[str, float]:
    """Equation error from the prediction's start values (falls back to the prediction if it cannot run)."""
    base = structure.start_values(ctx.prediction)
    if spec.estimation.start == "prediction":
        return base
    try:
        problem = build_problem(structure.model, mans, structure.parameter_table(base))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = equation_error(problem, EEMOptions())
        notes.extend(_toolkit_warnings(caught, f"{structure.model.name} eem"))
    except ToolkitError as exc:
        notes.append(f"{structure.model.name}: equation error failed ({exc}); start values from the prediction")
        return base
    out = dict(base)
    for name in structure.model.parameters:
        if name in structure.fixed:
            continue
        v = res.value(name)
        if math.isfinite(v) and structure.plausible(name, v, base.get(name)):
            out[name] = v
    return out


def structure_starts(structure: Structure, est: list[Maneuver], flights: list[tuple[FlightRecord, Any]],
                     ctx: StudyContext, spec: StudySpec, notes: list[str]) -> dict[str, float]:
    """Start values of a structure on its estimation segments ``est`` (from the ``flights``: record, trim). A
    structure with unmeasured states takes the equation error of its ``start_with`` (every state measured)."""
    first = structure.start_with
    if first is None:
        return start_values(structure, est, ctx, spec, notes)
    rule = spec.estimation.input_rule
    eem = start_values(first, [first.segment(rec, trim, rule) for rec, trim in flights], ctx, spec, notes)
    return {**structure.start_values(ctx.prediction), **{n: v for n, v in eem.items()
                                                          if n in structure.model.parameters}}


def to_fit(model: ModelSpec, structure: Structure, res: EstimationResult, problem: Any,
           starts: Mapping[str, float]) -> Fit:
    """The report's view of an estimation result (free parameters only)."""
    free = np.flatnonzero(res.free)
    names = tuple(res.names[i] for i in free)
    lengths = [t.size for t in res.time]
    edges = np.concatenate([[0], np.cumsum(lengths)])
    segments = tuple((n, int(a), int(b)) for n, a, b in zip(res.maneuver_names, edges[:-1], edges[1:], strict=True))
    m = problem.model  # the structure's, or the filter error's with sensed surfaces as states (surface_states)
    aero = [n for n in structure.fixed if n not in ENGINE_PARAMETERS]  # the engine's: toolkit.study.engine
    engine = [n for n in structure.fixed if n in ENGINE_PARAMETERS]
    return Fit(
        model=model.name, structure=model.structure, method=method_label(res.method), converged=res.converged,
        reason=res.stop_reason, iterations=res.iterations, cost=res.cost, names=names, values=res.values[free],
        std=res.std[free], correlation=res.correlation, param_history=res.history_values[:, free],
        cost_history=res.history_cost, time=np.concatenate(res.time), output_names=m.outputs,
        output_units=tuple(structure.display_units.get(n, m.units.get(n, "-")) for n in m.outputs),
        measured=np.vstack(res.measured), estimated=np.vstack(res.outputs), input_names=m.inputs,
        input_units=tuple(structure.display_units.get(n, m.units.get(n, "-")) for n in m.inputs),
        inputs=np.vstack([mm.u for mm in problem.maneuvers]), segments=segments,
        settings={"estimator": res.method, **{k: v for k, v in res.settings.items() if _scalar(v)},
                  **({"a priori": "; ".join(f"{p.name} ({p.describe()})" for p in structure.a_priori())}
                     if structure.a_priori() else {}),
                  **({"held at the prediction": ", ".join(aero)} if aero else {}),
                  **({"engine model, held (not identified)": ", ".join(engine)} if engine else {})},
        start_values=dict(starts),
    )


def _scalar(v: Any) -> bool:
    return isinstance(v, int | float | str | bool) or v is None


def validate(model: ModelSpec, structure: Structure, res: EstimationResult, mans: list[Maneuver]) -> list:
    """Open-loop proof of match of the identified model on maneuvers not used for estimation."""
    theta = np.array([res.value(n) for n in structure.model.parameters])
    out = []
    for man in mans:
        y = simulate_outputs(structure.model, man.time, man.u, man.x0[None], theta[None], man.u_mid)[0]
        out.append(ValidationRecord(model.name, method_label(res.method), man.name, man.time,
                                    structure.model.outputs,
                                    tuple(structure.model.units.get(n, "-") for n in structure.model.outputs),
                                    man.z, np.asarray(y)))
    return out


def warm_starts(structure: Structure, ctx: StudyContext, warm: Mapping[str, float]
                ) -> tuple[dict[str, float], dict[str, Any]]:
    """Start values and process-noise table of a warm start: the model parameters and the free F_ entries of
    ``warm`` (a converged estimate of the same structure, ``monte_carlo.warm_starts``) over the prediction's
    start values and the structure's process-noise starts (issue 20: a Monte Carlo run starts where the study
    flight converged; docs/study.md, "Cost of the Monte Carlo", measures that it ends where a cold start ends)."""
    starts = {**structure.start_values(ctx.prediction),
              **{n: float(v) for n, v in warm.items() if n in structure.model.parameters}}
    noise: dict[str, Any] = {}
    for key, entry in structure.process_noise.items():
        name = key if key.startswith("F_") else f"F_{key}"
        if name in warm and isinstance(entry, Mapping) and entry.get("free", True):
            entry = {**entry, "start": float(warm[name])}
        elif name in warm and not isinstance(entry, Mapping):
            entry = float(warm[name])
        noise[key] = entry
    noise.update(surface_states.warm_noise(structure.sensed, warm))  # the filter error's surface chains (F ≥ 0)
    return starts, noise


def identify(spec: StudySpec, ctx: StudyContext, records: Mapping[str, FlightRecord],
             progress: Progress | None = None, methods: tuple[str, ...] | None = None,
             checks: bool = True, warm: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None,
             ) -> ExperimentResult:
    """Start values, filter error and output error for every model structure of the spec (``methods`` restricts
    the spec's methods, e.g. ``("fem",)`` for a quick Monte Carlo; ``checks = False`` skips the validation
    reports and the validation maneuvers' proof of match, which a Monte Carlo run does not read). ``warm``: per
    model and method the free parameters of a converged estimate to start from (``warm_starts``) instead of the
    equation error; a model or method without one starts cold."""
    say = progress or (lambda _m: None)
    results, fits, vals, starts_all = {}, [], [], {}
    reports: dict[tuple[str, str], Any] = {}
    notes: list[str] = []
    structure_checks: dict[str, Any] = {}
    for model in spec.models:
        if model.candidates and checks:  # the model-structure check picks the structure estimated below
            model = _checked_structure(spec, ctx, records, model, structure_checks, say)
        trim = ctx.trims[spec.maneuver(model.maneuvers[0]).condition]
        first = records[spec.estimation_maneuvers(model)[0].name]
        try:
            scenario = spec.scenario(spec.maneuver(model.maneuvers[0]).condition)
            structure = catalog.build(model.structure, trim, scenario, tuple(first.measured.names)
                                      ).with_priors(model.priors)
            rule = spec.estimation.input_rule
            est = [structure.segment(records[m.name], ctx.trims[m.condition], rule)
                   for m in spec.estimation_maneuvers(model)]
            val = [structure.segment(records[m.name], ctx.trims[m.condition], rule)
                   for m in spec.validation_maneuvers(model)]
        except ToolkitError as exc:
            notes.append(f"model '{model.name}' ({model.structure}) not estimated: {exc}")
            say(f"{model.name}: SKIPPED ({exc})")
            continue
        run_methods = [m for m in model.methods if methods is None or m in methods]
        hot = (warm or {}).get(model.name, {})
        cold: dict[str, float] | None = None
        if not all(m in hot for m in run_methods):
            cold = structure_starts(structure, est, [(records[m.name], ctx.trims[m.condition])
                                                     for m in spec.estimation_maneuvers(model)], ctx, spec, notes)
            starts_all[model.name] = cold
        for method in run_methods:
            starts, noise = warm_starts(structure, ctx, hot[method]) if method in hot else (cold, None)
            assert starts is not None
            starts_all.setdefault(model.name, starts)
            try:
                res, problem = _estimate(structure, est, starts, method, spec, notes, ctx.prediction, noise)
            except (ToolkitError, ArithmeticError, np.linalg.LinAlgError) as exc:
                notes.append(f"{model.name} {method}: estimation failed ({type(exc).__name__}: {exc})")
                say(f"{model.name} {method}: FAILED ({exc})")
                continue
            if not math.isfinite(res.cost):
                res = replace(res, converged=False, stop_reason=f"cost is not finite ({res.stop_reason})")
            results[(model.name, method)] = res
            fits.append(to_fit(model, structure, res, problem, starts))
            if not checks:
                say(f"{model.name} {method}: {'converged' if res.converged else 'NOT converged'}")
                continue
            vals.extend(validate(model, structure, res, val))
            report = _check(res, problem, val, trim, ctx, f"{model.name} {method}", notes, structure)
            if report is not None:
                reports[(model.name, method)] = report
            say(f"{model.name} {method}: {'converged' if res.converged else 'NOT converged'} in "
                f"{res.iterations} iterations")
    return ExperimentResult(dict(records), results, tuple(fits), tuple(vals), starts_all, tuple(notes), reports,
                            structure_checks)


def check_structures(spec: StudySpec, ctx: StudyContext, records: Mapping[str, FlightRecord], model: ModelSpec,
                     candidates: tuple[str, ...], method: str = "fem") -> Any:
    """The model-structure check (``toolkit.study.structure_check``) of ``candidates`` on the flight ``records``."""
    from toolkit.study import structure_check

    return structure_check.check_structures(spec, ctx, records, model, candidates, method,
                                            structure_starts=structure_starts, validate=validate)


def _checked_structure(spec: StudySpec, ctx: StudyContext, records: Mapping[str, FlightRecord], model: ModelSpec,
                       out: dict[str, Any], say: Progress) -> ModelSpec:
    """The model with the structure check's winner (toolkit.study.structure_check); the check kept in ``out``."""
    names = tuple(dict.fromkeys((model.structure, *model.candidates)))
    check = check_structures(spec, ctx, records, model, names, "fem" if "fem" in model.methods else model.methods[0])
    out[model.name] = check
    say(f"{model.name}: structure check of {', '.join(names)}: {check.winner or 'none estimated'}")
    return replace(model, structure=check.winner) if check.winner else model


def _check(res: EstimationResult, problem: Any, val: list[Maneuver], trim: Any, ctx: StudyContext, label: str,
           notes: list[str], structure: Structure | None = None) -> Any:
    """Validation report of one estimate (issue 8); a failure becomes a note, never a lost study. A filter-error
    estimate with sensed surfaces as states is validated on the structure's plain model (``surface_states``)."""
    t = {"V": trim.state["V"], "alpha": trim.state["alpha"], "theta": trim.state["theta"]}
    try:
        if structure is not None and surface_states.sensed_inputs(problem.model):
            res, problem = (surface_states.plain_result(res, structure.model),
                            surface_states.plain_problem(res, problem, structure))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ToolkitWarning)
            return validation.validate(res, problem, val, trim=t,
                                       reference_modes=tuple(ctx.modes) + tuple(ctx.truth_modes))
    except (ToolkitError, ArithmeticError, np.linalg.LinAlgError, ValueError) as exc:
        notes.append(f"{label}: validation failed ({type(exc).__name__}: {exc})")
        return None


def run_experiment(spec: StudySpec, seed: int | np.random.SeedSequence, *, context: StudyContext | None = None,
                   progress: Progress | None = None, methods: tuple[str, ...] | None = None,
                   checks: bool = True, warm: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None,
                   ) -> ExperimentResult:
    """One rehearsal flight for ``seed``: simulate → sensors → estimate. ``context`` from ``prepare(spec)``;
    ``methods`` restricts the estimators (default: each model's ``methods`` in the spec); ``checks``, ``warm``: as
    ``identify``."""
    ctx = context or prepare(spec, progress)
    records = fly(spec, ctx, seed)
    if progress:
        progress("simulate + sensors")
    return identify(spec, ctx, records, progress, methods, checks, warm)
