"""Study specs (``maneuvers/<aircraft>.toml``): schema, validation with file:line messages, frozen dataclasses.

A spec is validated completely before anything runs: every unknown key, wrong type and out-of-range value is
reported at once, each as ``FILE:LINE: message`` with the allowed keys or values, in one ``SpecError``.
Units are in the key names (``airspeed_mps``, ``amplitude_deg``); the dataclasses hold SI and radians
(degrees are converted here, at the boundary, with ``toolkit.units``). The spec hash is the sha256 of the
validated content in canonical JSON, so comments and layout do not change it.
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toolkit.errors import InputError, SpecError
from toolkit.estimation.input_rule import LINEAR
from toolkit.manifest import spec_hash
from toolkit.sensors import load_suite
from toolkit.study import catalog
from toolkit.study.engine import suite_thrust
from toolkit.study.priors import NO_PREDICTION_PREFIXES, PriorSpec
from toolkit.study.scenario import Scenario, Turbulence, inertial_angles_of
from toolkit.study.schema import (
    ARRAY_TABLES,
    FOREIGN_TABLES,
    METHODS,
    PRIOR_KEYS,
    REQUIRED_TABLES,
    SCHEMA,
    SENSOR_SUITES,
    SPECTRAL_DESIGNS,
    SURFACES,
    Collector,
    check_table,
    describe_value,
    type_ok,
)
from toolkit.study.spec_lines import KeyPath, key_lines
from toolkit.units import deg_to_rad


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
    candidates: tuple[str, ...] = ()  # the model-structure check's other structures (toolkit.study.structure_check)
    choose_amplitude: bool = False  # fly its maneuvers at the amplitude toolkit.study.amplitude chooses


@dataclass(frozen=True)
class EstimationSettings:
    max_iterations: int
    tolerance: float
    start: str
    fd_band_hz: tuple[float, float] = (0.1, 1.5)  # frequency-domain methods (schema; docs/frequency.md)
    fd_residual: str = "white"  # fd-oem's residual spectrum
    input_rule: str = "cubic"  # the inputs between samples (toolkit.estimation.input_rule; schema)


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
    alpha_max_rad: float | None = None  # None: not given
    beta_max_rad: float | None = None
    accept_limit_violations: bool = False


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
            inertial = inertial_angles_of(suite.sensors)
        except (InputError, OSError):
            noise, inertial = {}, frozenset()
        return Scenario(self.aircraft, self.condition(condition).altitude_m,
                        Turbulence.resolve(self.turbulence_level, self.windspeed_20ft_mps), self.sensor_suite, noise,
                        dict(self.raw.get("thrust") or {}), inertial)

    def estimation_maneuvers(self, model: ModelSpec) -> tuple[ManeuverSpec, ...]:
        return tuple(self.maneuver(n) for n in model.maneuvers if self.maneuver(n).use == "estimation")

    def validation_maneuvers(self, model: ModelSpec) -> tuple[ManeuverSpec, ...]:
        return tuple(self.maneuver(n) for n in model.maneuvers if self.maneuver(n).use == "validation")

    def with_overrides(self, model: str, *, structure: str | None = None, other_axes: str | None = None,
                       sensors: str | None = None, airspeed_mps: float | None = None) -> StudySpec:
        """This spec with a Monte Carlo plant's overrides ([compare.plant]) for the model ``model``: its structure,
        the ``other_axes`` of its maneuvers, the sensor suite, the airspeed of the condition its maneuvers fly. The
        changed values are checked by the schema and the whole by the spec's cross-checks (the registry's surfaces,
        priors and primary parameters), messages naming the spec file's lines; SpecError when they do not fit."""
        return _with_overrides(self, model, structure, other_axes, sensors, airspeed_mps)


# ---------------------------------------------------------------------------------------------- validation


