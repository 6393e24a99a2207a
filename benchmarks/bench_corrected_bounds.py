"""Brief C of session 14 (issue 21, acceptance 3): is the residual-corrected σ the honest one? One structure fitted
by filter error on a spec's flight per master seed (``experiment.fly``), the fit pickled to OUT, then
per primary the Cramér-Rao σ, the residual-corrected σ (``validation.residuals.corrected_bounds``: the innovations
and sensitivities of the filter the estimate came from), the error and both ratios, and the CPU seconds of the fit
and of the bounds. ``--bounds`` skips the fits and reads OUT's pickles (a changed bounds code on the same fits; the
flights are flown again, the problem rebuilt). With more than one seed, the rms error over the seeds (σ_emp about
the truth) against the rms of each σ.

``.venv/bin/python -m benchmarks.bench_corrected_bounds SPEC STRUCTURE OUT SEED [SEED ...] [--bounds]
[--lags=auto,50,200,all]`` (``--lags``: the corrected σ with the lag sums truncated at each)
"""

from __future__ import annotations

import functools
import math
import pickle
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


@functools.lru_cache(maxsize=1)
def _prepared(spec_path: Path) -> tuple[Any, Any]:
    """The spec and its study context (trims, prediction, truth, designs): once for every seed."""
    from toolkit.study import experiment
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(spec_path)
    return spec, experiment.prepare(spec)


def setup(spec_path: Path, structure_name: str, seed: int) -> dict[str, Any]:
    """The flight of ``seed`` and the structure's estimation segments and start values (no fit)."""
    from toolkit.study import catalog, experiment

    spec, ctx = _prepared(spec_path)
    records = experiment.fly(spec, ctx, seed)
    model = next(m for m in spec.models if structure_name in (m.structure, *m.candidates))
    est_specs = spec.estimation_maneuvers(model)
    trim = ctx.trims[est_specs[0].condition]
    structure = catalog.build(structure_name, trim, spec.scenario(est_specs[0].condition),
                              tuple(records[est_specs[0].name].measured.names)).with_priors(model.priors)
    est = [structure.segment(records[m.name], ctx.trims[m.condition]) for m in est_specs]
    notes: list[str] = []
    starts = experiment.structure_starts(structure, est, [(records[m.name], ctx.trims[m.condition]) for m in est_specs],
                                         ctx, spec, notes)
    return {"seed": seed, "spec": spec, "ctx": ctx, "structure": structure, "est": est, "starts": starts,
            "truth": dict(ctx.truth), "primary": tuple(model.primary)}


def fit(case: dict[str, Any]) -> dict[str, Any]:
    from toolkit.study.estimate import estimate

    spec = case["spec"]
    cpu = time.process_time()
    out = estimate(case["structure"], case["est"], case["starts"], "fem", spec.estimation.max_iterations,
                   spec.estimation.tolerance, case["ctx"].prediction)
    return {**case, "result": out.result, "problem": out.problem, "fit_cpu": time.process_time() - cpu}


def problem_of(case: dict[str, Any], result: Any) -> Any:
    """The problem the study's filter error estimates (``study.estimate``), rebuilt from the flight (the models
    are closures: not picklable) with the prior of the study."""
    from toolkit.estimation.problem import build_problem

    structure = case["structure"]
    table = structure.parameter_table(case["starts"], case["ctx"].prediction)
    table = {n: table[n] for n in structure.model.parameters}
    return build_problem(structure.model, list(case["est"]), table, process_noise=structure.process_noise)


def lag_variants(entry: dict[str, Any], lags: list[str]) -> None:
    """The corrected σ of the primaries with the lag sums truncated at each of ``lags`` ("auto", an int, "all"),
    from one ``likelihood_terms`` pass (exact-likelihood filter error only), and the whitened innovations'
    decorrelation lag."""
    from toolkit.estimation.validation.metrics import result_problem
    from toolkit.estimation.validation.residuals import coloured_bounds, decorrelation_lag
    from toolkit.estimation.validation.sensitivity import likelihood_terms

    res = entry["result"]
    p = result_problem(res, entry["problem"])
    lt = likelihood_terms(res, p)
    k0 = [decorrelation_lag(w) for w in lt.w]
    cells = []
    for lag in lags:
        max_lag: int | str | None = None if lag == "all" else (lag if lag == "auto" else int(lag))
        b = coloured_bounds(lt.names, lt.T, lt.w, np.ones(p.model.ny), lt.prior_weight, max_lag,
                            information=lt.covariance_information, report=lt.n_free)
        shown = [n for n in (*entry["primary"], "Cmadot") if n in b.names]
        cells.append(f"{lag}: " + " ".join(f"{n} ×{b.ratio[b.names.index(n)]:.2f}" for n in shown))
    print(f"    whitened innovations' decorrelation lag per maneuver {k0}; corrected/CRB with the lags summed to "
          + "; ".join(cells), flush=True)
    # the same sandwich with the score's own autocovariance (Newey & West, Econometrica 55(3), 1987: Bartlett weights
    # over |m| ≤ L) instead of Morelli's stationary residual correlation: it sees colour where the sensitivities are
    M = sum(np.einsum("kap,kaq->pq", t, t) for t in lt.T) + lt.covariance_information + np.diag(lt.prior_weight)
    Mi = np.linalg.inv(M)
    g = [np.einsum("kap,ka->kp", t, w) for t, w in zip(lt.T, lt.w, strict=True)]  # per-sample score (N, p)
    plain = np.sqrt(np.diag(Mi))
    hac = []
    for lag in (a for a in lags if a not in ("auto", "all")):
        L = int(lag)
        V = np.zeros_like(M)
        for gk in g:
            V += gk.T @ gk
            for m in range(1, min(L, gk.shape[0] - 1) + 1):
                c = gk[:-m].T @ gk[m:]
                V += (1.0 - m / (L + 1.0)) * (c + c.T)
        cov = Mi @ (V + lt.covariance_information + np.diag(lt.prior_weight)) @ Mi
        ratio = np.sqrt(np.abs(np.diag(cov))) / plain
        shown = [n for n in (*entry["primary"], "Cmadot") if n in lt.names]
        hac.append(f"{L}: " + " ".join(f"{n} ×{ratio[lt.names.index(n)]:.2f}" for n in shown))
    if hac:
        print("    Newey-West score HAC/CRB, Bartlett lag " + "; ".join(hac), flush=True)


