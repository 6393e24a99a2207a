"""Small picklable tasks for the Monte Carlo runner (tests, benchmarks and examples).

``noise_statistics`` draws Gaussian samples from the run's own stream and returns their mean and standard
deviation; ``params["sleep_s"]`` makes a run last a while (used to kill a study mid-run in tests);
``params["fail"]`` makes it raise; ``params["warm"]``: whether ``mark_warm`` ran in the run's process.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

_WARMED: list[int] = []  # pids of the processes in which mark_warm ran


def mark_warm() -> None:
    """A worker warm-up (``runner.prestart``) that leaves its trace: ``noise_statistics`` with ``params["warm"]``
    reports whether it ran in the run's process."""
    _WARMED.append(os.getpid())


def noise_statistics(params: Mapping[str, Any], seed: np.random.SeedSequence) -> dict[str, Any]:
    if params.get("warm"):
        return {"warm": os.getpid() in _WARMED}
    if params.get("fail"):
        raise ValueError(f"run asked to fail (params {dict(params)})")
    rng = np.random.default_rng(seed)
    n = int(params.get("n", 1000))
    x = rng.normal(float(params.get("mean", 0.0)), float(params.get("std", 1.0)), n)
    if params.get("sleep_s"):
        time.sleep(float(params["sleep_s"]))
    return {"mean": float(np.mean(x)), "std": float(np.std(x, ddof=1)), "first": float(x[0])}
