"""Case files (TOML): data files and channels, model, constants, start values, free/fixed, initial states,
maneuvers, settings.

See docs/estimation.md for the schema. ``load_case(path)`` validates everything and names the file and key
at fault; ``toolkit.cases.run.estimate(case, method)`` runs one estimator on it.
"""

from __future__ import annotations

import importlib.util
import inspect
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.cases.expressions import parse
from toolkit.cases.reader import DataTable, read_table, unit_factor
from toolkit.cases.settings import METHODS, check_settings
from toolkit.errors import InputError, SpecError
from toolkit.estimation.delays import with_delays
from toolkit.estimation.input_rule import LINEAR, RULES
from toolkit.estimation.linear import linear_model
from toolkit.estimation.model import Model
from toolkit.estimation.problem import Maneuver, Problem, build_problem
from toolkit.estimation.settings import sample_interval
from toolkit.gravity import normal_gravity
from toolkit.paths import resolve_path, verify_sha256
from toolkit.tomlfile import read_toml

FD_METHODS = ("fd-oem", "fd-eem")  # [settings.fd-oem] / [settings.fd-eem]: FDOptions keys (docs/frequency.md)
_TOP = {"name", "title", "reference", "data", "model", "parameters", "process_noise", "initial_state",
        "maneuvers", "settings", "validation", "signs", "delays"}
_DATA_KEYS = {"file", "sha256", "dt", "columns", "units", "derived", "variable", "input_rule"}
_SEGMENT_KEYS = ("name", "rows", "initial_state", "file")
MEASURED_SAMPLES = 5  # default samples of the straight-line fit behind initial_state = "measured": at 10-50 Hz
# 0.1-0.4 s, short against the short period (>= 1 s) yet averaging the sensor noise of the first sample
MEASURED_METHOD = ("least-squares straight line through the first {n} samples of the measured output of the same "
                   "name, evaluated at the first sample")


@dataclass(frozen=True)
class Case:
    path: Path
    name: str
    title: str
    model: Model
    problem: Problem  # includes process noise when the case defines it
    data_file: Path  # the first data file
    settings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    validation: tuple[Maneuver, ...] = ()  # [[validation]] segments: not used for estimation (issue 8)
    data_files: tuple[Path, ...] = ()
    parameter_order: tuple[str, ...] = ()  # [parameters] as the case file lists them
    channel_units: Mapping[str, str] = field(default_factory=dict)  # unit each channel is given in ([data.units])
    notes: tuple[str, ...] = ()  # how initial states were measured, derived channels and their units
    signs: Mapping[str, tuple[str, str]] = field(default_factory=dict)  # [signs]: expected signs for validate
    validation_biases: Mapping[str, Mapping[str, float | str]] = field(default_factory=dict)  # per [[validation]]


def _table(d: Mapping, key: str, where: str, required: bool = True) -> Mapping:
    v = d.get(key)
    if v is None:
        if required:
            raise SpecError(f"{where}: missing table [{key}]")
        return {}
    if not isinstance(v, Mapping):
        raise SpecError(f"{where}: '{key}' must be a table")
    return v


def _factory(ref: str, case_dir: Path, where: str) -> Callable[..., Any]:
    """``package.module:factory`` (importable, or from the case file's folder) or ``file.py:factory`` (a path
    relative to the case file)."""
    mod_name, _, attr = ref.partition(":")
    try:
        if mod_name.endswith(".py"):
            file = (case_dir / mod_name).resolve()
            if not file.is_file():
                raise ImportError(f"no file {file}")
            key = f"_sysid_case_model_{abs(hash(str(file)))}"
            spec = importlib.util.spec_from_file_location(key, file)
            if spec is None or spec.loader is None:
                raise ImportError(f"cannot import {file}")
            module = importlib.util.module_from_spec(spec)
            sys.modules[key] = module
            spec.loader.exec_module(module)
        else:
            if mod_name.split(".")[0] in sys.stdlib_module_names:  # issue 23: `os:system` was called
                raise SpecError(f"{where} [model]: '{ref}' is in the Python standard library, not a model factory")
            local = case_dir / (mod_name.replace(".", "/") + ".py")
            if local.is_file() and str(case_dir) not in sys.path:
                sys.path.insert(0, str(case_dir))
            module = importlib.import_module(mod_name)
        factory = getattr(module, attr)
    except (ImportError, AttributeError, SyntaxError) as exc:
        raise SpecError(f"{where} [model]: cannot load model function '{ref}' ({exc})") from None
    if not inspect.isfunction(factory):
        raise SpecError(f"{where} [model]: '{ref}' is a {type(factory).__name__}, not a model factory function "
                        "(a factory(constants) returning a Model)")
    return factory


