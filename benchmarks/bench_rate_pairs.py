"""Issue 20, acceptance 1: JSBSim's integration rate of the acceptance configuration from a measured bias budget.

The acceptance configuration (``tests/cli/data/compare_trainer_lon_gust.toml``: 4800 Hz, AB2 rotational rates) flown
again at ``SYSID_BENCH_RATES`` (default "4800,1000", the first the reference) with the same seeds (the comparison's
``run_seed(seed, k)``, k = 1..``SYSID_BENCH_RATE_SEEDS``, default 10; docs/estimation.md "Speed" used 30) and the same
inputs (the designs normalised once, at the reference rate): per design and parameter the paired mean difference of
the filter-error estimates in σ_CRB (the reference rate's Cramér-Rao bound) with its standard error, the FE bias /
σ_emp at both rates, σ_emp / σ_CRB, and the CPU seconds of a run (flight + FE) per rate. One process.
"""

from __future__ import annotations

import importlib
import os
import time

import numpy as np

from benchmarks.bench_speed import CONFIG


def _runs(rates: list[float], seeds: int) -> tuple[dict, dict, dict, dict]:
    from toolkit.design import load_config
    from toolkit.design.plants import plant_from_mapping
    from toolkit.design.runner import run_seed

    cmp = importlib.import_module("toolkit.design.compare")
    cfg = load_config(CONFIG)
    plants = {r: plant_from_mapping({**cfg.plant, "integration_hz": r}, cfg.dt) for r in rates}
    ref = plants[rates[0]]
    n = round(cfg.record_s / cfg.dt) + 1
    us = {d["name"]: cmp._padded_input(cmp._raw_design(cmp._design_key(cfg, i)), ref, n)
          for i, d in enumerate(cfg.designs)}
    crb = {name: ref.crb(u)[1] for name, u in us.items()}
    est: dict[tuple[str, float], list[dict[str, float]]] = {}
    cpu: dict[float, list[float]] = {r: [] for r in rates}
    for k in range(1, seeds + 1):
        for name, u in us.items():
            got = {}
            for r in rates:
                c0 = time.process_time()
                res = plants[r].run(u, run_seed(cfg.seed, k), ("fem",))["fem"]
                cpu[r].append(time.process_time() - c0)
                got[r] = res.get("values")
            if all(v is not None for v in got.values()):  # paired: a seed counts only where every rate converged
                for r in rates:
                    est.setdefault((name, r), []).append(got[r])
    return est, crb, ref.truth(), cpu


def main() -> None:
    rates = [float(r) for r in os.environ.get("SYSID_BENCH_RATES", "4800,1000").split(",")]
    seeds = int(os.environ.get("SYSID_BENCH_RATE_SEEDS", "10"))
    est, crb, truth, cpu = _runs(rates, seeds)
    print("   CPU s per run (flight + FE), mean: " + ", ".join(f"{r:g} Hz {np.mean(c):.2f}" for r, c in cpu.items()))
    a, b = rates[0], rates[1]
    worst = 0.0
    for name, sig in crb.items():
        ra, rb = est.get((name, a), []), est.get((name, b), [])
        print(f"   {name}: {len(ra)} paired seeds; parameter: mean ({b:g} - {a:g}) / σ_CRB ± se | bias/σ_emp {a:g}, "
              f"{b:g} | σ_emp/σ_CRB {a:g}, {b:g}")
        for p in (p for p in sig if p in truth and len(ra) > 1):
            x, y = np.array([r[p] for r in ra]), np.array([r[p] for r in rb])
            dd = (y - x) / sig[p]
            m, se = float(dd.mean()), float(dd.std(ddof=1) / np.sqrt(dd.size))
            worst = max(worst, abs(m))
            print(f"     {p:9s} {m:+7.3f} ± {se:5.3f} | {(x.mean() - truth[p]) / x.std(ddof=1):+6.2f} "
                  f"{(y.mean() - truth[p]) / y.std(ddof=1):+6.2f} | {x.std(ddof=1) / sig[p]:5.2f} "
                  f"{y.std(ddof=1) / sig[p]:5.2f}")
    if min(len(v) for v in est.values()) < 2:
        print("   fewer than 2 paired seeds per design: no statistics (SYSID_BENCH_RATE_SEEDS)")
        return
    print(f"   largest |paired mean shift| {worst:.3f} σ_CRB (budget 0.1 σ_CRB: "
          f"{'inside' if worst <= 0.1 else 'NOT inside'})")
