"""Issue 20, speed: one run of the acceptance configuration (``tests/cli/data/compare_trainer_lon_gust.toml``: JSBSim
at 4800 Hz, fti_white sensors, filter error with the EKF, output error) per stage, with the numba kernels and with the
code before them side by side in this process; numba's compile time cold and warm; runs/min on 1 and 2 workers.

Printed per run (CPU seconds of this process, after a warm-up run; wall time is noisy on the shared machine):
simulate (JSBSim flight), sensors (the suite's measurement of the same true record, timed once more on its own and
subtracted from the flight), FE (equation-error start + filter error), OE (equation-error start + output error), for

- ``numba``: the default — the kernels of ``toolkit.estimation.accel.jit`` (records of ≥ 1500 samples), and
- ``before``: ``SYSID_JIT=0`` — the generated-Python kernels and numpy EKF of the code before (the last release's
  path), and their ratio. Targets (issue 20): one run ≤ 2.5 s of one core; 100 runs ≤ 2 min wall; 1 -> 2 workers
  ≥ 1.8x.

``SYSID_BENCH_SPEED_RUNS`` (default 10) runs per worker count for the runs/min figures (0 skips them).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from toolkit.paths import project_root

CONFIG = project_root() / "tests" / "cli" / "data" / "compare_trainer_lon_gust.toml"
TARGET_RUN_CPU_S = 2.5
TARGET_S_PER_100 = 120.0
TARGET_SPEEDUP = 1.8
_COMPILE_CHILD = """
import importlib, time
cmp = importlib.import_module("toolkit.design.compare")
from toolkit.design.plants import plant_from_mapping
cfg = cmp.load_config({config!r})
plant = plant_from_mapping(cfg.plant, cfg.dt)
model = plant._structure(plant._measured_names()).model
import numpy as np
t0 = time.process_time(); w0 = time.perf_counter()
from toolkit.estimation.accel import jit
k = jit.jit_for(model)
n = 8
t = np.arange(n) * 0.01
u = np.zeros((n, model.nu)); z = np.zeros((n, model.ny)); x0 = np.ones((1, model.nx))
th = np.ones((1, len(model.parameters)))
k.filter_outputs(t, u, z, x0, th, np.full((1, model.nx, model.ny), 1e-3))
k.ekf(t, u, z, x0, th, np.full((1, model.nx), 1e-3), np.ones((1, model.ny)), np.eye(model.nx)[None].copy(),
      np.zeros(1, bool), 1e-5, 0.01)
print(time.process_time() - t0, time.perf_counter() - w0)
"""


def _compile_times(cache: Path) -> tuple[float, float]:
    env = {**os.environ, "SYSID_CACHE": str(cache), "SYSID_JIT": "1"}
    proc = subprocess.run([sys.executable, "-c", _COMPILE_CHILD.format(config=str(CONFIG))], cwd=project_root(),
                          env=env, capture_output=True, text=True, check=True)
    cpu, wall = (float(v) for v in proc.stdout.split()[-2:])
    return cpu, wall


def _one_run(plant: object, u: np.ndarray, seed: int) -> dict[str, float]:
    """CPU seconds per stage of one run (the plant's own flight and estimation code, stage by stage)."""
    from toolkit.design.runner import run_seed
    from toolkit.design.study_flight import fly, identify
    from toolkit.study import stages

    run_spec, ctx = plant._run_spec(u, ("fem", "oem"))  # type: ignore[attr-defined]
    c0 = time.process_time()
    rec = fly(run_spec, ctx, run_seed(5, seed), plant.settings)  # type: ignore[attr-defined]
    c1 = time.process_time()
    stages.measure(run_spec, rec.true, np.random.default_rng(seed))
    c2 = time.process_time()
    structure = plant._structure(rec.measured.names)  # type: ignore[attr-defined]
    args = (structure, None, plant.estimation, plant.truth())  # type: ignore[attr-defined]
    fe = identify(run_spec, ctx, rec, ("fem",), *args)["fem"]
    c3 = time.process_time()
    identify(run_spec, ctx, rec, ("oem",), *args)
    c4 = time.process_time()
    sensors = c2 - c1
    return {"simulate": c1 - c0 - sensors, "sensors": sensors, "FE": c3 - c2, "OE": c4 - c3,
            "total": c1 - c0 + c4 - c2, "fe_iterations": float(getattr(fe, "iterations", 0))}


def _stages() -> dict[str, dict[str, float]]:
    import importlib

    from toolkit.design.plants import plant_from_mapping
    from toolkit.estimation.accel import jit

    cmp = importlib.import_module("toolkit.design.compare")
    cfg = cmp.load_config(CONFIG)
    plant = plant_from_mapping(cfg.plant, cfg.dt)
    n = round(cfg.record_s / cfg.dt) + 1
    u = cmp._padded_input(cmp._raw_design(cmp._design_key(cfg, 0)), plant, n)
    out = {}
    for label, flag in (("numba", True), ("before", False)):
        with contextlib.nullcontext() if flag else jit.use_jit(False):
            _one_run(plant, u, 0)  # warm-up: imports, caches, kernel load
            out[label] = _one_run(plant, u, 1)
    return out


def _runs_per_min(runs: int, workers: int) -> float:
    env = {**os.environ}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "toolkit", "compare-inputs", str(CONFIG), "--runs", str(runs),
                        "--workers", str(workers), "--run-dir", tmp, "--figure-dir", tmp, "--no-progress",
                        "--json", str(Path(tmp) / "out.json")], cwd=project_root(), env=env, check=True,
                       capture_output=True)
        return time.perf_counter() - t0