def _constants(given: Any, where: str) -> dict[str, Any] | None:
    """[model.constants], with ``NAME = { normal_gravity = { latitude_deg = φ, height_m = h } }`` resolved to the
    WGS-84 normal gravity at a log's GPS position (``toolkit.gravity.normal_gravity``)."""
    if given is None:
        return None
    if not isinstance(given, Mapping):
        raise SpecError(f"{where}: must be a table")
    out = dict(given)
    for name, value in given.items():
        if isinstance(value, Mapping) and "normal_gravity" in value:
            pos = value["normal_gravity"]
            if set(value) != {"normal_gravity"} or not isinstance(pos, Mapping) or set(pos) - {"latitude_deg",
                                                                                               "height_m"} \
                    or not isinstance(pos.get("latitude_deg"), int | float) or not -90 <= pos["latitude_deg"] <= 90:
                raise SpecError(f"{where}.{name}: normal gravity reads {{ normal_gravity = {{ latitude_deg = -90..90, "
                                f"height_m = ... }} }}, got {dict(value)}")
            out[name] = normal_gravity(math.radians(pos["latitude_deg"]), float(pos.get("height_m", 0.0)))
    return out


def _signs(given: Any, model: Model, where: str) -> dict[str, tuple[str, str]]:
    """[signs]: NAME = "+" | "-" | { sign = "+", reason = "..." } — the expected sign of a derivative for
    ``validate``'s sign check, over the toolkit's table (e.g. an elevator positive trailing edge up: Cmde = "+")."""
    if given is None:
        return {}
    if not isinstance(given, Mapping):
        raise SpecError(f"{where}: must be a table")
    out = {}
    for name, entry in given.items():
        sign, reason = (entry, "declared in the case file") if isinstance(entry, str) else (
            (entry.get("sign"), str(entry.get("reason", "declared in the case file"))) if isinstance(entry, Mapping)
            else (None, ""))
        if sign not in ("+", "-"):
            raise SpecError(f"{where}.{name}: a sign \"+\" or \"-\" (or {{ sign = ..., reason = ... }}), got {entry!r}")
        if name not in model.parameters:
            raise SpecError(f"{where}.{name}: not a parameter of model '{model.name}'")
        out[name] = (sign, reason)
    return out


def _biases(given: Any, model: Model, where: str) -> dict[str, float | str]:
    """[[validation]] biases = { NAME = value | "estimated" }: a model parameter's value on this validation maneuver
    (default: the first estimation maneuver's); "estimated" fits it to the maneuver with all else fixed."""
    if not isinstance(given, Mapping) or not given:
        raise SpecError(f"{where}: a table NAME = value or \"estimated\", got {given!r}")
    out: dict[str, float | str] = {}
    for name, v in given.items():
        if name not in model.parameters:
            raise SpecError(f"{where}.{name}: not a parameter of model '{model.name}'")
        if v != "estimated" and (isinstance(v, bool) or not isinstance(v, int | float)):
            raise SpecError(f"{where}.{name}: a number or \"estimated\", got {v!r}")
        out[name] = v if v == "estimated" else float(v)
    return out


def _load_model(spec: Mapping, where: str, case_dir: Path) -> Model:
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
        raise SpecError(f"{where} [model]: 'function' must read 'package.module:factory' or 'file.py:factory'")
    factory = _factory(ref, case_dir, where)
    constants = _constants(spec.get("constants"), f"{where} [model.constants]")
    try:
        model = factory(constants)
    except Exception as exc:  # a user's factory: any failure is reported against the case file
        raise SpecError(f"{where} [model]: model function '{ref}' failed ({type(exc).__name__}: {exc})") from None
    if not isinstance(model, Model):
        raise SpecError(f"{where} [model]: '{ref}' returned {type(model).__name__}, not a Model "
                        f"(toolkit.estimation.Model)")
    return model


