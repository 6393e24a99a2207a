"""Input time shifts as estimable parameters (issue 22, acceptance 5): ``tau_<input>``, one per input channel.

Convention: the model's input at time t is the recorded input at t − τ. τ > 0: the aircraft responds later than
the record says (actuator or transport lag); τ < 0: the record lags the aircraft (a servo output logged at 25 Hz
and held is up to one logging interval late, τ down to −40 ms). The name and sign are those of the frequency-
domain delays (``toolkit.estimation.frequency``, e^{−jωτ}).

The shift is applied to the data, not inside the integrator: for each batch row of parameter vectors the
recorded samples of a delayed input are re-sampled at t_k − τ by the shape-preserving piecewise cubic Hermite
interpolant through them (Fritsch & Carlson, SIAM J. Numer. Anal. 17(2), 1980; ``scipy.interpolate.
PchipInterpolator``). It passes through every recorded sample, does not overshoot at a step's edges, and is
continuously differentiable, so the outputs are C¹ in τ and a shift of a fraction of a sample has a finite-
difference sensitivity like any other parameter (linear interpolation would have a kink in ∂y/∂τ at every whole
sample). Outside the record the first (last) sample is held. Rows of a batch that share their delays share one
shifted input, so a Gauss-Newton step costs one extra propagation per free delay — the sensitivities come from
the estimators' own forward differences, consistent with the rest of θ. Works with any propagation (numpy loop
or compiled kernel) because only the input array changes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from toolkit.errors import SpecError
from toolkit.estimation.input_rule import midpoints
from toolkit.estimation.problem import Maneuver, Parameter, Problem

PREFIX = "tau_"
MAX_DELAY_S = 1.0  # default bounds ±1 s: servo, logging and transport delays are tens of ms; a shift near a second
# is a misaligned file, and the bound keeps a Gauss-Newton step from shifting the input off the record
_KEYS = {"start", "free", "lower", "upper"}


def with_delays(problem: Problem, spec: Mapping[str, Any] | None, where: str = "delays") -> Problem:
    """``problem`` with a ``tau_<input>`` entry appended per input named in ``spec`` (INPUT -> start value in s,
    or {start, free, lower, upper}); appended last, so no other entry moves."""
    if not spec:
        return problem
    if not isinstance(spec, Mapping):
        raise SpecError(f"{where}: a table INPUT = start (s) or {{ start = ..., free = ... }}, got {spec!r}")
    model = problem.model
    params = list(problem.parameters)
    for name, entry in spec.items():
        if name not in model.inputs:
            raise SpecError(f"{where}.{name}: not an input of model '{model.name}' (inputs: "
                            f"{', '.join(model.inputs) or 'none'})")
        if any(p.name == PREFIX + name for p in params):
            raise SpecError(f"{where}.{name}: the problem already has a delay of '{name}'")
        params.append(_parameter(name, entry, f"{where}.{name}"))
    return replace(problem, parameters=tuple(params))


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise SpecError(f"{key}: a finite number of seconds, got {value!r}")
    return float(value)


def _parameter(name: str, entry: Any, key: str) -> Parameter:
    if not isinstance(entry, Mapping):
        entry = {"start": entry}
    bad = sorted(set(entry) - _KEYS)
    if bad:
        raise SpecError(f"{key}: unknown key '{bad[0]}' (allowed: {', '.join(sorted(_KEYS))})")
    start = _number(entry.get("start", 0.0), f"{key}.start")
    lower = _number(entry.get("lower", -MAX_DELAY_S), f"{key}.lower")
    upper = _number(entry.get("upper", MAX_DELAY_S), f"{key}.upper")
    free = entry.get("free", True)
    if not isinstance(free, bool):
        raise SpecError(f"{key}.free: true or false, got {free!r}")
    if not lower <= start <= upper:
        raise SpecError(f"{key}: start {start:g} s outside [{lower:g}, {upper:g}] s")
    return Parameter(PREFIX + name, start, free, lower, upper, kind="delay", unit="s")


def columns(problem: Problem) -> tuple[tuple[int, int], ...]:
    """(input index, column of the full vector) of every delay entry."""
    inputs = problem.model.inputs
    return tuple((inputs.index(p.name[len(PREFIX):]), j) for j, p in enumerate(problem.parameters)
                 if p.kind == "delay")


def shift(time: np.ndarray, x: np.ndarray, tau: float) -> np.ndarray:
    """The recorded samples x (N,) at t_k − τ (module docstring: monotone cubic Hermite, ends held)."""
    if tau == 0.0:
        return x
    from scipy.interpolate import PchipInterpolator  # only when a delay is shifted: `estimate` loads no scipy otherwise

    at = np.clip(time - tau, time[0], time[-1])
    return np.asarray(PchipInterpolator(time, x)(at), float)


def shifted_inputs(m: Maneuver, taus: Mapping[int, float]) -> np.ndarray:
    """The maneuver's inputs (N, nu) with the columns in ``taus`` (input index -> τ) shifted."""
    u = m.u.copy()
    for i, tau in taus.items():
        u[:, i] = shift(m.time, m.u[:, i], float(tau))
    return u


