"""Issue 21, acceptance 5 (b): the prediction's lifting-surface derivatives against a vortex lattice (AeroSandbox).

Same geometry file, same condition, same method share: ``toolkit.predict.reference.lifting_surface_prediction``
(2π sections, q_h/q = 1, no fuselage terms, no fin in Clp) against ``toolkit.predict.vlm.vlm_derivatives`` (wing
and horizontal tail, controls as τ·δ over their strip with the prediction's τ), within VLM_TOLERANCE (5 %).
A derivative outside is a strict xfail with its reason (measured ratios in the reason; "not isolated" where the
cause was not separated in this work).

AeroSandbox is the optional extra ``vlm``; without it these tests skip, except under SYSID_REQUIRE_SHARED=1
(.ci/run, which installs the extra), where a missing AeroSandbox fails.
"""

from __future__ import annotations

import os

import pytest

from toolkit import units
from toolkit.predict import vlm
from toolkit.predict.reference import VLM_NAMES, VLM_TOLERANCE, compare_with_vlm

CASES = {"trainer": (35.0, 400.0), "c172p": (110.0, 5000.0), "DHC6": (140.0, 5000.0)}

if not vlm.available():
    if os.environ.get("SYSID_REQUIRE_SHARED") == "1":
        raise ImportError("SYSID_REQUIRE_SHARED=1: the vortex-lattice tests need AeroSandbox (pip install -e '.[vlm]')")
    pytest.skip("AeroSandbox not installed (optional extra 'vlm': pip install -e '.[vlm]')", allow_module_level=True)

_CHART = ("the DATCOM 6.2.1.1 aileron chart lies 6-16 % below a vortex lattice (docs/prediction.md, Charts: AVL "
          "A 4 0.444 / chart 0.392, A 8 0.619 / 0.579); the chart is the handbook method and the spread its method "
          "uncertainty (about 10 %)")
_DOWNWASH = ("the build-up's tail share uses the DATCOM 4.4.1 downwash gradient (an empirical formula) where the "
             "lattice has its own flat wake; a lower dε/dα raises CLα and Cmα together, as seen; not isolated")
_ELEVATOR = ("CLde agrees within 4 % while Cmde is 11-17 % above the lattice: the build-up puts the elevator's lift "
             "at the tail a.c. only, the lattice also carries the tail's induced upwash on the wing ahead of it; "
             "not isolated")
_NELSON = "Nelson's +10 % for the wing-body on the tail Cmq; the lattice's own wing term is smaller"
OUTSIDE = {
    ("trainer", "CLalpha"): "1.061: " + _DOWNWASH,
    ("trainer", "Cmalpha"): "1.228: " + _DOWNWASH,
    ("trainer", "Cmde"): "1.114: " + _ELEVATOR,
    ("trainer", "Clda"): "0.919: " + _CHART,
    ("c172p", "Cmalpha"): "1.117: " + _DOWNWASH,
    ("c172p", "Cmq"): "1.053: " + _NELSON,
    ("c172p", "Cmde"): "1.140: " + _ELEVATOR,
    ("c172p", "Clda"): "0.923: " + _CHART,
    ("DHC6", "CLalpha"): "1.084: " + _DOWNWASH,
    ("DHC6", "Cmalpha"): "1.164: " + _DOWNWASH,
    ("DHC6", "Cmq"): "1.136: " + _NELSON,
    ("DHC6", "Cmde"): "1.166: " + _ELEVATOR,
    ("DHC6", "Clda"): "0.860: " + _CHART,
}

_CACHE: dict[str, dict[str, dict]] = {}


def _rows(aircraft: str) -> dict[str, dict]:
    if aircraft not in _CACHE:
        kts, ft = CASES[aircraft]
        _CACHE[aircraft] = {r["name"]: r for r in compare_with_vlm(aircraft, units.kt_to_mps(kts), units.ft_to_m(ft))}
    return _CACHE[aircraft]


def _params() -> list:
    return [pytest.param(ac, n, marks=[pytest.mark.xfail(strict=True, reason=OUTSIDE[(ac, n)])]
                         if (ac, n) in OUTSIDE else [], id=f"{ac}-{n}") for ac in CASES for n in VLM_NAMES]


@pytest.mark.reference
@pytest.mark.parametrize(("aircraft", "name"), _params())
def test_lifting_surface_derivative_within_5_percent_of_vlm(aircraft: str, name: str) -> None:
    r = _rows(aircraft)[name]
    assert r["vlm"] * r["lifting_surface"] > 0, f"{aircraft} {name}: sign differs ({r})"
    assert abs(r["ratio"] - 1.0) <= VLM_TOLERANCE, (f"{aircraft} {name}: build-up {r['lifting_surface']:.4g}, "
                                                    f"lattice {r['vlm']:.4g}, ratio {r['ratio']:.3f}")


@pytest.mark.reference
def test_lattice_signs_and_magnitudes_are_physical() -> None:
    # an independent plausibility check of the lattice itself (c172p): stable, damped, controls of the right sign
    r = {n: row["vlm"] for n, row in _rows("c172p").items()}
    assert 4.0 < r["CLalpha"] < 2 * 3.1416  # below 2π for A 7.4
    assert r["Cmalpha"] < 0 and r["Cmq"] < 0 and r["Clp"] < 0 and r["Cmde"] < 0
    assert r["CLde"] > 0 and r["Clda"] > 0
