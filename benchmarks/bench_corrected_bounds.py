"""Brief C of session 14 (issue 21, acceptance 3): is the residual-corrected σ the honest one? One structure fitted
by filter error on a spec's flight per master seed (``experiment.fly``), the fit and its problem pickled to OUT, then
per primary the Cramér-Rao σ, the residual-corrected σ (``validation.residuals.corrected_bounds``: the innovations
and sensitivities of the filter the estimate came from), the error and both ratios, and the CPU seconds of the fit
and of the bounds. ``--bounds`` skips the fits and reads OUT's pickles (a changed bounds code on the same fits);
With more than one seed, the rms error over the seeds (σ_emp about the truth) against the rms of each σ.

``.venv/bin/python -m benchmarks.bench_corrected_bounds SPEC STRUCTURE OUT SEED [SEED ...] [--bounds]``
"""

from __future__ import annotations

import math
import pickle
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def setup(spec_path: Path, structure_name: str, seed: int) -> dict[str, Any]:
    """The flight of ``seed`` and the structure's estimation segments and start values (no fit)."""
    from toolkit.study import catalog, experiment
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(spec_path)
    ctx = experiment.prepare(spec)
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


def bounds(entry: dict[str, Any]) -> list[tuple[str, float, float, float, float]]:
    """Per primary (name, truth, error, CRB σ, corrected σ), and prints them."""
    from toolkit.estimation.validation.residuals import corrected_bounds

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
    return rows


def main(argv: list[str]) -> None:
    flags = {a for a in argv if a.startswith("--")}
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