def _check_document(col: Collector, doc: Mapping[str, Any]) -> dict[str, Any]:
    clean: dict[str, Any] = {}
    for name, value in doc.items():
        if name in FOREIGN_TABLES:
            if not isinstance(value, Mapping):
                col.add((name,), f"'{name}' must be a table ([{name}]), got {describe_value(value)}")
            continue  # validated by its own verb
        if name not in SCHEMA:
            close = difflib.get_close_matches(name, list(SCHEMA), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            col.add((name,), f"unknown table or key '{name}'{hint}; allowed: {', '.join((*SCHEMA, *FOREIGN_TABLES))}")
            continue
        if name in ARRAY_TABLES:
            if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
                col.add((name,), f"'{name}' must be an array of tables ([[{name}]] blocks), got "
                        f"{describe_value(value)}")
                continue
            clean[name] = [check_table(col, (name, i), v, SCHEMA[name]) for i, v in enumerate(value)]
        elif not isinstance(value, Mapping):
            col.add((name,), f"'{name}' must be a table ([{name}]), got {describe_value(value)}")
        else:
            clean[name] = check_table(col, (name,), value, SCHEMA[name])
    for name in SCHEMA:
        if name not in doc and name not in clean:
            if name in REQUIRED_TABLES:
                col.add((), f"missing table [{'[' + name + ']' if name in ARRAY_TABLES else name}]")
            elif name not in ARRAY_TABLES:
                clean[name] = check_table(col, (name,), {}, SCHEMA[name])
    return clean


def _check_cross(col: Collector, doc: Mapping[str, Any], clean: dict[str, Any]) -> None:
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
            col.add(("maneuvers", i, "sequence") if "sequence" in raw else ("maneuvers", i),
                    "design 'multistep' needs 'sequence' (integer step heights, e.g. [3, -2, 1])")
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
    _check_thrust(col, clean)
    if isinstance(clean.get("study", {}).get("aircraft"), str):
        _check_aircraft(col, clean["study"]["aircraft"])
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
            col.add(("models", i, "methods"), f"model '{model.get('name')}' lists no methods; allowed: "
                    f"{', '.join(METHODS)}")
        if model.get("priors") is not None and kind is not None:
            _check_priors(col, i, structure, model["priors"])
        _check_candidates(col, i, kind, model)
        # primary: the derivatives the structure estimates and the truth knows (the registry's list, not a table here)
        allowed = kind.derivatives if kind is not None else ()
        for j, p in enumerate(model.get("primary") or []):
            if kind is not None and p not in allowed:
                col.add(("models", i, "primary", j),
                        f"'{p}' is not a parameter of a {structure} model (the derivatives it estimates); "
                        f"allowed values: {', '.join(allowed)}")
    band = clean.get("estimation", {}).get("fd_band_hz")
    if isinstance(band, list) and (len(band) != 2 or not 0.0 < band[0] < band[1]):
        col.add(("estimation", "fd_band_hz"), f"fd_band_hz = {band!r} must be [F0, F1] with 0 < F0 < F1 (Hz)")
    br = clean.get("briefing", {})
    for surface, throw in (br.get("surface_throw_deg") or {}).items():
        where = ("briefing", "surface_throw_deg", surface)
        if surface not in SURFACES:
            col.add(where, f"unknown surface '{surface}' in briefing.surface_throw_deg; allowed: {', '.join(SURFACES)}")
        elif not type_ok("float", throw) or not 1.0 <= throw <= 60.0:
            col.add(where, f"'briefing.surface_throw_deg.{surface}' = {throw!r} must be a number, 1 ≤ x ≤ 60 deg")
    lo, hi = br.get("airspeed_min_mps"), br.get("airspeed_max_mps")
    if isinstance(lo, float) and isinstance(hi, float) and lo >= hi:
        col.add(("briefing", "airspeed_max_mps"), f"airspeed_max_mps = {hi:g} must exceed airspeed_min_mps = {lo:g}")
    for i, c in enumerate(clean.get("conditions", [])):
        v = c.get("airspeed_mps")
        if isinstance(v, float) and isinstance(lo, float) and isinstance(hi, float) and not lo <= v <= hi:
            col.add(("conditions", i, "airspeed_mps"),
                    f"condition airspeed {v:g} m/s lies outside the briefing limits {lo:g}..{hi:g} m/s")


def _check_thrust(col: Collector, clean: Mapping[str, Any]) -> None:
    """[thrust] model = "known" needs every flown suite (the planned one and [sensors] compare) to know the thrust."""
    if (clean.get("thrust") or {}).get("model") != "known":
        return
    sensors = clean.get("sensors") or {}
    for suite in (sensors.get("suite"), *(sensors.get("compare") or ())):
        if isinstance(suite, str) and suite in SENSOR_SUITES and suite_thrust(suite)[0] != "known":
            col.add(("thrust", "model"), f"thrust.model = 'known' but sensor suite '{suite}' records no thrust (it "
                    "logs the throttle); use 'estimated', 'fixed' or 'auto'")


def _check_aircraft(col: Collector, name: str) -> None:
    """The aircraft is one plain name (the study writes ``reports/<aircraft>/``: ``../trainer`` would leave
    ``--out``) and resolves to a model JSBSim can load: ``aircraft_models/<name>/`` or a stock model (issue 23:
    ``study --check`` accepted both). Nothing is created."""
    from toolkit.aircraft import find_aircraft
    from toolkit.atomic import safe_name
    from toolkit.simulate.fdm import model_source

    try:
        model_source(find_aircraft(safe_name(name, "aircraft")))
    except InputError as exc:
        col.add(("study", "aircraft"), str(exc))


def _check_candidates(col: Collector, i: int, kind: Any, model: Mapping[str, Any]) -> None:
    """A candidate structure must model the same axis and estimate every primary derivative of the model."""
    for j, name in enumerate(model.get("candidates") or []):
        if kind is None or name not in catalog.names():
            continue
        other = catalog.structure_class(name)
        if other.axis != kind.axis:
            col.add(("models", i, "candidates", j), f"candidate '{name}' models the {other.axis} axis, structure "
                    f"'{kind.name}' the {kind.axis} one")
        missing = [p for p in model.get("primary") or [] if p not in other.derivatives]
        if missing:
            col.add(("models", i, "candidates", j), f"candidate '{name}' does not estimate the primary "
                    f"derivative(s) {', '.join(missing)}")


def _check_turbulence(col: Collector, tu: Mapping[str, Any]) -> None:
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


def _check_priors(col: Collector, i: int, structure: str, priors: Mapping[str, Any]) -> None:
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
                    f"{{ value = -1.1, std = 0.2 }}, got {describe_value(entry)}")
            continue
        n_before = len(col.messages)
        clean = check_table(col, where, entry, PRIOR_KEYS)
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
                             tuple(x["primary"]), _prior_specs(x["priors"]), tuple(x["candidates"]),
                             bool(x["choose_amplitude"]))
                   for x in c["models"])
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
        alpha_max_rad=deg_to_rad(br["alpha_max_deg"]) if br["alpha_max_deg"] > 0 else None,
        beta_max_rad=deg_to_rad(br["beta_max_deg"]) if br["beta_max_deg"] > 0 else None,
        accept_limit_violations=br["accept_limit_violations"],
    )
    return StudySpec(
        path=path, sha256=digest, aircraft=st["aircraft"], title=st["title"] or f"{st['aircraft']} study",
        description=st["description"], conditions=conditions, sensor_suite=c["sensors"]["suite"],
        sensor_rate_hz=c["sensors"]["rate_hz"], turbulence_level=tu["level"],
        windspeed_20ft_mps=None if tu["windspeed_20ft_mps"] < 0 else tu["windspeed_20ft_mps"],
        maneuvers=maneuvers, models=models,
        estimation=EstimationSettings(est["max_iterations"], est["tolerance"], est["start"],
                                      (float(est["fd_band_hz"][0]), float(est["fd_band_hz"][1])),
                                      est["fd_residual"], est["input_rule"]),
        monte_carlo=MonteCarloSpec(mc["runs"]),
        seed=c["seeds"]["master"], briefing=briefing, raw=c,
    )


