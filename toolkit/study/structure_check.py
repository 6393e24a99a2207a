"""The model-structure check (issue 19, acceptance 4): candidate structures of one model compared on the same flight.

Each candidate is estimated (start values by equation error, then the filter error by default) on the model's
estimation maneuvers, then judged by evidence that needs no simulator truth — what a flight-test engineer has:

- the likelihood: −2 ln L = N·ln det R̂ + N·n_y·(1 + ln 2π) with R̂ the residuals' covariance (the filter
  error's innovations, the output error's output errors; Jategaonkar 2015, Eq. 4.12), and from it Akaike's and the
  Bayesian information criterion, AIC = −2 ln L + 2k, BIC = −2 ln L + k·ln N (k free parameters, process noise
  included; Jategaonkar 2015, Sect. 11.2.2 / Klein & Morelli 2006, Eqs. 5.75-5.76);
- the likelihood ratio against the first candidate (the reference, usually the simplest): 2(ln L − ln L₀), χ² with
  the parameter-count difference as degrees of freedom when the candidate extends it;
- the proof of match on the validation maneuvers: the mean Theil inequality coefficient U over the outputs of the
  open-loop simulation (U ≤ 0.3 passes, docs/study.md);
- the residuals' whiteness: the share of the autocorrelation lags 1..``WHITENESS_LAGS`` outside the 95 % band
  ±1.96/√N, mean over the outputs (white residuals: 5 %).

The winner is the candidate with the lowest BIC (penalising the added terms by ln N each; converged or not, see
``check_structures``); the check states its evidence. The truth never enters the choice; the study's scoring of the
winner does that afterwards.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.study import catalog
from toolkit.study.estimate import estimate

# Autocorrelation lags tested for whiteness (0.2 s at 50 Hz: the short period's time scale).
WHITENESS_LAGS = 10
# 95 % band of a white sequence's autocorrelation estimate: ±1.96/√N (Box & Jenkins).
WHITE_BAND_Z = 1.96


@dataclass(frozen=True)
class CandidateResult:
    """One candidate structure's evidence on the flight (NaN where the estimation failed)."""

    structure: str
    converged: bool
    k: int  # free parameters
    n: int  # samples
    neg2loglik: float
    theil_mean: float  # validation maneuvers, open loop; NaN without validation maneuvers
    whiteness_outside: float  # share of autocorrelation lags outside the 95 % band
    note: str = ""
    result: Any = None  # the EstimationResult (None when it failed)

    @property
    def aic(self) -> float:
        return self.neg2loglik + 2.0 * self.k

    @property
    def bic(self) -> float:
        return self.neg2loglik + self.k * math.log(self.n) if self.n > 0 else math.nan


@dataclass(frozen=True)
class StructureCheck:
    """The candidates of one model, the winner and the evidence as sentences for the report."""

    model: str
    method: str
    candidates: tuple[CandidateResult, ...]
    winner: str

    def candidate(self, name: str) -> CandidateResult:
        return next(c for c in self.candidates if c.structure == name)

    def problem(self) -> str:
        """One sentence: is the spec's structure (the first candidate) adequate, and if not, which terms and which
        evidence say so."""
        ref = self.candidates[0]
        if not self.winner:
            return f"Model '{self.model}': no candidate structure could be estimated."
        if self.winner == ref.structure:
            return (f"Model '{self.model}': the spec's structure '{ref.structure}' is the best of the candidates "
                    f"({', '.join(c.structure for c in self.candidates)}; lowest BIC, {self.method}).")
        win = self.candidate(self.winner)
        terms = catalog.structure_class(win.structure).terms
        lr = ref.neg2loglik - win.neg2loglik
        return (f"Model '{self.model}': the spec's structure '{ref.structure}' cannot represent the aircraft at the "
                f"planned inputs — '{win.structure}'" + (f" ({terms})" if terms else "")
                + f" explains the same flight better: likelihood ratio {lr:.0f} for {win.k - ref.k} more free "
                f"parameter(s), BIC lower by {ref.bic - win.bic:.0f}, validation Theil U {ref.theil_mean:.3f} → "
                f"{win.theil_mean:.3f}, residual autocorrelation outside the 95 % band "
                f"{100 * ref.whiteness_outside:.0f} % → {100 * win.whiteness_outside:.0f} % of lags ({self.method}). "
                f"The model is estimated and scored with '{win.structure}'.")

    def evidence(self) -> list[str]:
        ref = self.candidates[0]
        out = []
        for c in self.candidates:
            if not math.isfinite(c.neg2loglik):
                out.append(f"{c.structure}: not estimated ({c.note})")
                continue
            lr = ref.neg2loglik - c.neg2loglik
            dk = c.k - ref.k
            out.append(f"{c.structure}: {'converged' if c.converged else 'NOT converged'}, k = {c.k}, "
                       f"-2 ln L = {c.neg2loglik:.1f}, AIC {c.aic:.1f}, BIC {c.bic:.1f}"
                       + (f", likelihood ratio against {ref.structure} {lr:.1f} for {dk} parameter(s)" if c is not ref
                          else "")
                       + f", validation Theil U {c.theil_mean:.3f}, residual autocorrelation outside the 95 % band "
                         f"{100 * c.whiteness_outside:.0f} % of lags")
        return out