@dataclass(frozen=True)
class _Record:
    """One data file as the model's channels: time (N,), inputs (N, nu), outputs (N, ny), all SI."""

    path: Path
    table: DataTable
    time: np.ndarray
    U: np.ndarray
    Z: np.ndarray


def _channels(table: DataTable, dspec: Mapping, model: Model, where: str) -> dict[str, np.ndarray]:
    """Every channel the case defines, in SI: [data.columns], then [data.derived], then the file's named columns
    of a model input or output not given otherwise."""
    cols = _table(dspec, "columns", f"{where} [data]", required=False)
    units = _table(dspec, "units", f"{where} [data]", required=False)
    derived = _table(dspec, "derived", f"{where} [data]", required=False)
    out: dict[str, np.ndarray] = {}

    def convert(name: str, raw: np.ndarray, declared: str | None, key: str) -> np.ndarray:
        unit = units.get(name, declared)
        return raw if unit is None else raw * unit_factor(str(unit), key)

    for name, ref in cols.items():
        raw, declared = table.column(ref, f"{where} [data.columns].{name}")
        out[name] = convert(name, raw, declared, f"{where} [data.units].{name}")

    def lookup(name: str) -> np.ndarray:
        if name in out:
            return out[name]
        if name in table.named:
            return convert(name, table.named[name], table.units.get(name), f"{where} [data.units].{name}")
        raise SpecError(f"{where} [data.derived]: '{name}' is neither a channel defined above nor a named column "
                        f"of {table.path.name} (named columns: {', '.join(table.named) or 'none'})")

    def column(n: int) -> np.ndarray:
        return table.column(n, f"{where} [data.derived]: col")[0]

    for name, entry in derived.items():
        key = f"{where} [data.derived].{name}"
        text, unit = (entry, None) if isinstance(entry, str) else (
            (entry.get("expr"), entry.get("unit")) if isinstance(entry, Mapping) else (None, None))
        if isinstance(entry, Mapping) and set(entry) - {"expr", "unit"}:
            raise SpecError(f"{key}: unknown key '{sorted(set(entry) - {'expr', 'unit'})[0]}' (allowed: expr, unit)")
        value = parse(text, key).evaluate(lookup, column)
        if unit is not None:
            value = value * unit_factor(str(unit), f"{key}.unit")
        value = np.broadcast_to(value, (table.n_rows,)).astype(float)
        bad = np.flatnonzero(~np.isfinite(value))
        if bad.size:
            raise InputError(f"{key} = '{text}': not finite at {table.where(int(bad[0]))}")
        out[name] = value
    for name in (*model.inputs, *model.outputs, "time"):
        if name not in out and name in table.named:
            out[name] = lookup(name)
    return out


def _record(path: Path, dspec: Mapping, model: Model, where: str, sha: str | None) -> _Record:
    table = read_table(path, where, dspec.get("variable"))
    if sha is not None:
        verify_sha256(path, sha)
    ch = _channels(table, dspec, model, where)
    cols = _table(dspec, "columns", f"{where} [data]", required=False)
    derived = _table(dspec, "derived", f"{where} [data]", required=False)
    unused = [c for c in cols if c not in (*model.inputs, *model.outputs, "time") and
              not any(c in parse(e if isinstance(e, str) else e.get("expr"), "").names for e in derived.values())]
    if unused:
        raise SpecError(f"{where} [data.columns]: '{unused[0]}' is neither an input nor an output of model "
                        f"'{model.name}' (nor used by a derived channel)")
    missing = [n for n in (*model.inputs, *model.outputs) if n not in ch]
    if missing:
        kind = "input" if missing[0] in model.inputs else "output"
        raise SpecError(f"{where} [data.columns]: no column for {kind} '{missing[0]}' ({path.name}: give it in "
                        f"[data.columns] or [data.derived])")
    if "dt" in dspec:
        time = sample_interval(dspec["dt"], where) * np.arange(table.n_rows)
    elif "time" in ch:
        time = ch["time"]
        back = np.flatnonzero(np.diff(time) <= 0)
        if back.size:  # issue 23: reported as "maneuver 'all'" without the file
            raise InputError(f"{where} [data]: time does not increase at {table.where(int(back[0]) + 1)} "
                             f"({time[back[0]]:g} s, then {time[back[0] + 1]:g} s)")
    else:
        raise SpecError(f"{where} [data]: give 'dt' (time rebuilt as k·dt) or a 'time' column")
    return _Record(path, table, time, np.column_stack([ch[n] for n in model.inputs]) if model.inputs else
                   np.zeros((table.n_rows, 0)), np.column_stack([ch[n] for n in model.outputs]))


