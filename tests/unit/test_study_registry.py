"""The study's registry of model structures and its resolved scenario (issue 18): the spec validator asks the
registry, a structure class registers once under its name, and the gust height and scale lengths are one fact read
by both gust structures (``lat_gust``'s roll gust and ``lon_gust``'s vertical gust at the same height ASL)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from toolkit import milspec
from toolkit.errors import InputError, SpecError
from toolkit.study import catalog
from toolkit.study.lon_gust import LonGust
from toolkit.study.registry import ModelStructure, Structure, register, structure_class
from toolkit.study.schema import describe_schema
from toolkit.study.spec import model_parameters, validate_text
from toolkit.study.structures import LatGust

ROOT = Path(__file__).resolve().parents[2]
TRAINER = ROOT / "maneuvers" / "trainer.toml"
# rounding only: the same formula evaluated in the same order
TOL_SAME = 1e-12


def _trim(h: float = 100.0) -> SimpleNamespace:
    """A trim point as the simulator returns it (the trainer's numbers, rounded; no JSBSim needed)."""
    return SimpleNamespace(state={"V": 17.9, "beta": 0.0, "alpha": 0.05, "theta": 0.05, "h": h, "u": 17.88,
                                  "w": 0.9}, mass_kg=2.3,
                           inertia_kgm2={"Ixx": 0.27, "Iyy": 0.37, "Izz": 0.60, "Ixz": 0.0},
                           geometry={"b_m": 1.575, "S_m2": 0.54, "cbar_m": 0.3}, rho_kgm3=1.213,
                           controls={"da": 0.0, "dr": 0.0, "de": -0.02})


def test_builtin_structures_are_registered_with_their_lists() -> None:
    assert catalog.names()[:4] == ("lon_nonlinear", "lon_gust", "lat_linear", "lat_gust")
    assert structure_class("lat_gust").surfaces == ("aileron", "rudder")
    assert "Clbeta" not in structure_class("lat_gust").derivatives
    assert "CDalpha2" in structure_class("lon_gust").derivatives
    assert model_parameters("lat_gust")[-6:] == ("bx_p", "bx_r", "by_beta", "by_ay", "by_p", "by_r")
    assert "lon_nonlinear, lon_gust, lat_linear, lat_gust" in describe_schema()  # the schema table asks too
    with pytest.raises(InputError, match="unknown model structure 'nope'"):
        structure_class("nope")


def test_register_refuses_a_second_class_under_a_taken_name() -> None:
    class Other(ModelStructure):
        name = "lon_gust"
        axis = "longitudinal"
        surfaces = ("elevator",)
        derivatives = ("Cmq",)

        def build(self) -> Structure:
            raise AssertionError("never built")

    with pytest.raises(ValueError, match="registered already"):
        register(Other)
    assert structure_class("lon_gust") is LonGust
    with pytest.raises(TypeError):
        register(dict)  # type: ignore[arg-type]


def _spec(old: str, new: str) -> object:
    text = TRAINER.read_text(encoding="utf-8")
    assert text.count(old) == 1
    return validate_text(text.replace(old, new), TRAINER)


def test_one_gust_height_for_both_gust_structures() -> None:
    """With the field 60 m above sea level the two structures still read the one height the simulator's turbulence
    takes (the condition's altitude ASL; before, lat_gust took 40 m AGL and lon_gust the trim's ASL)."""
    spec = _spec("ground_elevation_m = 0.0", "ground_elevation_m = 60.0")
    sc = spec.scenario()
    assert sc.gust_height_m == spec.conditions[0].altitude_m == 100.0
    trim = _trim()
    b, V0 = trim.geometry["b_m"], trim.state["V"]
    lat = LatGust(trim, sc).build().model
    x = np.zeros(len(lat.states))
    x[lat.states.index("pg")] = 1.0
    u = np.array([{"V": V0}.get(n, 0.0) for n in lat.inputs])
    a_pg = -lat.f(0.0, x, u, np.zeros(len(lat.parameters)))[lat.states.index("pg")]
    assert a_pg == pytest.approx(1.0 / milspec.roll_gust_time_constant(b, 100.0, V0), rel=TOL_SAME)
    assert a_pg != pytest.approx(1.0 / milspec.roll_gust_time_constant(b, 40.0, V0), rel=1e-3)
    lon = LonGust(trim, sc).build()
    _, lw = milspec.low_altitude_scale_lengths(100.0)
    sw = 0.1 * sc.turbulence.w20_mps
    assert lw == milspec.vertical_scale_length(100.0) == pytest.approx(100.0, rel=TOL_SAME)
    assert lon.process_noise["wg"]["start"] == pytest.approx(sw * math.sqrt(4.0 * V0 / lw), rel=TOL_SAME)


def test_turbulence_is_resolved_once() -> None:
    calm = _spec('level = "light"\nwindspeed_20ft_mps = 3.0', 'level = "none"\nwindspeed_20ft_mps = 0.0')
    assert calm.scenario().turbulence.calm
    assert LatGust(_trim(), calm.scenario()).build().model.states == ("eta", "p", "r")  # no gust states
    light = _spec('windspeed_20ft_mps = 3.0', 'windspeed_20ft_mps = 0.0')  # light, but no wind: calm for all
    assert light.scenario().turbulence.calm
    stock = _spec('windspeed_20ft_mps = 3.0', 'windspeed_20ft_mps = -1.0')
    assert stock.scenario().turbulence.w20_mps == pytest.approx(15.0 * milspec.KT)
    with pytest.raises(SpecError, match="level = 'none'"):
        _spec('level = "light"\nwindspeed_20ft_mps = 3.0', 'level = "none"\nwindspeed_20ft_mps = 5.0')
    assert dataclasses.replace(stock, turbulence_level="none", windspeed_20ft_mps=None).scenario().turbulence.calm
    # level "none" is calm even where a wind speed was left behind (a spec object changed after validation)
    assert dataclasses.replace(light, turbulence_level="none", windspeed_20ft_mps=5.0).scenario().turbulence.calm


def test_simulator_and_milspec_import_nothing_of_the_study() -> None:
    """``toolkit.simulate`` and ``toolkit.milspec`` sit below the study layer: their imports (function-level ones
    too) name no study module (on main the simulator took the MIL-F-8785C W20 table from ``toolkit.spec``)."""
    import ast

    below = ("toolkit.simulate", "toolkit.milspec", "toolkit.units", "toolkit.errors", "toolkit.aircraft",
             "toolkit.paths", "toolkit.timehistory")
    bad = []
    for path in [*sorted((ROOT / "toolkit" / "simulate").glob("*.py")), ROOT / "toolkit" / "milspec.py"]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            for name in names:
                if name.startswith("toolkit.") and not name.startswith(below):
                    bad.append(f"{path.name}: {name}")
    assert not bad, bad


def test_with_overrides_is_checked_by_the_spec_rules() -> None:
    """[compare.plant] overrides as a typed StudySpec.with_overrides: the same schema and cross-checks, messages with
    the spec file's lines, the result equal to the spec written with those values."""
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(TRAINER)
    fast = spec.with_overrides("longitudinal", airspeed_mps=22.0, structure="lon_nonlinear", other_axes="free")
    assert fast.conditions[0].airspeed_mps == 22.0 and fast.models[0].structure == "lon_nonlinear"
    assert {m.other_axes for m in fast.maneuvers if m.name in fast.models[0].maneuvers} == {"free"}
    assert fast.models[1] == spec.models[1] and fast.sha256 != spec.sha256
    text = TRAINER.read_text(encoding="utf-8").replace("airspeed_mps = 17.9", "airspeed_mps = 22.0", 1)
    text = text.replace('structure = "lon_gust"', 'structure = "lon_nonlinear"')
    text = text.replace('other_axes = "wings_level"', 'other_axes = "free"')
    assert validate_text(text, TRAINER).sha256 == fast.sha256  # as if written into the file
    lines = TRAINER.read_text(encoding="utf-8").splitlines()
    surface = next(i for i, s in enumerate(lines) if s.startswith("maneuvers = [\"elevator_3211\"")) + 1
    with pytest.raises(SpecError, match=rf"trainer.toml:{surface}: maneuver 'elevator_3211' moves the elevator; a "
                                        r"lat_gust model takes maneuvers on: aileron, rudder"):
        spec.with_overrides("longitudinal", structure="lat_gust")
    with pytest.raises(SpecError, match=r"'sensors.suite' = 'nope' is not allowed"):
        spec.with_overrides("longitudinal", sensors="nope")
    with pytest.raises(SpecError, match=r"airspeed_mps' = 500.0 is out of range"):
        spec.with_overrides("longitudinal", airspeed_mps=500.0)
    with pytest.raises(SpecError, match="no \\[\\[models\\]\\] named 'x'"):
        spec.with_overrides("x", sensors="fti")