def main() -> None:
    load = os.getloadavg()[0]
    print(f"   machine: {os.cpu_count()} cores, load average {load:.1f} at the start (shared with other jobs: CPU "
          "seconds per run are the figure to trust, wall times scale with the load)")
    with tempfile.TemporaryDirectory() as tmp:
        cold = _compile_times(Path(tmp))
        warm = _compile_times(Path(tmp))
    print(f"   numba kernels of lon_gust (filter pass + EKF): cold cache {cold[0]:.1f} s CPU ({cold[1]:.1f} s "
          f"wall), warm cache {warm[0]:.2f} s CPU ({warm[1]:.2f} s wall; numba's import included)")
    st = _stages()
    for label in ("numba", "before"):
        s = st[label]
        print(f"   one run, {label:6s} (CPU s): simulate {s['simulate']:.2f}, sensors {s['sensors']:.2f}, FE "
              f"{s['FE']:.2f} ({s['fe_iterations']:.0f} iterations), OE {s['OE']:.2f}; total {s['total']:.2f}")
    a, b = st["numba"], st["before"]
    met = "met" if a["total"] <= TARGET_RUN_CPU_S else "NOT met"
    print(f"   ratio before/numba: FE {b['FE'] / a['FE']:.1f}x, OE {b['OE'] / a['OE']:.1f}x, run "
          f"{b['total'] / a['total']:.1f}x; target one run <= {TARGET_RUN_CPU_S} s of one core -> {met}")
    runs = int(os.environ.get("SYSID_BENCH_SPEED_RUNS", "10"))
    if runs <= 0:
        return
    t0 = _runs_per_min(0, 1)  # the comparison without Monte Carlo: start-up, trim, normalisation flights, CRBs
    t1 = _runs_per_min(runs, 1)
    t2 = _runs_per_min(runs, 2)
    print(f"   the comparison without runs (start-up, trim, designs' normalisation flights, CRBs): {t0:.1f} s wall")
    for w, t in ((1, t1), (2, t2)):
        print(f"   {runs} runs (x3 designs) on {w} worker(s): {t:.1f} s wall = {60 * 3 * runs / t:.1f} runs/min; "
              f"without the fixed part {60 * 3 * runs / max(t - t0, 1e-9):.1f} runs/min")
    per100 = 100 * (t2 - t0) / (3 * runs)
    print(f"   100 runs on 2 workers ≈ {per100:.0f} s + {t0:.0f} s fixed (target {TARGET_S_PER_100:.0f} s: "
          f"{'met' if per100 + t0 <= TARGET_S_PER_100 else 'NOT met'}); speed-up 1 -> 2 workers of the runs "
          f"{(t1 - t0) / max(t2 - t0, 1e-9):.2f}x (target {TARGET_SPEEDUP}x; load {os.getloadavg()[0]:.1f} at the end)")
