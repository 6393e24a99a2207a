"""Issue 21, acceptance 1: the truth of stock JSBSim aircraft against their own aerodynamics XML.

Independent of the truth's method (a model copy with frozen α̇, β̇, finite differences through JSBSim): where the
XML writes a rate derivative as a plain product — q̄ · S [· c̄] · (c̄/2V) · rate · coefficient, optionally times
one table of α — the coefficient (its table read at the trim α) is the derivative about the aerodynamic reference
point. The truth is about the loaded c.g.: CL is unchanged, Cm gains the lift's moment,
ΔCm = [CL_x (r_z sin α + r_x cos α) − CD_x (r_z cos α − r_x sin α)]/c̄ with r the reference point from the c.g.
in body axes (x forward, z down) and CD_x = 2 k CL CL_x the induced drag the lift term brings through JSBSim's
``aero/cl-squared`` (J3Cub at 60 kt: CDq 0.38, 1.1 % of Cmq with the c.g. 1.9 ft below the reference point).
Every aircraft here has α̇ terms in its XML; none of them needs a hand-written setting.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import jsbsim
import numpy as np
import pytest

from toolkit.simulate import trim, truth
from toolkit.simulate.trim import trimmed_fdm
from toolkit.units import FT, KT

pytestmark = [pytest.mark.jsbsim, pytest.mark.reference]

# Acceptance 1: within 1 % (the XML's numbers carry 3-5 digits; the finite differences are exact to 1e-6 on the
# trainer, tests/reference/test_sim_truth.py)
XML_REL = 0.01
ABS_FLOOR = 1e-3  # a term of the XML that is 0 (Shuttle-like) is compared absolutely

# (aircraft, KTAS, ft): a cruise of each inside its envelope, inside the α range of its tables
CASES = [
    ("J3Cub", 60, 2000),
    ("c172p", 100, 3000),
    ("c182", 110, 3000),
    ("737", 280, 20000),
    ("t6texan2", 180, 5000),
    ("c172r", 100, 3000),
    ("787-8", 450, 35000),
    ("A320", 300, 20000),
]

RATE = {"aero/alphadot-rad_sec": "adot", "velocities/q-aero-rad_sec": "q", "velocities/q-rad_sec": "q"}
FORCE = {"aero/qbar-psf", "metrics/Sw-sqft", "aero/ci2vel"}
MOMENT = FORCE | {"metrics/cbarw-ft"}


Lookup = Callable[[str], float]


def _product(fn: ET.Element, lookup: Lookup, scale: set[str]) -> float | None:
    """The coefficient of a function that is a plain product: the properties ``scale`` (q̄, S, ..., the rate) times
    values, other properties and one-dimensional tables, these read at the trim (``lookup``). None otherwise."""
    kids = [k for k in fn if k.tag != "description"]
    if len(kids) != 1 or kids[0].tag != "product":
        return None
    found, coef = set(), 1.0
    for k in kids[0]:
        text = (k.text or "").strip()
        if k.tag == "property" and text in scale:
            found.add(text)
        elif k.tag == "property":
            coef *= lookup(text)
        elif k.tag == "value":
            coef *= float(text)
        elif k.tag == "table" and k.find("independentVar") is not None and k.find("tableData") is not None:
            var = (k.findtext("independentVar") or "").strip()
            rows = np.array([[float(x) for x in line.split()] for line in (k.findtext("tableData") or "").splitlines()
                             if line.strip()])
            if rows.ndim != 2 or rows.shape[1] != 2:
                return None
            coef *= float(np.interp(lookup(var), rows[:, 0], rows[:, 1]))  # linear, clamped as JSBSim's tables
        else:
            return None
    return coef if found == scale else None


def xml_terms(xml: Path, lookup: Lookup) -> dict[str, float | None]:
    """``{"CLadot", "Cmadot", "CLq", "Cmq"}`` summed over the plain products on LIFT and PITCH (None where a
    non-plain function on that axis also reads the rate: the XML then gives no single number), and ``"k"``, the
    factor of JSBSim's ``aero/cl-squared`` on the DRAG axis (induced drag: CD = k CL², so a lift term CL_x brings
    the drag 2 k CL CL_x)."""
    root = ET.parse(xml).getroot()
    out: dict[str, float | None] = {"k": 0.0}
    for axis in root.iter("axis"):
        name = axis.get("name", "").upper()
        for fn in axis.findall("function"):
            text = ET.tostring(fn, encoding="unicode")
            if name == "DRAG" and "aero/cl-squared" in text:
                k = _product(fn, lookup, {"aero/qbar-psf", "metrics/Sw-sqft", "aero/cl-squared"})
                out["k"] = None if k is None or out["k"] is None else out["k"] + k
            if name not in ("LIFT", "PITCH"):
                continue
            for prop, rate in RATE.items():
                if prop not in text:
                    continue
                key = ("CL" if name == "LIFT" else "Cm") + rate
                c = _product(fn, lookup, (FORCE if name == "LIFT" else MOMENT) | {prop})
                out[key] = None if c is None or (key in out and out[key] is None) else (out.get(key) or 0.0) + c
    return out


@pytest.mark.parametrize(("name", "kts", "ft"), CASES, ids=[c[0] for c in CASES])
def test_truth_rate_terms_are_the_xml_terms_at_the_cg(name: str, kts: float, ft: float) -> None:
    tp = trim(name, kts * KT, ft * FT)
    t = truth(tp)
    nd = t.nondimensional
    _, props, _ = trimmed_fdm(name, tp.speed_mps, tp.altitude_m)
    xml = Path(jsbsim.get_default_root_dir()) / "aircraft" / name / f"{name}.xml"
    terms = xml_terms(xml, props.get)
    assert terms.get("Cmadot") is not None or terms.get("CLadot") is not None, "no plain α̇ term to check"
    assert t.rate_terms["alphadot"], "the truth found no α̇ function"
    g, a, c = props.get, tp.state["alpha"], tp.geometry["cbar_m"] / FT
    r_x = -(g("metrics/aero-rp-x-in") - g("inertia/cg-x-in")) / 12.0  # structural x aft → body x forward [ft]
    r_z = -(g("metrics/aero-rp-z-in") - g("inertia/cg-z-in")) / 12.0  # structural z up → body z down [ft]
    assert terms["k"] is not None, "induced drag not a plain product"
    checked = 0
    for rate in ("adot", "q"):
        cl, cm = terms.get(f"CL{rate}", 0.0), terms.get(f"Cm{rate}", 0.0)
        if cl is None:
            continue
        assert nd[f"CL{rate}"] == pytest.approx(cl, rel=XML_REL, abs=ABS_FLOOR), f"CL{rate}"
        checked += 1
        if cm is None:
            continue
        cd = 2.0 * terms["k"] * nd["CLtrim"] * cl  # the induced drag of the lift term
        # moment about the c.g. of lift (sin α, 0, −cos α)·L and drag −(cos α, 0, sin α)·D acting at r: (r × F)_y
        transfer = (cl * (r_z * math.sin(a) + r_x * math.cos(a)) - cd * (r_z * math.cos(a) - r_x * math.sin(a))) / c
        assert nd[f"Cm{rate}"] == pytest.approx(cm + transfer, rel=XML_REL, abs=ABS_FLOOR), f"Cm{rate}"
        checked += 1
    assert checked >= 2


def test_no_hand_settings_left() -> None:
    """The α̇ terms come from the XML alone: no aircraft folder carries a [truth] table any more."""
    from toolkit.paths import project_root

    for sim in (project_root() / "aircraft_models").glob("*/simulation.toml"):
        assert "[truth" not in sim.read_text(), sim
