"""Study specs (``maneuvers/<aircraft>.toml``): schema, validation with file:line messages, frozen dataclasses.

A spec is validated completely before anything runs: every unknown key, wrong type and out-of-range value is
reported at once, each as ``FILE:LINE: message`` with the allowed keys or values, in one ``SpecError``.
Units are in the key names (``airspeed_mps``, ``amplitude_deg``); the dataclasses hold SI and radians
(degrees are converted here, at the boundary, with ``toolkit.units``). The spec hash is the sha256 of the
validated content in canonical JSON, so comments and layout do not change it.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toolkit import milspec
from toolkit.errors import InputError, SpecError
from toolkit.manifest import spec_hash
from toolkit.sensors import available_suites, load_suite
from toolkit.study import catalog
from toolkit.study.priors import NO_PREDICTION_PREFIXES, PriorSpec
from toolkit.study.scenario import Scenario, Turbulence
from toolkit.study.spec_lines import KeyPath, key_lines, line_of
from toolkit.units import deg_to_rad

# ---------------------------------------------------------------------------------------------- schema
_REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One allowed key: its TOML type, default, allowed values or range, and a one-line description."""

    kind: str  # "str", "int", "float", "bool", "list[str]", "list[int]", "list[float]", "table"
    default: Any = _REQUIRED
    choices: tuple[str, ...] | None = None
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    doc: str = ""
    # choices asked for at validation time (the registry of model structures grows at run time)
    dynamic_choices: Callable[[], tuple[str, ...]] | None = None

    def allowed(self) -> tuple[str, ...] | None:
        return self.dynamic_choices() if self.dynamic_choices is not None else self.choices

    def range_text(self) -> str:
        lo = "" if self.lo is None else f"{self.lo:g} {'<' if self.lo_open else '≤'} "
        hi = "" if self.hi is None else f" ≤ {self.hi:g}"
        return f"{lo}x{hi}"


SURFACES = ("elevator", "aileron", "rudder")
DESIGNS = ("doublet", "3211", "m3211", "211", "multistep", "pulse", "sweep", "schroeder", "multisine")
SPECTRAL_DESIGNS = ("sweep", "schroeder", "multisine")
MODES = ("auto", "short_period", "phugoid", "dutch_roll", "roll")
METHODS = ("fem", "oem")
OTHER_AXES = ("free", "wings_level")
TURBULENCE_LEVELS = milspec.TURBULENCE_LEVELS
SENSOR_SUITES = tuple(available_suites())  # the suite files in toolkit/sensors/suites
# A priori information per model parameter ([models.priors]): where the value comes from and how its σ is given.
PRIOR_SOURCES = ("prediction", "value")
PRIOR_KEYS: dict[str, Key] = {
    "source": Key("str", "", choices=PRIOR_SOURCES, doc="'prediction' (DATCOM-style, at the trim point) or 'value'"),
    "value": Key("float", None, doc="the a priori value (source 'value'), SI per rad"),
    "std": Key("float", None, lo=0.0, lo_open=True, doc="σ in the parameter's unit"),
    "rel_std": Key("float", None, lo=0.0, hi=10.0, lo_open=True, doc="σ as a fraction of |value|"),
}

