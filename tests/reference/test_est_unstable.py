"""Simulated unstable aircraft, short period: book Table 9.1 filter-error and output-error rows.

Reference: Jategaonkar, Flight Vehicle System Identification, 2nd ed., AIAA 2015, Table 9.1 (as stored in
chapter09/eig_uAC_ID.m; shared README flight_test/unstable_ac_sim/README.md).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from toolkit.cases import estimate as _estimate
from toolkit.cases import load_case
from toolkit.errors import ToolkitWarning
from toolkit.paths import project_root, verify_sha256

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "unstable_ac.toml"
SHA256 = "368a5c361b2aefca20b644fb5d782173f5244e0b165e8397c62dca0602757045"
FEM_ROW = {"Zw": -1.42780, "Mw": 0.217171, "Mq": -3.71967}  # filter error, Ch. 5, tc 8
OEM_ROW = {"Zw": -1.30856, "Mw": 0.0521602, "Mq": -1.92771}  # output error, Ch. 4, tc 8 (fails: stable model)
TRUE = {"Zw": -1.4249, "Mw": 0.2163, "Mq": -3.7067}
U0 = 44.5695  # m/s, README
TOL = 5e-3  # acceptance line 3: within 0.5 %
TOL_EIG = 5e-3  # eigenvalues of the estimated model vs those derived in the README (3 digits printed)


def estimate(case, method: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)  # (Zw, Mde) correlation is reported, not tested here
        return _estimate(case, method)


@pytest.fixture(scope="module")
def case():
    from tests.conftest import require_shared

    verify_sha256(require_shared("flight_test/unstable_ac_sim/unStabAC_sim.asc"), SHA256)
    return load_case(CASE)


def test_sha256_of_the_data(shared_file) -> None:
    verify_sha256(shared_file("flight_test/unstable_ac_sim/unStabAC_sim.asc"), SHA256)


@pytest.mark.parametrize("method", ["fem", "fem-linear"])
def test_filter_error_row(case, method: str) -> None:
    res = estimate(case, method)
    assert res.converged, res.stop_reason
    assert res.value("Zq") == -1.4768 and not res.free[res.names.index("Zq")]
    for name, ref in FEM_ROW.items():
        assert res.value(name) == pytest.approx(ref, rel=TOL), name
    a = np.array([[res.value("Zw"), U0 + res.value("Zq")], [res.value("Mw"), res.value("Mq")]])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(a).real), [-5.840, 0.693], rtol=TOL_EIG)


def test_output_error_row(case) -> None:
    res = estimate(case, "oem")
    assert res.converged, res.stop_reason
    for name, ref in OEM_ROW.items():
        assert res.value(name) == pytest.approx(ref, rel=TOL), name
    a = np.array([[res.value("Zw"), U0 + res.value("Zq")], [res.value("Mw"), res.value("Mq")]])
    assert np.all(np.linalg.eigvals(a).real < 0)  # the textbook failure: a stable model of an unstable aircraft


def test_equation_error_recovers_true_zw(case) -> None:
    """Least squares on the measured states: Zw to the 4 digits of the simulation (Table 9.1 LS rows)."""
    res = estimate(case, "eem")
    assert res.value("Zw") == pytest.approx(TRUE["Zw"], rel=1e-4)


def test_potter_and_care_give_the_same_filter_error_estimates(case) -> None:
    """The Riccati solver is interchangeable (CARE with the weight R·Δt): identical estimates to rounding."""
    potter = estimate(case, "fem")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)
        care = _estimate(case, "fem", riccati="care")
    np.testing.assert_allclose(care.values, potter.values, rtol=1e-7)
