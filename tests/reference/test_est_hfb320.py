"""HFB-320 longitudinal flight data (textbook test case 4): filter error reproduces the stored estimates.

Reference: shared README flight_test/hfb320_lon/README.md — filter-error estimates stored with the book
software (Jategaonkar, Flight Vehicle System Identification, 2nd ed., AIAA 2015; chapter07/mDefCase04.m)
and the Cramér-Rao standard deviations printed by the textbook code run under GNU Octave (12 iterations,
det R = 3.1256e-31).
"""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.cases import estimate, load_case
from toolkit.errors import ToolkitWarning
from toolkit.paths import project_root, verify_sha256

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "hfb320_lon.toml"
SHA256 = "23e1dd980fec5315c1a18fbb6d9bd1b303cb101dbb69a94a9e4567843bb297a4"
REFERENCE = {  # README "Reference results"
    "CD0": 0.122688, "CDV": -0.0644969, "CDalpha": 0.320055, "CL0": -0.0929113, "CLV": 0.148726,
    "CLalpha": 4.32785, "Cm0": 0.111905, "CmV": 0.00395154, "Cmalpha": -0.967854, "Cmq": -34.7098,
    "Cmde": -1.52913, "F_V": 0.358553, "F_alpha": 2.42099e-3, "F_theta": 4.47607e-4, "F_q": 1.73778e-3,
}
REFERENCE_STD = dict(zip(REFERENCE, [3.0116e-3, 2.5476e-3, 7.2315e-3, 1.9521e-2, 1.6515e-2, 4.6744e-2, 3.6600e-3,
                                     3.2446e-3, 1.0858e-2, 0.78633, 1.9412e-2, 1.6837e-2, 7.4349e-5, 4.6632e-5,
                                     9.9789e-5], strict=True))
REFERENCE_R = [0.01758668956825, 9.9020743e-7, 1.9774013e-7, 3.3836151e-7, 3.168412236e-5, 4.1909760875e-4,
               0.0202031037228]
REFERENCE_COST = 3.1256e-31
TOL_ESTIMATE = 5e-3  # issue 2 acceptance line 1: within 0.5 % of the reference table
TOL_STD = 1e-2  # σ printed to 5 digits by the Octave run; 1 % allows the last-iteration M to differ slightly
TOL_R = 1e-2  # README: "a looser one (about 1e-2) on R"
TOL_COST = 1e-3  # cost printed to 5 significant digits
MAX_ITERATIONS = 15  # acceptance line 1


@pytest.fixture(scope="module")
def fem():
    from tests.conftest import require_shared

    verify_sha256(require_shared("flight_test/hfb320_lon/hfb320_1_10.asc"), SHA256)
    case = load_case(CASE)
    with pytest.warns(ToolkitWarning, match="CD0, CDV"):
        return estimate(case, "fem")


def test_sha256_of_the_data(shared_file) -> None:
    verify_sha256(shared_file("flight_test/hfb320_lon/hfb320_1_10.asc"), SHA256)


def test_fem_converges_within_15_iterations(fem) -> None:
    assert fem.converged, fem.stop_reason
    assert fem.iterations <= MAX_ITERATIONS


@pytest.mark.parametrize("name", list(REFERENCE))
def test_fem_estimate_matches_reference(fem, name: str) -> None:
    assert fem.value(name) == pytest.approx(REFERENCE[name], rel=TOL_ESTIMATE)


@pytest.mark.parametrize("name", list(REFERENCE))
def test_fem_crb_matches_textbook_run(fem, name: str) -> None:
    assert fem.sigma(name) == pytest.approx(REFERENCE_STD[name], rel=TOL_STD)


def test_fem_R_and_cost(fem) -> None:
    np.testing.assert_allclose(fem.R, REFERENCE_R, rtol=TOL_R)
    assert fem.cost == pytest.approx(REFERENCE_COST, rel=TOL_COST)


def test_fem_flags_the_textbook_correlations(fem) -> None:
    pairs = {frozenset((a, b)) for a, b, _ in fem.correlated}
    assert pairs == {frozenset(("CD0", "CDV")), frozenset(("CL0", "CLV")), frozenset(("Cm0", "CmV"))}


def test_oem_converges_and_differs_from_fem(fem) -> None:
    """Output error on the same data converges; it models no process noise, so it fits worse."""
    case = load_case(CASE)
    with pytest.warns(ToolkitWarning):
        oem = estimate(case, "oem")
    assert oem.converged, oem.stop_reason
    assert oem.cost > 100 * fem.cost  # det R of output errors vs innovations: turbulence unmodelled
    assert set(oem.free_names) == set(REFERENCE) - {"F_V", "F_alpha", "F_theta", "F_q"}
