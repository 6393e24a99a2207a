"""Case files (TOML): data file and columns, model, constants, start values, free/fixed, settings.

See docs/estimation.md for the schema. ``load_case(path)`` validates everything and names the file and key
at fault; ``estimate(case, method)`` runs one estimator on it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import InputError, SpecError
from toolkit.estimation.linear import linear_model
from toolkit.estimation.model import Model
from toolkit.estimation.problem import Maneuver, Problem, build_problem
from toolkit.estimation.settings import model_from_function, sample_interval
from toolkit.paths import resolve_path, verify_sha256
from toolkit.tomlfile import read_toml
from toolkit.units import TO_SI, to_si

METHODS = ("fem", "fem-linear", "oem", "eem")
SI_UNITS = {"m", "m/s", "m/s^2", "rad", "rad/s", "rad/s^2", "N", "Pa", "kg", "s", "-", "1"}
_TOP = {"name", "title", "reference", "data", "model", "parameters", "process_noise", "initial_state",
        "maneuvers", "settings", "validation"}


@dataclass(frozen=True)
class Case:
    path: Path
    name: str
    title: str
    model: Model
    problem: Problem  # includes process noise when the case defines it
    data_file: Path
    settings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    validation: tuple[Maneuver, ...] = ()  # [[validation]] segments: not used for estimation (issue 8)


def _table(d: Mapping, key: str, where: str, required: bool = True) -> Mapping:
    v = d.get(key)
    if v is None:
        if required:
            raise SpecError(f"{where}: missing table [{key}]")
        return {}
    if not isinstance(v, Mapping):
        raise SpecError(f"{where}: '{key}' must be a table")
    return v


def _load_model(spec: Mapping, where: str) -> Model:
    kind = spec.get("type", "function")
    if kind == "linear":
        for k in ("states", "inputs", "outputs"):
            if not isinstance(spec.get(k), list) or not spec[k]:
                raise SpecError(f"{where} [model]: linear model needs a non-empty list '{k}'")
        mats = {k: v for k, v in spec.items() if k in ("A", "B", "C", "D", "bx", "by")}
        extra = [k for k in spec if k not in {"type", "states", "inputs", "outputs", "units", "name", *mats}]
        if extra:
            raise SpecError(f"{where} [model]: unknown key '{extra[0]}'")
        return linear_model(spec.get("name", "linear"), spec["states"], spec["inputs"], spec["outputs"], mats,
                            units=spec.get("units"), where=f"{where} [model]")
    if kind != "function":
        raise SpecError(f"{where} [model]: type must be 'function' or 'linear', got '{kind}'")
    ref = spec.get("function")
    if not isinstance(ref, str) or ":" not in ref:
        raise SpecError(f"{where} [model]: 'function' must read 'package.module:factory'")
    return model_from_function(ref, spec.get("constants"), where)  # issue 23: checked (toolkit.estimation.settings)


def _read_matrix(path: Path, where: str) -> np.ndarray:
    if not path.is_file():
        raise InputError(f"{where} [data]: data file {path} not found")
    rows = []
    with path.open(encoding="utf-8") as fh:
        for line_no, line in enumerate(fh, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            try:
                rows.append((line_no, [float(v) for v in text.replace(",", " ").split()]))
            except ValueError:
                raise InputError(f"{path}, line {line_no}: not a row of numbers") from None
    if not rows:
        raise InputError(f"{path}: no data rows")
    width = len(rows[0][1])
    for line_no, r in rows:
        if len(r) != width:
            raise InputError(f"{path}, line {line_no}: {len(r)} columns, the first row has {width}")
    data = np.array([r for _, r in rows])
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        i, j = bad[0]
        raise InputError(f"{path}, line {rows[i][0]} (row {i + 1}), column {j + 1}: value is not finite (NaN/inf)")
    return data


def _columns(data: np.ndarray, cols: Mapping, names: tuple[str, ...], units: Mapping, path: Path,
             where: str, label: str) -> np.ndarray:
    out = np.empty((data.shape[0], len(names)))
    for j, name in enumerate(names):
        if name not in cols:
            raise SpecError(f"{where} [data.columns]: no column for {label} '{name}'")
        c = cols[name]
        if isinstance(c, bool) or not isinstance(c, int):
            raise SpecError(f"{where} [data.columns].{name}: column must be an integer (1-based), got {c!r}")
        if not 1 <= c <= data.shape[1]:
            raise SpecError(f"{where} [data.columns].{name} = {c}: column index out of range, {path.name} has "
                            f"{data.shape[1]} columns")
        factor = 1.0
        if name in units:
            unit = str(units[name])
            if unit not in TO_SI and unit not in SI_UNITS:
                raise SpecError(f"{where} [data.units].{name}: unknown unit '{unit}' (known: "
                                f"{', '.join(sorted(TO_SI))}, or an SI unit)")
            factor, _ = to_si(1.0, unit)
        out[:, j] = data[:, c - 1] * factor
    return out


def load_case(path: str | Path) -> Case:
    """Read and validate a case file; errors name the file and the key at fault."""
    p = Path(path)
    where = str(p)
    if not p.is_file():
        raise InputError(f"{p}: case file not found")
    doc = read_toml(p, "case file", SpecError)
    unknown = [k for k in doc if k not in _TOP]
    if unknown:
        raise SpecError(f"{where}: unknown key '{unknown[0]}' (allowed: {', '.join(sorted(_TOP))})")
    model = _load_model(_table(doc, "model", where), where)
    dspec = _table(doc, "data", where)
    if "file" not in dspec:
        raise SpecError(f"{where} [data]: missing 'file'")
    data_file = resolve_path(str(dspec["file"]), p.parent)
    data = _read_matrix(data_file, where)
    if "sha256" in dspec:
        verify_sha256(data_file, str(dspec["sha256"]))
    cols = _table(dspec, "columns", f"{where} [data]")
    units = _table(dspec, "units", f"{where} [data]", required=False)
    unused = [c for c in cols if c not in model.inputs + model.outputs + ("time",)]
    if unused:
        raise SpecError(f"{where} [data.columns]: '{unused[0]}' is neither an input nor an output of model "
                        f"'{model.name}'")
    U = _columns(data, cols, model.inputs, units, data_file, where, "input")
    Z = _columns(data, cols, model.outputs, units, data_file, where, "output")
    if "dt" in dspec:
        time = sample_interval(dspec["dt"], where) * np.arange(data.shape[0])
    elif "time" in cols:
        time = _columns(data, cols, ("time",), {}, data_file, where, "time")[:, 0]
    else:
        raise SpecError(f"{where} [data]: give 'dt' (time rebuilt as k·dt) or a 'time' column")
    x0spec = dict(doc.get("initial_state", {}))
    x0_free = x0spec.pop("free", False)
    bad = [s for s in x0spec if s not in model.states]
    if bad:
        raise SpecError(f"{where} [initial_state]: '{bad[0]}' is not a state (states: {', '.join(model.states)})")
    x0 = np.array([float(x0spec.get(s, 0.0)) for s in model.states])
    maneuvers = []
    for i, ms in enumerate(doc.get("maneuvers", [{"name": "all", "rows": [1, data.shape[0]]}])):
        mw = f"{where} [[maneuvers]] #{i + 1}"
        maneuvers.append(_segment(ms, mw, data.shape[0], time, U, Z, x0, model, f"m{i + 1}", measured_x0=False))
    validation = []
    for i, ms in enumerate(doc.get("validation", [])):
        mw = f"{where} [[validation]] #{i + 1}"
        validation.append(_segment(ms, mw, data.shape[0], time, U, Z, x0, model, f"v{i + 1}", measured_x0=True))
    params = _table(doc, "parameters", where)
    noise = doc.get("process_noise")
    problem = build_problem(model, maneuvers, params, process_noise=noise, x0_free=x0_free,
                            where=f"{where} [parameters]")
    settings = _table(doc, "settings", where, required=False)
    bad = [k for k in settings if k not in METHODS]
    if bad:
        raise SpecError(f"{where} [settings]: unknown method '{bad[0]}' (use {', '.join(METHODS)})")
    return Case(p, str(doc.get("name", p.stem)), str(doc.get("title", "")), model, problem, data_file,
                {k: dict(v) for k, v in settings.items()}, tuple(validation))


def _segment(ms: Mapping, mw: str, nrows: int, time: np.ndarray, U: np.ndarray, Z: np.ndarray, x0: np.ndarray,
             model: Model, default_name: str, measured_x0: bool) -> Maneuver:
    """One [[maneuvers]] or [[validation]] entry: rows [first, last] (1-based, inclusive), name, initial_state.

    A validation segment starts each state not given at the measured output of the same name (first row)."""
    bad = [k for k in ms if k not in ("name", "rows", "initial_state")]
    if bad:
        raise SpecError(f"{mw}: unknown key '{bad[0]}' (allowed: initial_state, name, rows)")
    r = ms.get("rows", [1, nrows])
    if not (isinstance(r, list) and len(r) == 2 and 1 <= r[0] < r[1] <= nrows):
        raise SpecError(f"{mw}: rows must be [first, last] within 1..{nrows}, got {r!r}")
    sl = slice(r[0] - 1, r[1])
    mx0 = x0.copy()
    if measured_x0:
        for j, s in enumerate(model.states):
            if s in model.outputs:
                mx0[j] = Z[sl][0, model.outputs.index(s)]
    for s, v in dict(ms.get("initial_state", {})).items():
        if s not in model.states:
            raise SpecError(f"{mw}.initial_state: '{s}' is not a state")
        mx0[model.states.index(s)] = float(v)
    return Maneuver(str(ms.get("name", default_name)), time[sl] - time[sl][0], U[sl], Z[sl], mx0)


def split_case(case: Case, at_s: float) -> Case:
    """The case estimated on its single maneuver up to ``at_s`` seconds and validated on the rest (a
    [[validation]] segment starting at the measured states, as ``load_case`` builds one)."""
    from toolkit.estimation.problem import Problem

    if len(case.problem.maneuvers) != 1:
        raise SpecError(f"{case.path}: splitting needs a case with one maneuver, it has "
                        f"{len(case.problem.maneuvers)}")
    m = case.problem.maneuvers[0]
    k = int(np.searchsorted(m.time, m.time[0] + float(at_s)))
    if not 2 <= k <= m.n - 2:
        raise InputError(f"{case.path}: split at {at_s:g} s leaves fewer than two samples on one side "
                         f"(record {m.time[-1] - m.time[0]:g} s)")
    model = case.model
    x0 = m.x0.copy()
    for j, s in enumerate(model.states):
        if s in model.outputs:
            x0[j] = m.z[k, model.outputs.index(s)]
    est = Maneuver(m.name, m.time[:k], m.u[:k], m.z[:k], m.x0)
    val = Maneuver(f"{m.name}_after_{at_s:g}s", m.time[k:] - m.time[k], m.u[k:], m.z[k:], x0)
    p = case.problem
    return replace(case, problem=Problem(model, (est,), p.parameters, p.sys_index, p.noise_index, p.x0_index,
                                         p.output_names), validation=(val, *case.validation))


def _options(cls: type, given: Mapping[str, Any], where: str) -> Any:
    known = {f.name for f in fields(cls)}
    bad = [k for k in given if k not in known]
    if bad:
        raise SpecError(f"{where}: unknown setting '{bad[0]}' (known: {', '.join(sorted(known))})")
    kw = {k: tuple(v) if isinstance(v, list) else v for k, v in given.items()}
    try:
        return cls(**kw)
    except InputError as exc:  # issue 23: toolkit.estimation.settings.validate names the setting
        raise SpecError(f"{where}: {exc}") from None


def start_from_equation_error(case: Case) -> Case:
    """The case with the free model parameters started at their equation-error estimates (book Ch. 6)."""
    from toolkit.estimation.eem import EEMOptions, equation_error

    eem = equation_error(case.problem, _options(EEMOptions, case.settings.get("eem", {}),
                                                f"{case.path} [settings.eem]"))
    est = dict(zip(eem.names, eem.values, strict=True))
    values = np.array([est[p.name] if p.kind == "model" and p.free and p.name in est else p.value
                       for p in case.problem.parameters])
    return replace(case, problem=case.problem.with_values(values))


def estimate(case: Case, method: str = "fem", **overrides: Any) -> Any:
    """Run ``method`` (fem, fem-linear, oem, eem) on a loaded case with its settings (plus overrides)."""
    from toolkit.estimation.eem import EEMOptions, equation_error
    from toolkit.estimation.fem import FEMOptions, filter_error
    from toolkit.estimation.fem_linear import filter_error_linear
    from toolkit.estimation.oem import OEMOptions, output_error

    if method not in METHODS:
        raise InputError(f"unknown method '{method}' (use {', '.join(METHODS)})")
    given = {**case.settings.get(method, {}), **overrides}
    where = f"{case.path} [settings.{method}]"
    if method == "oem":
        return output_error(case.problem, _options(OEMOptions, given, where))
    if method == "eem":
        return equation_error(case.problem, _options(EEMOptions, given, where))
    if case.problem.noise_index is None:
        raise SpecError(f"{case.path}: filter error needs a [process_noise] table (one entry per state)")
    if method == "fem":
        return filter_error(case.problem, _options(FEMOptions, given, where))
    return filter_error_linear(case.problem, _options(FEMOptions, given, where))
