"""Issue 20, speed: one run of the acceptance configuration (``tests/cli/data/compare_trainer_lon_gust.toml``: JSBSim
at 4800 Hz, fti_white sensors, filter error with the EKF, output error) per stage, for this tree and for the last
release side by side; numba's compile time cold and warm; runs/min on 1 and 2 local workers and on a Dask
``LocalCluster`` of 2 workers, with the numbers of the Dask runs checked identical to the local pool's.

Printed per run (CPU seconds of the process that runs it; wall time is noisy on the shared machine), for a fresh
process separately: its set-up (imports, trim, designs), its first run (doublet, seed 0: numba's import and the
kernels' load are in it) and the same run again (the difference is the cold cost a fresh process pays once); then the
steady state, the mean over the designs and seeds 0 .. ``SYSID_BENCH_SPEED_SEEDS``-1 (default 3: the Monte Carlo's
seed indices; a run's cost depends on its seed through the iterations, 1.9-3.9 s CPU over seeds 0-9 at load 6).
Per stage: simulate (JSBSim flight), sensors (the suite's measurement of the same true record, timed once more on its
own and subtracted from the flight), FE (equation-error start + filter error), OE (equation-error start + output
error), for

- ``this tree``: the default path (numba kernels with the traced analytic Jacobians, ``accel.derivative``), and
- ``release``: the tree of the last release, commit ``RELEASE`` (``git archive`` into a temporary folder, run by the
  same interpreter and venv, its own toolkit imported), in child processes taking turns with this tree's so that
  both see the same machine load; and their ratio.

Targets (issue 20): one run <= 2.5 s of one core; 100 runs <= 2 min wall; 1 -> 2 workers >= 1.8x; Dask within 10 %
of the local pool with identical numbers. ``SYSID_BENCH_SPEED_RUNS`` (default 10) runs per design (3 designs) for
the runs/min figures (0 skips them); ``SYSID_BENCH_RELEASE`` another commit to compare with (empty: none).
"""

from __future__ import annotations

import json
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
TARGET_DASK_RATIO = 1.10
RELEASE = os.environ.get("SYSID_BENCH_RELEASE", "61b6438")  # the last release before the analytic Jacobians
PAIRS = 2  # child processes per tree for the one-run figures, taking turns
SEEDS = int(os.environ.get("SYSID_BENCH_SPEED_SEEDS", "3"))  # steady-state runs per design in each child
# In a fresh process of a tree (``cwd``): the set-up (imports, the plant's trim and designs), the first run (design 0,
# seed 0: it pays the process's one-time costs, numba's import and the kernels' load), then the steady state: seeds
# 0 .. SEEDS-1 of every design (the Monte Carlo's seed indices under its master seed; design 0 seed 0 again, so
# first minus steady on the same run is the cold cost). The same code for this tree and the release (its
# ``benchmarks.bench_speed._one_run``, unchanged since before the release).
_RUN_CHILD = """
import time
c0 = time.process_time()
import importlib, json, sys
import numpy as np
from benchmarks import bench_speed as b
from toolkit.design.plants import plant_from_mapping
cmp = importlib.import_module("toolkit.design.compare")
load = getattr(cmp, "load_config", None) or importlib.import_module("toolkit.design").load_config  # moved since
cfg = load(b.CONFIG)
plant = plant_from_mapping(cfg.plant, cfg.dt)
n = round(cfg.record_s / cfg.dt) + 1
us = [cmp._padded_input(cmp._raw_design(cmp._design_key(cfg, i)), plant, n) for i in range(len(cfg.designs))]
setup = time.process_time() - c0
first = b._one_run(plant, us[0], 0)
steady = [dict(b._one_run(plant, u, s), design=i, seed=s) for s in range(int(sys.argv[1])) for i, u in enumerate(us)]
print(json.dumps({"setup": setup, "first": first, "steady": steady}))
"""
_COMPILE_CHILD = """
import importlib, time
cmp = importlib.import_module("toolkit.design.compare")
from toolkit.design.plants import plant_from_mapping
cfg = (getattr(cmp, "load_config", None) or importlib.import_module("toolkit.design").load_config)({config!r})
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
L = getattr(jit, "LANES", 1)  # the rows side by side of a batch (filter_pass_lanes), where the tree has them
k.filter_outputs(t, u, z, x0, np.ones((L, th.shape[1])), np.full((L, model.nx, model.ny), 1e-3))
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


def _release_tree(dest: Path) -> Path | None:
    """The release's files in ``dest`` (``git archive``; no worktree, nothing written to the repository)."""
    if not RELEASE:
        return None
    archive = subprocess.run(["git", "archive", RELEASE], cwd=project_root(), capture_output=True, check=False)
    if archive.returncode != 0:
        print(f"   release {RELEASE}: not in this repository ({archive.stderr.decode().strip()[:200]})")
        return None
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    return dest


