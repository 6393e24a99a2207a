"""An estimation problem: a model, one or more maneuvers and the full parameter vector.

The full vector holds, in this order: the system parameters (shared, or one copy per maneuver when asked,
named ``NAME@MANEUVER``), the process-noise entries ``F_<state>`` (filter error only) and the initial
states ``x0_<state>@MANEUVER``. Each entry is free or fixed and may carry bounds. Batched evaluation maps
rows of full vectors ``Θ (B, n)`` to per-maneuver arrays θ (B, np), F (B, nx), x0 (B, nx).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from toolkit.errors import InputError, SpecError
from toolkit.estimation import input_rule
from toolkit.estimation.model import Model
from toolkit.timehistory import TimeHistory


@dataclass(frozen=True)
class Maneuver:
    """One time segment: time [s] (N,), inputs (N, nu), measured outputs (N, ny), initial state (nx,), and the rule
    for the inputs between samples (``toolkit.estimation.input_rule``: "linear", the textbook's, or "cubic")."""

    name: str
    time: np.ndarray
    u: np.ndarray
    z: np.ndarray
    x0: np.ndarray
    input_rule: str = input_rule.LINEAR

    def __post_init__(self) -> None:
        input_rule.check(self.input_rule, f"maneuver '{self.name}': input_rule")
        t = np.asarray(self.time, float)
        u = np.atleast_2d(np.asarray(self.u, float))
        z = np.atleast_2d(np.asarray(self.z, float))
        if t.ndim != 1 or t.size < 2:
            raise InputError(f"maneuver '{self.name}': needs at least two samples")
        if u.shape[0] != t.size or z.shape[0] != t.size:
            raise InputError(f"maneuver '{self.name}': time has {t.size} samples, inputs {u.shape[0]}, "
                             f"outputs {z.shape[0]}")
        d = np.diff(t)
        if np.any(d <= 0) or np.max(np.abs(d - d.mean())) > 1e-3 * d.mean():  # as TimeHistory.dt
            raise InputError(f"maneuver '{self.name}': time must increase uniformly (intervals {d.min():.6g} to "
                             f"{d.max():.6g} s)")
        for label, arr in (("input", u), ("output", z)):
            bad = np.argwhere(~np.isfinite(arr))
            if bad.size:
                raise InputError(f"maneuver '{self.name}': {label} column {bad[0][1] + 1} is not finite at "
                                 f"sample {bad[0][0] + 1}")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "x0", np.asarray(self.x0, float).ravel())

    @property
    def n(self) -> int:
        return int(self.time.size)

    @cached_property
    def u_mid(self) -> np.ndarray:
        """The inputs at the middle of every sample interval (N − 1, nu) by the maneuver's input rule: computed once,
        the same array for every propagation of this maneuver."""
        return input_rule.midpoints(self.u, self.input_rule)

    @property
    def dt(self) -> float:
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))


def maneuver_from_timehistory(record: TimeHistory, model: Model, name: str = "m1",
                              x0: Mapping[str, float] | None = None) -> Maneuver:
    """A maneuver from a TimeHistory: the model's inputs and outputs by channel name (SI, as the record).

    ``x0`` by state name; a state not given starts at the first sample of the output channel of the same
    name, or at 0.
    """
    missing = [c for c in model.inputs + model.outputs if c not in record]
    if missing:
        raise InputError(f"record has no channel(s) {', '.join(missing)} needed by model '{model.name}' "
                         f"(channels: {', '.join(record.names)})")
    x0 = dict(x0 or {})
    bad = [s for s in x0 if s not in model.states]
    if bad:
        raise InputError(f"x0: '{bad[0]}' is not a state of model '{model.name}'")
    start = np.array([float(x0[s]) if s in x0 else (float(record[s][0]) if s in record else 0.0)
                      for s in model.states])
    return Maneuver(name, record.time - record.time[0], record.matrix(model.inputs), record.matrix(model.outputs),
                    start)


@dataclass(frozen=True)
class Parameter:
    """One entry of the full parameter vector."""

    name: str
    value: float
    free: bool = True
    lower: float = -np.inf
    upper: float = np.inf
    kind: str = "model"  # "model" | "noise" | "x0"
    unit: str = "-"
    prior: float = float("nan")  # a priori value (NaN: none)
    prior_std: float = float("inf")  # its standard deviation (inf: no a priori information)

    @property
    def has_prior(self) -> bool:
        return bool(np.isfinite(self.prior) and np.isfinite(self.prior_std))


