"""Filter-error maximum likelihood (book Ch. 5): the dispatcher above its formulations.

``FEMOptions.formulation`` picks the estimator: ``"relaxation"`` the textbook iteration of ``ml_fem2`` with a
closed-form diagonal R (``fem_relaxation``, book Sec. 5.5); ``"exact"`` that result refined by the exact
likelihood with the measurement noise among the parameters (``fem_exact``); ``"ekf"`` the same likelihood along
the time-varying extended Kalman filter (``fem_ekf``). The formulations import none of each other's dispatcher:
this module sits above all three (tests/unit/test_import_cycles.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation.accel.blas import single_threaded_blas
from toolkit.estimation.fem_ekf import EKFFilterError
from toolkit.estimation.fem_exact import exact_pass
from toolkit.estimation.fem_options import FORMULATIONS, FEMOptions
from toolkit.estimation.fem_relaxation import FilterError, run_filter_error
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult

__all__ = ["FORMULATIONS", "FEMOptions", "filter_error"]


def filter_error(problem: Problem, options: FEMOptions | None = None,
                 progress: Callable[[int, float], None] | None = None) -> EstimationResult:
    """Estimate the free parameters (system and F) by the nonlinear filter error method."""
    opt = options or FEMOptions()
    if opt.formulation not in FORMULATIONS:
        raise InputError(f"FEMOptions.formulation '{opt.formulation}': use one of {', '.join(FORMULATIONS)}")
    if opt.riccati in ("care", "discrete"):
        import scipy.linalg  # noqa: F401  (load scipy and its BLAS before limiting the BLAS threads)
    # a diverging trial step gives inf/nan, which the iteration detects and halves: numpy's warnings about it are noise
    with single_threaded_blas(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        res = run_filter_error(problem, opt, FilterError(problem, opt), "fem", progress)
        if opt.formulation == "exact":
            res = exact_pass(problem, opt, res, progress)
        elif opt.formulation == "ekf":
            res = exact_pass(problem, opt, res, progress, EKFFilterError)
        return res
