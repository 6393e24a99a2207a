"""Brief B of session 14: the trainer study's own flights (``maneuvers/trainer.toml``: 4800 Hz, every maneuver, fti)
before and after the acquisition changes (``bench_compare_lon_acq``'s variants), filter error only, no checks: per
model and primary derivative the error against the truth in % and in the estimate's σ, paired on the same seeds.

``SYSID_BENCH_VARIANTS=old,matched SYSID_BENCH_SEEDS=0,1,2 .venv/bin/python -m benchmarks.bench_study_acq``
(the seed list are offsets added to the spec's seed; 0 is the study's own flight). ``SYSID_BENCH_MC=20``: instead the
study's Monte Carlo runs 0..19 (``monte_carlo.MC_STREAM``, the planned suite), with per variant FE bias/σ_emp and
σ_emp/mean σ of each primary. ``SYSID_BENCH_SUITE=ardupilot``: the study's compare suite instead of the planned one.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np


def main() -> None:
    from benchmarks.bench_compare_lon_acq import _variant
    from toolkit.paths import project_root
    from toolkit.study import experiment
    from toolkit.study.monte_carlo import MC_STREAM, with_suite
    from toolkit.study.spec import load_study_spec

    variants = os.environ.get("SYSID_BENCH_VARIANTS", "old,exact").split(",")
    offsets = [int(s) for s in os.environ.get("SYSID_BENCH_SEEDS", "0").split(",")]
    spec = load_study_spec(project_root() / "maneuvers" / "trainer.toml")
    if os.environ.get("SYSID_BENCH_SUITE"):  # another data system, as the study's [sensors] compare flies it
        spec = with_suite(spec, os.environ["SYSID_BENCH_SUITE"])
    n_mc = int(os.environ.get("SYSID_BENCH_MC", "0"))
    seeds: list[Any] = ([np.random.SeedSequence([spec.seed, MC_STREAM, i]) for i in range(n_mc)] if n_mc
                        else [spec.seed + k for k in offsets])
    est: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    ctx = experiment.prepare(spec)
    err: dict[tuple[str, str, str], list[float]] = {}
    for k, seed in enumerate(seeds):
        for v in variants:
            c0 = time.process_time()
            with _variant(v):
                res = experiment.run_experiment(spec, seed, context=ctx, methods=("fem",), checks=False)
            cpu = time.process_time() - c0
            for model in spec.models:
                r = res.results.get((model.name, "fem"))
                if r is None:
                    print(f"   seed +{k} {v} {model.name}: not estimated")
                    continue
                cells = []
                for p in model.primary:
                    i = r.names.index(p)
                    tr = ctx.truth[p]
                    e = float(r.values[i]) - tr
                    err.setdefault((model.name, p, v), []).append(e / float(r.std[i]))
                    est.setdefault((model.name, p, v), []).append((e, float(r.std[i])))
                    cells.append(f"{p} {100 * e / abs(tr):+.2f} % ({e / float(r.std[i]):+.2f}σ)")
                print(f"   seed +{k} {v} {model.name} ({'converged' if r.converged else 'NOT converged'}, "
                      f"{r.iterations} it): {', '.join(cells)}", flush=True)
            print(f"   seed +{k} {v}: CPU {cpu:.1f} s (load {os.getloadavg()[0]:.1f})", flush=True)
    for (model, p, v), e in sorted(err.items()):
        rms = float(np.sqrt(np.mean(np.square(e))))
        x = np.array(est[(model, p, v)])
        emp = float(x[:, 0].std(ddof=1)) if len(x) > 1 else math.nan
        print(f"{model} {p} {v}: mean error {np.mean(e):+.2f}σ over {len(e)} flights (rms {rms:.2f}σ); bias/σ_emp "
              f"{x[:, 0].mean() / emp:+.2f}, σ_emp/σ {emp / x[:, 1].mean():.2f}")


if __name__ == "__main__":
    main()
