"""Issue 21, acceptance 3: a ``new-study`` spec flown on several master seeds, filter error only, the structure check
included (the longitudinal model estimated is the check's winner per flight), as the study flies its one flight
(``experiment.fly(spec, ctx, master)``: the study seed is the spec's master seed). Prints per seed and model the
winner, convergence, every primary's error in % and in σ (the CRB σ of the fit), and the study's FE verdict rule
(converged and every primary within 3σ: ``toolkit.study.scoring.Scorecard.verdict_line``); with ``--candidates``
also every candidate of the check the same way (BIC, iterations), and the CPU seconds of each seed. About 1-3 min
a seed in calm air, 10-40 min in turbulence (the gust candidates) on the loaded 2-core machine.

``.venv/bin/python -m benchmarks.bench_new_study_seeds maneuvers/J3Cub.toml 903306980 20261225 7 [--candidates]``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

ACCEPT_SIGMA = 3.0  # the study's ACCEPT rule (toolkit/report/decision.py PRIMARY_SIGMA)


def scored(fit: Any, primary: tuple[str, ...], truth: dict[str, float]) -> tuple[bool, str]:
    """The FE verdict rule on one fit and its primaries' cells, error % and error/σ."""
    cells, ok = [], bool(fit.converged)
    for n in primary:
        t = truth[n]
        v, s = fit.value(n), float(fit.std[fit.names.index(n)])
        ok = ok and abs(v - t) <= ACCEPT_SIGMA * s
        cells.append(f"{n} {100 * (v - t) / abs(t):+.1f} % ({(v - t) / s:+.1f}σ)")
    return ok, ", ".join(cells)


def main(argv: list[str]) -> None:
    from toolkit.study import experiment
    from toolkit.study.spec import load_study_spec

    every = "--candidates" in argv
    argv = [a for a in argv if not a.startswith("--")]
    spec_path = Path(argv[0])
    base = load_study_spec(spec_path)
    seeds = [int(s) for s in argv[1:]] or [base.seed]
    ctx = experiment.prepare(base)
    for seed in seeds:
        cpu, wall = time.process_time(), time.time()
        records = experiment.fly(base, ctx, seed)
        res = experiment.identify(base, ctx, records, methods=("fem",))
        for model in base.models:
            fit = res.results.get((model.name, "fem"))
            if fit is None:
                print(f"seed {seed} {model.name}: not estimated", flush=True)
                continue
            check = res.structure_checks.get(model.name)
            ok, cells = scored(fit, model.primary, ctx.truth)
            print(f"seed {seed} {model.name} [{check.winner if check else model.structure}, "
                  f"{'converged' if fit.converged else 'NOT converged'} {fit.iterations}]: "
                  f"{'ACCEPT' if ok else 'REVIEW'}; " + cells, flush=True)
            for c in (check.candidates if check is not None and every else ()):
                if c.result is None:
                    print(f"    {c.structure}: not estimated ({c.note})", flush=True)
                    continue
                c_ok, c_cells = scored(c.result, model.primary, ctx.truth)
                print(f"    {c.structure}: {'converged' if c.converged else 'NOT converged'} {c.result.iterations}, "
                      f"BIC {c.bic:.0f}, U {c.theil_mean:.3f}: {'ACCEPT' if c_ok else 'REVIEW'}; " + c_cells,
                      flush=True)
        print(f"seed {seed}: {time.process_time() - cpu:.0f} s CPU, {time.time() - wall:.0f} s wall", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
