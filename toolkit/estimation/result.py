"""The result of one estimation: everything a report needs, so reporting never re-estimates."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class EstimationResult:
    """Estimates with Cramér-Rao standard deviations, correlations, history, residuals, R, F and K.

    ``names``/``values``/``free`` cover the full parameter vector (model parameters, F_<state>, x0 entries);
    ``std`` is NaN for fixed entries. ``correlation`` and ``information`` are over the free entries, in the
    order of ``free_names``. ``history_values`` (iterations + 1, n) and ``history_cost`` hold the accepted
    iterates. ``outputs``, ``measured`` and ``residuals`` are per maneuver, (N_k, ny).
    """

    method: str
    names: tuple[str, ...]
    values: np.ndarray
    free: np.ndarray
    std: np.ndarray
    kinds: tuple[str, ...]
    free_names: tuple[str, ...]
    correlation: np.ndarray
    information: np.ndarray
    cost: float
    iterations: int
    converged: bool
    stop_reason: str
    history_values: np.ndarray
    history_cost: np.ndarray
    output_names: tuple[str, ...]
    state_names: tuple[str, ...]
    maneuver_names: tuple[str, ...]
    time: tuple[np.ndarray, ...]
    outputs: tuple[np.ndarray, ...]
    measured: tuple[np.ndarray, ...]
    R: np.ndarray
    F: np.ndarray | None = None
    K: tuple[np.ndarray, ...] | None = None
    correlated: tuple[tuple[str, str, float], ...] = ()
    settings: dict[str, Any] = field(default_factory=dict)
    prior: np.ndarray | None = None  # a priori values over the full vector (NaN: none); None without priors
    prior_std: np.ndarray | None = None  # their σ (inf: none)
    prior_penalty: float = 0.0  # ½ Σ ((θ̂ − θp)/σp)² at the estimate

    @property
    def residuals(self) -> tuple[np.ndarray, ...]:
        return tuple(z - y for z, y in zip(self.measured, self.outputs, strict=True))

    @property
    def std_percent(self) -> np.ndarray:
        """σ as a percentage of |estimate| (inf for an estimate of zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return 100.0 * self.std / np.abs(self.values)

    def value(self, name: str) -> float:
        return float(self.values[self.names.index(name)])

    def sigma(self, name: str) -> float:
        return float(self.std[self.names.index(name)])

    @property
    def prior_names(self) -> tuple[str, ...]:
        """Free parameters that carried a prior (a priori weighting)."""
        if self.prior is None or self.prior_std is None:
            return ()
        return tuple(n for i, n in enumerate(self.names)
                     if self.free[i] and np.isfinite(self.prior[i]) and np.isfinite(self.prior_std[i]))

    def prior_table(self) -> list[dict[str, float | str]]:
        """Per constrained parameter: prior value and σ, estimate, posterior σ (CRB with the prior), the ratio
        σ_post/σ_prior (1: the data added nothing) and the shift (θ̂ − θp)/σp (how far the data moved it)."""
        out: list[dict[str, float | str]] = []
        for n in self.prior_names:
            i = self.names.index(n)
            assert self.prior is not None and self.prior_std is not None
            p, sp = float(self.prior[i]), float(self.prior_std[i])
            out.append({"name": n, "prior": p, "prior_std": sp, "value": float(self.values[i]),
                        "posterior_std": float(self.std[i]), "std_ratio": float(self.std[i] / sp),
                        "shift_sigmas": float((self.values[i] - p) / sp)})
        return out

    @property
    def estimates(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.values, strict=True)}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: method, converged, iterations, cost, parameters {NAME: {value, std}} and more."""
        params = {}
        pct = self.std_percent
        for i, n in enumerate(self.names):
            if self.kinds[i] == "x0" and not self.free[i]:
                continue
            params[n] = {"value": float(self.values[i]),
                         "std": None if not np.isfinite(self.std[i]) else float(self.std[i]),
                         "std_percent": None if not np.isfinite(pct[i]) else float(pct[i]),
                         "free": bool(self.free[i]), "kind": self.kinds[i]}
            if self.prior is not None and self.prior_std is not None and n in self.prior_names:
                params[n]["prior"] = float(self.prior[i])
                params[n]["prior_std"] = float(self.prior_std[i])
        return {
            "method": self.method,
            "converged": bool(self.converged),
            "stop_reason": self.stop_reason,
            "iterations": int(self.iterations),
            "cost": float(self.cost),
            "parameters": params,
            "R": {n: float(r) for n, r in zip(self.output_names, self.R, strict=True)},
            "F": None if self.F is None else {f"F_{s}": float(v) for s, v in zip(self.state_names, self.F,
                                                                                  strict=True)},
            "K": None if self.K is None else [np.asarray(k).tolist() for k in self.K],
            "correlation": {"names": list(self.free_names), "matrix": np.asarray(self.correlation).tolist()},
            "correlated_pairs": [{"a": a, "b": b, "r": r} for a, b, r in self.correlated],
            "history": {"cost": [float(c) for c in self.history_cost],
                        "values": np.asarray(self.history_values).tolist()},
            "maneuvers": list(self.maneuver_names),
            "settings": dict(self.settings),
            **({"priors": self.prior_table(), "prior_penalty": float(self.prior_penalty)} if self.prior_names
               else {}),
        }


def make_result(problem: Any, method: str, values: np.ndarray, M: np.ndarray | None, *, cost: float,
                iterations: int, converged: bool, stop_reason: str, history_values: list, history_cost: list,
                outputs: list, R: np.ndarray, F: np.ndarray | None = None, K: list | None = None,
                settings: dict | None = None) -> EstimationResult:
    """Assemble the result: CRB σ from M⁻¹, correlations, warnings for highly correlated pairs."""
    from toolkit.estimation import stats

    free = problem.free
    free_names = problem.free_names
    std = np.full(values.size, np.nan)
    nf = int(free.sum())
    corr = np.full((nf, nf), np.nan)
    pairs: list = []
    if M is not None and nf:
        stats.check_identifiable(M, free_names, context=method)
        cov = stats.covariance(M)
        std[free] = np.sqrt(np.abs(np.diag(cov)))
        corr = stats.correlation(cov)
        pairs = stats.warn_correlations(corr, free_names, method)
    if not converged:
        import warnings

        from toolkit.errors import ToolkitWarning

        warnings.warn(f"{method} did not converge: {stop_reason}", ToolkitWarning, stacklevel=3)
    mans = problem.maneuvers
    prior = prior_std = None
    penalty = 0.0
    if problem.has_prior:
        prior = np.array([p.prior if p.has_prior else np.nan for p in problem.parameters])
        prior_std = np.array([p.prior_std if p.has_prior else np.inf for p in problem.parameters])
        prior_terms = stats.prior_of(problem)
        assert prior_terms is not None  # problem.has_prior
        penalty = prior_terms.penalty(np.asarray(values, float)[free])
    return EstimationResult(
        method=method, names=problem.names, values=np.asarray(values, float).copy(), free=free, std=std,
        kinds=tuple(p.kind for p in problem.parameters), free_names=free_names, correlation=corr,
        information=np.zeros((nf, nf)) if M is None else M, cost=float(cost), iterations=int(iterations),
        converged=bool(converged), stop_reason=stop_reason, history_values=np.array(history_values),
        history_cost=np.array(history_cost), output_names=problem.model.outputs,
        state_names=problem.model.states, maneuver_names=tuple(m.name for m in mans),
        time=tuple(m.time for m in mans), outputs=tuple(np.asarray(y) for y in outputs),
        measured=tuple(m.z for m in mans), R=np.asarray(R, float), F=None if F is None else np.asarray(F, float),
        K=None if K is None else tuple(np.asarray(k) for k in K), correlated=tuple(pairs),
        settings={**(settings or {}), "input_rule": _input_rule(mans)}, prior=prior, prior_std=prior_std,
        prior_penalty=penalty,
    )


def _input_rule(maneuvers: Any) -> str | dict[str, str]:
    """The inputs between samples the propagations took (``toolkit.estimation.input_rule``): one rule, or per
    maneuver where they differ."""
    rules = {m.name: getattr(m, "input_rule", "linear") for m in maneuvers}
    return next(iter(rules.values())) if len(set(rules.values())) == 1 else rules
