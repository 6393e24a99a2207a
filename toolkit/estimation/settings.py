"""Type and range checks of estimator settings and case-file numbers (issue 23 defects 6 and 7).

``max_iterations = -5`` ran unbounded and was stored, ``max_iterations = "many"`` was stored, ``dt = "fast"`` was
a ValueError traceback. The options dataclasses (FEMOptions, OEMOptions, EEMOptions) call :func:`validate` from
``__post_init__``; the case-file reader calls :func:`sample_interval` for ``[data] dt``.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

from toolkit.errors import InputError

MAX_ITERATIONS = 10_000  # far above any textbook case (15-50); a typo like 1e9 would run for days
# (lower, upper) of the numeric settings, inclusive; a float range is open at 0 where the lower bound is 0.0
RANGES: dict[str, tuple[float, float]] = {
    "max_iterations": (1, MAX_ITERATIONS),
    "max_halvings": (0, 100),
    "r_update_from": (0, MAX_ITERATIONS),
    "tolerance": (0.0, 1.0),
    "step": (0.0, 0.1),
    "linearisation_step": (0.0, 0.1),
    "lm_lambda": (0.0, 1e12),
}
MAX_DT_S = 10.0  # a sample interval above 10 s is no flight-test record


def _check_int(name: str, value: Any, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f"{where}setting '{name}' = {value!r}: must be a whole number")
    lo, hi = RANGES.get(name, (0, math.inf))
    if not lo <= value <= hi:
        raise InputError(f"{where}setting '{name}' = {value!r}: must be a whole number in {lo:g}..{hi:g}")


def _check_float(name: str, value: Any, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}setting '{name}' = {value!r}: must be a number")
    lo, hi = RANGES.get(name, (-math.inf, math.inf))
    if not (math.isfinite(value) and (value > lo if lo == 0.0 else value >= lo) and value <= hi):
        bound = f"above 0 and at most {hi:g}" if lo == 0.0 else f"in {lo:g}..{hi:g}"
        raise InputError(f"{where}setting '{name}' = {value!r}: must be a finite number {bound}")


def validate(options: Any, where: str = "") -> None:
    """Check every field of an options dataclass against its annotation (int, float, bool, str, Literal) and
    RANGES; an InputError names the setting, its value and the allowed range."""
    hints = typing.get_type_hints(type(options))
    for f in dataclasses.fields(options):
        value = getattr(options, f.name)
        hint = hints.get(f.name)
        if hint is int:
            _check_int(f.name, value, where)
        elif hint is float:
            _check_float(f.name, value, where)
        elif hint is bool and not isinstance(value, bool):
            raise InputError(f"{where}setting '{f.name}' = {value!r}: must be true or false")
        elif hint is str and not isinstance(value, str):
            raise InputError(f"{where}setting '{f.name}' = {value!r}: must be a string")
        elif typing.get_origin(hint) is typing.Literal and value not in typing.get_args(hint):
            raise InputError(f"{where}setting '{f.name}' = {value!r}: must be one of "
                             f"{', '.join(map(repr, typing.get_args(hint)))}")


def sample_interval(value: Any, where: str) -> float:
    """``[data] dt`` of a case file: a positive finite number of seconds, at most MAX_DT_S."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where} [data]: dt = {value!r} must be a number of seconds")
    if not (math.isfinite(value) and 0 < value <= MAX_DT_S):
        raise InputError(f"{where} [data]: dt = {value!r} must be positive and at most {MAX_DT_S:g} s")
    return float(value)