SCHEMA: dict[str, dict[str, Key]] = {
    "study": {
        "aircraft": Key("str", doc="aircraft folder in aircraft_models/ or a stock JSBSim model"),
        "title": Key("str", ""),
        "description": Key("str", ""),
    },
    "conditions": {  # array of tables
        "name": Key("str"),
        "airspeed_mps": Key("float", lo=3.0, hi=150.0, doc="true airspeed"),
        "altitude_m": Key("float", lo=0.0, hi=6000.0, doc="altitude above sea level"),
        "ground_elevation_m": Key("float", 0.0, lo=0.0, hi=5000.0, doc="field elevation (for AGL on the card)"),
        "flight_path_deg": Key("float", 0.0, lo=-15.0, hi=15.0),
        "configuration": Key("str", "clean"),
    },
    "sensors": {
        "suite": Key("str", "hobby", choices=SENSOR_SUITES),
        "rate_hz": Key("float", 100.0, lo=10.0, hi=1000.0, doc="record rate after the sensors"),
    },
    "turbulence": {
        "level": Key("str", "light", choices=TURBULENCE_LEVELS),
        "windspeed_20ft_mps": Key("float", -1.0, lo=-1.0, hi=40.0, doc="override; -1 = from the level; with level "
                                  "'none' only 0 (calm air is calm for the simulator and the structures alike)"),
    },
    "maneuvers": {  # array of tables
        "name": Key("str"),
        "surface": Key("str", choices=SURFACES),
        "design": Key("str", choices=DESIGNS),
        "amplitude_deg": Key("float", lo=0.0, hi=30.0, lo_open=True, doc="peak surface deflection"),
        "target_mode": Key("str", "auto", choices=MODES, doc="mode the timing rule is tuned to"),
        "step_s": Key("float", 0.0, lo=0.0, hi=10.0, doc="multistep step width; 0 = from the predicted mode"),
        "sequence": Key("list[int]", [], doc="multistep: integer step heights"),
        "f_min_hz": Key("float", 0.0, lo=0.0, hi=50.0, doc="sweeps/multisines; 0 = from the predicted modes"),
        "f_max_hz": Key("float", 0.0, lo=0.0, hi=50.0),
        "duration_s": Key("float", 0.0, lo=0.0, hi=120.0, doc="sweeps/multisines; 0 = automatic"),
        "quiet_before_s": Key("float", 2.0, lo=0.0, hi=30.0),
        "free_response_s": Key("float", 4.0, lo=0.0, hi=60.0),
        "repeats": Key("int", 1, lo=1, hi=10),
        "alternate_polarity": Key("bool", True),
        "use": Key("str", "estimation", choices=("estimation", "validation")),
        "condition": Key("str", "", doc="name of a [[conditions]] entry; empty = the first"),
        "other_axes": Key("str", "free", choices=OTHER_AXES, doc="'free': the other controls stay at trim; "
                          "'wings_level': the aircraft's autopilot keeps the wings level and the heading (aileron and "
                          "rudder loops during a pitch input; docs/study.md)"),
    },
    "models": {  # array of tables
        "name": Key("str"),
        "structure": Key("str", dynamic_choices=catalog.names, doc="a registered model structure "
                         "(toolkit.study.registry)"),
        "maneuvers": Key("list[str]", doc="maneuver names; estimation ones are estimated jointly"),
        "methods": Key("list[str]", ["fem", "oem"], choices=METHODS),
        "primary": Key("list[str]", [], doc="derivatives that must be identified (acceptance: within 3σ)"),
        "priors": Key("table", None, doc="a priori value and σ per parameter ([models.priors]: NAME = { source = "
                      "\"prediction\", rel_std = 0.3 } or { value = -1.1, std = 0.2 }); absent: the structure's "
                      "defaults, {} none (docs/study.md, Priors)"),
    },
    "estimation": {
        "max_iterations": Key("int", 15, lo=1, hi=100),
        "tolerance": Key("float", 1e-4, lo=1e-10, hi=0.1),
        "start": Key("str", "eem", choices=("eem", "prediction")),
    },
    "monte_carlo": {
        "runs": Key("int", 0, lo=0, hi=1000, doc="repeat the rehearsal with independent seeds; the input-design "
                    "comparison is `compare-inputs` ([compare])"),
    },
    "seeds": {
        "master": Key("int", lo=0, hi=2**63 - 1, doc="every other seed is derived from it"),
    },
    "briefing": {
        "card_prefix": Key("str", "ST"),
        "control_mode": Key("str", "MANUAL", choices=("MANUAL", "FBWA", "FBWB", "ACRO", "STABILIZE")),
        "recovery_mode": Key("str", "FBWA", choices=("FBWA", "FBWB", "RTL", "CIRCLE", "LOITER", "MANUAL")),
        "trigger": Key("str", "momentary switch RC6 (> 1700 us); release aborts"),
        "log_rate_hz": Key("float", 50.0, lo=10.0, hi=1000.0),
        "first_run_amplitude_pct": Key("float", 50.0, lo=10.0, hi=100.0),
        "airspeed_min_mps": Key("float", lo=1.0, hi=150.0),
        "airspeed_max_mps": Key("float", lo=1.0, hi=200.0),
        "altitude_floor_m": Key("float", lo=0.0, hi=3000.0, doc="AGL"),
        "altitude_ceiling_m": Key("float", lo=1.0, hi=6000.0, doc="AGL"),
        "bank_max_deg": Key("float", 45.0, lo=5.0, hi=90.0),
        "pitch_max_deg": Key("float", 25.0, lo=5.0, hi=60.0),
        "load_factor_min": Key("float", 0.0, lo=-3.0, hi=1.0),
        "load_factor_max": Key("float", 2.5, lo=1.0, hi=10.0),
        "wind_max_mps": Key("float", 6.0, lo=0.0, hi=30.0),
        "turbulence_max": Key("str", "light", choices=("none", "light", "moderate")),
        "vlos_range_m": Key("float", 300.0, lo=30.0, hi=3000.0),
        "battery_min_pct": Key("float", 30.0, lo=0.0, hi=100.0),
        "surface_throw_deg": Key("table", {}, doc="full servo throw per surface, for % of stick on the card"),
    },
}
ARRAY_TABLES = ("conditions", "maneuvers", "models")
# Tables that belong to another verb and are validated there: [compare] is read by `compare-inputs` (docs/inputs.md).
FOREIGN_TABLES = ("compare",)
REQUIRED_TABLES = ("study", "conditions", "maneuvers", "models", "seeds", "briefing")


