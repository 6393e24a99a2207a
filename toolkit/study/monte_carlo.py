"""The study's Monte Carlo: the rehearsal flown ``[monte_carlo] runs`` times per data system, summarised per
derivative by ``toolkit.study.mc_stats``. The runs go through ``map_runs`` (a list of ``run_task`` parameters in,
their results out, in order): in this process by default, on the Monte Carlo runner's worker pool with
``toolkit.design.study_mc.pooled`` (what ``python -m toolkit study`` passes).

Run ``i`` flies with ``SeedSequence([master, MC_STREAM, i])`` whatever the data system: the suites compared see
the same turbulence and the same inputs (common random numbers), so their difference is the data system's. The
planned suite is the spec's ``[sensors] suite``; ``[sensors] compare`` names the others (the ideal data system,
or a changed logging set-up), each flown as the spec with only the suite replaced. Each run estimates with every
method of every model, without the validation report (the single study flight carries it).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.study import experiment
from toolkit.study.mc_stats import estimate_stats
from toolkit.study.spec import StudySpec, load_study_spec

MC_STREAM = 0x4D43  # spawn-key word of the Monte Carlo runs ("MC"), apart from the study's own children
NUISANCE = ("F_", "bx_", "by_")  # process noise and biases: no simulator truth to score them against


def suites_of(spec: StudySpec) -> tuple[str, ...]:
    """The planned data system first, then the ``[sensors] compare`` suites (no repeats)."""
    compare = tuple((spec.raw.get("sensors") or {}).get("compare", ()) or ())
    return tuple(dict.fromkeys((spec.sensor_suite, *compare)))


def with_suite(spec: StudySpec, suite: str) -> StudySpec:
    """The spec with only its sensor suite replaced (validated as the spec is)."""
    if suite == spec.sensor_suite:
        return spec
    return spec.with_overrides(spec.models[0].name, sensors=suite)


def as_flown(spec: StudySpec, structures: Mapping[str, str], amplitudes: Mapping[str, float]) -> StudySpec:
    """The spec as the study flew and estimated it: each model's structure the model-structure check's winner (no
    candidates left to check again) and each maneuver's amplitude the one the amplitude check chose [rad]."""
    from dataclasses import replace

    models = tuple(replace(m, structure=structures[m.name], candidates=()) if m.name in structures else m
                   for m in spec.models)
    mans = tuple(replace(m, amplitude_rad=amplitudes[m.name]) if m.name in amplitudes else m for m in spec.maneuvers)
    return replace(spec, models=models, maneuvers=mans)


@functools.lru_cache(maxsize=4)
def _prepared(path: str, sha256: str, suite: str, structures: tuple[tuple[str, str], ...] = (),
              amplitudes: tuple[tuple[str, float], ...] = ()) -> tuple[StudySpec, experiment.StudyContext]:
    spec = load_study_spec(path)
    if spec.sha256 != sha256:
        raise ToolkitError(f"{path}: the study spec changed while its Monte Carlo ran (sha256 {spec.sha256[:12]}, "
                           f"started with {sha256[:12]})")
    one = as_flown(with_suite(spec, suite), dict(structures), dict(amplitudes))
    return one, experiment.prepare(one)


def run_task(params: Mapping[str, Any], _seed: np.random.SeedSequence) -> dict[str, Any]:
    """One Monte Carlo flight (runner task): every model and method of the spec with the suite ``params["suite"]``.

    The runner's own seed is not used: the flight's is ``SeedSequence([master, MC_STREAM, run])``, the same for
    every suite."""
    spec, ctx = _prepared(str(params["spec"]), str(params["sha256"]), str(params["suite"]),
                          tuple(sorted(dict(params.get("structures") or {}).items())),
                          tuple(sorted(dict(params.get("amplitudes") or {}).items())))
    seed = np.random.SeedSequence([spec.seed, MC_STREAM, int(params["run"])])
    res = experiment.run_experiment(spec, seed, context=ctx, checks=False, warm=params.get("warm") or None)
    fits = [{"model": f.model, "method": f.method, "converged": bool(f.converged), "names": list(f.names),
             "values": [float(v) for v in f.values], "std": [float(s) for s in f.std]} for f in res.fits]
    return {"fits": fits}


