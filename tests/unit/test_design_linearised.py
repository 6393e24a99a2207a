"""Linearisation of a model structure about a reference point (toolkit.design.linearised): analytic Jacobians,
the affine-in-θ check, dropped parameters, and the study's lon_nonlinear structure at a trim-like point."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from toolkit.design.linearised import linearise
from toolkit.errors import InputError
from toolkit.estimation import Model, pack, unpack
from toolkit.estimation.riccati import linearise as fd_linearise

# Central differences of smooth functions at step 1e-5: truncation ~1e-10, rounding ~1e-11 (relative).
JAC_RTOL = 1e-7


def _toy(f_extra: str = "") -> Model:
    """ẋ0 = a sin x0 + x1, ẋ1 = b x1² + c u + d (+ e (x0 − 0.3)² when asked); y = (x0, a x0 u)."""

    def f(t, x, u, th):
        x0, x1 = unpack(x)
        (u0,) = unpack(u)
        a, b, c, d, e = unpack(th)
        extra = {"": 0.0, "square": a * a * x1, "curvature": e * (x0 - 0.3) * (x0 - 0.3)}[f_extra]
        return pack(a * np.sin(x0) + x1 + extra, b * x1 * x1 + c * u0 + d)

    def g(t, x, u, th):
        x0, _ = unpack(x)
        (u0,) = unpack(u)
        a, *_ = unpack(th)
        return pack(x0, a * x0 * u0)

    return Model("toy", ("x0", "x1"), ("u0",), ("y0", "y1"), ("a", "b", "c", "d", "e"), f, g)


X_R, U_R = np.array([0.3, -0.7]), np.array([0.2])
THETA_R = {"a": 1.5, "b": -0.4, "c": 2.0, "d": 0.1, "e": 0.0}


def test_matrices_equal_the_analytic_jacobians_for_any_parameter_vector() -> None:
    lin = linearise(_toy(), X_R, U_R, THETA_R)
    assert lin.dropped == ("e",)  # e does not appear in the model at all
    assert lin.model.parameters == ("a", "b", "c", "d")
    rng = np.random.default_rng(3)
    for _ in range(3):
        a, b, c, d = rng.normal(size=4)
        A, B, C, D, bx, by = lin.model.linear.matrices(np.array([a, b, c, d]))
        x0, x1 = X_R
        np.testing.assert_allclose(A, [[a * np.cos(x0), 1.0], [0.0, 2 * b * x1]], rtol=JAC_RTOL, atol=1e-9)
        np.testing.assert_allclose(B, [[0.0], [c]], rtol=JAC_RTOL, atol=1e-9)
        np.testing.assert_allclose(C, [[1.0, 0.0], [a * U_R[0], 0.0]], rtol=JAC_RTOL, atol=1e-9)
        np.testing.assert_allclose(D, [[0.0], [a * x0]], rtol=JAC_RTOL, atol=1e-9)
        # at the reference point the linear model reproduces f and g exactly (bx, by carry the offsets)
        th = np.array([a, b, c, d, 0.0])
        np.testing.assert_allclose(lin.model.f(0, X_R, U_R, th[:4]), _toy().f(0, X_R, U_R, th), rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(lin.model.g(0, X_R, U_R, th[:4]), _toy().g(0, X_R, U_R, th), rtol=1e-9,
                                   atol=1e-9)
        assert bx.shape == (2, 1) and by.shape == (2, 1)


def test_a_parameter_entering_non_affinely_is_named_and_can_be_held() -> None:
    with pytest.raises(InputError, match=r"not affine in a\b"):
        linearise(_toy("square"), X_R, U_R, THETA_R)
    lin = linearise(_toy("square"), X_R, U_R, THETA_R, held=("a",))
    assert "a" not in lin.model.parameters and lin.held == {"a": 1.5}
    A = lin.model.linear.matrices(np.array([-0.4, 2.0, 0.1]))[0]  # b, c, d
    np.testing.assert_allclose(A[0], [1.5 * np.cos(0.3), 1.0 + 1.5**2], rtol=JAC_RTOL)


def test_a_curvature_term_about_the_reference_drops_out() -> None:
    lin = linearise(_toy("curvature"), X_R, U_R, {**THETA_R, "e": 2.0})
    assert lin.dropped == ("e",)


def test_unknown_or_missing_names_are_errors() -> None:
    with pytest.raises(InputError, match="held parameter"):
        linearise(_toy(), X_R, U_R, THETA_R, held=("zz",))
    with pytest.raises(InputError, match="no reference value for e"):
        linearise(_toy(), X_R, U_R, {k: v for k, v in THETA_R.items() if k != "e"})


def _trainer_like_trim() -> SimpleNamespace:
    """Round numbers of the trainer's cruise trim (mass, inertia, geometry, density; no JSBSim needed)."""
    return SimpleNamespace(mass_kg=2.6, inertia_kgm2={"Iyy": 0.25, "Ixx": 0.2, "Izz": 0.4, "Ixz": 0.0},
                           state={"V": 17.9, "alpha": 0.054, "theta": 0.054, "q": 0.0},
                           geometry={"S_m2": 0.5, "cbar_m": 0.27, "b_m": 1.9}, rho_kgm3=1.21,
                           controls={"de": -0.02}, thrust_N=4.6)


def test_lon_nonlinear_linearised_matches_its_finite_difference_jacobian() -> None:
    """The study's lon structure with CLα̇, Cmα̇ held: affine in the rest; A and C equal the central-difference
    Jacobians of the nonlinear model (the filter error's own linearisation) at other parameter values."""
    from toolkit.study.structures import GENERIC_START, LonNonlinear

    trim = _trainer_like_trim()
    st = LonNonlinear(trim, SimpleNamespace(aircraft="trainer"), ("V", "alpha", "theta", "q", "ax", "az", "de")).build()
    x_r = [17.9, 0.054, 0.054, 0.0]
    u_r = [-0.02, 4.6]
    lin = linearise(st.model, x_r, u_r, GENERIC_START, held=("CLadot", "Cmadot"))
    assert lin.dropped == ("CDalpha2",)  # zero slope at the trim α by construction
    other = {**GENERIC_START, "CLalpha": 5.1, "Cmq": -14.0, "Cmalpha": -0.5, "CD0": 0.05}
    th_full = np.array([[other[n] for n in st.model.parameters]])
    A_fd, C_fd = fd_linearise(st.model, np.array([x_r]), np.array(u_r), th_full, 0.0, 1e-6)
    A, _, C, _, _, _ = lin.model.linear.matrices(np.array([other[n] for n in lin.model.parameters]))
    np.testing.assert_allclose(A, A_fd[0], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(C, C_fd[0], rtol=1e-5, atol=1e-7)