# ---------------------------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class Condition:
    name: str
    airspeed_mps: float
    altitude_m: float  # above sea level
    ground_elevation_m: float
    flight_path_rad: float
    configuration: str

    @property
    def height_agl_m(self) -> float:
        return self.altitude_m - self.ground_elevation_m


@dataclass(frozen=True)
class ManeuverSpec:
    name: str
    surface: str
    design: str
    amplitude_rad: float
    target_mode: str
    step_s: float  # 0: from the predicted mode
    sequence: tuple[int, ...]
    f_min_hz: float
    f_max_hz: float
    duration_s: float
    quiet_before_s: float
    free_response_s: float
    repeats: int
    alternate_polarity: bool
    use: str  # "estimation" | "validation"
    condition: str
    other_axes: str = "free"  # "free" | "wings_level" (the aircraft's hold of the other axes on during the maneuver)


@dataclass(frozen=True)
class ModelSpec:
    name: str
    structure: str
    maneuvers: tuple[str, ...]
    methods: tuple[str, ...]
    primary: tuple[str, ...]
    priors: tuple[PriorSpec, ...] | None = None  # None: the structure's default priors (study_structures)


@dataclass(frozen=True)
class EstimationSettings:
    max_iterations: int
    tolerance: float
    start: str


@dataclass(frozen=True)
class MonteCarloSpec:
    runs: int


@dataclass(frozen=True)
class BriefingSpec:
    card_prefix: str
    control_mode: str
    recovery_mode: str
    trigger: str
    log_rate_hz: float
    first_run_amplitude_pct: float
    airspeed_min_mps: float
    airspeed_max_mps: float
    altitude_floor_m: float
    altitude_ceiling_m: float
    bank_max_rad: float
    pitch_max_rad: float
    load_factor_min: float
    load_factor_max: float
    wind_max_mps: float
    turbulence_max: str
    vlos_range_m: float
    battery_min_pct: float
    surface_throw_rad: Mapping[str, float]


