"""Issue 21, acceptance 4: an aircraft folder flies its own XML, and the XML's reference data are checked.

All folders are built in tmp_path (a copy of aircraft_models/trainer), never in the repository.
"""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import pytest

from toolkit.aircraft import find_aircraft
from toolkit.errors import InputError, ToolkitWarning
from toolkit.paths import aircraft_dir
from toolkit.simulate import trim
from toolkit.units import FT, KT, LBM

pytestmark = pytest.mark.jsbsim

MASS_REL = 1e-6  # JSBSim's slug constant differs from the exact one at 1e-8


def _copy(tmp_path: Path, name: str = "mycopy") -> Path:
    dest = tmp_path / name
    shutil.copytree(aircraft_dir("trainer"), dest, ignore=shutil.ignore_patterns("source", "__pycache__"))
    return dest


def _edit(xml: Path, old: str, new: str) -> None:
    text = xml.read_text()
    assert old in text, old
    xml.write_text(text.replace(old, new))


def test_copied_folder_flies_its_own_xml(tmp_path: Path) -> None:
    """The issue's case: cp -r trainer mycopy, mass edited in mycopy/trainer.xml; the copy's simulation.toml
    still names model 'trainer', and the copy's own trainer.xml is what flies."""
    folder = _copy(tmp_path)
    _edit(folder / "trainer.xml", '<emptywt unit="LBS">8.64</emptywt>', '<emptywt unit="LBS">10.5</emptywt>')
    tp = trim(str(folder), 40 * KT, 400 * FT)
    assert tp.mass_kg == pytest.approx(10.5 * LBM, rel=MASS_REL)
    assert tp.aircraft == str(folder.resolve())
    original = trim("trainer", 40 * KT, 400 * FT)
    assert original.mass_kg == pytest.approx(8.64 * LBM, rel=MASS_REL)


def test_folder_naming_a_model_it_does_not_hold_is_one_clear_error(tmp_path: Path) -> None:
    """A copy whose XML was renamed (mycopy.xml) while simulation.toml still names 'trainer': the error names the
    settings file, the XML looked for, and the XML the folder has."""
    folder = _copy(tmp_path)
    (folder / "trainer.xml").rename(folder / "mycopy.xml")
    with pytest.raises(InputError) as err:
        find_aircraft(str(folder))
    msg = str(err.value)
    assert str(folder / "simulation.toml") in msg and str(folder / "trainer.xml") in msg and "mycopy.xml" in msg


def test_stock_settings_beside_an_own_xml_is_an_error(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    _edit(folder / "simulation.toml", "stock = false", "stock = true")
    with pytest.raises(InputError, match="stock = true loads JSBSim's bundled model 'trainer'"):
        find_aircraft(str(folder))


def test_negative_wingspan_names_file_and_element(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    _edit(folder / "trainer.xml", '<wingspan unit="FT">5.167</wingspan>', '<wingspan unit="FT">-5.167</wingspan>')
    with pytest.raises(InputError) as err:
        trim(str(folder), 35 * KT, 400 * FT)
    msg = str(err.value)
    assert f"{folder / 'trainer.xml'}:13" in msg and "<wingspan>" in msg and "-5.167" in msg


@pytest.mark.parametrize(("old", "new", "tag"), [
    ('<chord unit="FT">0.9375</chord>', '<chord unit="FT">9.375</chord>', "<chord>"),  # 10x: a typing error
    ('<ixx unit="SLUG*FT2">0.2</ixx>', '<ixx unit="SLUG*FT2">0</ixx>', "<ixx>"),
])
def test_implausible_reference_data_name_the_element(tmp_path: Path, old: str, new: str, tag: str) -> None:
    folder = _copy(tmp_path)
    _edit(folder / "trainer.xml", old, new)
    with pytest.raises(InputError, match=tag):
        trim(str(folder), 35 * KT, 400 * FT)


def test_geometry_file_disagreeing_with_the_xml_is_a_warning(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    _edit(folder / "geometry.toml", "span_ft = 5.167              # [P] b", "span_ft = 5.5              # [P] b")
    with pytest.warns(ToolkitWarning, match=r"geometry.toml: \[reference\] span_ft = 5.5 .*<wingspan> gives 5.167"):
        trim(str(folder), 35 * KT, 400 * FT)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ToolkitWarning)
        trim("trainer", 35 * KT, 400 * FT)  # the shipped trainer agrees with its geometry.toml


# A β̇ yawing moment nested two functions deep (the inner one outside the axes), inside a sum with a term that
# does not read β̇, in degrees per second: Cn = CNBDOT · β̇ b/2V through aero/betadot-deg_sec · π/180 (the truth
# must find it and give CNBDOT)
CNBDOT = -0.25
INNER = """    <function name="aero/test/betadot-inner">
      <product><property>aero/betadot-deg_sec</property><value>0.017453292519943295</value></product>
    </function>
    <axis name="YAW">"""
NESTED = f"""
      <function name="aero/coefficient/Cn-betadot">
        <description>nested beta-dot term</description>
        <product><property>aero/qbar-area</property><property>metrics/bw-ft</property><property>aero/bi2vel</property>
          <sum><property>aero/test/betadot-inner</property><value>0.0</value></sum>
          <value>{CNBDOT}</value></product>
      </function>
    </axis>
  </aerodynamics>"""


def test_nested_betadot_term_on_the_yaw_axis_is_found_and_held_apart(tmp_path: Path) -> None:
    from toolkit.simulate import truth

    folder = _copy(tmp_path)
    _edit(folder / "trainer.xml", "    </axis>\n  </aerodynamics>", NESTED)
    _edit(folder / "trainer.xml", '    <axis name="YAW">', INNER)  # outside the axes: not summed into a moment
    base = truth(trim("trainer", 35 * KT, 400 * FT))
    t = truth(trim(str(folder), 35 * KT, 400 * FT))
    assert t.rate_terms["betadot"] == {"YAW": ["aero/coefficient/Cn-betadot"]}
    assert t.nondimensional["Cnbetadot"] == pytest.approx(CNBDOT, rel=1e-6)
    for name in ("Cnbeta", "Cnr", "Cnp", "Cndr"):  # the β̇ term does not leak into the other derivatives
        assert t.nondimensional[name] == pytest.approx(base.nondimensional[name], rel=1e-6, abs=1e-9), name
