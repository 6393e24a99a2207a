"""Model validation: proof of match on maneuvers not used for estimation, residual analysis, plausibility.

``validate(result, problem, validation_maneuvers)`` -> ``ValidationReport`` (frozen, ``to_dict()``):

- ``matches``: per validation maneuver the open-loop prediction (and, for filter error, the one-step
  prediction of the filter with the identified K), with Theil U, normalised RMS error and R² per output
  (``metrics``);
- ``whiteness``: residual autocorrelation and the Ljung-Box whiteness test per output on the estimation
  maneuvers (``residuals``);
- ``bounds``: Cramér-Rao σ beside the coloured-residual corrected σ (Morelli & Klein);
- ``modes``: eigenvalues of the identified linearised model, named; ``mode_comparison`` against truth and
  prediction modes when given; ``signs``: primary derivatives against their expected signs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.estimation.problem import Maneuver, Problem
from toolkit.estimation.result import EstimationResult
from toolkit.estimation.validation.metrics import (
    MatchRecord,
    OutputFit,
    coefficient_of_determination,
    normalised_rms_error,
    proof_of_match,
    result_problem,
    theil_inequality,
)
from toolkit.estimation.validation.modes import (
    IdentifiedMode,
    ModeComparison,
    SignCheck,
    check_signs,
    compare_modes,
    expected_signs,
    identified_modes,
    name_modes,
)
from toolkit.estimation.validation.residuals import (
    WHITENESS_ALPHA,
    WHITENESS_LAGS,
    ColouredBounds,
    Whiteness,
    coloured_bounds,
    corrected_bounds,
    whiteness,
)

THEIL_ACCEPT = 0.3  # Theil U below this on every output: an acceptable proof of match (Jategaonkar 2015, Ch. 11
# quotes 0.25-0.3 as the usual limit; section not verified)

__all__ = [
    "THEIL_ACCEPT", "WHITENESS_ALPHA", "WHITENESS_LAGS", "ColouredBounds", "IdentifiedMode", "MatchRecord",
    "ModeComparison", "OutputFit", "SignCheck", "ValidationReport", "Whiteness", "check_signs",
    "coefficient_of_determination", "coloured_bounds", "compare_modes", "expected_signs", "identified_modes",
    "name_modes", "normalised_rms_error", "proof_of_match", "theil_inequality", "validate", "whiteness",
]


@dataclass(frozen=True)
class ValidationReport:
    method: str
    matches: tuple[MatchRecord, ...]
    whiteness: tuple[Whiteness, ...]
    bounds: ColouredBounds | None
    modes: tuple[IdentifiedMode, ...]
    mode_comparison: tuple[ModeComparison, ...] = ()
    signs: tuple[SignCheck, ...] = ()
    notes: tuple[str, ...] = field(default=())

    def theil(self, maneuver: str | None = None, mode: str = "open-loop") -> dict[str, float]:
        """Theil U per output for one validation maneuver (default the first) run ``mode``."""
        recs = [m for m in self.matches if m.mode == mode and (maneuver is None or m.maneuver == maneuver)]
        return recs[0].theil() if recs else {}

    @property
    def match_ok(self) -> bool:
        """Every output of every open-loop (output error) or filter (filter error) record has U < THEIL_ACCEPT."""
        mode = "filter" if self.method.startswith("fem") else "open-loop"
        recs = [m for m in self.matches if m.mode == mode]
        return bool(recs) and all(f.theil < THEIL_ACCEPT for m in recs for f in m.fits)

    @property
    def white(self) -> bool:
        return bool(self.whiteness) and all(w.white for w in self.whiteness)

    @property
    def wrong_signs(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.signs if not s.ok)

    def verdict(self) -> str:
        """One pass/fail line for a report."""
        parts = [f"proof of match {'PASS' if self.match_ok else 'FAIL'} (Theil U < {THEIL_ACCEPT:g})" if
                 self.matches else "no validation maneuver",
                 f"residuals {'white' if self.white else 'coloured'} (Ljung-Box, {WHITENESS_LAGS} lags, "
                 f"α = {WHITENESS_ALPHA:g})"]
        parts.append("signs as expected" if not self.wrong_signs else f"unexpected sign: {', '.join(self.wrong_signs)}")
        return f"{self.method}: " + "; ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method, "verdict": self.verdict(), "match_ok": self.match_ok, "white": self.white,
            "matches": [m.to_dict() for m in self.matches],
            "whiteness": [w.to_dict() for w in self.whiteness],
            "bounds": None if self.bounds is None else self.bounds.to_dict(),
            "modes": [m.to_dict() for m in self.modes],
            "mode_comparison": [c.to_dict() for c in self.mode_comparison],
            "signs": [s.to_dict() for s in self.signs],
            "notes": list(self.notes),
        }


def validate(result: EstimationResult, problem: Problem, validation_maneuvers: Sequence[Maneuver] = (), *,
             trim: Mapping[str, float] | None = None, reference_modes: Sequence[Any] = (),
             signs: str | Path | Mapping[str, tuple[str, str]] | None = None,
             coloured: bool = True, max_lag: int | str | None = "auto", cross: bool = True,
             gain: str = "identified") -> ValidationReport:
    """Validate an estimation ``result`` of ``problem`` (the problem it was estimated on).

    ``validation_maneuvers``: maneuvers not used for estimation (same model inputs/outputs). ``trim``: {V,
    alpha, theta} to complete a (p, r) lateral model for the dutch roll and spiral. ``reference_modes``:
    objects with name, omega_n, zeta, source (truth, prediction). ``signs``: a CSV path or a table name ->
    (sign, reason) (default the toolkit's table). ``coloured``: compute the coloured-residual bounds, summing
    lags up to ``max_lag`` ("auto", an int, or None for all lags), with the cross-correlations between outputs
    (``cross``; ``residuals`` docstring). ``gain``: the filter predictions use the identified K of the first
    estimation maneuver ("identified") or a gain recomputed per validation maneuver ("recomputed").
    """
    p = result_problem(result, problem)
    values = np.asarray(result.values, float)
    notes: list[str] = []
    matches = proof_of_match(result, problem, validation_maneuvers, gain)
    if result.K is not None and len(result.K) > 1 and validation_maneuvers and gain == "identified":
        notes.append("filter predictions use the gain of the first estimation maneuver")
    if any("@" in n for n in p.names if not n.startswith("x0_")) and validation_maneuvers:
        notes.append("per-maneuver parameters: the first maneuver's copy is used on validation maneuvers")
    white = whiteness(p.model.outputs, result.residuals)
    bounds = corrected_bounds(result, problem, max_lag, cross) if coloured else None
    modes = identified_modes(p, values, trim)
    comparison: list[ModeComparison] = []
    by_source: dict[str, list[Any]] = {}
    for ref in reference_modes:
        by_source.setdefault(str(getattr(ref, "source", "reference")), []).append(ref)
    for src, refs in by_source.items():
        comparison.extend(compare_modes(modes, refs, src))
    table = signs if isinstance(signs, Mapping) else expected_signs(signs)
    free = np.asarray(result.free, bool)
    checks = check_signs([n for n, f in zip(result.names, free, strict=True) if f], values[free], table)
    return ValidationReport(result.method, matches, white, bounds, modes, tuple(comparison), checks, tuple(notes))
