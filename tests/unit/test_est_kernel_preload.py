"""``accel.jit.preload``: a fresh process loads every numba loop a real pass runs (the one-row and side-by-side
filter passes, the EKF) with the argument types of those passes, so the passes after it load or compile nothing
(the Monte Carlo runner's warm-up, ``runner.prestart``); below ``JIT_MIN_SAMPLES`` it loads nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_CHILD = """
import json
import numpy as np
from toolkit.estimation.accel import jit
from toolkit.estimation.fem_ekf import ekf_pass
from toolkit.estimation.simulate import filter_pass, simulate_outputs
from tests.unit.test_est_kernel import _hfb_inputs, HFB_START
from toolkit.estimation.models.hfb320 import model
m = model()
assert not jit.preload(m, jit.JIT_MIN_SAMPLES - 1)  # the automatic choice keeps such records off numba
assert jit.preload(m, jit.JIT_MIN_SAMPLES)
k = jit.jit_for(m)
names = ("filter_pass", "filter_pass_lanes", "ekf")
before = {n: [str(s) for s in getattr(k.mod, n).signatures] for n in names}
t, u, z, x0 = _hfb_inputs(jit.JIT_MIN_SAMPLES)
rows = HFB_START[None] * (1.0 + 0.01 * np.arange(5)[:, None])
per_row = np.repeat(x0, 5, axis=0)
with jit.use_jit(True):
    for x in (x0, per_row):
        filter_pass(m, t, u, z, x, rows, np.full((5, m.nx, m.ny), 1e-4))
        simulate_outputs(m, t, u, x, rows)
        ekf_pass(m, t, u, z, x, rows, np.full((5, m.nx), 1e-3), np.full((5, m.ny), 1e-2), 1e-5)
    filter_pass(m, t, u, z, x0, rows[:1], np.full((1, m.nx, m.ny), 1e-4))
    simulate_outputs(m, t, u, x0, rows[:1])
    ekf_pass(m, t, u, z, x0, rows[:1], np.full((1, m.nx), 1e-3), np.full((1, m.ny), 1e-2), 1e-5)
after = {n: [str(s) for s in getattr(k.mod, n).signatures] for n in names}
print(json.dumps([before, after]))
"""


def test_preload_loads_what_the_passes_run() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("SYSID_JIT", None)
    proc = subprocess.run([sys.executable, "-c", _CHILD], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    before, after = json.loads(proc.stdout.strip().splitlines()[-1])
    assert all(before[n] for n in before), before  # every loop loaded by the preload
    assert after == before  # the real passes needed no other signature: nothing loaded or compiled in them