def _with_overrides(spec: StudySpec, model: str, structure: str | None, other_axes: str | None,
                    sensors: str | None, airspeed_mps: float | None) -> StudySpec:
    text = spec.path.read_text(encoding="utf-8") if spec.path.is_file() else ""
    clean = copy.deepcopy(dict(spec.raw))
    doc = tomllib.loads(text) if text else clean  # the document as written: which keys it states
    found = [i for i, m in enumerate(clean["models"]) if m["name"] == model]
    if not found:
        names = ", ".join(m.name for m in spec.models)
        raise SpecError(f"{spec.path}: no [[models]] named '{model}' (models: {names})")
    i = found[0]
    flown = set(clean["models"][i]["maneuvers"])
    changes: list[tuple[KeyPath, dict[str, Any], str, str, Any]] = []  # (where, table, schema, key, value)
    if structure is not None:
        changes.append((("models", i), clean["models"][i], "models", "structure", structure))
    for j, m in enumerate(clean["maneuvers"]):
        if other_axes is not None and m["name"] in flown:
            changes.append((("maneuvers", j), m, "maneuvers", "other_axes", other_axes))
    if sensors is not None:
        changes.append((("sensors",), clean["sensors"], "sensors", "suite", sensors))
    if airspeed_mps is not None:
        first = clean["conditions"][0]["name"]
        conditions = {m["condition"] or first for m in clean["maneuvers"] if m["name"] in flown}
        changes.extend((("conditions", j), c, "conditions", "airspeed_mps", airspeed_mps)
                       for j, c in enumerate(clean["conditions"]) if c["name"] in conditions)
    col = Collector(spec.path, key_lines(text) if text else {})
    for where, table, schema, key, value in changes:
        got = check_table(col, where, {key: value}, {key: SCHEMA[schema][key]})
        if key in got:
            table[key] = got[key]
    return _checked(col, doc, clean, spec.path, "with the overrides")


