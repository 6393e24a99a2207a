"""Residual analysis on the DHC-2 data in turbulence (issue 8, acceptance 1, second half): the filter-error
innovations pass the Ljung-Box whiteness test on every output, the output-error residuals (turbulence not
modelled) fail it on every output; the coloured-residual bounds of output error exceed the plain ones."""

from __future__ import annotations

import pytest

from toolkit.cases import estimate, load_case
from toolkit.errors import ToolkitWarning
from toolkit.estimation.validation import validate
from toolkit.paths import project_root

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "dhc2_lat.toml"
DERIVATIVES = ("Lp", "Lr", "Lda", "Ldr", "Lv", "Np", "Nr", "Nda", "Ndr", "Nv", "Yp", "Yr", "Yda", "Ydr", "Yv")
TRIM = {"V": 44.0}  # m/s, the order of the DHC-2 test speed; only the completion's v̇ row uses it (no test on it)


@pytest.fixture(scope="module")
def case():
    from tests.conftest import require_shared

    require_shared("flight_test/dhc2_lat_turbulence/y13aus_da1.asc")
    return load_case(CASE)


@pytest.fixture(scope="module")
def fem(case):
    with pytest.warns(ToolkitWarning, match="correlation"):  # bias pairs (bx_p, by_pdot), as in test_est_dhc2
        res = estimate(case, "fem-linear")
    return res, validate(res, case.problem, trim=TRIM)


@pytest.fixture(scope="module")
def oem(case):
    with pytest.warns(ToolkitWarning):
        res = estimate(case, "oem")
    return res, validate(res, case.problem, trim=TRIM)


def test_filter_error_innovations_are_white(fem) -> None:
    rep = fem[1]
    assert [w.output for w in rep.whiteness] == ["pdot", "rdot", "ay", "p", "r"]
    assert rep.white, [(w.output, w.p_value) for w in rep.whiteness]


def test_output_error_residuals_are_not_white(oem) -> None:
    rep = oem[1]
    assert not rep.white
    assert not any(w.white for w in rep.whiteness), [(w.output, w.p_value) for w in rep.whiteness]


def test_coloured_residuals_inflate_the_output_error_bounds(oem) -> None:
    b = oem[1].bounds
    ratio = dict(zip(b.names, b.ratio, strict=True))
    assert all(ratio[n] > 1.0 for n in DERIVATIVES), ratio


def test_lateral_modes_of_the_completed_model(fem) -> None:
    modes = {m.name: m for m in fem[1].modes}
    assert set(modes) == {"dutch_roll", "roll", "spiral"}
    assert modes["roll"].eigenvalue.real < 0 and abs(modes["roll"].eigenvalue) > abs(modes["spiral"].eigenvalue)
    assert modes["dutch_roll"].eigenvalue.imag > 0
    # the roll root of the completed model lies near Lp (roll subsidence approximation, Etkin & Reid Ch. 6)
    assert modes["roll"].eigenvalue.real == pytest.approx(fem[0].value("Lp"), rel=0.1)


def test_sign_table_flags_the_dhc2_aileron_convention(fem) -> None:
    """The reference data use the book's aileron sign (positive for left roll): Lda < 0 is flagged by name."""
    assert fem[1].wrong_signs == ("Lda",)