@dataclass(frozen=True)
class Problem:
    """Model + maneuvers + full parameter vector, with index maps for batched evaluation."""

    model: Model
    maneuvers: tuple[Maneuver, ...]
    parameters: tuple[Parameter, ...]
    sys_index: np.ndarray  # (n_maneuvers, np) columns of the full vector
    noise_index: np.ndarray | None  # (nx,) or None when the problem has no process noise
    x0_index: np.ndarray  # (n_maneuvers, nx)
    output_names: tuple[str, ...] = field(default=())

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def values(self) -> np.ndarray:
        return np.array([p.value for p in self.parameters])

    @property
    def free(self) -> np.ndarray:
        return np.array([p.free for p in self.parameters], bool)

    @property
    def free_index(self) -> np.ndarray:
        return np.flatnonzero(self.free)

    @property
    def free_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters if p.free)

    @property
    def lower(self) -> np.ndarray:
        return np.array([p.lower for p in self.parameters])

    @property
    def upper(self) -> np.ndarray:
        return np.array([p.upper for p in self.parameters])

    @property
    def has_prior(self) -> bool:
        """True when a free entry carries a prior (a priori weighting in the cost and information matrix)."""
        return any(p.free and p.has_prior for p in self.parameters)

    def prior_terms(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(θp, 1/σp²) over the free entries, in the order of ``free_names`` (0 weight where no prior); None
        when no free entry has a prior."""
        if not self.has_prior:
            return None
        free = [p for p in self.parameters if p.free]
        value = np.array([p.prior if p.has_prior else 0.0 for p in free])
        weight = np.array([1.0 / p.prior_std**2 if p.has_prior else 0.0 for p in free])
        return value, weight

    def split(self, full: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Rows of full vectors (B, n) -> θ (B, np), F (B, nx) or None, x0 (B, nx) for maneuver k."""
        full = np.atleast_2d(full)
        theta = full[:, self.sys_index[k]]
        noise = None if self.noise_index is None else full[:, self.noise_index]
        return theta, noise, full[:, self.x0_index[k]]

    def with_values(self, values: np.ndarray) -> Problem:
        params = tuple(replace(p, value=float(v)) for p, v in zip(self.parameters, values, strict=True))
        return Problem(self.model, self.maneuvers, params, self.sys_index, self.noise_index, self.x0_index,
                       self.output_names)

    def without_noise(self) -> Problem:
        """The same problem without the process-noise entries (output error, equation error)."""
        if self.noise_index is None:
            return self
        keep = np.array([p.kind != "noise" for p in self.parameters])
        newpos = np.cumsum(keep) - 1
        params = tuple(p for p, k in zip(self.parameters, keep, strict=True) if k)
        return Problem(self.model, self.maneuvers, params, newpos[self.sys_index], None, newpos[self.x0_index],
                       self.output_names)


def _spec(entry: float | Mapping | None, where: str) -> dict:
    if entry is None:
        return {}
    if isinstance(entry, bool):
        raise SpecError(f"{where}: expected a number or a table, got {entry!r}")
    if isinstance(entry, int | float):
        return {"start": float(entry)}
    if isinstance(entry, Mapping):
        allowed = {"start", "free", "lower", "upper", "per_maneuver", "unit", "prior", "prior_std"}
        bad = [k for k in entry if k not in allowed]
        if bad:
            raise SpecError(f"{where}: unknown key '{bad[0]}' (allowed: {', '.join(sorted(allowed))})")
        out = dict(entry)
        for key in ("free", "per_maneuver"):  # issue 23: free = "no" was bool("no"), a free parameter
            if key in out and not isinstance(out[key], bool):
                raise SpecError(f"{where}.{key} = {out[key]!r}: must be true or false")
        for key in ("start", "lower", "upper"):
            if key in out and (isinstance(out[key], bool) or not isinstance(out[key], int | float)):
                raise SpecError(f"{where}.{key} = {out[key]!r}: must be a number")
        if "prior" in out or "prior_std" in out:
            out["prior"], out["prior_std"] = _prior(out.get("prior"), out.get("prior_std"), where)
            out.setdefault("start", out["prior"])  # no start value given: start at the prior
        return out
    raise SpecError(f"{where}: expected a number or a table, got {entry!r}")


def _prior(value: object, std: object, where: str) -> tuple[float, float]:
    """Validate a prior (value, σ): value finite, σ > 0 (inf allowed: no information)."""
    if value is None or std is None:
        raise SpecError(f"{where}: a prior needs both 'prior' and 'prior_std'")
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise SpecError(f"{where}.prior: must be a finite number, got {value!r}")
    if isinstance(std, bool) or not isinstance(std, int | float) or not std > 0:
        raise SpecError(f"{where}.prior_std: must be a positive number, got {std!r}")
    return float(value), float(std)


def _prior_entry(entry: object, where: str) -> tuple[float, float]:
    if isinstance(entry, Mapping):
        bad = [k for k in entry if k not in ("value", "std", "prior", "prior_std")]
        if bad:
            raise SpecError(f"{where}: unknown key '{bad[0]}' (use value and std)")
        return _prior(entry.get("value", entry.get("prior")), entry.get("std", entry.get("prior_std")), where)
    if isinstance(entry, tuple | list) and len(entry) == 2:
        return _prior(entry[0], entry[1], where)
    raise SpecError(f"{where}: a prior is (value, std) or {{value, std}}, got {entry!r}")


def priors_from(values: Mapping[str, float], names: Iterable[str], relative_std: float | Mapping[str, float],
                floor: float = 0.0) -> dict[str, tuple[float, float]]:
    """Priors (value, σ) for ``names`` from a table of values, e.g. the DATCOM-style prediction:
    σ = max(relative_std·|value|, floor), ``relative_std`` one number or per name (e.g.
    ``toolkit.predict.model.expected_accuracy()``). A name missing from ``values`` or ``relative_std``, or with
    σ = 0, gets no prior."""
    out = {}
    for n in names:
        v = values.get(n)
        rel = relative_std if isinstance(relative_std, int | float) else relative_std.get(n)
        if v is None or rel is None or not np.isfinite(v):
            continue
        sd = max(float(rel) * abs(float(v)), float(floor))
        if sd > 0 and np.isfinite(sd):
            out[n] = (float(v), sd)
    return out


def with_priors(problem: Problem, priors: Mapping[str, object]) -> Problem:
    """The problem with a priori values attached: NAME -> (value, σ) or {value, σ}.

    A model parameter name applies to all its per-maneuver copies (``NAME@MANEUVER``); ``F_<state>`` and
    ``x0_<state>@MANEUVER`` entries are named in full. σ = inf removes the information (no prior). Unknown
    names raise SpecError naming them.
    """
    given = {name: _prior_entry(e, f"priors.{name}") for name, e in priors.items()}
    used: set[str] = set()
    params = []
    for p in problem.parameters:
        base = p.name.split("@")[0] if p.kind == "model" else p.name
        key = p.name if p.name in given else (base if base in given else None)
        if key is None:
            params.append(p)
            continue
        used.add(key)
        params.append(replace(p, prior=given[key][0], prior_std=given[key][1]))
    unknown = [n for n in given if n not in used]
    if unknown:
        raise SpecError(f"priors: '{unknown[0]}' is not a parameter of the problem (parameters: "
                        f"{', '.join(problem.names)})")
    return Problem(problem.model, problem.maneuvers, tuple(params), problem.sys_index, problem.noise_index,
                   problem.x0_index, problem.output_names)


def build_problem(
    model: Model,
    maneuvers: Sequence[Maneuver],
    parameters: Mapping[str, float | Mapping],
    *,
    process_noise: Mapping[str, float | Mapping] | None = None,
    x0_free: bool | Iterable[str] = False,
    where: str = "parameters",
    priors: Mapping[str, object] | None = None,
) -> Problem:
    """Assemble the full parameter vector.

    ``parameters``: NAME -> start value, or {start, free, lower, upper, per_maneuver}; every model
    parameter needs a start value, and a name the model does not use is an error naming it.
    ``process_noise``: STATE (or F_STATE) -> start value or table; None for a problem without process noise.
    ``x0_free``: estimate the initial states of every maneuver (True) or of the named states.
    ``priors``: NAME -> (value, σ) a priori information (see ``with_priors``); a parameter table may instead
    carry ``prior`` and ``prior_std`` keys.
    """
    _check_problem(model, maneuvers, parameters, where)
    plist: list[Parameter] = []
    sys_index = _model_parameters(model, maneuvers, parameters, where, plist)
    noise_index = None if process_noise is None else _noise_parameters(model, process_noise, plist)
    x0_index = _initial_states(model, maneuvers, x0_free, plist)
    problem = Problem(model, tuple(maneuvers), tuple(plist), sys_index, noise_index, x0_index, model.outputs)
    return problem if not priors else with_priors(problem, priors)


def _check_problem(model: Model, maneuvers: Sequence[Maneuver], parameters: Mapping[str, float | Mapping],
                   where: str) -> None:
    """Maneuvers given and shaped as the model, every model parameter given a start value and no other name."""
    if not maneuvers:
        raise SpecError("no maneuver given")
    unknown = [n for n in parameters if n not in model.parameters]
    if unknown:
        raise SpecError(f"{where}: parameter '{unknown[0]}' is not used by model '{model.name}' "
                        f"(its parameters: {', '.join(model.parameters)})")
    missing = [n for n in model.parameters if n not in parameters]
    if missing:
        raise SpecError(f"{where}: no start value for parameter(s) {', '.join(missing)} of model '{model.name}'")
    for m in maneuvers:
        if m.u.shape[1] != model.nu or m.z.shape[1] != model.ny or m.x0.size != model.nx:
            raise InputError(f"maneuver '{m.name}': {m.u.shape[1]} inputs, {m.z.shape[1]} outputs, "
                             f"{m.x0.size} initial states; model '{model.name}' has {model.nu}, {model.ny}, "
                             f"{model.nx}")


def _model_parameters(model: Model, maneuvers: Sequence[Maneuver], parameters: Mapping[str, float | Mapping],
                      where: str, plist: list[Parameter]) -> np.ndarray:
    """Append the model parameters (one per maneuver when ``per_maneuver``); their index (maneuver, parameter)."""
    nm = len(maneuvers)
    sys_index = np.zeros((nm, len(model.parameters)), int)
    for j, name in enumerate(model.parameters):
        s = _spec(parameters[name], f"{where}.{name}")
        start = float(s.get("start", np.nan))
        if not np.isfinite(start):
            raise SpecError(f"{where}.{name}: start value must be a finite number")
        proto = Parameter(name, start, free=bool(s.get("free", True)), lower=float(s.get("lower", -np.inf)),
                          upper=float(s.get("upper", np.inf)), kind="model",
                          unit=str(s.get("unit", model.parameter_units.get(name, "-"))),
                          prior=float(s.get("prior", np.nan)), prior_std=float(s.get("prior_std", np.inf)))
        if not proto.lower <= start <= proto.upper:
            raise SpecError(f"{where}.{name}: start value {start:g} is outside its bounds")
        if s.get("per_maneuver", False) and nm > 1:
            for k, m in enumerate(maneuvers):
                sys_index[k, j] = len(plist)
                plist.append(replace(proto, name=f"{name}@{m.name}"))
        else:
            sys_index[:, j] = len(plist)
            plist.append(proto)
    return sys_index


def _noise_parameters(model: Model, process_noise: Mapping[str, float | Mapping],
                      plist: list[Parameter]) -> np.ndarray:
    """Append F_<state> for every state (fixed at 0 when not given); their index per state."""
    keyed = {}
    for key, entry in process_noise.items():
        state = key[2:] if key.startswith("F_") else key
        if state not in model.states:
            raise SpecError(f"process_noise.{key}: '{state}' is not a state of model '{model.name}' "
                            f"(states: {', '.join(model.states)})")
        keyed[state] = _spec(entry, f"process_noise.{key}")
    noise_index = np.zeros(model.nx, int)
    for i, state in enumerate(model.states):
        s = keyed.get(state, {"start": 0.0, "free": False})
        noise_index[i] = len(plist)
        plist.append(Parameter(f"F_{state}", float(s.get("start", 0.0)), bool(s.get("free", True)),
                               float(s.get("lower", -np.inf)), float(s.get("upper", np.inf)), "noise",
                               model.units.get(state, "-") + "/s^0.5", float(s.get("prior", np.nan)),
                               float(s.get("prior_std", np.inf))))
    return noise_index


def _initial_states(model: Model, maneuvers: Sequence[Maneuver], x0_free: bool | Iterable[str],
                    plist: list[Parameter]) -> np.ndarray:
    """Append x0_<state>@<maneuver> (free for the states in ``x0_free``); their index (maneuver, state)."""
    if isinstance(x0_free, bool):
        x0_set = set(model.states) if x0_free else set()
    else:
        x0_set = set(x0_free)
        bad = [s for s in x0_set if s not in model.states]
        if bad:
            raise SpecError(f"initial_state.free: '{bad[0]}' is not a state of model '{model.name}'")
    x0_index = np.zeros((len(maneuvers), model.nx), int)
    for k, m in enumerate(maneuvers):
        for i, state in enumerate(model.states):
            x0_index[k, i] = len(plist)
            plist.append(Parameter(f"x0_{state}@{m.name}", float(m.x0[i]), state in x0_set, kind="x0",
                                   unit=model.units.get(state, "-")))
    return x0_index


def with_input_rule(problem: Problem, rule: str) -> Problem:
    """The problem with every maneuver's inputs between samples taken by ``rule`` (``toolkit.estimation.input_rule``:
    "linear", the textbook's, or "cubic" for sampled smooth inputs)."""
    input_rule.check(rule)
    if all(m.input_rule == rule for m in problem.maneuvers):
        return problem
    return replace(problem, maneuvers=tuple(replace(m, input_rule=rule) for m in problem.maneuvers))