def warm_starts(results: Mapping[tuple[str, str], Any]) -> dict[str, dict[str, dict[str, float]]]:
    """Per model and method the free parameters (system and F_) of the study flight's converged estimates
    (``ExperimentResult.results``): where every Monte Carlo run starts (``experiment.identify``'s ``warm``). A
    method whose study estimate did not converge (or is not finite) is left out: its runs start cold."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for (model, method), res in results.items():
        if not res.converged or not np.all(np.isfinite(res.values)):
            continue
        free = {n: float(v) for n, v, f in zip(res.names, res.values, res.free, strict=True) if f}
        out.setdefault(model, {})[method] = free
    return out


def summarise(results: Sequence[Mapping[str, Any]], truth: Mapping[str, float]) -> list[dict[str, Any]]:
    """Per model, method and derivative: the ``mc_stats`` statistics over the runs against the truth."""
    samples: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    converged: dict[tuple[str, str], int] = {}
    for res in results:
        for fit in res["fits"]:
            key = (fit["model"], fit["method"])
            converged[key] = converged.get(key, 0) + int(fit["converged"])
            for name, v, s in zip(fit["names"], fit["values"], fit["std"], strict=True):
                samples.setdefault((*key, name), []).append((float(v), float(s)))
    rows = []
    for (model, method, name), vals in samples.items():
        t = truth.get(name)
        if t is None or name.startswith(NUISANCE):
            continue
        st = estimate_stats([a for a, _ in vals], [b for _, b in vals], t)
        rows.append({"model": model, "method": method, "name": name, "truth": t, "runs": st.runs,
                     "converged": converged.get((model, method), 0), "mean": st.mean, "bias": st.bias,
                     "std": st.std, "rmse": st.rmse, "mean_crb": st.mean_crb, "std_over_crb": st.std_over_crb,
                     "bias_sigma": st.bias_over_std, "coverage_2sigma": st.coverage_2sigma})
    return rows


MapRuns = Callable[[list[dict[str, Any]]], list[Mapping[str, Any]]]


def serial(params: list[dict[str, Any]]) -> list[Mapping[str, Any]]:
    """The runs one after the other in this process."""
    return [run_task(p, np.random.SeedSequence(0)) for p in params]


def run_params(spec: StudySpec, structures: Mapping[str, str] | None = None,
               warm: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None) -> list[dict[str, Any]]:
    """The ``run_task`` parameters of every Monte Carlo run, the planned suite's runs first (``monte_carlo``)."""
    flown = {"structures": dict(structures or {}),
             "amplitudes": {m.name: float(m.amplitude_rad) for m in spec.maneuvers},
             "warm": {mo: {me: dict(v) for me, v in by.items()} for mo, by in (warm or {}).items()}}
    return [{"spec": str(Path(spec.path).resolve()), "sha256": spec.sha256, "suite": suite, "run": i, **flown}
            for suite in suites_of(spec) for i in range(spec.monte_carlo.runs)]


def summary(spec: StudySpec, ctx: experiment.StudyContext, params: Sequence[Mapping[str, Any]],
            results: Sequence[Mapping[str, Any]], warm: bool = False) -> dict[str, Any]:
    """``monte_carlo``'s result from the runs' ``results`` (in the order of ``params``)."""
    from toolkit.sensors import load_suite

    suites = suites_of(spec)
    by_suite: dict[str, list[Mapping[str, Any]]] = {s: [] for s in suites}
    for p, res in zip(params, results, strict=True):
        by_suite[str(p["suite"])].append(res)
    out_suites = {s: {"description": load_suite(s).description, "rows": summarise(by_suite[s], ctx.truth)}
                  for s in suites}
    return {"runs": spec.monte_carlo.runs, "seeds": f"SeedSequence([master, {MC_STREAM}, run])", "suite": suites[0],
            "starts": "the study flight's converged estimates" if warm else "equation error (cold)",
            "rows": out_suites[suites[0]]["rows"], "suites": out_suites}


def monte_carlo(spec: StudySpec, ctx: experiment.StudyContext, progress: Callable[[str], None] | None = None,
                map_runs: MapRuns | None = None, structures: Mapping[str, str] | None = None,
                warm: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None) -> dict[str, Any]:
    """The study's Monte Carlo for the planned suite and every compared one: ``rows`` (the planned suite's),
    ``suites`` (per suite: its description and rows), the run count and the seeds. ``structures``: per model the
    structure the study estimated (the model-structure check's winner); the runs fly ``spec``'s amplitudes (those
    the amplitude check chose), whatever the spec file says. ``warm``: the study flight's converged estimates
    (``warm_starts``), where every run's estimation starts instead of the equation error (None: cold starts)."""
    say = progress or (lambda _m: None)
    params = run_params(spec, structures, warm)
    suites = suites_of(spec)
    say(f"      Monte Carlo: {spec.monte_carlo.runs} runs x {len(suites)} data system(s) ({', '.join(suites)})")
    t0 = time.perf_counter()
    results = (map_runs or serial)(params)
    say(f"      Monte Carlo: {len(params)} flights in {time.perf_counter() - t0:.1f} s")
    return summary(spec, ctx, params, results, bool(warm))