def _files(dspec: Mapping, where: str) -> list[tuple[str, str | None]]:
    files, shas = dspec.get("file"), dspec.get("sha256")
    if isinstance(files, str):
        files = [files]
        shas = None if shas is None else [shas]
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise SpecError(f"{where} [data]: 'file' must be a path or a non-empty list of paths")
    if shas is not None and (not isinstance(shas, list) or len(shas) != len(files)):
        raise SpecError(f"{where} [data]: 'sha256' needs one entry per data file ({len(files)})")
    return list(zip(files, shas if shas is not None else [None] * len(files), strict=True))


def _measured(rec: _Record, sl: slice, model: Model, state: str, samples: int, where: str) -> float:
    """The state at the first sample of ``sl`` from the measured output of the same name (MEASURED_METHOD)."""
    if state not in model.outputs:
        raise SpecError(f"{where}: '{state}' = \"measured\" needs an output of the same name (outputs: "
                        f"{', '.join(model.outputs)})")
    z = rec.Z[sl, model.outputs.index(state)]
    t = rec.time[sl] - rec.time[sl][0]
    n = min(samples, z.size)
    if n < 2:
        return float(z[0])
    _slope, intercept = np.polyfit(t[:n], z[:n], 1)
    return float(intercept)


def _x0_entry(entry: Any, state: str, units: Mapping[str, str], where: str) -> float | str:
    """A given initial state in SI (in [data.units] of the same channel, or {value, unit}), or "measured"."""
    if entry == "measured":
        return "measured"
    unit = units.get(state)
    if isinstance(entry, Mapping):
        if set(entry) - {"value", "unit"} or "value" not in entry:
            raise SpecError(f"{where}.{state}: a table needs 'value' (and optionally 'unit'), got {dict(entry)}")
        unit, entry = entry.get("unit", unit), entry["value"]
    if isinstance(entry, bool) or not isinstance(entry, int | float):
        raise SpecError(f"{where}.{state}: a number, \"measured\" or {{ value = ..., unit = \"...\" }}, got {entry!r}")
    return float(entry) * (1.0 if unit is None else unit_factor(str(unit), f"{where}.{state}"))


def _initial_spec(spec: Any, model: Model, units: Mapping[str, str], where: str) -> dict[str, float | str]:
    if spec == "measured":
        return dict.fromkeys([s for s in model.states if s in model.outputs], "measured")
    if not isinstance(spec, Mapping):
        raise SpecError(f"{where}: initial_state is a table or \"measured\", got {spec!r}")
    bad = [s for s in spec if s not in model.states]
    if bad:
        raise SpecError(f"{where}: '{bad[0]}' is not a state (states: {', '.join(model.states)})")
    return {s: _x0_entry(v, s, units, where) for s, v in spec.items()}


