"""Aircraft geometry for the DATCOM-style prediction: ``aircraft_models/<name>/geometry.toml`` → SI.

Every key in the file carries its unit in its name (``span_ft``, ``area_m2``, ``sweep_le_deg``); the loader
accepts the English or the SI spelling of each quantity and converts to SI (m, m², kg, N, rad). A missing
or bad value raises :class:`toolkit.errors.SpecError` naming the file, the line, the table and the key.
The schema (the table ``SCHEMA`` below) is documented in ``docs/prediction.md``.

Position frame of the file: x positive aft from the wing mean-geometric-chord leading edge, z positive
up from the fuselage reference line, y positive right. :class:`Geometry` keeps that frame (in metres).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolkit import units
from toolkit.errors import SpecError
from toolkit.paths import aircraft_dir

# unit dimension → {suffix: factor to SI}
_SUFFIXES: dict[str, dict[str, float]] = {
    "length": {"_ft": units.FT, "_m": 1.0},
    "area": {"_ft2": units.FT**2, "_m2": 1.0},
    "volume": {"_ft3": units.FT**3, "_m3": 1.0},
    "angle": {"_deg": units.DEG, "_rad": 1.0},
    "force": {"_lbf": units.LBF, "_n": 1.0},
    "inertia": {"_slugft2": units.SLUG_FT2, "_kgm2": 1.0},
    "speed": {"_fps": units.FT, "_kts": units.KT, "_mps": 1.0},
    "per_rad": {"_per_rad": 1.0, "_per_deg": 1.0 / units.DEG},
    "number": {"": 1.0},
    "text": {"": 1.0},
    "lengths": {"_ft": units.FT, "_m": 1.0},
}

# (table, base key, dimension, default or None if required). Order is the documentation order.
SCHEMA: list[tuple[str, str, str, object]] = [
    ("reference", "area", "area", None),
    ("reference", "span", "length", None),
    ("reference", "chord", "length", None),
    ("reference", "cg_x_frac_mac", "number", None),
    ("reference", "cg_z", "length", 0.0),
    ("reference", "cruise_speed", "speed", None),
    ("reference", "cruise_altitude", "length", 0.0),
    ("mass", "weight", "force", None),
    ("mass", "ixx", "inertia", None),
    ("mass", "iyy", "inertia", None),
    ("mass", "izz", "inertia", None),
    ("mass", "ixz", "inertia", 0.0),
    ("wing", "area", "area", None),
    ("wing", "span", "length", None),
    ("wing", "root_chord", "length", None),
    ("wing", "tip_chord", "length", None),
    ("wing", "break_y", "length", 0.0),
    ("wing", "sweep_le", "angle", 0.0),
    ("wing", "dihedral", "angle", 0.0),
    ("wing", "twist", "angle", 0.0),
    ("wing", "incidence", "angle", 0.0),
    ("wing", "thickness_ratio", "number", None),
    ("wing", "max_thickness_x_frac", "number", 0.3),
    ("wing", "airfoil_cl_alpha", "per_rad", 2 * math.pi),
    ("wing", "airfoil_alpha0", "angle", 0.0),
    ("wing", "airfoil_cm0", "number", 0.0),
    ("wing", "oswald_e", "number", None),
    ("wing", "z", "length", None),
    ("wing", "position", "text", None),
    ("horizontal_tail", "area", "area", None),
    ("horizontal_tail", "span", "length", None),
    ("horizontal_tail", "root_chord", "length", None),
    ("horizontal_tail", "tip_chord", "length", None),
    ("horizontal_tail", "sweep_le", "angle", 0.0),
    ("horizontal_tail", "ac_x", "length", None),
    ("horizontal_tail", "z", "length", None),
    ("horizontal_tail", "incidence", "angle", 0.0),
    ("horizontal_tail", "thickness_ratio", "number", 0.09),
    ("horizontal_tail", "airfoil_cl_alpha", "per_rad", 2 * math.pi),
    ("horizontal_tail", "efficiency", "number", float("nan")),
    ("horizontal_tail", "elevator_chord_frac", "number", None),
    ("horizontal_tail", "elevator_span_frac", "number", 1.0),
    ("horizontal_tail", "elevator_max_up", "angle", None),
    ("horizontal_tail", "elevator_max_down", "angle", None),
    ("vertical_tail", "area", "area", None),
    ("vertical_tail", "height", "length", None),
    ("vertical_tail", "root_chord", "length", None),
    ("vertical_tail", "tip_chord", "length", None),
    ("vertical_tail", "sweep_le", "angle", 0.0),
    ("vertical_tail", "ac_x", "length", None),
    ("vertical_tail", "ac_z", "length", None),
    ("vertical_tail", "root_z", "length", None),
    ("vertical_tail", "thickness_ratio", "number", 0.09),
    ("vertical_tail", "airfoil_cl_alpha", "per_rad", 2 * math.pi),
    ("vertical_tail", "effective_aspect_ratio_factor", "number", float("nan")),
    ("vertical_tail", "fuselage_depth_at_fin", "length", None),
    ("vertical_tail", "rudder_chord_frac", "number", None),
    ("vertical_tail", "rudder_span_frac", "number", 1.0),
    ("vertical_tail", "rudder_max", "angle", None),
    ("fuselage", "length", "length", None),
    ("fuselage", "max_width", "length", None),
    ("fuselage", "max_depth", "length", None),
    ("fuselage", "max_cross_section", "area", None),
    ("fuselage", "side_area", "area", None),
    ("fuselage", "planform_area", "area", None),
    ("fuselage", "wetted_area", "area", None),
    ("fuselage", "volume", "volume", None),
    ("fuselage", "depth_at_quarter_length", "length", float("nan")),
    ("fuselage", "depth_at_three_quarter_length", "length", float("nan")),
    ("fuselage", "nose_x", "length", None),
    ("fuselage", "width_stations", "lengths", None),
    ("fuselage", "widths", "lengths", None),
    ("aileron", "inboard_y", "length", None),
    ("aileron", "outboard_y", "length", None),
    ("aileron", "chord_frac", "number", None),
    ("aileron", "max", "angle", None),
    ("controls", "effectiveness_factor", "number", float("nan")),
    ("drag", "extra_drag_area", "area", 0.0),
    ("drag", "laminar_fraction", "number", 0.0),
    ("propulsion", "model", "text", "constant_power"),
    ("propulsion", "thrust_line_z", "length", 0.0),
]

PROPULSION_MODELS = ("constant_power", "constant_thrust", "none")
WING_POSITIONS = ("high", "mid", "low")


@dataclass(frozen=True)
class Surface:
    """A straight-tapered (optionally cranked) lifting surface; SI, positions in the geometry frame."""

    area: float
    span: float  # full span (for a vertical tail: its height)
    root_chord: float
    tip_chord: float
    break_y: float  # constant root chord out to this station (0 for a plain trapezoid)
    sweep_le: float
    thickness_ratio: float
    cl_alpha_section: float

    @property
    def aspect_ratio(self) -> float:
        return self.span**2 / self.area

    @property
    def taper(self) -> float:
        return self.tip_chord / self.root_chord

    def chord(self, y: np.ndarray | float) -> np.ndarray:
        """Chord at spanwise station |y| (m), for the full-span surface (half span for a fin)."""
        s = self.span / 2.0
        ya = np.abs(np.asarray(y, dtype=float))
        frac = np.clip((ya - self.break_y) / max(s - self.break_y, 1e-12), 0.0, 1.0)
        return self.root_chord + (self.tip_chord - self.root_chord) * frac

    def with_section_slope(self, cl_alpha_section: float) -> Surface:
        """The same planform with another section lift slope (e.g. Prandtl-Glauert scaled)."""
        from dataclasses import replace

        return replace(self, cl_alpha_section=cl_alpha_section)

    def sweep_at(self, chord_frac: float) -> float:
        """Sweep of the constant-chord-fraction line ``chord_frac`` of the tapered panel (rad)."""
        s = self.span / 2.0 - self.break_y
        return math.atan(math.tan(self.sweep_le) - chord_frac * (self.root_chord - self.tip_chord) / s)

    def mac(self) -> tuple[float, float, float]:
        """(mean aerodynamic chord, its spanwise station, x of its LE behind the root LE) by integration."""
        s = self.span / 2.0
        y = np.linspace(0.0, s, 2001)
        c = self.chord(y)
        xle = np.where(y > self.break_y, (y - self.break_y) * math.tan(self.sweep_le), 0.0)
        area = np.trapezoid(c, y)
        cbar = np.trapezoid(c * c, y) / area
        ybar = np.trapezoid(c * y, y) / area
        xbar = np.trapezoid(c * xle, y) / area
        return float(cbar), float(ybar), float(xbar)


@dataclass(frozen=True)
class Geometry:
    """Everything the prediction needs, in SI; positions in the geometry-file frame (x aft, z up)."""

    name: str
    source: Path
    S: float
    b: float
    cbar: float
    x_cg: float
    z_cg: float
    V_cruise: float
    h_cruise: float
    weight: float
    Ixx: float
    Iyy: float
    Izz: float
    Ixz: float
    wing: Surface
    wing_dihedral: float
    wing_twist: float
    wing_incidence: float
    wing_x_tmax: float
    wing_alpha0: float
    wing_cm0: float
    oswald_e: float
    wing_z: float
    wing_position: str
    htail: Surface
    htail_ac_x: float
    htail_z: float
    htail_incidence: float
    htail_efficiency: float  # nan → computed from the wing wake
    elevator_chord_frac: float
    elevator_span_frac: float
    elevator_max_up: float
    elevator_max_down: float
    vtail: Surface  # span = exposed height, spanwise station measured up from root_z
    vtail_ac_x: float
    vtail_ac_z: float
    vtail_root_z: float
    vtail_ar_factor: float  # nan → DATCOM 5.3.1.1 effective aspect ratio
    fuselage_depth_at_fin: float
    rudder_chord_frac: float
    rudder_span_frac: float
    rudder_max: float
    fus_length: float
    fus_max_width: float
    fus_max_depth: float
    fus_max_cross_section: float
    fus_side_area: float
    fus_planform_area: float
    fus_wetted_area: float
    fus_volume: float
    fus_depth_q1: float  # depth at 1/4 of the body length (nan → Raymer's fuselage Cnβ instead of DATCOM 5.2.3.1)
    fus_depth_q3: float  # depth at 3/4 of the body length
    fus_nose_x: float
    fus_stations: np.ndarray  # x aft of the nose
    fus_widths: np.ndarray
    aileron_y_in: float
    aileron_y_out: float
    aileron_chord_frac: float
    aileron_max: float
    control_effectiveness: float  # nan → DATCOM 6.1.1.1 flap charts; else a factor on thin-airfoil τ
    extra_drag_area: float
    laminar_fraction: float
    propulsion_model: str
    thrust_line_z: float

    @property
    def mass(self) -> float:
        return self.weight / units.G0

    @property
    def htail_arm(self) -> float:
        """Horizontal-tail a.c. behind the c.g. (m) — JSBSim ``htailarm``."""
        return self.htail_ac_x - self.x_cg

    @property
    def vtail_arm(self) -> float:
        """Vertical-tail a.c. behind the c.g. (m) — JSBSim ``vtailarm``."""
        return self.vtail_ac_x - self.x_cg

    @property
    def vtail_height_above_cg(self) -> float:
        return self.vtail_ac_z - self.z_cg

    def width_at(self, x: np.ndarray | float) -> np.ndarray:
        """Fuselage planform width at frame station x (m); zero outside the body."""
        xs = np.asarray(x, dtype=float) - self.fus_nose_x
        return np.interp(xs, self.fus_stations, self.fus_widths, left=0.0, right=0.0)

    def with_changes(self, **changes: Any) -> Geometry:
        """A copy with some fields replaced (for studies and invariant tests)."""
        from dataclasses import replace

        return replace(self, **changes)


def _line_of(text: str, table: str, key: str) -> int | None:
    """1-based line of ``key`` inside ``[table]`` in the TOML text, or of the table header."""
    current = ""
    header_line = None
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if line.startswith("[") and not line.startswith("[["):
            current = line.strip("[] ")
            if current == table:
                header_line = i
            continue
        if current == table and line.split("=", 1)[0].strip() == key:
            return i
    return header_line


def _where(path: Path, text: str, table: str, key: str) -> str:
    line = _line_of(text, table, key)
    where = f"[{table}] {key}" if table else key
    return f"{path}" + (f" line {line}" if line else "") + f": {where}"


def _read_field(path: Path, text: str, data: dict, table: str, base: str, dim: str, default: object) -> object:
    sect = data.get(table, {})
    if not isinstance(sect, dict):
        raise SpecError(f"{path}: [{table}] must be a table")
    found = [(base + suf, f) for suf, f in _SUFFIXES[dim].items() if base + suf in sect]
    if len(found) > 1:
        raise SpecError(f"{_where(path, text, table, found[1][0])}: given twice (also as {found[0][0]})")
    if not found:
        if default is None:
            names = " or ".join(base + s for s in _SUFFIXES[dim])
            raise SpecError(f"{path}: [{table}] {names} is missing")
        return default
    key, factor = found[0]
    value = sect[key]
    where = _where(path, text, table, key)
    if dim == "text":
        if not isinstance(value, str):
            raise SpecError(f"{where}: must be a string, got {value!r}")
        return value
    if dim == "lengths":
        if not isinstance(value, list) or len(value) < 2:
            raise SpecError(f"{where}: must be a list of at least two numbers")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise SpecError(f"{where}: {v!r} is not a finite number")
            out.append(float(v) * factor)
        return np.array(out)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SpecError(f"{where}: {value!r} is not a finite number")
    return float(value) * factor


def _check(cond: bool, path: Path, text: str, table: str, key: str, msg: str) -> None:
    if not cond:
        raise SpecError(f"{_where(path, text, table, key)}: {msg}")


def geometry_path(path_or_name: str | Path) -> Path:
    """A geometry file path from a path or an aircraft name (``aircraft_models/<name>/geometry.toml``)."""
    p = Path(path_or_name)
    if p.suffix == ".toml" or p.is_file():
        return p
    return aircraft_dir(str(path_or_name)) / "geometry.toml"


def load_geometry(path_or_name: str | Path) -> Geometry:
    """Read and check a geometry file; ``path_or_name`` is a path or an aircraft name such as ``"trainer"``."""
    path = geometry_path(path_or_name)
    if not path.is_file():
        raise SpecError(f"{path}: geometry file not found (aircraft {str(path_or_name)!r})")
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML: {exc}") from exc
    known_tables = {t for t, *_ in SCHEMA}
    for key, value in data.items():
        if not isinstance(value, dict) and key not in ("schema", "name", "description"):
            raise SpecError(f"{_where(path, text, '', key)}: unknown top-level key (see docs/prediction.md)")
    if data.get("schema", 1) != 1:
        raise SpecError(f"{path}: schema {data.get('schema')!r} is not supported (this loader reads schema 1)")
    for table, sect in data.items():
        if isinstance(sect, dict):
            if table not in known_tables:
                raise SpecError(f"{_where(path, text, table, '')[:-1].rstrip(' :')}: unknown table [{table}]")
            allowed = {b + s for t, b, d, _ in SCHEMA if t == table for s in _SUFFIXES[d]}
            for key in sect:
                if key not in allowed:
                    raise SpecError(f"{_where(path, text, table, key)}: unknown key (see docs/prediction.md)")
    v: dict[str, object] = {}
    for table, base, dim, default in SCHEMA:
        v[f"{table}.{base}"] = _read_field(path, text, data, table, base, dim, default)

    def f(k: str) -> float:
        return float(v[k])  # type: ignore[arg-type]

    def key_of(table: str, base: str) -> str:
        dim = next(d for t, b, d, _ in SCHEMA if t == table and b == base)
        return next((base + s for s in _SUFFIXES[dim] if base + s in data.get(table, {})), base)

    positive = [
        "reference.area", "reference.span", "reference.chord", "reference.cruise_speed", "mass.weight",
        "mass.ixx", "mass.iyy", "mass.izz", "wing.area", "wing.span", "wing.root_chord", "wing.tip_chord",
        "wing.thickness_ratio", "wing.airfoil_cl_alpha", "wing.oswald_e", "horizontal_tail.area",
        "horizontal_tail.span", "horizontal_tail.root_chord", "horizontal_tail.tip_chord",
        "horizontal_tail.airfoil_cl_alpha", "vertical_tail.area", "vertical_tail.height",
        "vertical_tail.root_chord", "vertical_tail.tip_chord", "vertical_tail.airfoil_cl_alpha",
        "vertical_tail.fuselage_depth_at_fin", "fuselage.length", "fuselage.max_width", "fuselage.max_depth",
        "fuselage.max_cross_section", "fuselage.side_area", "fuselage.planform_area", "fuselage.wetted_area",
        "fuselage.volume", "aileron.chord_frac",
    ]
    for k in positive:
        t, b = k.split(".")
        _check(f(k) > 0.0, path, text, t, key_of(t, b), f"must be positive, got {v[k]}")

    fracs = [("reference", "cg_x_frac_mac"), ("wing", "max_thickness_x_frac"),
             ("horizontal_tail", "elevator_chord_frac"), ("horizontal_tail", "elevator_span_frac"),
             ("vertical_tail", "rudder_chord_frac"), ("vertical_tail", "rudder_span_frac"),
             ("aileron", "chord_frac"), ("drag", "laminar_fraction")]
    for t, b in fracs:
        val = f(f"{t}.{b}")
        _check(0.0 <= val <= 1.0 or (b == "cg_x_frac_mac" and -1.0 < val < 2.0), path, text, t,
               key_of(t, b), f"must be a fraction in [0, 1], got {val}")
    for t in ("wing", "horizontal_tail"):
        s, c_r, c_t = f(f"{t}.span"), f(f"{t}.root_chord"), f(f"{t}.tip_chord")
        by = f(f"{t}.break_y") if t == "wing" else 0.0
        planform = 2.0 * (by * c_r + (s / 2 - by) * (c_r + c_t) / 2)
        _check(abs(planform - f(f"{t}.area")) <= 0.05 * f(f"{t}.area"), path, text, t, key_of(t, "area"),
               f"{f(f'{t}.area') / units.FT**2:.4g} ft^2 disagrees by more than 5 % with span and chords "
               f"({planform / units.FT**2:.4g} ft^2)")
    _check(0.0 <= f("wing.break_y") < f("wing.span") / 2, path, text, "wing", key_of("wing", "break_y"),
           "must lie between the root and the tip")
    h, cr, ct = f("vertical_tail.height"), f("vertical_tail.root_chord"), f("vertical_tail.tip_chord")
    _check(abs(h * (cr + ct) / 2 - f("vertical_tail.area")) <= 0.05 * f("vertical_tail.area"), path, text,
           "vertical_tail", key_of("vertical_tail", "area"), "disagrees by more than 5 % with height and chords")
    yin, yout = f("aileron.inboard_y"), f("aileron.outboard_y")
    _check(0.0 <= yin < yout <= f("wing.span") / 2 + 1e-9, path, text, "aileron", key_of("aileron", "outboard_y"),
           f"aileron must satisfy 0 <= inboard_y < outboard_y <= semi-span ({f('wing.span') / 2:.4g} m)")
    _check(str(v["wing.position"]) in WING_POSITIONS, path, text, "wing", "position",
           f"must be one of {WING_POSITIONS}, got {v['wing.position']!r}")
    _check(str(v["propulsion.model"]) in PROPULSION_MODELS, path, text, "propulsion", "model",
           f"must be one of {PROPULSION_MODELS}, got {v['propulsion.model']!r}")
    st, wd = v["fuselage.width_stations"], v["fuselage.widths"]
    assert isinstance(st, np.ndarray) and isinstance(wd, np.ndarray)
    _check(st.shape == wd.shape, path, text, "fuselage", key_of("fuselage", "widths"),
           f"has {wd.size} values but width_stations has {st.size}")
    _check(bool(np.all(np.diff(st) > 0)), path, text, "fuselage", key_of("fuselage", "width_stations"),
           "must increase strictly")
    _check(bool(np.all(wd >= 0)), path, text, "fuselage", key_of("fuselage", "widths"), "must not be negative")
    _check(abs(st[-1] - f("fuselage.length")) <= 0.02 * f("fuselage.length") and abs(st[0]) < 1e-9, path, text,
           "fuselage", key_of("fuselage", "width_stations"), "must run from 0 (nose) to the fuselage length")
    # optional overrides (NaN: computed by the DATCOM charts, docs/prediction.md)
    eff = f("controls.effectiveness_factor")
    if math.isfinite(eff):
        _check(0.0 < eff <= 1.0, path, text, "controls", "effectiveness_factor", f"must lie in (0, 1], got {eff}")
    arf = f("vertical_tail.effective_aspect_ratio_factor")
    if math.isfinite(arf):
        _check(0.5 <= arf <= 3.0, path, text, "vertical_tail", "effective_aspect_ratio_factor",
               f"implausible value {arf} (expected 0.5 to 3)")
    for base in ("depth_at_quarter_length", "depth_at_three_quarter_length"):
        dq = f(f"fuselage.{base}")
        _check(math.isnan(dq) or 0.0 < dq <= 1.0001 * f("fuselage.max_depth"), path, text, "fuselage",
               key_of("fuselage", base), f"must be positive and at most max_depth, got {dq}")
    _check(math.isnan(f("fuselage.depth_at_quarter_length")) == math.isnan(f("fuselage.depth_at_three_quarter_length")),
           path, text, "fuselage", key_of("fuselage", "depth_at_quarter_length"),
           "give both depth_at_quarter_length and depth_at_three_quarter_length, or neither")
    eta = f("horizontal_tail.efficiency")
    if math.isfinite(eta):
        _check(0.0 < eta <= 1.5, path, text, "horizontal_tail", "efficiency", f"implausible value {eta}")

    def surface(t: str, span_key: str = "span") -> Surface:
        return Surface(area=f(f"{t}.area"), span=f(f"{t}.{span_key}"), root_chord=f(f"{t}.root_chord"),
                       tip_chord=f(f"{t}.tip_chord"), break_y=f("wing.break_y") if t == "wing" else 0.0,
                       sweep_le=f(f"{t}.sweep_le"), thickness_ratio=f(f"{t}.thickness_ratio"),
                       cl_alpha_section=f(f"{t}.airfoil_cl_alpha"))

    # the fin is a half wing: its "span" for the chord law is twice its height
    vt = Surface(area=f("vertical_tail.area"), span=2 * f("vertical_tail.height"),
                 root_chord=f("vertical_tail.root_chord"), tip_chord=f("vertical_tail.tip_chord"), break_y=0.0,
                 sweep_le=f("vertical_tail.sweep_le"), thickness_ratio=f("vertical_tail.thickness_ratio"),
                 cl_alpha_section=f("vertical_tail.airfoil_cl_alpha"))
    cbar = f("reference.chord")
    return Geometry(
        name=str(data.get("name", path.parent.name)), source=path,
        S=f("reference.area"), b=f("reference.span"), cbar=cbar,
        x_cg=f("reference.cg_x_frac_mac") * cbar, z_cg=f("reference.cg_z"),
        V_cruise=f("reference.cruise_speed"), h_cruise=f("reference.cruise_altitude"),
        weight=f("mass.weight"), Ixx=f("mass.ixx"), Iyy=f("mass.iyy"), Izz=f("mass.izz"), Ixz=f("mass.ixz"),
        wing=surface("wing"), wing_dihedral=f("wing.dihedral"), wing_twist=f("wing.twist"),
        wing_incidence=f("wing.incidence"), wing_x_tmax=f("wing.max_thickness_x_frac"),
        wing_alpha0=f("wing.airfoil_alpha0"), wing_cm0=f("wing.airfoil_cm0"), oswald_e=f("wing.oswald_e"),
        wing_z=f("wing.z"), wing_position=str(v["wing.position"]),
        htail=surface("horizontal_tail"), htail_ac_x=f("horizontal_tail.ac_x"), htail_z=f("horizontal_tail.z"),
        htail_incidence=f("horizontal_tail.incidence"), htail_efficiency=eta,
        elevator_chord_frac=f("horizontal_tail.elevator_chord_frac"),
        elevator_span_frac=f("horizontal_tail.elevator_span_frac"),
        elevator_max_up=f("horizontal_tail.elevator_max_up"), elevator_max_down=f("horizontal_tail.elevator_max_down"),
        vtail=vt, vtail_ac_x=f("vertical_tail.ac_x"), vtail_ac_z=f("vertical_tail.ac_z"),
        vtail_root_z=f("vertical_tail.root_z"), vtail_ar_factor=f("vertical_tail.effective_aspect_ratio_factor"),
        fuselage_depth_at_fin=f("vertical_tail.fuselage_depth_at_fin"),
        rudder_chord_frac=f("vertical_tail.rudder_chord_frac"), rudder_span_frac=f("vertical_tail.rudder_span_frac"),
        rudder_max=f("vertical_tail.rudder_max"),
        fus_length=f("fuselage.length"), fus_max_width=f("fuselage.max_width"), fus_max_depth=f("fuselage.max_depth"),
        fus_max_cross_section=f("fuselage.max_cross_section"), fus_side_area=f("fuselage.side_area"),
        fus_planform_area=f("fuselage.planform_area"), fus_wetted_area=f("fuselage.wetted_area"),
        fus_volume=f("fuselage.volume"), fus_depth_q1=f("fuselage.depth_at_quarter_length"),
        fus_depth_q3=f("fuselage.depth_at_three_quarter_length"), fus_nose_x=f("fuselage.nose_x"), fus_stations=st,
        fus_widths=wd,
        aileron_y_in=yin, aileron_y_out=yout, aileron_chord_frac=f("aileron.chord_frac"), aileron_max=f("aileron.max"),
        control_effectiveness=f("controls.effectiveness_factor"),
        extra_drag_area=f("drag.extra_drag_area"), laminar_fraction=f("drag.laminar_fraction"),
        propulsion_model=str(v["propulsion.model"]), thrust_line_z=f("propulsion.thrust_line_z"),
    )