def per_input(problem: Problem, rows: np.ndarray, k: int,
              fn: Callable[[np.ndarray, np.ndarray, np.ndarray], Any]) -> Any:
    """``fn(selection, u, um)`` for maneuver k over the batch ``rows`` (B, n) of full vectors, grouped by the rows'
    delays: ``selection`` the row indices of a group, ``u`` its shifted inputs (N, nu), ``um`` their mid-step inputs
    (N − 1, nu) by the maneuver's input rule (``toolkit.estimation.input_rule``), once per shift. The results (an
    array or a tuple of arrays with a leading axis of len(selection)) are put back in row order. Without delay
    entries one call with all rows, the recorded inputs and the maneuver's ``u_mid``."""
    m = problem.maneuvers[k]
    rows = np.atleast_2d(rows)
    cols = columns(problem)
    if not cols:
        return fn(np.arange(rows.shape[0]), m.u, m.u_mid)
    taus = rows[:, [j for _, j in cols]]
    uniq, inverse = np.unique(taus, axis=0, return_inverse=True)
    inverse = np.asarray(inverse).ravel()
    parts = []
    for g in range(uniq.shape[0]):
        sel = np.flatnonzero(inverse == g)
        u = shifted_inputs(m, {i: uniq[g, c] for c, (i, _) in enumerate(cols)})
        parts.append((sel, fn(sel, u, midpoints(u, m.input_rule))))
    if len(parts) == 1:
        return parts[0][1]
    first = parts[0][1]
    if isinstance(first, tuple):
        return tuple(_assemble(rows.shape[0], [(s, r[n]) for s, r in parts]) for n in range(len(first)))
    return _assemble(rows.shape[0], parts)


def _assemble(b: int, parts: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    first = np.asarray(parts[0][1])
    out = np.empty((b, *first.shape[1:]), dtype=first.dtype)
    for sel, r in parts:
        out[sel] = r
    return out


def applied(problem: Problem, values: np.ndarray | None = None) -> Problem:
    """The problem with its maneuvers' inputs shifted by the delays at ``values`` (default: the problem's) and the
    delay entries removed: for the methods that take the inputs as given (equation error, the linear filter error
    with its analytic sensitivities) and for validation maneuvers."""
    cols = columns(problem)
    if not cols:
        return problem
    v = problem.values if values is None else np.asarray(values, float)
    taus = {i: float(v[j]) for i, j in cols}
    mans = tuple(replace(m, u=shifted_inputs(m, taus)) for m in problem.maneuvers)
    keep = np.array([p.kind != "delay" for p in problem.parameters])
    if np.any(keep[int(np.flatnonzero(~keep)[0]):]):  # dropping them must move no index of the other entries
        raise SpecError("delay entries must be the last entries of the parameter vector (as with_delays puts them)")
    params = tuple(p for p, kp in zip(problem.parameters, keep, strict=True) if kp)
    return replace(problem, maneuvers=mans, parameters=params)


def shift_maneuvers(model_inputs: tuple[str, ...], estimates: Mapping[str, float],
                    maneuvers: tuple[Maneuver, ...]) -> tuple[Maneuver, ...]:
    """Other maneuvers (validation) with their inputs shifted by the ``tau_<input>`` among ``estimates`` (name ->
    value, e.g. ``EstimationResult.estimates``)."""
    taus = {i: float(estimates[PREFIX + n]) for i, n in enumerate(model_inputs) if PREFIX + n in estimates}
    if not taus:
        return maneuvers
    return tuple(replace(m, u=shifted_inputs(m, taus)) for m in maneuvers)
