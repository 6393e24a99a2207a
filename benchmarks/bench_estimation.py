"""Wall time of the reference estimations, with the ratio to the textbook code under GNU Octave.

HFB-320 filter error is timed in a fresh process (start-up and imports included), as the issue's target
(≤ 1 s on the 2-core machine) is stated: best of 3, by default (the perturbation rows split with a worker
process when the load average leaves a core free), with the worker forced (``SYSID_WORKERS=2``), serially
(``SYSID_WORKERS=1``) and on the numpy path without the compiled kernels (``SYSID_KERNELS=0``, the code
before them). The others are timed in-process after one warm-up import.
The load average is printed with each figure: other jobs on the 2 cores inflate wall time (CPU time, which
counts the worker process too, is the steadier figure). Octave figures (shared README
flight_test/hfb320_lon): about 74 s for filter error (12 iterations) and about 25 s for output error.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

OCTAVE_FEM_S = 74.0
OCTAVE_OEM_S = 25.0
TARGET_FEM_S = 1.0
ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "maneuvers" / "reference"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def _fresh_process(case: str, method: str, env: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall, CPU) seconds of ``python -m toolkit estimate`` in a new interpreter (CPU includes the worker)."""
    with tempfile.TemporaryDirectory() as tmp:
        c0 = _children_cpu()
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "toolkit", "estimate", str(CASES / case), "--method", method,
                        "--json", str(Path(tmp) / "r.json")], cwd=ROOT, check=True, capture_output=True,
                       env={**os.environ, **(env or {})})
        return time.perf_counter() - t0, _children_cpu() - c0


def _fresh_library(case: str, method: str) -> tuple[float, float]:
    """(wall, CPU) seconds of a new interpreter that imports toolkit.estimation and runs one case."""
    code = ("import warnings; warnings.simplefilter('ignore'); from toolkit.cases import estimate, load_case; "
            f"estimate(load_case({str(CASES / case)!r}), {method!r})")
    c0 = _children_cpu()
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - t0, _children_cpu() - c0


def _in_process(case: str, method: str) -> tuple[float, float, int]:
    from toolkit.cases import estimate, load_case
    from toolkit.errors import ToolkitWarning

    c = load_case(CASES / case)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)
        t0, c0 = time.perf_counter(), time.process_time()
        r = estimate(c, method)
        return time.perf_counter() - t0, time.process_time() - c0, r.iterations


def _best(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return min(r[0] for r in runs), min(r[1] for r in runs)


def main() -> None:
    variants = [("default (worker process when the load leaves a core free)", {}, 3),
                ("worker process forced, SYSID_WORKERS=2", {"SYSID_WORKERS": "2"}, 3),
                ("serial, SYSID_WORKERS=1", {"SYSID_WORKERS": "1"}, 3),
                ("numpy path without kernels, SYSID_KERNELS=0", {"SYSID_KERNELS": "0"}, 1)]
    walls = {}
    for label, env, n in variants:
        load = _load()
        best, cpu = _best([_fresh_process("hfb320_lon.toml", "fem", env) for _ in range(n)])
        walls[label] = best
        verdict = f"target {TARGET_FEM_S:.1f} s {'met' if best <= TARGET_FEM_S else 'NOT met'}" if not env else ""
        print(f"   HFB-320 filter error, fresh `python -m toolkit estimate` (start-up included), {label}, best of {n}: "
              f"wall {best:.2f} s, CPU {cpu:.2f} s ({load}); Octave {OCTAVE_FEM_S:.0f} s -> "
              f"{OCTAVE_FEM_S / best:.0f}x faster {verdict}".rstrip(), flush=True)
    base = walls[variants[3][0]]
    print(f"   kernels over the numpy path (fresh-process wall): {base / walls[variants[2][0]]:.1f}x serial, "
          f"{base / walls[variants[1][0]]:.1f}x with the worker", flush=True)
    load = _load()
    best, cpu = _best([_fresh_library("hfb320_lon.toml", "fem") for _ in range(3)])
    print(f"   HFB-320 filter error, fresh process via the library (no CLI start-up), best of 3: wall {best:.2f} s, "
          f"CPU {cpu:.2f} s ({load}); Octave {OCTAVE_FEM_S:.0f} s -> {OCTAVE_FEM_S / best:.0f}x faster", flush=True)
    rows = [("hfb320_lon.toml", "fem", OCTAVE_FEM_S), ("hfb320_lon.toml", "oem", OCTAVE_OEM_S),
            ("dhc2_lat.toml", "fem", None), ("dhc2_lat.toml", "fem-linear", None), ("dhc2_lat.toml", "oem", None),
            ("unstable_ac.toml", "fem", None), ("unstable_ac.toml", "fem-linear", None),
            ("unstable_ac.toml", "oem", None)]
    for case, method, octave in rows:
        dt, cpu, it = _in_process(case, method)
        ratio = f"; Octave {octave:.0f} s -> {octave / dt:.0f}x" if octave else ""
        print(f"   {case:<18} {method:<11} wall {dt:6.2f} s, CPU {cpu:6.2f} s in-process (CPU of this process only), "
              f"{it:2d} iterations{ratio}", flush=True)


if __name__ == "__main__":
    main()