@dataclass(frozen=True)
class StudySpec:
    """A validated study spec. Angles in rad, speeds in m/s, altitudes in m."""

    path: Path
    sha256: str
    aircraft: str
    title: str
    description: str
    conditions: tuple[Condition, ...]
    sensor_suite: str
    sensor_rate_hz: float
    turbulence_level: str
    windspeed_20ft_mps: float | None
    maneuvers: tuple[ManeuverSpec, ...]
    models: tuple[ModelSpec, ...]
    estimation: EstimationSettings
    monte_carlo: MonteCarloSpec
    seed: int
    briefing: BriefingSpec
    raw: Mapping[str, Any] = field(repr=False, compare=False, default_factory=dict)

    def maneuver(self, name: str) -> ManeuverSpec:
        for m in self.maneuvers:
            if m.name == name:
                return m
        raise KeyError(name)

    def condition(self, name: str = "") -> Condition:
        if not name:
            return self.conditions[0]
        for c in self.conditions:
            if c.name == name:
                return c
        raise KeyError(name)

    def scenario(self, condition: str = "") -> Scenario:
        """The resolved scenario of a condition (default the first): what the simulation stage and the model
        structures read (``toolkit.study.scenario``)."""
        try:
            suite = load_suite(self.sensor_suite)
            noise = {n: s.noise_std for n, s in suite.sensors.items() if s.noise_std > 0}
        except (InputError, OSError):
            noise = {}
        return Scenario(self.aircraft, self.condition(condition).altitude_m,
                        Turbulence.resolve(self.turbulence_level, self.windspeed_20ft_mps), self.sensor_suite, noise)

    def estimation_maneuvers(self, model: ModelSpec) -> tuple[ManeuverSpec, ...]:
        return tuple(self.maneuver(n) for n in model.maneuvers if self.maneuver(n).use == "estimation")

    def validation_maneuvers(self, model: ModelSpec) -> tuple[ManeuverSpec, ...]:
        return tuple(self.maneuver(n) for n in model.maneuvers if self.maneuver(n).use == "validation")


# ---------------------------------------------------------------------------------------------- validation
class _Collector:
    def __init__(self, path: Path, lines: dict[KeyPath, int]) -> None:
        self.path, self.lines, self.messages = path, lines, []

    def add(self, where: KeyPath, message: str) -> None:
        line = line_of(self.lines, where)
        loc = f"{self.path}:{line}" if line else str(self.path)
        self.messages.append(f"{loc}: {message}")


def _where(path: KeyPath) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _type_ok(kind: str, value: Any) -> bool:
    if kind == "str":
        return isinstance(value, str)
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "float":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "table":
        return isinstance(value, Mapping)
    if kind.startswith("list["):
        inner = kind[5:-1]
        return isinstance(value, list) and all(_type_ok(inner, v) for v in value)
    raise AssertionError(kind)


_TYPE_WORDS = {"str": "a string", "int": "an integer", "float": "a number", "bool": "true or false",
               "table": "a table", "list[str]": "an array of strings", "list[int]": "an array of integers",
               "list[float]": "an array of numbers"}


def _describe(value: Any) -> str:
    names = {str: "string", bool: "boolean", int: "integer", float: "number", list: "array", dict: "table"}
    return f"{names.get(type(value), type(value).__name__)} {value!r}"


