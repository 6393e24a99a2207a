"""Proof of match: run the identified model on maneuvers not used for estimation; fit metrics per output.

Open loop (output error's view): the model simulated from the maneuver's initial state with the identified
parameters. Through the filter (filter error's view): the constant-gain filter with the identified gain K,
so the outputs are one-step predictions that use the measurements (Jategaonkar, Flight Vehicle System
Identification, 2nd ed., AIAA 2015, Ch. 11 "model validation"; section numbers not verified).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation.problem import Maneuver, Problem
from toolkit.estimation.result import EstimationResult
from toolkit.estimation.simulate import filter_pass, simulate_outputs


def theil_inequality(z: np.ndarray, y: np.ndarray) -> float:
    """Theil inequality coefficient U = rms(z − y) / (rms z + rms y): 0 perfect match, 1 no match.

    H. Theil, *Economic Forecasts and Policy*, North-Holland, 1961; used for proof of match in Jategaonkar
    2015, Ch. 11 (U < 0.25-0.3 is the usual acceptance, section not verified).
    """
    z, y = np.asarray(z, float), np.asarray(y, float)
    den = math.sqrt(float(np.mean(z * z))) + math.sqrt(float(np.mean(y * y)))
    return math.sqrt(float(np.mean((z - y) ** 2))) / den if den > 0 else 0.0


def normalised_rms_error(z: np.ndarray, y: np.ndarray) -> float:
    """rms(z − y) / (max z − min z): the error as a fraction of the measured range (Morelli & Klein,
    *Aircraft System Identification*, AIAA 2006, Ch. 5 fit-error measures; nan for a constant record)."""
    z, y = np.asarray(z, float), np.asarray(y, float)
    span = float(np.max(z) - np.min(z))
    return math.sqrt(float(np.mean((z - y) ** 2))) / span if span > 0 else float("nan")


def coefficient_of_determination(z: np.ndarray, y: np.ndarray) -> float:
    """R² = 1 − Σ(z − y)² / Σ(z − z̄)² (Morelli & Klein 2006, Ch. 5; can be negative for a poor prediction)."""
    z, y = np.asarray(z, float), np.asarray(y, float)
    ss = float(np.sum((z - np.mean(z)) ** 2))
    return 1.0 - float(np.sum((z - y) ** 2)) / ss if ss > 0 else float("nan")


@dataclass(frozen=True)
class OutputFit:
    output: str
    theil: float
    nrmse: float
    r2: float

    def to_dict(self) -> dict[str, float | str]:
        return {"output": self.output, "theil": self.theil, "nrmse": self.nrmse, "r2": self.r2}


@dataclass(frozen=True)
class MatchRecord:
    """One validation maneuver run one way (``mode`` "open-loop" or "filter"): measured and predicted."""

    maneuver: str
    mode: str
    time: np.ndarray
    output_names: tuple[str, ...]
    measured: np.ndarray  # (N, ny)
    predicted: np.ndarray  # (N, ny)
    fits: tuple[OutputFit, ...]

    def theil(self) -> dict[str, float]:
        return {f.output: f.theil for f in self.fits}

    def to_dict(self) -> dict:
        return {"maneuver": self.maneuver, "mode": self.mode, "samples": int(self.time.size),
                "fits": [f.to_dict() for f in self.fits]}


def fit_metrics(names: Sequence[str], z: np.ndarray, y: np.ndarray) -> tuple[OutputFit, ...]:
    return tuple(OutputFit(n, theil_inequality(z[:, i], y[:, i]), normalised_rms_error(z[:, i], y[:, i]),
                           coefficient_of_determination(z[:, i], y[:, i])) for i, n in enumerate(names))


def result_problem(result: EstimationResult, problem: Problem) -> Problem:
    """``problem`` in the layout of ``result`` (without process noise for output error) at the estimates."""
    p = problem if result.method.startswith("fem") else problem.without_noise()
    if p.names != result.names:
        raise InputError(f"validation: the problem's parameters ({', '.join(p.names)}) are not those of the "
                         f"{result.method} result ({', '.join(result.names)})")
    return p.with_values(result.values)


def system_parameters(problem: Problem, values: np.ndarray) -> np.ndarray:
    """θ (np,) for a new maneuver: shared parameters, and the first maneuver's copy of per-maneuver ones."""
    theta, _, _ = problem.split(values[None], 0)
    return theta[0]


def check_maneuver(problem: Problem, m: Maneuver) -> None:
    model = problem.model
    if m.u.shape[1] != model.nu or m.z.shape[1] != model.ny or m.x0.size != model.nx:
        raise InputError(f"validation maneuver '{m.name}': {m.u.shape[1]} inputs, {m.z.shape[1]} outputs, "
                         f"{m.x0.size} initial states; model '{model.name}' has {model.nu}, {model.ny}, {model.nx}")


def open_loop(problem: Problem, values: np.ndarray, m: Maneuver) -> np.ndarray:
    """Outputs (N, ny) of the identified model simulated open loop from the maneuver's x0."""
    check_maneuver(problem, m)
    theta = system_parameters(problem, values)
    return simulate_outputs(problem.model, m.time, m.u, m.x0[None], theta[None], m.u_mid)[0]


def through_filter(problem: Problem, values: np.ndarray, m: Maneuver, K: np.ndarray) -> np.ndarray:
    """One-step predicted outputs (N, ny) of the constant-gain filter with the identified gain K (nx, ny)."""
    check_maneuver(problem, m)
    theta = system_parameters(problem, values)
    return filter_pass(problem.model, m.time, m.u, m.z, m.x0[None], theta[None], np.asarray(K)[None], m.u_mid)[0]


def recomputed_gain(result: EstimationResult, problem: Problem, m: Maneuver) -> np.ndarray:
    """The steady-state gain (nx, ny) for a new maneuver: the identified θ, F and R, linearised at the
    maneuver's x0 and first input, as the filter error computes its own gains (book Sec. 5.5)."""
    from toolkit.estimation.riccati import linearise, steady_gain

    values = np.asarray(result.values, float)
    theta = system_parameters(problem, values)
    assert problem.noise_index is not None
    F = values[problem.noise_index]
    s = result.settings
    A, C = linearise(problem.model, m.x0[None], m.u[0], theta[None], float(m.time[0]),
                     float(s.get("linearisation_step", 1e-4)))
    return steady_gain(A, C, F[None], 1.0 / np.asarray(result.R, float), m.dt, str(s.get("riccati", "potter")))[0]


def proof_of_match(result: EstimationResult, problem: Problem, maneuvers: Sequence[Maneuver],
                   gain: str = "identified") -> tuple[MatchRecord, ...]:
    """Open-loop records for every maneuver; for filter-error results also the filter records, with the
    identified gain of the first estimation maneuver (``gain="identified"``) or a gain recomputed for each
    validation maneuver from the identified θ, F and R (``"recomputed"``)."""
    if gain not in ("identified", "recomputed"):
        raise InputError(f"validation: gain must be 'identified' or 'recomputed', got {gain!r}")
    p = result_problem(result, problem)
    values = np.asarray(result.values, float)
    out = []
    names = p.model.outputs
    for m in maneuvers:
        y = open_loop(p, values, m)
        out.append(MatchRecord(m.name, "open-loop", m.time, names, m.z, y, fit_metrics(names, m.z, y)))
        if result.K is not None:
            K = result.K[0] if gain == "identified" else recomputed_gain(result, p, m)
            yf = through_filter(p, values, m, K)
            out.append(MatchRecord(m.name, "filter", m.time, names, m.z, yf, fit_metrics(names, m.z, yf)))
    return tuple(out)