def _child_runs(tree: Path) -> dict:
    """One fresh process of ``tree``: {"setup": CPU s, "first": the first run, "steady": the runs after it}."""
    from toolkit.paths import shared_data_root

    env = {**os.environ, "SYSID_DATA": str(shared_data_root())}
    env.pop("PYTHONPATH", None)
    proc = subprocess.run([sys.executable, "-c", _RUN_CHILD, str(SEEDS)], cwd=tree, env=env, capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"one-run child in {tree} failed: {proc.stderr[-1500:]}")
    child: dict = json.loads(proc.stdout.strip().splitlines()[-1])
    return child


def _stages() -> dict[str, list[dict]]:
    """Per tree, the PAIRS child processes, taking turns (this tree, the release, this tree, ...)."""
    out: dict[str, list[dict]] = {"this tree": []}
    with tempfile.TemporaryDirectory() as tmp:
        release = _release_tree(Path(tmp))
        if release is not None:
            out[f"release {RELEASE}"] = []
        for _ in range(PAIRS):
            out["this tree"].append(_child_runs(project_root()))
            if release is not None:
                out[f"release {RELEASE}"].append(_child_runs(release))
    return out


def _comparison(runs: int, workers: int, scheduler: str | None, tmp: Path) -> tuple[float, dict]:
    """Wall seconds and the JSON of ``compare-inputs`` on the acceptance configuration."""
    out = tmp / "out.json"
    where = ["--scheduler", scheduler] if scheduler else ["--workers", str(workers)]
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "toolkit", "compare-inputs", str(CONFIG), "--runs", str(runs), *where,
                    "--run-dir", str(tmp), "--figure-dir", str(tmp), "--no-progress", "--json", str(out)],
                   cwd=project_root(), env={**os.environ}, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    return wall, json.loads(out.read_text(encoding="utf-8"))


def _numbers(doc: dict) -> tuple[list, list]:
    """What the Monte Carlo produced (per design and parameter, the ranking), without timings and worker names."""
    return [d["parameters"] for d in doc["designs"]], doc["ranking"]


def _worker_runs(tmp: Path) -> dict[str, float]:
    """The runs' own seconds in their worker (the runner's ``elapsed_s`` wall and ``worker_cpu_s``), for every run
    and split into each worker's first run (``worker_seq`` 0: it pays the process's set-up, the plant and the
    kernels' load) and the others (the steady state)."""
    recs = [json.loads(f.read_text(encoding="utf-8")) for f in (tmp / "runs").rglob("*.json")]

    def mean(key: str, first: bool | None) -> float:
        vals = [r[key] for r in recs if key in r and (first is None or (r.get("worker_seq") == 0) == first)]
        return float(np.mean(vals)) if vals else float("nan")

    return {"wall": mean("elapsed_s", None), "cpu": mean("worker_cpu_s", None),
            "first_wall": mean("elapsed_s", True), "first_cpu": mean("worker_cpu_s", True),
            "steady_wall": mean("elapsed_s", False), "steady_cpu": mean("worker_cpu_s", False),
            "workers": float(len({r["worker_pid"] for r in recs}))}


