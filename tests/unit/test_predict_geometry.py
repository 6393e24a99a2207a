"""Geometry loader: SI conversion of the published trainer values and error messages that name the fault."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolkit import units
from toolkit.errors import SpecError
from toolkit.predict import load_geometry
from toolkit.predict.geometry import geometry_path

REL = 1e-12  # unit conversion is a product of exact constants: only rounding error is allowed


def test_trainer_published_values_in_si() -> None:
    g = load_geometry("trainer")
    assert g.S == pytest.approx(4.8472 * units.FT**2, rel=REL)
    assert g.b == pytest.approx(5.167 * units.FT, rel=REL)
    assert g.cbar == pytest.approx(0.9375 * units.FT, rel=REL)
    assert g.weight == pytest.approx(8.64 * units.LBF, rel=REL)
    assert g.Iyy == pytest.approx(0.2712 * units.SLUG_FT2, rel=REL)
    assert g.wing_dihedral == pytest.approx(3.0 * units.DEG, rel=REL)
    # published arms: vertical-tail a.c. 2.52 ft behind the c.g. (to the file's 4 digits), horizontal-tail
    # a.c. 2.7552 ft behind the MAC leading edge, c.g. at 31 % c-bar
    assert g.vtail_arm == pytest.approx(2.52 * units.FT, abs=1e-4 * units.FT)
    assert g.vtail_height_above_cg == pytest.approx(0.4292 * units.FT, rel=REL)
    assert g.htail_arm == pytest.approx((2.7552 - 0.31 * 0.9375) * units.FT, rel=1e-12)
    assert g.htail.area == pytest.approx(1.0938 * units.FT**2, rel=REL)
    assert g.vtail.area == pytest.approx(0.9375 * units.FT**2, rel=REL)
    assert g.fus_length == pytest.approx(4.2917 * units.FT, rel=REL)


def test_mac_of_rectangular_wing_is_its_chord() -> None:
    g = load_geometry("trainer")
    cbar, ybar, xle = g.wing.mac()
    assert cbar == pytest.approx(g.wing.root_chord, rel=1e-9)
    assert ybar == pytest.approx(g.wing.span / 4.0, rel=1e-6)  # quadrature on 2001 points
    assert xle == 0.0


def _copy(tmp_path: Path, old: str, new: str) -> Path:
    text = geometry_path("trainer").read_text(encoding="utf-8")
    assert old in text, old
    out = tmp_path / "geometry.toml"
    out.write_text(text.replace(old, new, 1), encoding="utf-8")
    return out


def _line(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if line.startswith(fragment))


def test_missing_key_names_file_table_and_key(tmp_path: Path) -> None:
    p = _copy(tmp_path, "span_ft = 5.167              # [P] b\n", "")
    with pytest.raises(SpecError) as exc:
        load_geometry(p)
    msg = str(exc.value)
    assert str(p) in msg and "[reference]" in msg and "span_ft" in msg and "missing" in msg


def test_bad_value_names_line(tmp_path: Path) -> None:
    p = _copy(tmp_path, "dihedral_deg = 3.0", 'dihedral_deg = "three"')
    with pytest.raises(SpecError) as exc:
        load_geometry(p)
    assert f"line {_line(p, 'dihedral_deg')}" in str(exc.value) and "[wing] dihedral_deg" in str(exc.value)


def test_negative_value(tmp_path: Path) -> None:
    p = _copy(tmp_path, "iyy_slugft2 = 0.2712", "iyy_slugft2 = -0.2712")
    with pytest.raises(SpecError, match=r"line \d+: \[mass\] iyy_slugft2: must be positive"):
        load_geometry(p)


def test_unknown_key_and_duplicate_units(tmp_path: Path) -> None:
    p = _copy(tmp_path, "[wing]\n", "[wing]\nspan_in = 62.0\n")
    with pytest.raises(SpecError, match=r"\[wing\] span_in: unknown key"):
        load_geometry(p)
    p = _copy(tmp_path, "[wing]\n", "[wing]\nspan_m = 1.57\n")
    with pytest.raises(SpecError, match="given twice"):
        load_geometry(p)


def test_inconsistent_area_and_aileron(tmp_path: Path) -> None:
    p = _copy(tmp_path, "area_ft2 = 1.0938", "area_ft2 = 2.0")
    with pytest.raises(SpecError, match=r"\[horizontal_tail\] area_ft2: .*disagrees"):
        load_geometry(p)
    p = _copy(tmp_path, "outboard_y_ft = 2.45", "outboard_y_ft = 3.0")
    with pytest.raises(SpecError, match=r"\[aileron\] outboard_y_ft"):
        load_geometry(p)


def test_si_spelling_is_accepted(tmp_path: Path) -> None:
    p = _copy(tmp_path, "weight_lbf = 8.64", f"weight_n = {8.64 * units.LBF!r}")
    assert load_geometry(p).weight == pytest.approx(load_geometry("trainer").weight, rel=REL)


def test_unknown_aircraft() -> None:
    with pytest.raises(SpecError, match="geometry file not found"):
        load_geometry("no_such_aircraft")


def test_top_level_keys(tmp_path: Path) -> None:
    p = _copy(tmp_path, "schema = 1\n", "schema = 1\nwingspan_ft = 5.0\n")
    with pytest.raises(SpecError, match=r"line 24: wingspan_ft: unknown top-level key"):
        load_geometry(p)
    p = _copy(tmp_path, "schema = 1\n", "schema = 2\n")
    with pytest.raises(SpecError, match="schema 2 is not supported"):
        load_geometry(p)


def test_optional_method_overrides(tmp_path: Path) -> None:
    # the trainer file gives both overrides; c172p leaves them out, so the DATCOM charts are used (NaN)
    import math

    assert load_geometry("trainer").control_effectiveness == pytest.approx(0.85)
    assert load_geometry("trainer").vtail_ar_factor == pytest.approx(1.55)
    c172 = load_geometry("c172p")
    assert math.isnan(c172.control_effectiveness) and math.isnan(c172.vtail_ar_factor)
    p = _copy(tmp_path, "effectiveness_factor = 0.85", "effectiveness_factor = 1.5")
    with pytest.raises(SpecError, match=r"line \d+: \[controls\] effectiveness_factor: must lie in \(0, 1\]"):
        load_geometry(p)
    p = _copy(tmp_path, "effective_aspect_ratio_factor = 1.55", "effective_aspect_ratio_factor = 9.0")
    with pytest.raises(SpecError, match=r"\[vertical_tail\] effective_aspect_ratio_factor: implausible"):
        load_geometry(p)


def _jsbsim_c172p_xml() -> Path:
    # the XML file shipped with the jsbsim package, found without importing jsbsim
    import importlib.util

    spec = importlib.util.find_spec("jsbsim")
    assert spec is not None and spec.submodule_search_locations
    return Path(next(iter(spec.submodule_search_locations))) / "aircraft" / "c172p" / "c172p.xml"


def test_c172p_cg_is_the_jsbsim_models_loaded_cg() -> None:
    # the truth (--compare-truth) is about JSBSim's loaded c.g.: the geometry file must describe the same point.
    # Loaded c.g. = empty weight at CG + point masses + fuel contents; MAC LE = AERORP x - c-bar/4; the wing
    # (AERORP, fuel tanks) is at the AERORP height.
    import xml.etree.ElementTree as ET

    root = ET.parse(_jsbsim_c172p_xml()).getroot()

    def num(el: ET.Element, tag: str) -> float:
        found = el.find(tag)
        assert found is not None and found.text is not None, tag
        return float(found.text)

    mb = root.find("mass_balance")
    cg = mb.find("location[@name='CG']")
    items = [(num(mb, "emptywt"), num(cg, "x"), num(cg, "z"))]
    items += [(num(pm, "weight"), num(pm.find("location"), "x"), num(pm.find("location"), "z"))
              for pm in mb.findall("pointmass")]
    items += [(num(t, "contents"), num(t.find("location"), "x"), num(t.find("location"), "z"))
              for t in root.findall("propulsion/tank")]
    weight = sum(w for w, _, _ in items)
    x_cg_in = sum(w * x for w, x, _ in items) / weight
    z_cg_in = sum(w * z for w, _, z in items) / weight
    aerorp = root.find("metrics/location[@name='AERORP']")
    cbar_in = num(root.find("metrics"), "chord") * 12.0
    g = load_geometry("c172p")
    ROUNDING = 1e-3  # the file gives the c.g. to 4 digits of c-bar and 3 decimals of a foot
    assert g.weight == pytest.approx(weight * units.LBF, rel=1e-9)
    assert g.x_cg / g.cbar == pytest.approx((x_cg_in - (num(aerorp, "x") - cbar_in / 4)) / cbar_in, abs=ROUNDING)
    wing_above_cg_ft = (num(aerorp, "z") - z_cg_in) / 12.0
    assert (g.wing_z - g.z_cg) / units.FT == pytest.approx(wing_above_cg_ft, abs=ROUNDING)