@dataclass
class _Segments:
    """Builds [[maneuvers]] and [[validation]] entries from the data files."""

    model: Model
    records: dict[str, _Record]
    default_files: list[str]
    read: Callable[[str], _Record]
    base: dict[str, float | str]
    units: Mapping[str, str]
    samples: int
    free_x0: frozenset[str] = frozenset()  # states whose x0 is estimated ([initial_state] free)
    notes: list[str] = field(default_factory=list)
    input_rule: str = LINEAR  # [data] input_rule: the inputs between samples (toolkit.estimation.input_rule)

    def build(self, ms: Mapping, mw: str, default_name: str, default_file: str, validation: bool) -> Maneuver:
        keys = (*_SEGMENT_KEYS, "biases") if validation else _SEGMENT_KEYS
        bad = [k for k in ms if k not in keys]
        if bad:
            raise SpecError(f"{mw}: unknown key '{bad[0]}' (allowed: {', '.join(keys)})")
        fname = ms.get("file", default_file)
        if not isinstance(fname, str):
            raise SpecError(f"{mw}.file: a path, got {fname!r}")
        rec = self.read(fname)
        nrows = rec.time.size
        r = ms.get("rows", [1, nrows])
        if not (isinstance(r, list) and len(r) == 2 and 1 <= r[0] < r[1] <= nrows):
            raise SpecError(f"{mw}: rows must be [first, last] within 1..{nrows} ({rec.path.name}), got {r!r}")
        sl = slice(r[0] - 1, r[1])
        given = dict(self.base)
        if validation:  # a validation segment starts each state not given at its first measured sample
            for s in self.model.states:
                if s in self.model.outputs and s not in given:
                    given[s] = float(rec.Z[sl][0, self.model.outputs.index(s)])
        given.update(_initial_spec(ms.get("initial_state", {}), self.model, self.units, f"{mw}.initial_state"))
        name = str(ms.get("name", default_name))
        x0 = np.zeros(self.model.nx)
        for j, s in enumerate(self.model.states):
            v = given.get(s)
            if v is None:  # issue 22: no silent 0 — measured, estimated from 0, or an error naming the state
                if s in self.model.outputs:
                    v, why = "measured", "not given: measured"
                elif s in self.free_x0:
                    self.notes.append(f"{name}: {s}(0) not given and not measured: estimated, starting at 0")
                    continue
                else:
                    raise SpecError(f"{mw}: initial state '{s}' of maneuver '{name}' is neither given nor measured "
                                    f"(no output '{s}'): give it in [initial_state] or the maneuver's "
                                    f"initial_state, or estimate it ([initial_state] free = [\"{s}\"])")
            else:
                why = "measured"
            x0[j] = _measured(rec, sl, self.model, s, self.samples, f"{mw}.initial_state") if v == "measured" \
                else float(v)
            if v == "measured":
                self.notes.append(f"{name}: {s}(0) = {x0[j]:.6g} {why} ({MEASURED_METHOD.format(n=self.samples)})")
        return Maneuver(name, rec.time[sl] - rec.time[sl][0], rec.U[sl], rec.Z[sl], x0, self.input_rule)


def _settings(doc: Mapping[str, Any], model: Model, where: str) -> Mapping[str, Any]:
    settings = _table(doc, "settings", where, required=False)
    bad = [k for k in settings if k not in (*METHODS, *FD_METHODS)]
    if bad:
        raise SpecError(f"{where} [settings]: unknown method '{bad[0]}' (use {', '.join((*METHODS, *FD_METHODS))})")
    for k in FD_METHODS:
        if k in settings:
            _fd_settings(settings[k], model, f"{where} [settings.{k}]")
    # every time-domain method's table, not only the one that runs (issue 23)
    check_settings({k: v for k, v in settings.items() if k not in FD_METHODS}, where)
    return settings


