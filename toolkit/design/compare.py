"""Input-design comparison: rank designs by Cramér-Rao bounds and by Monte Carlo estimation.

For one plant (aircraft, trim, model structure) and a set of designs under one stated normalization
(``equal_peak_input``, ``equal_energy`` or ``equal_peak_output``, see ``input_design.md`` §4: the ranking
depends on it):

(a) CRB: the output-error Fisher information M = Σ S_kᵀ R⁻¹ S_k along the noise-free simulated response at
    the true parameters (S_k = ∂y_k/∂θ by the estimator's own sensitivities, R the sensor-noise covariance),
    σ_j = √[M⁻¹]_jj (Jategaonkar 2015, Sec. 4.17; Morelli & Klein 2016, Ch. 9).
(b) Monte Carlo: N runs per design with independent turbulence and sensor seeds (run k uses the same seed
    for every design: common random numbers), each estimated with filter error and output error; bias,
    standard deviation and RMSE against the truth, and empirical σ / mean estimator CRB.

Ranking criterion: Σ over the primary parameters of (σ_j/|θ_j|)², σ the CRB (runs = 0) or the filter-error
RMSE (runs > 0); smallest first, with its standard error from the runs and whether each design is distinguishable
from the next (``toolkit.design.ranking``). Every output names its plant (``plant.kind``: "jsbsim", or
"numpy_stand_in" for the screening stand-in). A study spec is compared on JSBSim, one comparison per model
(``toolkit.design.study_compare``).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.design import ranking as rk
from toolkit.design.plants import Plant, plant_from_mapping
from toolkit.design.runner import RunSpec, discard_prestarted, prestart, run_all
from toolkit.design.sequences import MULTISTEP_KINDS, sequential
from toolkit.errors import InputError
from toolkit.estimation import stats
from toolkit.inputs import InputDesign, design_from_mapping, metrics
from toolkit.manifest import build_manifest, spec_hash, write_manifest
from toolkit.study.mc_stats import estimate_stats
from toolkit.units import DEG

NONLINEAR_SCALE_ITERATIONS = 2  # equal_peak_output on a nonlinear plant: excursions agree to < 1 % after two
NORMALIZATIONS = ("equal_peak_input", "equal_energy", "equal_peak_output")
METHODS = ("fem", "oem")  # the default; the frequency-domain methods on request (docs/frequency.md)
ALL_METHODS = (*METHODS, "fd-oem", "fd-eem")
_LABEL = {"fem": "FE", "oem": "OE", "fd-oem": "FD-OE", "fd-eem": "FD-EE"}


@dataclass(frozen=True)
class CompareConfig:
    """A comparison study (the ``[compare]`` table of a study TOML). Angles in rad inside."""

    plant: Mapping[str, Any]
    designs: tuple[Mapping[str, Any], ...]
    normalization: str = "equal_peak_input"
    runs: int = 0
    seed: int = 1
    dt: float = 0.02
    record_s: float = 30.0
    reference_peak_rad: float = 2.0 * DEG
    reference_energy: float | None = None
    reference_output: str = "alpha"
    reference_output_peak_rad: float | None = None
    methods: tuple[str, ...] = METHODS
    primary: tuple[str, ...] = ()
    workers: int = 2
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        where = self.source or "compare"
        if self.normalization not in NORMALIZATIONS:
            raise InputError(f"{where}: normalization '{self.normalization}' is not one of "
                             f"{', '.join(NORMALIZATIONS)}")
        bad = [m for m in self.methods if m not in ALL_METHODS]
        if bad or not self.methods:
            raise InputError(f"{where}: methods must be a non-empty subset of {', '.join(ALL_METHODS)}, got "
                             f"{list(self.methods)}")
        if self.runs < 0 or not self.dt > 0 or not self.record_s > 0 or not self.reference_peak_rad > 0:
            raise InputError(f"{where}: runs ≥ 0, dt_s, record_s and reference_peak_deg > 0 are required")
        if not self.designs:
            raise InputError(f"{where}: no [[compare.designs]] given")
        names = [str(d.get("name", d.get("kind"))) for d in self.designs]
        if len(set(names)) != len(names):
            raise InputError(f"{where}: design names must be unique, got {names}")

    def with_(self, **kw: Any) -> CompareConfig:
        return CompareConfig(**{**asdict(self), **kw})

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("source")
        return json.loads(json.dumps(d, sort_keys=True))

    def run_json(self) -> dict[str, Any]:
        """What one Monte Carlo run depends on: not the run count, the worker count or the normalization
        (its effect, the scale factor, is a run parameter), so a study can be extended or resumed on any
        number of workers."""
        d = self.to_json()
        for k in ("runs", "workers", "normalization"):
            d.pop(k)
        return d

    @property
    def design_names(self) -> list[str]:
        return [str(d.get("name", d.get("kind"))) for d in self.designs]


_TOP_KEYS = {"plant", "designs", "normalization", "runs", "seed", "dt_s", "record_s", "reference_peak_deg",
             "reference_energy", "reference_output", "reference_output_peak_deg", "methods", "primary", "workers"}


def config_from_mapping(table: Mapping[str, Any], source: str = "compare") -> CompareConfig:
    """Validate a ``[compare]`` table (keys in ``_TOP_KEYS``; degrees at this boundary only)."""
    unknown = sorted(set(table) - _TOP_KEYS)
    if unknown:
        raise InputError(f"{source}: unknown key(s) in [compare]: {', '.join(unknown)} "
                         f"(allowed: {', '.join(sorted(_TOP_KEYS))})")
    t = dict(table)
    try:
        return CompareConfig(
            plant=dict(t.get("plant", {"type": "linear_short_period"})),
            designs=tuple(dict(d) for d in t.get("designs", [])),
            normalization=str(t.get("normalization", "equal_peak_input")),
            runs=int(t.get("runs", 0)), seed=int(t.get("seed", 1)), dt=float(t.get("dt_s", 0.02)),
            record_s=float(t.get("record_s", 30.0)),
            reference_peak_rad=float(t.get("reference_peak_deg", 2.0)) * DEG,
            reference_energy=None if t.get("reference_energy") is None else float(t["reference_energy"]),
            reference_output=str(t.get("reference_output", "alpha")),
            reference_output_peak_rad=None if t.get("reference_output_peak_deg") is None
            else float(t["reference_output_peak_deg"]) * DEG,
            methods=tuple(t.get("methods", METHODS)), primary=tuple(t.get("primary", ())),
            workers=int(t.get("workers", 2)), source=source,
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{source}: {exc}") from exc


# ---------------------------------------------------------------------- designs and normalization
def _design_key(cfg: CompareConfig, index: int) -> str:
    """What a design depends on (not the normalization or the run count): the cache key of ``_raw_design``."""
    c = cfg.to_json()
    return json.dumps({"plant": c["plant"], "dt": c["dt"], "reference_peak_rad": c["reference_peak_rad"],
                       "design": c["designs"][index], "index": index}, sort_keys=True)


@functools.lru_cache(maxsize=64)
def _raw_design(key: str) -> InputDesign:
    """The design at its own amplitude (cached per process: phase optimisation is deterministic but slow)."""
    cfg = json.loads(key)
    index = cfg["index"]
    plant = plant_from_mapping(cfg["plant"], cfg["dt"])
    spec = dict(cfg["design"])
    spec.setdefault("name", spec.get("kind"))
    where = f"compare.designs[{index}] '{spec['name']}'"
    if spec.get("kind") == "study":  # the study's own estimation maneuvers, as it flies them
        if not hasattr(plant, "study_design") or set(spec) - {"kind", "name"}:
            raise InputError(f"{where}: kind 'study' (the spec's own maneuvers) needs a study plant and takes only "
                             f"a name")
        return plant.study_design().renamed(spec["name"])
    spec.setdefault("amplitude_rad", cfg["reference_peak_rad"])
    spec.setdefault("surfaces", list(plant.input_names))
    if spec.get("kind") in MULTISTEP_KINDS and len(spec["surfaces"]) > 1:
        return sequential(spec, spec["surfaces"], cfg["dt"], plant.mode_omega, where)  # type: ignore[attr-defined]
    if spec.get("kind") in MULTISTEP_KINDS and "omega_n" not in spec \
            and "step_s" not in spec and "band_hz" not in spec:
        spec["omega_n"] = plant.omega_n()
    if spec.get("kind") in ("multisine", "schroeder") and "band_hz" in spec and "duration_s" in spec:
        from toolkit.design.design_cache import cached  # a pure function of the table: phase optimisation once

        return cached({"design": spec, "dt": cfg["dt"]}, lambda: design_from_mapping(spec, cfg["dt"], where=where))
    return design_from_mapping(spec, cfg["dt"], where=where)


def _padded_input(design: InputDesign, plant: Plant, n: int) -> np.ndarray:
    extra = [s for s in design.surfaces if s not in plant.input_names]
    if extra:
        raise InputError(f"design '{design.name}' moves {', '.join(extra)}; the plant takes "
                         f"{', '.join(plant.input_names)}")
    if design.n > n:
        raise InputError(f"design '{design.name}' lasts {design.duration_s:.2f} s, longer than record_s "
                         f"{(n - 1) * design.dt:.2f} s")
    u = np.zeros((n, len(plant.input_names)))
    for j, s in enumerate(plant.input_names):
        if s in design.signals:
            u[: design.n, j] = design.signals[s]
    return u


@dataclass(frozen=True)
class Prepared:
    """A design at its normalised amplitude on the common record."""

    design: InputDesign
    scale: float
    u: np.ndarray
    output_peak: float


def prepare(cfg: CompareConfig) -> tuple[Plant, list[Prepared]]:
    """Build, pad and normalise every design; returns the plant and the prepared designs."""
    try:
        plant = plant_from_mapping(cfg.plant, cfg.dt)
    except InputError as exc:  # the plant's own messages name the key, not the file it came from
        raise InputError(f"{cfg.source or 'compare'}: {exc}") from exc
    n = round(cfg.record_s / cfg.dt) + 1
    raw = [_raw_design(_design_key(cfg, i)) for i in range(len(cfg.designs))]
    us = [_padded_input(d, plant, n) for d in raw]
    if cfg.reference_output not in plant.output_names:
        raise InputError(f"reference_output '{cfg.reference_output}' is not an output of the plant "
                         f"({', '.join(plant.output_names)})")
    yi = plant.output_names.index(cfg.reference_output)

    def out_peak(u: np.ndarray) -> float:
        return float(np.max(np.abs(plant.response(u)[:, yi])))

    if cfg.normalization == "equal_peak_input":
        factors = [cfg.reference_peak_rad / metrics.peak(u) for u in us]
    elif cfg.normalization == "equal_energy":
        first = us[0] * cfg.reference_peak_rad / metrics.peak(us[0])
        e_ref = cfg.reference_energy or metrics.energy(first, cfg.dt)
        factors = [math.sqrt(e_ref / metrics.energy(u, cfg.dt)) for u in us]
    else:
        ref = cfg.reference_output_peak_rad or out_peak(us[0] * cfg.reference_peak_rad / metrics.peak(us[0]))
        factors = []
        for u in us:
            f = ref / out_peak(u)
            for _ in range(0 if plant.linear else NONLINEAR_SCALE_ITERATIONS):
                f *= ref / out_peak(u * f)  # fixed point: the excursion of a nonlinear plant is not linear in u
            factors.append(f)
    out = []
    for d, u, f in zip(raw, us, factors, strict=True):
        out.append(Prepared(d.scaled(f), float(f), u * f, out_peak(u * f)))
    return plant, out


# ---------------------------------------------------------------------- Cramér-Rao bounds
def crb(plant: Plant, u: np.ndarray) -> dict[str, Any]:
    """The plant's CRB along the noise-free response; σ per parameter, the D-criterion of the relative parameters
    (log det M̃, M̃ = D M D, D = diag θ0) and the largest correlation."""
    M, sigma = plant.crb(u)
    names = list(sigma)
    truth = plant.truth()
    theta0 = np.array([truth[n] for n in names])
    corr = stats.correlation(stats.covariance(M))
    return {"sigma": sigma, "log_det_scaled": float(np.linalg.slogdet(M * np.outer(theta0, theta0))[1]),
            "max_correlation": float(np.max(np.abs(corr - np.eye(len(names))))) if len(names) > 1 else 0.0}


def monte_carlo_task(params: Mapping[str, Any], seed: np.random.SeedSequence) -> dict[str, Any]:
    """One Monte Carlo run: fly design ``params['design']`` at ``params['scale']``, measure, estimate."""
    cfg = CompareConfig(**params["config"])
    plant = plant_from_mapping(cfg.plant, cfg.dt)
    n = round(cfg.record_s / cfg.dt) + 1
    design = _raw_design(_design_key(cfg, int(params["design"])))
    u = _padded_input(design, plant, n) * float(params["scale"])
    t0 = time.process_time()
    out = dict(plant.run(u, seed, cfg.methods))
    out["cpu_s"] = time.process_time() - t0  # this process's CPU for the flight and the estimations
    return out


def monte_carlo_warm(config: Mapping[str, Any]) -> None:
    """A worker's one-time set-up for ``monte_carlo_task`` (``runner.prestart``): the plant, the designs and the
    plant's own ``warm`` (its structure and kernels), so the worker's first run costs what the others cost."""
    cfg = CompareConfig(**config)
    plant = plant_from_mapping(cfg.plant, cfg.dt)
    for i in range(len(cfg.designs)):
        _raw_design(_design_key(cfg, i))
    warm = getattr(plant, "warm", None)
    if warm is not None:
        warm(round(cfg.record_s / cfg.dt) + 1)


def _prestart(cfg: CompareConfig, run_dir: str | Path | None, scheduler: str | None, workers: int) -> None:
    """Start the workers' set-up (a local pool's or the Dask cluster's) now, before this process's own (trim,
    designs, the code's fingerprint), when the comparison will run on them and its run directory does not hold
    every run yet."""
    if cfg.runs <= 0 or run_dir is None or (workers <= 0 and not scheduler):
        return
    done = Path(run_dir) / "runs"
    if done.is_dir() and sum(1 for _ in done.glob("*.json")) >= cfg.runs * len(cfg.designs):
        return
    prestart(workers, functools.partial(monte_carlo_warm, cfg.run_json()), scheduler)


# ---------------------------------------------------------------------- statistics and ranking
def _estimators(results: Sequence[Mapping], methods: Sequence[str]) -> dict[str, list[str]]:
    """Which estimator produced each method's numbers (e.g. fem -> ["fem-linear"] with a linearised plant)."""
    return {m: sorted({str(r[m].get("estimator", m)) for r in results if m in r and "error" not in r[m]})
            for m in methods}


def _mean_cpu(results: Sequence[Mapping]) -> float | None:
    cpu = [float(r["cpu_s"]) for r in results if "cpu_s" in r]
    return float(np.mean(cpu)) if cpu else None


def _mean_wall(records: Sequence[Mapping]) -> float:
    return float(np.mean([r["elapsed_s"] for r in records]))


def _method_stats(results: Sequence[Mapping], method: str, name: str, truth: float) -> dict[str, Any]:
    ok = [r[method] for r in results if method in r and "error" not in r[method]]
    values = [r["values"][name] for r in ok]
    st = estimate_stats(values, [r["std"][name] for r in ok], truth)
    sq = (np.asarray(values, float) - truth) ** 2
    # standard error of the RMSE from the runs (delta method: se(MSE) / (2 RMSE), se(MSE) = s(e²)/√N)
    rmse_se = float(sq.std(ddof=1) / math.sqrt(sq.size) / (2 * st.rmse)) if sq.size > 1 and st.rmse else None
    return {"mean": st.mean, "bias": st.bias, "std": st.std, "rmse": st.rmse, "rmse_se": rmse_se,
            "mean_crb": st.mean_crb, "sigma_ratio": st.std_over_crb, "std_over_crb": st.std_over_crb,
            "bias_over_std": st.bias_over_std,
            "coverage": st.coverage_2sigma,
            "rmse_over_truth": None if st.rmse is None or truth == 0 else st.rmse / abs(truth),
            "runs_used": len(ok), "runs_converged": sum(1 for r in ok if r["converged"])}


def _criterion(params: Mapping[str, Mapping[str, Any]], names: Sequence[str], key: str) -> float:
    """Σ (σ/|truth|)²; infinite when a value is missing (every run of the design failed): it ranks last."""
    vals = [params[n][key] for n in names]
    if any(v is None or not math.isfinite(v) for v in vals):
        return math.inf
    return float(sum((v / abs(params[n]["truth"])) ** 2 for v, n in zip(vals, names, strict=True)))


def plant_label(plant: Plant, cfg: CompareConfig) -> dict[str, Any]:
    """What flew the designs, for every output: ``kind`` "jsbsim" or "numpy_stand_in" (screening only)."""
    describe = getattr(plant, "describe", None)
    label = describe() if describe is not None else {"kind": "unknown", "screening": True,
                                                     "label": type(plant).__name__}
    return {**label, "table": dict(cfg.plant)}


def _run_extra(plant: Plant) -> dict[str, Any]:
    """What a run depends on besides the config: the plant's files (``content_digest``), where its a priori values
    sit (``prior_source``) and the toolkit's own code (``manifest.source_fingerprint``), so a run made under other
    files, other a priori values or another version of the toolkit is not reused."""
    from toolkit.manifest import source_fingerprint

    digest = plant.content_digest() if hasattr(plant, "content_digest") else None
    extra: dict[str, Any] = {"content_sha256": digest} if digest else {}
    extra["code_sha256"] = source_fingerprint()  # the toolkit's code and packages: another version recomputes
    if getattr(plant, "prior_source", None):
        extra["priors"] = plant.prior_source  # type: ignore[attr-defined]
    return extra


def compare(cfg: CompareConfig, run_dir: str | Path | None = None, *, scheduler: str | None = None,
            workers: int | None = None, progress: bool = True) -> dict[str, Any]:
    """The comparison table (JSON form of issue 4) for one normalization; Monte Carlo when cfg.runs > 0."""
    try:  # the prestarted workers are stopped however the comparison ends, their own start-up failing included
        _prestart(cfg, run_dir, scheduler, cfg.workers if workers is None else workers)
        return _compare(cfg, run_dir, scheduler=scheduler, workers=workers, progress=progress)
    finally:
        discard_prestarted()


def _compare(cfg: CompareConfig, run_dir: str | Path | None, *, scheduler: str | None, workers: int | None,
             progress: bool) -> dict[str, Any]:
    plant, prepared = prepare(cfg)
    truth = plant.truth()
    names = list(plant.parameter_names())
    primary = list(cfg.primary) or names
    bad = [p for p in primary if p not in names]
    if bad:
        raise InputError(f"{cfg.source or 'compare'}: primary parameter(s) {', '.join(bad)} are not in the model "
                         f"({', '.join(names)})")
    mc: dict[str, list[dict]] = {}
    run_info: dict[str, Any] = {}
    main = next((m for m in METHODS if m in cfg.methods), cfg.methods[0])  # the method the ranking reads
    if cfg.runs > 0:
        if run_dir is None:
            raise InputError("a Monte Carlo comparison needs a run directory")
        cj = cfg.run_json()
        extra = _run_extra(plant)
        specs = [RunSpec(f"{cfg.normalization}/{p.design.name}/{k:04d}",
                         {"config": cj, "design": i, "scale": p.scale, **extra}, k)
                 for k in range(cfg.runs) for i, p in enumerate(prepared)]  # run k of every design, then k + 1
        summary = run_all(monte_carlo_task, specs, run_dir, cfg.seed, workers=cfg.workers if workers is None
                          else workers, scheduler=scheduler, progress=progress,
                          description=f"compare {cfg.normalization}")
        per_design = {i: summary.results[i::len(prepared)] for i in range(len(prepared))}
        for i, p in enumerate(prepared):
            mc[p.design.name] = [r["result"] for r in per_design[i]]
        run_info = {"run_dir": str(run_dir), "computed": len(summary.computed), "skipped": len(summary.skipped),
                    "elapsed_s": summary.elapsed_s, "workers": summary.workers,
                    "estimators": _estimators([r["result"] for r in summary.results], cfg.methods),
                    "cpu_s_per_run": {p.design.name: _mean_cpu(mc[p.design.name]) for p in prepared},
                    "wall_s_per_run": {p.design.name: _mean_wall(per_design[i]) for i, p in enumerate(prepared)}}
        write_manifest(Path(run_dir) / f"manifest_{cfg.normalization}.json", build_manifest(
            seeds={"master": cfg.seed, "per_run": "SeedSequence(master, spawn_key=(k,)), k = run index"},
            spec_sha256=spec_hash(cfg.run_json()),
            extra={"normalization": cfg.normalization, "runs": cfg.runs, "designs": cfg.design_names,
                   "computed": len(summary.computed), "skipped": len(summary.skipped)}))
    designs = []
    for p in prepared:
        c = crb(plant, p.u)
        rep = p.design.report()
        params: dict[str, dict[str, Any]] = {}
        for n in names:
            entry: dict[str, Any] = {"truth": truth[n], "crb": c["sigma"][n], "mean": None, "bias": None,
                                     "std": None, "rmse": None, "coverage": None}
            if p.design.name in mc:
                st = {m: _method_stats(mc[p.design.name], m, n, truth[n]) for m in cfg.methods}
                entry.update({k: st[main][k] for k in ("mean", "bias", "std", "rmse", "rmse_se", "coverage",
                                                        "bias_over_std", "rmse_over_truth")})
                entry["std_over_crb"] = st[main]["sigma_ratio"]
                entry.update({m: st[m] for m in cfg.methods})
            params[n] = entry
        d = {"name": p.design.name, "kind": p.design.kind, "surfaces": [s for s in p.design.surfaces
                                                                        if np.any(p.design.signals[s])],
             "energy": rep["energy"], "peak": rep["peak"],
             "rpf": rep["rpf"], "scale": p.scale, "output_peak": p.output_peak,
             "maneuver_s": rep["maneuver_s"][1] - rep["maneuver_s"][0],
             "log_det_scaled_information": c["log_det_scaled"], "max_correlation": c["max_correlation"],
             "criterion_crb": _criterion(params, primary, "crb"), "parameters": params}
        if p.design.name in mc:
            d["criterion_rmse"] = _criterion(params, primary, "rmse")
        designs.append(d)
    key = "criterion_rmse" if cfg.runs > 0 else "criterion_crb"
    ranking = [d["name"] for d in sorted(designs, key=lambda d: d[key])]
    ranking_crb = [d["name"] for d in sorted(designs, key=lambda d: d["criterion_crb"])]
    reference = {"peak_input_rad": cfg.reference_peak_rad, "output": cfg.reference_output,
                 "output_peak_rad": cfg.reference_output_peak_rad, "energy": cfg.reference_energy}
    if mc:
        scores = {p.design.name: rk.run_scores(mc[p.design.name], main, primary, truth) for p in prepared}
        for d in designs:
            d["ranking_statistic"] = rk.statistic(scores[d["name"]])
        pairs = rk.significance(ranking, scores)
    else:
        for d in designs:
            d["ranking_statistic"] = {"value": d["criterion_crb"], "se": 0.0, "runs": 0}
        pairs = [{"better": x, "worse": y, "verdict": "CRB (no sampling error)"}
                 for x, y in itertools.pairwise(ranking)]
    for d in designs:  # JSON has no infinity: a criterion that could not be formed is null
        for k in ("criterion_crb", "criterion_rmse"):
            if k in d and not math.isfinite(d[k]):
                d[k] = None
    return {
        "normalization": cfg.normalization, "runs": cfg.runs, "designs": designs, "ranking": ranking,
        "ranking_crb": ranking_crb,
        "ranking_criterion": f"sum over {', '.join(primary)} of "
                             f"({_LABEL.get(main, main) + ' RMSE' if cfg.runs else 'CRB'}/|truth|)^2, smallest first",
        "ranking_normalization": rk.normalization_text(cfg.normalization, reference),
        "ranking_significance": pairs,
        "ranking_verdict": rk.summary_text(ranking, pairs) if mc else " > ".join(ranking) + " (CRB)",
        "significance_rule": f"paired difference of the per-run statistic over common-random-number runs, "
                             f"|z| >= {rk.SIGNIFICANCE_Z} distinguishable" if mc else "none (CRB ranking)",
        "reference": reference,
        "primary": primary, "methods": list(cfg.methods), "seed": cfg.seed, "record_s": cfg.record_s,
        "axis": str(cfg.plant.get("model", "short_period")), "plant": plant_label(plant, cfg),
        "monte_carlo": run_info,
        "spec_sha256": spec_hash({**cfg.run_json(), "runs": cfg.runs, "normalization": cfg.normalization}),
    }
