"""Monte Carlo statistics of estimates against a known truth: the one module behind the study's ``[monte_carlo]``
table (``pipeline.monte_carlo``) and the input-design comparison (``design.compare``).

Per parameter over the runs: mean, bias = mean − truth, the sample standard deviation (ddof = 1; undefined for
one run), RMSE about the truth, the mean Cramér-Rao σ of the runs (finite ones), σ/CRB and bias/σ, and the
coverage of the ±2σ(CRB) interval (the fraction of runs whose estimate lies within 2 of its own σ of the truth;
0.95 for an efficient, unbiased Gaussian estimator).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

COVERAGE_K = 2.0  # the ±2σ interval of the coverage


@dataclass(frozen=True)
class EstimateStats:
    runs: int
    mean: float | None
    bias: float | None
    std: float | None  # None with fewer than two runs
    rmse: float | None
    mean_crb: float | None  # None when no run has a finite σ
    coverage_2sigma: float | None

    @property
    def std_over_crb(self) -> float | None:
        return self.std / self.mean_crb if self.std is not None and self.mean_crb else None

    @property
    def bias_over_std(self) -> float | None:
        return self.bias / self.std if self.bias is not None and self.std else None


def estimate_stats(values: Sequence[float], crbs: Sequence[float], truth: float) -> EstimateStats:
    """Statistics of the runs' estimates ``values`` with their CRB σ ``crbs`` (same order) against ``truth``."""
    if not values:
        return EstimateStats(0, None, None, None, None, None, None)
    v = np.asarray(values, float)
    c = np.asarray(crbs, float)
    finite = [s for s in crbs if math.isfinite(s)]
    return EstimateStats(
        runs=int(v.size), mean=float(v.mean()), bias=float(v.mean() - truth),
        std=float(v.std(ddof=1)) if v.size > 1 else None, rmse=float(np.sqrt(np.mean((v - truth) ** 2))),
        mean_crb=float(np.mean(finite)) if finite else None,
        coverage_2sigma=float(np.mean(np.abs(v - truth) <= COVERAGE_K * c)) if c.size == v.size else None)