def neg2_log_likelihood(residuals: np.ndarray) -> float:
    """−2 ln L of Gaussian residuals (N × n_y) with their own covariance: N·ln det R̂ + N·n_y·(1 + ln 2π)."""
    n, ny = residuals.shape
    R = residuals.T @ residuals / n
    sign, logdet = np.linalg.slogdet(R)
    if sign <= 0:
        return math.nan
    return float(n * logdet + n * ny * (1.0 + math.log(2.0 * math.pi)))


def whiteness_outside(residuals: np.ndarray, lags: int = WHITENESS_LAGS) -> float:
    """Mean over the outputs of the share of autocorrelation lags 1..``lags`` outside ±1.96/√N."""
    n = residuals.shape[0]
    band = WHITE_BAND_Z / math.sqrt(n)
    shares = []
    for j in range(residuals.shape[1]):
        r = residuals[:, j] - residuals[:, j].mean()
        r0 = float(r @ r)
        if r0 <= 0:
            continue
        rho = np.array([float(r[:-k] @ r[k:]) / r0 for k in range(1, lags + 1)])
        shares.append(float(np.mean(np.abs(rho) > band)))
    return float(np.mean(shares)) if shares else math.nan


def check_structures(spec: Any, ctx: Any, records: Mapping[str, Any], model: Any, candidates: Sequence[str],
                     method: str, *, structure_starts: Callable[..., dict[str, float]],
                     validate: Callable[..., list]) -> StructureCheck:
    """Estimate every candidate structure of ``model`` (a ModelSpec) on the flight ``records`` and pick one.
    ``structure_starts`` and ``validate``: the study's (``experiment.check_structures`` passes them)."""
    est_specs = spec.estimation_maneuvers(model)
    trim = ctx.trims[est_specs[0].condition]
    scenario = spec.scenario(est_specs[0].condition)
    measured = tuple(records[est_specs[0].name].measured.names)
    out = []
    for name in candidates:
        try:
            structure = catalog.build(name, trim, scenario, measured).with_priors(model.priors)
            rule = spec.estimation.input_rule
            est = [structure.segment(records[m.name], ctx.trims[m.condition], rule) for m in est_specs]
            val = [structure.segment(records[m.name], ctx.trims[m.condition], rule)
                   for m in spec.validation_maneuvers(model)]
            notes: list[str] = []
            starts = structure_starts(structure, est, [(records[m.name], ctx.trims[m.condition]) for m in est_specs],
                                      ctx, spec, notes)
            fit = estimate(structure, est, starts, method, spec.estimation.max_iterations, spec.estimation.tolerance,
                           ctx.prediction).result
        except (ToolkitError, ArithmeticError, np.linalg.LinAlgError) as exc:
            out.append(CandidateResult(name, False, 0, 0, math.nan, math.nan, math.nan, f"{type(exc).__name__}: {exc}"))
            continue
        # the structure's own outputs (the filter error appends sensed surfaces' readings: surface_states)
        res = (np.vstack(fit.measured) - np.vstack(fit.outputs))[:, :structure.model.ny]
        vals = validate(model, structure, fit, val)
        theil = [u for v in vals for u in v.theil().values() if math.isfinite(u)]
        out.append(CandidateResult(name, bool(fit.converged), int(np.count_nonzero(fit.free)), int(res.shape[0]),
                                   neg2_log_likelihood(res), float(np.mean(theil)) if theil else math.nan,
                                   whiteness_outside(res), result=fit))
    # Lowest BIC of every estimated candidate, converged or not: the Gauss-Newton steps only ever lower the cost
    # (step halving), so a candidate stopped early would only score better at its minimum. (Preferring converged
    # ones dropped the c172p's gust structures in turbulence, stopped at the exact pass's iteration limit with
    # -2 ln L 5000 below the converged ones'; issue 19.)
    ok = [c for c in out if math.isfinite(c.bic)]
    winner = min(ok, key=lambda c: c.bic).structure if ok else ""
    return StructureCheck(model.name, method, tuple(out), winner)