def _throughput(runs: int) -> None:
    import distributed

    walls: dict[str, float] = {}
    per_run: dict[str, dict[str, float]] = {}
    docs: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        walls["fixed"], _ = _comparison(0, 1, None, root / "fixed")
        for label, w in (("1 worker", 1), ("2 workers", 2)):
            walls[label], docs[label] = _comparison(runs, w, None, root / label.replace(" ", "_"))
            per_run[label] = _worker_runs(root / label.replace(" ", "_"))
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                      silence_logs=40) as cluster:
            walls["dask"], docs["dask"] = _comparison(runs, 2, cluster.scheduler_address, root / "dask")
            per_run["dask"] = _worker_runs(root / "dask")
    t0 = walls["fixed"]
    n = 3 * runs
    print(f"   the comparison without runs (start-up, trim, designs' normalisation flights, CRBs): {t0:.1f} s wall")
    for label in ("1 worker", "2 workers", "dask"):
        t = walls[label]
        name = "Dask LocalCluster(n_workers=2)" if label == "dask" else f"local pool, {label}"
        w = per_run[label]
        print(f"   {runs} runs x 3 designs on {name}: {t:.1f} s wall = {60 * n / t:.1f} runs/min; without the fixed "
              f"part {60 * n / max(t - t0, 1e-9):.1f} runs/min; per run in its worker {w['wall']:.2f} s wall, "
              f"{w['cpu']:.2f} s CPU (each of the {w['workers']:.0f} workers' first run {w['first_wall']:.2f} s wall, "
              f"{w['first_cpu']:.2f} s CPU; the others {w['steady_wall']:.2f} s wall, {w['steady_cpu']:.2f} s CPU)")
    per100 = 100 * (walls["2 workers"] - t0) / n
    speedup = (walls["1 worker"] - t0) / max(walls["2 workers"] - t0, 1e-9)
    ratio = (walls["dask"] - t0) / max(walls["2 workers"] - t0, 1e-9)
    same = _numbers(docs["dask"]) == _numbers(docs["2 workers"]) == _numbers(docs["1 worker"])
    print(f"   100 runs on 2 workers ~ {per100:.0f} s + {t0:.0f} s fixed (target {TARGET_S_PER_100:.0f} s: "
          f"{'met' if per100 + t0 <= TARGET_S_PER_100 else 'NOT met'}); speed-up 1 -> 2 workers of the runs "
          f"{speedup:.2f}x (target {TARGET_SPEEDUP}x: {'met' if speedup >= TARGET_SPEEDUP else 'NOT met'})")
    print(f"   Dask / local pool (2 workers, runs only): {ratio:.2f}x (target <= {TARGET_DASK_RATIO:.2f}: "
          f"{'met' if ratio <= TARGET_DASK_RATIO else 'NOT met'}); numbers of 1 worker, 2 workers and Dask "
          f"{'identical' if same else 'DIFFERENT'}")
    if not same:
        raise AssertionError("the Dask runs' numbers differ from the local pool's")


def _mean(runs: list[dict[str, float]], key: str) -> float:
    return float(np.mean([r[key] for r in runs]))


def _line(rs: list[dict[str, float]]) -> str:
    return (f"simulate {_mean(rs, 'simulate'):.2f}, sensors {_mean(rs, 'sensors'):.3f}, FE {_mean(rs, 'FE'):.2f} "
            f"({_mean(rs, 'fe_iterations'):.1f} iterations), OE {_mean(rs, 'OE'):.2f}; total {_mean(rs, 'total'):.2f} "
            f"(min-max {min(r['total'] for r in rs):.2f}-{max(r['total'] for r in rs):.2f})")


def main() -> None:
    print(f"   machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start (shared with other "
          "jobs: CPU seconds per run are the figure to trust, wall times scale with the load)")
    with tempfile.TemporaryDirectory() as tmp:
        cold = _compile_times(Path(tmp))
        warm = _compile_times(Path(tmp))
    print(f"   numba kernels of lon_gust (filter pass + EKF): cold cache {cold[0]:.1f} s CPU ({cold[1]:.1f} s "
          f"wall), warm cache {warm[0]:.2f} s CPU ({warm[1]:.2f} s wall; numba's import included)")
    st = _stages()
    steady: dict[str, list[dict[str, float]]] = {}
    for label, children in st.items():
        steady[label] = [r for c in children for r in c["steady"]]
        first = [c["first"] for c in children]
        again = [r for c in children for r in c["steady"] if r["design"] == 0 and r["seed"] == 0]
        print(f"   {label}, fresh process (CPU s, mean of {len(children)}): set-up (imports, trim, designs) "
              f"{float(np.mean([c['setup'] for c in children])):.2f}; first run (doublet, seed 0) {_line(first)}; "
              f"the same run again {_mean(again, 'total'):.2f}: cold cost "
              f"{_mean(first, 'total') - _mean(again, 'total'):.2f}")
        print(f"   {label}, steady state (CPU s, mean of {len(steady[label])} runs: {len(children)} processes x 3 "
              f"designs x seeds 0-{SEEDS - 1}): {_line(steady[label])}")
    a = steady["this tree"]
    met = "met" if _mean(a, "total") <= TARGET_RUN_CPU_S else "NOT met"
    if len(st) > 1:
        b = next(v for k, v in steady.items() if k != "this tree")
        print(f"   ratio release/this tree (steady state): FE {_mean(b, 'FE') / _mean(a, 'FE'):.2f}x, OE "
              f"{_mean(b, 'OE') / _mean(a, 'OE'):.2f}x, run {_mean(b, 'total') / _mean(a, 'total'):.2f}x")
    print(f"   target one run <= {TARGET_RUN_CPU_S} s of one core (steady state) -> {met} (load "
          f"{os.getloadavg()[0]:.1f}); a fresh process pays its set-up and cold cost once besides")
    runs = int(os.environ.get("SYSID_BENCH_SPEED_RUNS", "10"))
    if runs > 0:
        _throughput(runs)
        print(f"   (load average {os.getloadavg()[0]:.1f} at the end)")
