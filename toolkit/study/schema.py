"""The study spec's schema: every table and key with its TOML type, default, allowed values or range and a one-line
description, and the checks of one table against it (``toolkit.study.spec`` validates a whole spec with them).
Units are in the key names (``airspeed_mps``, ``amplitude_deg``); ``describe_schema`` gives docs/study.md's tables.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from toolkit import milspec
from toolkit.sensors import available_suites
from toolkit.study import catalog, engine
from toolkit.study.spec_lines import KeyPath, line_of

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
METHODS = ("fem", "oem", "fd-oem", "fd-eem")  # time domain; frequency domain (docs/frequency.md)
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
        "aircraft": Key("str", doc="aircraft folder in aircraft_models/ or a stock JSBSim model: one plain name, "
                            "and validation checks that JSBSim can load it (nothing is created)"),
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
        "compare": Key("list[str]", [], choices=SENSOR_SUITES, doc="suites the Monte Carlo also flies, beside the "
                       "planned one (docs/study.md, Data systems)"),
    },
    "actuator": {
        "model": Key("str", "auto", choices=("auto", "none"), doc="'auto': a surface the aircraft's FCS moves to a "
                     "step command within one frame (no actuator dynamics: stock JSBSim models) flies behind a "
                     "first-order lag with a rate limit and the estimators take its measured position unshifted; a "
                     "surface with its own actuator (the trainer's servo model) is untouched. 'none': every surface "
                     "as the FCS moves it, a stepping one a held input shifted half a sample (docs/study.md, The c172p "
                     "lateral axis over seven seeds)"),
        "bandwidth_rad_s": Key("float", 20.2, lo=1.0, hi=500.0, doc="the lag's bandwidth 1/τ (the F-16 model's "
                               "actuator, Stevens & Lewis 2003; toolkit.simulate.actuator)"),
        "rate_limit_deg_s": Key("float", 60.0, lo=0.0, hi=10000.0, doc="surface rate limit; 0: none"),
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
        "candidates": Key("list[str]", [], dynamic_choices=catalog.names, doc="other structures of the same axis "
                          "for the model-structure check: each is estimated on the flight, the lowest BIC is "
                          "estimated and scored as the model and the report states the evidence (docs/study.md, "
                          "Model-structure check); [] none"),
        "choose_amplitude": Key("bool", False, doc="fly the model's maneuvers at the largest of 1, 0.5, 0.25 × "
                                "their amplitude whose structure bias (noise-free rehearsal) stays within 0.3σ "
                                "(toolkit.study.amplitude; docs/study.md, Amplitude as a design variable)"),
        "methods": Key("list[str]", ["fem", "oem"], choices=METHODS),
        "primary": Key("list[str]", [], doc="derivatives that must be identified (acceptance: within 3σ)"),
        "priors": Key("table", None, doc="a priori value and σ per parameter ([models.priors]: NAME = { source = "
                      "\"prediction\", rel_std = 0.3 } or { value = -1.1, std = 0.2 }); absent: the structure's "
                      "defaults, {} none (docs/study.md, Priors)"),
    },
    "thrust": {
        "model": Key("str", "auto", choices=engine.THRUST_MODELS, doc="how the estimation model knows the thrust: "
                     "'known' (the suite's thrust input), 'estimated' (the engine model T = kT·T_ref·(δt/δt0)^ndt·"
                     "(V/V0)^nV, its `free` parameters estimated), 'fixed' (the engine model held at its start "
                     "values), "
                     "'auto' (known when the suite knows it, else estimated; docs/study.md, Data systems)"),
        "free": Key("list[str]", list(engine.DEFAULT_FREE), choices=engine.ENGINE_PARAMETERS,
                    doc="the engine parameters estimated (model 'estimated'); the others are held"),
        "speed_exponent": Key("float", engine.PROPELLER_SPEED_EXPONENT, lo=-3.0, hi=1.0,
                              doc="start value of nV = ∂lnT/∂lnV: -1 a constant-power propeller, about 0 a jet"),
    },
    "estimation": {
        "max_iterations": Key("int", 15, lo=1, hi=100),
        "tolerance": Key("float", 1e-4, lo=1e-10, hi=0.1),
        "start": Key("str", "eem", choices=("eem", "prediction")),
        "fd_band_hz": Key("list[float]", [0.1, 1.5], lo=0.0, hi=50.0, doc="[F0, F1], 0 < F0 < F1: the band of the "
                          "frequency-domain methods fd-oem, fd-eem (docs/frequency.md)"),
        "fd_residual": Key("str", "white", choices=("white", "process"), doc="fd-oem's residual spectrum: "
                           "'white' (measurement noise) or 'process' (the structure's process noise through the "
                           "dynamics too; docs/frequency.md)"),
        "input_rule": Key("str", "cubic", choices=("linear", "cubic"), doc="the inputs between samples in every "
                          "propagation: 'cubic' (4-point cubic mid-step input, limited at steps) for the sampled "
                          "smooth surfaces of a study, 'linear' the textbook's (docs/estimation.md, Inputs between "
                          "samples)"),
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
        "alpha_max_deg": Key("float", 0.0, lo=0.0, hi=45.0,
                             doc="angle-of-attack knock-it-off limit (the aircraft's linear range); 0: not given"),
        "beta_max_deg": Key("float", 0.0, lo=0.0, hi=45.0, doc="sideslip knock-it-off limit; 0: not given"),
        "accept_limit_violations": Key("bool", False,
                                       doc="run the study even when a rehearsal breaks a knock-it-off limit (the "
                                           "card is then marked NOT FLYABLE AS PLANNED); false: such a study stops"),
    },
}
ARRAY_TABLES = ("conditions", "maneuvers", "models")
# Tables that belong to another verb and are validated there: [compare] is read by `compare-inputs` (docs/inputs.md).
FOREIGN_TABLES = ("compare",)
REQUIRED_TABLES = ("study", "conditions", "maneuvers", "models", "seeds", "briefing")


class Collector:
    """Every problem of a spec, each as ``FILE:LINE: message``."""

    def __init__(self, path: Any, lines: dict[KeyPath, int]) -> None:
        self.path, self.lines = path, lines
        self.messages: list[str] = []

    def add(self, where: KeyPath, message: str) -> None:
        from_line = line_of(self.lines, where)
        loc = f"{self.path}:{from_line}" if from_line else str(self.path)
        self.messages.append(f"{loc}: {message}")


def where_text(path: KeyPath) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def type_ok(kind: str, value: Any) -> bool:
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
        return isinstance(value, list) and all(type_ok(inner, v) for v in value)
    raise AssertionError(kind)


_TYPE_WORDS = {"str": "a string", "int": "an integer", "float": "a number", "bool": "true or false",
               "table": "a table", "list[str]": "an array of strings", "list[int]": "an array of integers",
               "list[float]": "an array of numbers"}


def describe_value(value: Any) -> str:
    names = {str: "string", bool: "boolean", int: "integer", float: "number", list: "array", dict: "table"}
    return f"{names.get(type(value), type(value).__name__)} {value!r}"


def check_table(col: Collector, where: KeyPath, data: Mapping[str, Any], schema: dict[str, Key]) -> dict:
    out: dict[str, Any] = {}
    for key, value in data.items():
        path = (*where, key)
        spec = schema.get(key)
        if spec is None:
            close = difflib.get_close_matches(key, list(schema), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            col.add(path, f"unknown key '{key}' in [{where_text(where)}]{hint}; allowed keys: {', '.join(schema)}")
            continue
        if not type_ok(spec.kind, value):
            col.add(path, f"'{where_text(path)}' must be {_TYPE_WORDS[spec.kind]}, got {describe_value(value)}")
            continue
        values = value if isinstance(value, list) else [value]
        ok = True
        for v in values:
            choices = spec.allowed()
            if choices is not None and v not in choices:
                col.add(path, f"'{where_text(path)}' = {v!r} is not allowed; allowed values: {', '.join(choices)}")
                ok = False
            elif type_ok("float", v) and (spec.lo is not None or spec.hi is not None):
                low = spec.lo is not None and (v <= spec.lo if spec.lo_open else v < spec.lo)
                high = spec.hi is not None and v > spec.hi
                if low or high or not math.isfinite(v):
                    col.add(path, f"'{where_text(path)}' = {v!r} is out of range; allowed: {spec.range_text()}")
                    ok = False
        if ok:
            out[key] = float(value) if spec.kind == "float" else value
    for key, spec in schema.items():
        if key not in data:
            if spec.default is _REQUIRED:
                col.add(where, f"missing key '{key}' in [{where_text(where)}] ({spec.doc or _TYPE_WORDS[spec.kind]})")
            else:
                out[key] = spec.default
    return out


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