def bounds(entry: dict[str, Any]) -> list[tuple[str, float, float, float, float]]:
    """Per primary (name, truth, error, CRB σ, corrected σ), and prints them."""
    from toolkit.estimation.validation.residuals import corrected_bounds, whiteness

    res, problem, truth = entry["result"], entry["problem"], entry["truth"]
    cpu = time.process_time()
    b = corrected_bounds(res, problem)
    dt = time.process_time() - cpu
    rows = []
    cells = []
    for n in entry["primary"]:
        i = b.names.index(n) if b is not None else -1
        crb = float(res.std[res.names.index(n)])
        cor = float(b.coloured[i]) if b is not None else math.nan
        err = res.value(n) - truth[n]
        rows.append((n, truth[n], err, crb, cor))
        cells.append(f"{n} {100 * err / abs(truth[n]):+.1f} % CRB {crb:.4g} ({err / crb:+.1f}σ) corrected {cor:.4g} "
                     f"({err / cor:+.1f}σ, ×{cor / crb:.2f})")
    print(f"seed {entry['seed']} [{'converged' if res.converged else 'NOT converged'} {res.iterations}, fit "
          f"{entry['fit_cpu']:.0f} s CPU, bounds {dt:.1f} s CPU]: " + "; ".join(cells), flush=True)
    print("    innovations, lag-1 autocorrelation and share of lags 1-20 outside ±1.96/√N per output: " + ", ".join(
        f"{w.output} {float(np.mean([a[1] for a in w.acf])):+.2f} {w.fraction_outside:.2f}"
        for w in whiteness(problem.model.outputs, res.residuals)), flush=True)
    return rows


def main(argv: list[str]) -> None:
    flags = {a for a in argv if a.startswith("--")}
    lags = next((a.split("=", 1)[1].split(",") for a in flags if a.startswith("--lags=")), [])
    spec_path, structure_name, out_dir, *seeds = [a for a in argv if not a.startswith("--")]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = []
    for s in seeds:
        path = out / f"{structure_name}_{s}.pkl"
        if "--bounds" in flags:
            saved = pickle.loads(path.read_bytes())
            case = setup(spec_path, structure_name, int(s))
            entry = {**case, **saved, "problem": problem_of(case, saved["result"])}
        else:
            entry = fit(setup(spec_path, structure_name, int(s)))
            path.write_bytes(pickle.dumps({k: entry[k] for k in ("seed", "result", "fit_cpu")}))
        try:  # the fits are what a long run is for: a bounds failure is printed, the next seed flown
            table.append(bounds(entry))
            if lags:
                lag_variants(entry, lags)
        except Exception as exc:
            print(f"seed {s}: bounds failed ({type(exc).__name__}: {exc})", flush=True)
    if len(table) > 1:
        for j, n in enumerate(r[0] for r in table[0]):
            e = np.array([t[j][2] for t in table])
            crb = math.sqrt(float(np.mean([t[j][3] ** 2 for t in table])))
            cor = math.sqrt(float(np.mean([t[j][4] ** 2 for t in table])))
            emp = float(np.sqrt(np.mean(e ** 2)))
            print(f"{n}: rms error {emp:.4g} (mean {e.mean():+.4g}), rms CRB {crb:.4g} (×{emp / crb:.2f}), rms "
                  f"corrected {cor:.4g} (×{emp / cor:.2f}); rms error/CRB "
                  f"{math.sqrt(np.mean([(t[j][2] / t[j][3]) ** 2 for t in table])):.2f}, /corrected "
                  f"{math.sqrt(np.mean([(t[j][2] / t[j][4]) ** 2 for t in table])):.2f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
