"""A case file (``toolkit.estimation.case``) estimated with ``fd-eem`` or ``fd-oem`` (the ``estimate`` verb)."""

from __future__ import annotations

from typing import Any

from toolkit.errors import InputError
from toolkit.estimation.frequency.common import FDOptions
from toolkit.estimation.frequency.fdoem import frequency_output_error
from toolkit.estimation.frequency.ftr import fourier_regression
from toolkit.estimation.result import EstimationResult

METHODS = ("fd-eem", "fd-oem")


def estimate_case(case: Any, method: str, **options: Any) -> EstimationResult:
    """Run ``method`` on a loaded case's problem with ``FDOptions(**options)`` (band_hz, delays, fixed, ...)."""
    if method not in METHODS:
        raise InputError(f"unknown frequency-domain method '{method}' (use {', '.join(METHODS)})")
    try:
        opt = FDOptions(**{k: v for k, v in options.items() if v is not None})
    except TypeError as exc:
        raise InputError(f"{case.path}: {method}: {exc}") from None
    run = fourier_regression if method == "fd-eem" else frequency_output_error
    return run(case.problem, opt)
