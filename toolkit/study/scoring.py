"""Score estimates against the simulator truth and the DATCOM-style prediction: error in σ and in %.

``Fit`` is the report's view of one estimation (one model structure × one method): estimates, Cramér-Rao σ,
correlations, iteration history, measured and estimated outputs, inputs. ``score(fit, truth, prediction)``
turns it into a ``Scorecard``: one row per derivative with error vs truth in σ and %, error of the prediction
in %, and a verdict with the reason (correlation, low excitation, bias). Pure numpy; SI units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.estimation.validation.metrics import theil_inequality

# Identified well: within 2σ of truth (issue 6) and σ small. 2σ covers 95 % of a Gaussian estimate; 10 % relative
# σ is the usual flight-test threshold for a "well determined" derivative (Jategaonkar 2015, Sect. 11.3.1 uses
# a few % for primary derivatives; 10 % admits the weaker secondary ones).
WELL_SIGMA = 2.0
SMALL_REL_STD_PCT = 10.0
# Poorly identified: σ above 25 % of the value (little information: low excitation), or |ρ| above 0.9 with another
# parameter (input_design.md §4 flags correlations above 0.9), or more than 3σ from truth (bias, model error).
LOW_EXCITATION_REL_STD_PCT = 25.0
HIGH_CORRELATION = 0.9
BIAS_SIGMA = 3.0
NOT_DERIVATIVES = ("F_", "bx_", "by_", "b_", "x0_")


@dataclass(frozen=True)
class Fit:
    """Everything a report shows about one estimation; arrays are (samples, channels), SI units."""

    model: str
    structure: str
    method: str
    converged: bool
    reason: str
    iterations: int
    cost: float
    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    param_history: np.ndarray  # (iterations + 1, parameters): start values first
    cost_history: np.ndarray  # (iterations + 1,)
    time: np.ndarray  # (samples,), per-segment time from each maneuver's start
    output_names: tuple[str, ...]
    output_units: tuple[str, ...]
    measured: np.ndarray
    estimated: np.ndarray
    input_names: tuple[str, ...]
    input_units: tuple[str, ...]
    inputs: np.ndarray
    segments: tuple[tuple[str, int, int], ...]  # (maneuver, first sample, one past the last)
    settings: Mapping[str, Any] = field(default_factory=dict)
    start_values: Mapping[str, float] = field(default_factory=dict)

    @property
    def residuals(self) -> np.ndarray:
        return self.measured - self.estimated

    def value(self, name: str) -> float:
        return float(self.values[self.names.index(name)])


@dataclass(frozen=True)
class ValidationRecord:
    """Proof of match on a maneuver that was not used for estimation."""

    model: str
    method: str
    maneuver: str
    time: np.ndarray
    output_names: tuple[str, ...]
    output_units: tuple[str, ...]
    measured: np.ndarray
    predicted: np.ndarray

    def theil(self) -> dict[str, float]:
        return {n: theil_inequality(self.measured[:, i], self.predicted[:, i]) for i, n in enumerate(self.output_names)}


@dataclass(frozen=True)
class ScoreRow:
    name: str
    estimate: float
    std: float
    truth: float | None
    prediction: float | None
    start: float | None
    primary: bool
    max_corr: float
    max_corr_with: str

    @property
    def rel_std_pct(self) -> float:
        return 100.0 * self.std / abs(self.estimate) if self.estimate else math.inf

    @property
    def error_sigma(self) -> float | None:
        if self.truth is None:
            return None
        return (self.estimate - self.truth) / self.std if self.std > 0 else math.inf

    @property
    def error_pct(self) -> float | None:
        if self.truth is None or self.truth == 0:
            return None
        return 100.0 * (self.estimate - self.truth) / abs(self.truth)

    @property
    def prediction_error_pct(self) -> float | None:
        if self.truth is None or self.prediction is None or self.truth == 0:
            return None
        return 100.0 * (self.prediction - self.truth) / abs(self.truth)

    def within(self, k: float) -> bool | None:
        e = self.error_sigma
        return None if e is None else abs(e) <= k

    @property
    def verdict(self) -> str:
        """'good', 'fair' or 'poor'."""
        return _verdict(self)[0]

    @property
    def reason(self) -> str:
        return _verdict(self)[1]


def _verdict(row: ScoreRow) -> tuple[str, str]:
    reasons = []
    if abs(row.max_corr) > HIGH_CORRELATION:
        reasons.append(f"correlated with {row.max_corr_with} (ρ = {row.max_corr:+.2f})")
    if row.rel_std_pct > LOW_EXCITATION_REL_STD_PCT:
        reasons.append(f"low excitation (σ = {row.rel_std_pct:.0f} % of the value)")
    e = row.error_sigma
    if e is not None and abs(e) > BIAS_SIGMA:
        reasons.append(f"off truth by {e:+.1f}σ (bias or model error)")
    if reasons:
        return "poor", "; ".join(reasons)
    if (e is None or abs(e) <= WELL_SIGMA) and row.rel_std_pct <= SMALL_REL_STD_PCT:
        return "good", "within 2σ of truth, σ small" if e is not None else "σ small (no truth)"
    if e is not None and abs(e) > WELL_SIGMA:
        return "fair", f"{abs(e):.1f}σ from truth"
    return "fair", f"σ = {row.rel_std_pct:.0f} % of the value"


@dataclass(frozen=True)
class Scorecard:
    model: str
    structure: str
    method: str
    converged: bool
    reason: str
    iterations: int
    rows: tuple[ScoreRow, ...]

    def row(self, name: str) -> ScoreRow:
        for r in self.rows:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def primary(self) -> tuple[ScoreRow, ...]:
        return tuple(r for r in self.rows if r.primary)

    def primary_within(self, k: float) -> bool:
        return all(r.within(k) is True for r in self.primary)

    def verdict_line(self) -> str:
        """One line per model structure and method, for the summary."""
        good = [r.name for r in self.rows if r.verdict == "good"]
        poor = [r.name for r in self.rows if r.verdict == "poor"]
        prim = self.primary
        n_in = sum(1 for r in prim if r.within(WELL_SIGMA))
        n_in3 = sum(1 for r in prim if r.within(BIAS_SIGMA))
        head = "converged" if self.converged else f"NOT converged ({self.reason})"
        line = (f"{self.model} / {self.method.upper()}: {head} in {self.iterations} iterations; "
                f"{n_in}/{len(prim)} primary derivatives within 2σ of truth ({n_in3}/{len(prim)} within 3σ); "
                f"{len(good)}/{len(self.rows)} identified well")
        if poor:
            line += f"; poorly: {', '.join(poor)}"
        ok = self.converged and (not prim or n_in3 == len(prim))
        return ("ACCEPT — " if ok else "REVIEW — ") + line


def score(fit: Fit, truth: Mapping[str, float], prediction: Mapping[str, float],
          primary: Sequence[str] = ()) -> Scorecard:
    """Compare ``fit`` with ``truth`` and ``prediction`` (missing names give None entries)."""
    corr = np.asarray(fit.correlation, dtype=float)
    rows = []
    for i, name in enumerate(fit.names):
        if name.startswith(NOT_DERIVATIVES):
            continue  # process noise, biases and initial states are not derivatives
        c = corr[i].copy() if corr.size else np.zeros(len(fit.names))
        if c.size:
            c[i] = 0.0
        j = int(np.argmax(np.abs(c))) if c.size else 0
        rows.append(ScoreRow(
            name=name, estimate=float(fit.values[i]), std=float(fit.std[i]),
            truth=_get(truth, name), prediction=_get(prediction, name), start=_get(fit.start_values, name),
            primary=name in primary, max_corr=float(c[j]) if c.size else 0.0,
            max_corr_with=fit.names[j] if c.size else "",
        ))
    return Scorecard(fit.model, fit.structure, fit.method, fit.converged, fit.reason, fit.iterations, tuple(rows))


def _get(mapping: Mapping[str, float], name: str) -> float | None:
    v = mapping.get(name)
    return None if v is None or not math.isfinite(float(v)) else float(v)


def scorecard_table(card: Scorecard) -> list[dict[str, Any]]:
    """Rows as plain dicts (JSON, and the estimate tables compared between runs)."""
    return [{
        "name": r.name, "estimate": r.estimate, "std": r.std, "rel_std_pct": r.rel_std_pct, "truth": r.truth,
        "prediction": r.prediction, "error_sigma": r.error_sigma, "error_pct": r.error_pct,
        "prediction_error_pct": r.prediction_error_pct, "primary": r.primary, "verdict": r.verdict,
        "reason": r.reason,
    } for r in card.rows]