def _check_table(col: _Collector, where: KeyPath, data: Mapping[str, Any], schema: dict[str, Key]) -> dict:
    out: dict[str, Any] = {}
    for key, value in data.items():
        path = (*where, key)
        spec = schema.get(key)
        if spec is None:
            close = difflib.get_close_matches(key, list(schema), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            col.add(path, f"unknown key '{key}' in [{_where(where)}]{hint}; allowed keys: {', '.join(schema)}")
            continue
        if not _type_ok(spec.kind, value):
            col.add(path, f"'{_where(path)}' must be {_TYPE_WORDS[spec.kind]}, got {_describe(value)}")
            continue
        values = value if isinstance(value, list) else [value]
        ok = True
        for v in values:
            choices = spec.allowed()
            if choices is not None and v not in choices:
                col.add(path, f"'{_where(path)}' = {v!r} is not allowed; allowed values: {', '.join(choices)}")
                ok = False
            elif _type_ok("float", v) and (spec.lo is not None or spec.hi is not None):
                low = spec.lo is not None and (v <= spec.lo if spec.lo_open else v < spec.lo)
                high = spec.hi is not None and v > spec.hi
                if low or high or not math.isfinite(v):
                    col.add(path, f"'{_where(path)}' = {v!r} is out of range; allowed: {spec.range_text()}")
                    ok = False
        if ok:
            out[key] = float(value) if spec.kind == "float" else value
    for key, spec in schema.items():
        if key not in data:
            if spec.default is _REQUIRED:
                col.add(where, f"missing key '{key}' in [{_where(where)}] ({spec.doc or _TYPE_WORDS[spec.kind]})")
            else:
                out[key] = spec.default
    return out


def _check_document(col: _Collector, doc: Mapping[str, Any]) -> dict[str, Any]:
    clean: dict[str, Any] = {}
    for name, value in doc.items():
        if name in FOREIGN_TABLES:
            if not isinstance(value, Mapping):
                col.add((name,), f"'{name}' must be a table ([{name}]), got {_describe(value)}")
            continue  # validated by its own verb
        if name not in SCHEMA:
            close = difflib.get_close_matches(name, list(SCHEMA), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            col.add((name,), f"unknown table or key '{name}'{hint}; allowed: {', '.join((*SCHEMA, *FOREIGN_TABLES))}")
            continue
        if name in ARRAY_TABLES:
            if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
                col.add((name,), f"'{name}' must be an array of tables ([[{name}]] blocks), got {_describe(value)}")
                continue
            clean[name] = [_check_table(col, (name, i), v, SCHEMA[name]) for i, v in enumerate(value)]
        elif not isinstance(value, Mapping):
            col.add((name,), f"'{name}' must be a table ([{name}]), got {_describe(value)}")
        else:
            clean[name] = _check_table(col, (name,), value, SCHEMA[name])
    for name in SCHEMA:
        if name not in doc and name not in clean:
            if name in REQUIRED_TABLES:
                col.add((), f"missing table [{'[' + name + ']' if name in ARRAY_TABLES else name}]")
            elif name not in ARRAY_TABLES:
                clean[name] = _check_table(col, (name,), {}, SCHEMA[name])
    return clean


def _check_cross(col: _Collector, doc: Mapping[str, Any], clean: dict[str, Any]) -> None:
    """Relations between tables: unique names, references, design-specific keys, structure vs surfaces."""
    for table in ARRAY_TABLES:
        seen: set[str] = set()
        for i, item in enumerate(clean.get(table, [])):
            name = item.get("name")
            if name in seen:
                col.add((table, i, "name"), f"duplicate {table[:-1]} name '{name}'")
            seen.add(name)
    conditions = [c.get("name") for c in clean.get("conditions", [])]
    maneuvers = {m.get("name"): m for m in clean.get("maneuvers", [])}
    for i, m in enumerate(clean.get("maneuvers", [])):
        if m.get("condition") and m["condition"] not in conditions:
            col.add(("maneuvers", i, "condition"),
                    f"maneuver condition '{m['condition']}' is not defined; allowed values: {', '.join(conditions)}")
        design = m.get("design")
        raw = doc["maneuvers"][i]
        if m.get("other_axes") == "wings_level" and m.get("surface") != "elevator":
            col.add(("maneuvers", i, "other_axes"),
                    f"other_axes = 'wings_level' holds the aileron and the rudder; maneuver '{m.get('name')}' moves "
                    f"the {m.get('surface')} (use it with elevator maneuvers)")
        if design != "multistep" and "sequence" in raw:
            col.add(("maneuvers", i, "sequence"), f"'sequence' applies only to design 'multistep', not '{design}'")
        if design == "multistep" and not m.get("sequence"):
            col.add(("maneuvers", i), "design 'multistep' needs 'sequence' (integer step heights, e.g. [3, -2, 1])")
        if design not in SPECTRAL_DESIGNS:
            for key in ("f_min_hz", "f_max_hz", "duration_s"):
                if key in raw:
                    col.add(("maneuvers", i, key),
                            f"'{key}' applies only to designs {', '.join(SPECTRAL_DESIGNS)}, not '{design}'")
        elif "step_s" in raw:
            col.add(("maneuvers", i, "step_s"), f"'step_s' applies only to multistep designs, not '{design}'")
        fmin, fmax = m.get("f_min_hz", 0.0), m.get("f_max_hz", 0.0)
        if isinstance(fmin, float) and isinstance(fmax, float) and fmax and fmin >= fmax:
            col.add(("maneuvers", i, "f_max_hz"), f"f_max_hz = {fmax:g} must exceed f_min_hz = {fmin:g}")
    _check_turbulence(col, clean.get("turbulence", {}))
    for i, model in enumerate(clean.get("models", [])):
        structure = model.get("structure")
        kind = catalog.structure_class(structure) if structure in catalog.names() else None
        names = model.get("maneuvers") or []
        for j, name in enumerate(names):
            if name not in maneuvers:
                col.add(("models", i, "maneuvers", j),
                        f"model '{model.get('name')}' uses unknown maneuver '{name}'; allowed values: "
                        f"{', '.join(str(k) for k in maneuvers)}")
            elif kind is not None and maneuvers[name].get("surface") not in kind.surfaces:
                col.add(("models", i, "maneuvers", j),
                        f"maneuver '{name}' moves the {maneuvers[name].get('surface')}; a {structure} model takes "
                        f"maneuvers on: {', '.join(kind.surfaces)}")
        if names and all(n in maneuvers for n in names) and not any(
                maneuvers[n].get("use") == "estimation" for n in names):
            col.add(("models", i, "maneuvers"), f"model '{model.get('name')}' has no maneuver with use = 'estimation'")
        if not names:
            col.add(("models", i, "maneuvers"), f"model '{model.get('name')}' lists no maneuvers")
        if not model.get("methods") and "methods" in model:
            col.add(("models", i, "methods"), f"model '{model.get('name')}' lists no methods; allowed: fem, oem")
        if model.get("priors") is not None and kind is not None:
            _check_priors(col, i, structure, model["priors"])
        # primary: the derivatives the structure estimates and the truth knows (the registry's list, not a table here)
        allowed = kind.derivatives if kind is not None else ()
        for j, p in enumerate(model.get("primary") or []):
            if kind is not None and p not in allowed:
                col.add(("models", i, "primary", j),
                        f"'{p}' is not a parameter of a {structure} model (the derivatives it estimates); "
                        f"allowed values: {', '.join(allowed)}")
    br = clean.get("briefing", {})
    for surface, throw in (br.get("surface_throw_deg") or {}).items():
        where = ("briefing", "surface_throw_deg", surface)
        if surface not in SURFACES:
            col.add(where, f"unknown surface '{surface}' in briefing.surface_throw_deg; allowed: {', '.join(SURFACES)}")
        elif not _type_ok("float", throw) or not 1.0 <= throw <= 60.0:
            col.add(where, f"'briefing.surface_throw_deg.{surface}' = {throw!r} must be a number, 1 ≤ x ≤ 60 deg")
    lo, hi = br.get("airspeed_min_mps"), br.get("airspeed_max_mps")
    if isinstance(lo, float) and isinstance(hi, float) and lo >= hi:
        col.add(("briefing", "airspeed_max_mps"), f"airspeed_max_mps = {hi:g} must exceed airspeed_min_mps = {lo:g}")
    for i, c in enumerate(clean.get("conditions", [])):
        v = c.get("airspeed_mps")
        if isinstance(v, float) and isinstance(lo, float) and isinstance(hi, float) and not lo <= v <= hi:
            col.add(("conditions", i, "airspeed_mps"),
                    f"condition airspeed {v:g} m/s lies outside the briefing limits {lo:g}..{hi:g} m/s")


def _check_turbulence(col: _Collector, tu: Mapping[str, Any]) -> None:
    """One reading of the turbulence: level 'none' is calm air, so a wind speed at 20 ft other than 0 contradicts it
    (the simulator would fly it while the structures assume calm air)."""
    w20 = tu.get("windspeed_20ft_mps", -1.0)
    if tu.get("level") == "none" and isinstance(w20, float) and w20 > 0.0:
        col.add(("turbulence", "windspeed_20ft_mps"),
                f"turbulence.windspeed_20ft_mps = {w20:g} with level = 'none': calm air has no wind speed at 20 ft; "
                f"choose a level (light, moderate, severe) to fly turbulence at {w20:g} m/s, or drop the key")


def model_parameters(structure: str) -> tuple[str, ...]:
    """Every parameter of a registered model structure (what may carry a prior)."""
    return catalog.structure_class(structure).parameters()


def _check_priors(col: _Collector, i: int, structure: str, priors: Mapping[str, Any]) -> None:
    """[models.priors]: each key a parameter of the structure, each value a {source, value, std | rel_std} table."""
    allowed = model_parameters(structure)
    for name, entry in priors.items():
        where: KeyPath = ("models", i, "priors", name)
        label = f"models[{i}].priors.{name}"
        if name not in allowed:
            close = difflib.get_close_matches(name, list(allowed), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            col.add(where, f"prior on '{name}': not a parameter of a {structure} model{hint}; allowed values: "
                    f"{', '.join(allowed)}")
            continue
        if not isinstance(entry, Mapping):
            col.add(where, f"'{label}' must be a table such as {{ source = \"prediction\", rel_std = 0.3 }} or "
                    f"{{ value = -1.1, std = 0.2 }}, got {_describe(entry)}")
            continue
        n_before = len(col.messages)
        clean = _check_table(col, where, entry, PRIOR_KEYS)
        if len(col.messages) > n_before:
            continue
        source = clean["source"] or ("value" if clean["value"] is not None else "prediction")
        if clean["value"] is not None and not math.isfinite(clean["value"]):
            col.add((*where, "value"), f"'{label}.value' = {clean['value']!r} must be a finite number")
        if source == "value" and clean["value"] is None:
            col.add(where, f"'{label}': source 'value' needs 'value' (the a priori value)")
        if source == "prediction" and clean["value"] is not None:
            col.add((*where, "value"), f"'{label}': 'value' is given but source is 'prediction'; drop one")
        if source == "prediction" and name.startswith(NO_PREDICTION_PREFIXES):
            col.add(where, f"'{label}': the prediction has no value for the bias '{name}'; give value and std")
        if (clean["std"] is None) == (clean["rel_std"] is None):
            col.add(where, f"'{label}' needs exactly one of 'std' (absolute σ) or 'rel_std' (σ / |value|)")


def _prior_specs(raw: Mapping[str, Any] | None) -> tuple[PriorSpec, ...] | None:
    if raw is None:
        return None
    out = []
    for name, e in raw.items():
        value = None if e.get("value") is None else float(e["value"])
        source = e.get("source") or ("value" if value is not None else "prediction")
        out.append(PriorSpec(name, source, value, None if e.get("std") is None else float(e["std"]),
                             None if e.get("rel_std") is None else float(e["rel_std"])))
    return tuple(out)


# ---------------------------------------------------------------------------------------------- load
def _build(path: Path, c: dict[str, Any], digest: str) -> StudySpec:
    st, br, tu = c["study"], c["briefing"], c["turbulence"]
    conditions = tuple(
        Condition(x["name"], x["airspeed_mps"], x["altitude_m"], x["ground_elevation_m"],
                  deg_to_rad(x["flight_path_deg"]), x["configuration"]) for x in c["conditions"])
    maneuvers = tuple(
        ManeuverSpec(
            name=m["name"], surface=m["surface"], design=m["design"], amplitude_rad=deg_to_rad(m["amplitude_deg"]),
            target_mode=m["target_mode"], step_s=m["step_s"], sequence=tuple(m["sequence"]),
            f_min_hz=m["f_min_hz"], f_max_hz=m["f_max_hz"], duration_s=m["duration_s"],
            quiet_before_s=m["quiet_before_s"], free_response_s=m["free_response_s"], repeats=m["repeats"],
            alternate_polarity=m["alternate_polarity"], use=m["use"], condition=m["condition"] or conditions[0].name,
            other_axes=m["other_axes"],
        ) for m in c["maneuvers"])
    models = tuple(ModelSpec(x["name"], x["structure"], tuple(x["maneuvers"]), tuple(dict.fromkeys(x["methods"])),
                             tuple(x["primary"]), _prior_specs(x["priors"])) for x in c["models"])
    est, mc = c["estimation"], c["monte_carlo"]
    briefing = BriefingSpec(
        card_prefix=br["card_prefix"], control_mode=br["control_mode"], recovery_mode=br["recovery_mode"],
        trigger=br["trigger"], log_rate_hz=br["log_rate_hz"], first_run_amplitude_pct=br["first_run_amplitude_pct"],
        airspeed_min_mps=br["airspeed_min_mps"], airspeed_max_mps=br["airspeed_max_mps"],
        altitude_floor_m=br["altitude_floor_m"], altitude_ceiling_m=br["altitude_ceiling_m"],
        bank_max_rad=deg_to_rad(br["bank_max_deg"]), pitch_max_rad=deg_to_rad(br["pitch_max_deg"]),
        load_factor_min=br["load_factor_min"], load_factor_max=br["load_factor_max"], wind_max_mps=br["wind_max_mps"],
        turbulence_max=br["turbulence_max"], vlos_range_m=br["vlos_range_m"], battery_min_pct=br["battery_min_pct"],
        surface_throw_rad={k: deg_to_rad(float(v)) for k, v in br["surface_throw_deg"].items()},
    )
    return StudySpec(
        path=path, sha256=digest, aircraft=st["aircraft"], title=st["title"] or f"{st['aircraft']} study",
        description=st["description"], conditions=conditions, sensor_suite=c["sensors"]["suite"],
        sensor_rate_hz=c["sensors"]["rate_hz"], turbulence_level=tu["level"],
        windspeed_20ft_mps=None if tu["windspeed_20ft_mps"] < 0 else tu["windspeed_20ft_mps"],
        maneuvers=maneuvers, models=models,
        estimation=EstimationSettings(est["max_iterations"], est["tolerance"], est["start"]),
        monte_carlo=MonteCarloSpec(mc["runs"]),
        seed=c["seeds"]["master"], briefing=briefing, raw=c,
    )


def validate_text(text: str, path: str | Path = "<spec>") -> StudySpec:
    """Validate spec text; raises SpecError listing every problem as ``FILE:LINE: message``."""
    p = Path(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{p}: not valid TOML: {exc}") from None
    col = _Collector(p, key_lines(text))
    clean = _check_document(col, doc)
    if not col.messages:
        _check_cross(col, doc, clean)
    if col.messages:
        n = len(col.messages)
        raise SpecError(f"{p}: {n} problem{'s' if n > 1 else ''} in the study spec; nothing was run\n"
                        + "\n".join(col.messages))
    return _build(p, clean, spec_hash(clean))


def load_study_spec(path: str | Path) -> StudySpec:
    """Read and validate ``path`` (a study spec TOML)."""
    p = Path(path)
    if not p.is_file():
        raise SpecError(f"{p}: no such study spec")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{p}: cannot read ({exc})") from None
    return validate_text(text, p)


def describe_schema() -> str:
    """The schema as Markdown (every table, key, type, default and allowed values) for docs/study.md."""
    rows = []
    for table, keys in SCHEMA.items():
        head = f"[[{table}]]" if table in ARRAY_TABLES else f"[{table}]"
        rows.append(f"\n### `{head}`\n\n| key | type | default | allowed | meaning |\n|---|---|---|---|---|")
        for name, k in keys.items():
            default = "required" if k.default is _REQUIRED else repr(k.default)
            choices = k.allowed()
            allowed = ", ".join(choices) if choices else (k.range_text() if k.lo is not None or k.hi is not None
                                                          else "")
            rows.append(f"| `{name}` | {k.kind} | {default} | {allowed} | {k.doc} |")
    return "\n".join(rows) + "\n"
