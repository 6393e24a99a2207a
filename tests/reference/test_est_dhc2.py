"""Simulated lateral-directional data in turbulence ("DHC-2", textbook test case 2).

Reference: Jategaonkar & Plaetschke, J. Aircraft 26(4), 1989, filter-error results, as reproduced in Patel,
MS thesis, Auburn 2007, Table 5.1 (shared README flight_test/dhc2_lat_turbulence/README.md).
"""

from __future__ import annotations

import warnings

import pytest

from toolkit.cases import estimate, load_case
from toolkit.errors import ToolkitWarning
from toolkit.paths import project_root, verify_sha256

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "dhc2_lat.toml"
SHA256 = "ab7eb0d6c0c9b947651bb0a8f344fa09a965f20e5c6f92fb1d8a022ed5790178"
# name: (published estimate, published sd in %, nominal)
PUBLISHED = {
    "Lp": (-5.718, 6.6, -5.820), "Lr": (1.720, 9.1, 1.782), "Lda": (-14.925, 11.1, -16.434),
    "Ldr": (0.200, 216, 0.434), "Lv": (-0.0883, 12.8, -0.097), "Np": (-0.621, 9.4, -0.665),
    "Nr": (-0.722, 3.4, -0.712), "Nda": (-0.427, 58.9, -0.428), "Ndr": (-2.828, 2.4, -2.824),
    "Nv": (0.0092, 19.0, 0.0084), "Yp": (-0.297, 27.7, -0.278), "Yr": (1.415, 2.5, 1.410),
    "Yda": (-0.514, 72.9, -0.447), "Ydr": (2.688, 3.7, 2.657), "Yv": (-0.180, 1.5, -0.180),
}
PUBLISHED_COST = 2.146e-12
TOL_REL = 0.02  # acceptance line 2: within 2 % ...
TOL_SIGMA = 0.2  # ... or 0.2 published σ, whichever is larger
K_NOMINAL = 3.0  # every derivative within 3 CRB σ of the nominal value
TOL_LINEAR = 1e-3  # linear (analytic) vs nonlinear (finite-difference) filter error within 0.1 %
K_OEM_BIAS = 3.0  # output error is biased: Lp off nominal by more than 3 σ
TOL_COST = 2e-3  # published cost given to 4 digits


def _run(method: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)  # correlations among biases are reported, not tested here
        return estimate(load_case(CASE), method)


@pytest.fixture(scope="module")
def fem():
    from tests.conftest import require_shared

    verify_sha256(require_shared("flight_test/dhc2_lat_turbulence/y13aus_da1.asc"), SHA256)
    return _run("fem")


@pytest.fixture(scope="module")
def fem_linear(fem):
    return _run("fem-linear")


def test_sha256_of_the_data(shared_file) -> None:
    verify_sha256(shared_file("flight_test/dhc2_lat_turbulence/y13aus_da1.asc"), SHA256)


def test_fem_converges_to_published_cost(fem) -> None:
    assert fem.converged, fem.stop_reason
    assert fem.cost == pytest.approx(PUBLISHED_COST, rel=TOL_COST)


@pytest.mark.parametrize("name", list(PUBLISHED))
def test_fem_matches_published(fem, name: str) -> None:
    est, sd_pct, _ = PUBLISHED[name]
    tol = max(TOL_REL * abs(est), TOL_SIGMA * sd_pct / 100 * abs(est))
    assert fem.value(name) == pytest.approx(est, abs=tol)


@pytest.mark.parametrize("name", list(PUBLISHED))
def test_fem_within_3_sigma_of_nominal(fem, name: str) -> None:
    nominal = PUBLISHED[name][2]
    assert abs(fem.value(name) - nominal) < K_NOMINAL * fem.sigma(name)


def test_linear_fem_agrees_with_nonlinear(fem, fem_linear) -> None:
    assert fem_linear.converged, fem_linear.stop_reason
    assert fem_linear.free_names == fem.free_names
    for name in fem.free_names:
        assert fem_linear.value(name) == pytest.approx(fem.value(name), rel=TOL_LINEAR), name
        assert fem_linear.sigma(name) == pytest.approx(fem.sigma(name), rel=10 * TOL_LINEAR), name


def test_oem_is_biased_on_lp(fem) -> None:
    oem = _run("oem")
    assert oem.converged, oem.stop_reason
    nominal = PUBLISHED["Lp"][2]
    assert abs(oem.value("Lp") - nominal) > K_OEM_BIAS * oem.sigma("Lp")
    assert abs(fem.value("Lp") - nominal) < abs(oem.value("Lp") - nominal)