def validate_text(text: str, path: str | Path = "<spec>") -> StudySpec:
    """Validate spec text; raises SpecError listing every problem as ``FILE:LINE: message``."""
    p = Path(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{p}: not valid TOML: {exc}") from None
    col = Collector(p, key_lines(text))
    clean = _check_document(col, doc)
    return _checked(col, doc, clean, p, "in the study spec; nothing was run")


def _checked(col: Collector, doc: Mapping[str, Any], clean: dict[str, Any], path: Path, what: str) -> StudySpec:
    """The cross-checks on a clean document, then one SpecError with every problem, or the StudySpec."""
    if not col.messages:
        _check_cross(col, doc, clean)
    if col.messages:
        n = len(col.messages)
        raise SpecError(f"{path}: {n} problem{'s' if n > 1 else ''} {what}\n" + "\n".join(col.messages))
    return _build(path, clean, spec_hash(_hashed(clean)))


def _hashed(clean: dict[str, Any]) -> dict[str, Any]:
    """The validated content the spec hash covers: an empty ``candidates``, a false ``choose_amplitude``, the
    default ``[actuator]`` and ``input_rule = "linear"`` are left out, so a spec written before the keys existed keeps
    its hash (with the linear rule it ran: the cubic default changes its numbers, and its hash)."""
    models = [{k: v for k, v in m.items() if not (k in ("candidates", "choose_amplitude") and not v)}
              for m in clean.get("models", [])]
    out = {**clean, "models": models} if "models" in clean else dict(clean)
    if out.get("actuator") == {k: key.default for k, key in SCHEMA["actuator"].items()}:
        del out["actuator"]  # the default [actuator] (issue 19) leaves the hash of a spec written before it
    est = out.get("estimation")
    if isinstance(est, dict) and est.get("input_rule") == LINEAR:
        # the linear rule is what a spec written before [estimation] input_rule ran: its hash is that spec's; the
        # cubic rule (the default since) gives other numbers, and another hash
        out["estimation"] = {k: v for k, v in est.items() if k != "input_rule"}
    return out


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