def _fd_settings(table: Any, model: Model, where: str) -> None:
    """A case's frequency-domain settings: FDOptions keys with valid values, delays on the model's inputs."""
    from toolkit.estimation.frequency.common import FDOptions

    if not isinstance(table, Mapping):
        raise SpecError(f"{where} must be a table of FDOptions keys")
    allowed = [f.name for f in fields(FDOptions)]
    bad = [k for k in table if k not in allowed]
    if bad:
        raise SpecError(f"{where}: unknown key '{bad[0]}' (use {', '.join(allowed)})")
    delays = [d for d in table.get("delays", []) if d not in model.inputs]
    if delays:
        raise SpecError(f"{where}: delays: '{delays[0]}' is not an input of the model ({', '.join(model.inputs)})")
    try:
        FDOptions(**table)
    except (InputError, TypeError, ValueError) as exc:
        raise SpecError(f"{where}: {exc}") from None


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
    model = _load_model(_table(doc, "model", where), where, p.parent)
    dspec = _table(doc, "data", where)
    bad = [k for k in dspec if k not in _DATA_KEYS]
    if bad:
        raise SpecError(f"{where} [data]: unknown key '{bad[0]}' (allowed: {', '.join(sorted(_DATA_KEYS))})")
    files = _files(dspec, where)
    shas = dict(files)
    records: dict[str, _Record] = {}

    def read(fname: str) -> _Record:
        if fname not in records:
            records[fname] = _record(resolve_path(fname, p.parent), dspec, model, where, shas.get(fname))
        return records[fname]

    for fname, _ in files:
        read(fname)
    units = {k: str(v) for k, v in _table(dspec, "units", f"{where} [data]", required=False).items()}
    for name, entry in _table(dspec, "derived", f"{where} [data]", required=False).items():
        if isinstance(entry, Mapping) and "unit" in entry:
            units[name] = str(entry["unit"])
    x0raw = doc.get("initial_state", {})
    x0spec = dict(x0raw) if isinstance(x0raw, Mapping) else {"_all": x0raw}
    x0_free = x0spec.pop("free", False)
    samples = x0spec.pop("measured_samples", MEASURED_SAMPLES)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise SpecError(f"{where} [initial_state].measured_samples: a positive integer, got {samples!r}")
    base = _initial_spec(x0spec.get("_all", x0spec), model, units, f"{where} [initial_state]")
    free_x0 = frozenset(model.states if x0_free is True else (x0_free if isinstance(x0_free, list) else ()))
    rule = dspec.get("input_rule", LINEAR)
    if not isinstance(rule, str) or rule not in RULES:
        raise SpecError(f"{where} [data]: input_rule = {rule!r} must be one of {', '.join(map(repr, RULES))} (the "
                        f"inputs between samples; docs/estimation.md, 'Inputs between samples')")
    seg = _Segments(model, records, [f for f, _ in files], read, base, units, samples, free_x0, input_rule=rule)
    mspecs = doc.get("maneuvers")
    if mspecs is None:
        mspecs = [{"name": "all" if len(files) == 1 else Path(f).stem, "file": f} for f, _ in files]
    elif len(files) > 1 and len(mspecs) != len(files) and any("file" not in m for m in mspecs):
        raise SpecError(f"{where} [[maneuvers]]: with {len(files)} data files give each maneuver its 'file' (or "
                        f"one maneuver per file, in order)")
    maneuvers = [seg.build(ms, f"{where} [[maneuvers]] #{i + 1}", f"m{i + 1}",
                           files[i][0] if len(files) == len(mspecs) else files[0][0], False)
                 for i, ms in enumerate(mspecs)]
    validation = [seg.build(ms, f"{where} [[validation]] #{i + 1}", f"v{i + 1}", files[0][0], True)
                  for i, ms in enumerate(doc.get("validation", []))]
    biases = {m.name: _biases(ms.get("biases"), model, f"{where} [[validation]] #{i + 1}.biases")
              for i, (m, ms) in enumerate(zip(validation, doc.get("validation", []), strict=True)) if "biases" in ms}
    names = [m.name for m in (*maneuvers, *validation)]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SpecError(f"{where}: maneuver name '{dup[0]}' used twice")
    params = _table(doc, "parameters", where)
    problem = build_problem(model, maneuvers, params, process_noise=doc.get("process_noise"), x0_free=x0_free,
                            where=f"{where} [parameters]")
    problem = with_delays(problem, _table(doc, "delays", where, required=False), f"{where} [delays]")
    settings = _settings(doc, model, where)
    paths = tuple(r.path for r in records.values())
    return Case(p, str(doc.get("name", p.stem)), str(doc.get("title", "")), model, problem, paths[0],
                {k: dict(v) for k, v in settings.items()}, tuple(validation), paths, tuple(params), units,
                tuple(seg.notes), _signs(doc.get("signs"), model, f"{where} [signs]"), biases)
