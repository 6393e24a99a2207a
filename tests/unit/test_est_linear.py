"""Linear models from named entries and the analytic sensitivities of the linear filter error."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolkit.errors import SpecError
from toolkit.estimation import FEMOptions, Maneuver, build_problem, linear_model
from toolkit.estimation.fem_linear import LinearFilterError
from toolkit.estimation.simulate import simulate_outputs

SPEC = {
    "A": {"w": ["Zw", ["Zq", 40.0]], "q": ["Mw", "Mq"]},
    "B": {"w": ["Zde"], "q": ["Mde"]},
    "C": {"az": ["Zw", "Zq"], "w": [1, 0], "q": [0, 1]},
    "D": {"az": ["Zde"]},
    "by": {"az": "baz"},
}
TRUE = {"Zw": -1.2, "Zq": -1.5, "Zde": -4.0, "Mw": -0.05, "Mq": -2.5, "Mde": -12.0, "baz": 0.01}
TOL_FD = 2e-4  # analytic vs central-difference sensitivities (difference error ~ step², rounding ~ 1e-9/step)


def _model():
    return linear_model("sp", ["w", "q"], ["de"], ["az", "w", "q"], SPEC)


def test_matrices_from_named_entries() -> None:
    m = _model()
    theta = np.array([TRUE[n] for n in m.parameters])
    A, B, C, D, bx, by = m.linear.matrices(theta)
    np.testing.assert_allclose(bx[:, 0], [0, 0])
    np.testing.assert_allclose(A, [[-1.2, 40.0 - 1.5], [-0.05, -2.5]])
    np.testing.assert_allclose(B, [[-4.0], [-12.0]])
    np.testing.assert_allclose(C, [[-1.2, -1.5], [1, 0], [0, 1]])
    np.testing.assert_allclose(D, [[-4.0], [0], [0]])
    np.testing.assert_allclose(by[:, 0], [0.01, 0, 0])
    x, u = np.array([0.3, -0.02]), np.array([0.05])
    np.testing.assert_allclose(m.f(0.0, x, u, theta), A @ x + B @ u)
    np.testing.assert_allclose(m.g(0.0, x, u, theta), C @ x + D @ u + by[:, 0])


def test_unknown_row_and_bad_entry_are_named() -> None:
    with pytest.raises(SpecError, match=r"model\.A: row 'x'"):
        linear_model("bad", ["w"], ["de"], ["w"], {"A": {"x": ["Zw"]}})
    with pytest.raises(SpecError, match=r"model\.B\.w: expected 1 entries"):
        linear_model("bad", ["w"], ["de"], ["w"], {"B": {"w": ["Zde", "Zx"]}})


def _problem(seed: int = 1):
    m = _model()
    t = np.arange(200) * 0.05
    u = np.where((t > 1) & (t < 2), 0.05, 0.0)[:, None] - np.where((t > 2) & (t < 3), 0.05, 0.0)[:, None]
    theta = np.array([TRUE[n] for n in m.parameters])
    y = simulate_outputs(m, t, u, np.zeros((1, 2)), theta[None])[0]
    rng = np.random.default_rng(seed)
    z = y + rng.normal(size=y.shape) * np.array([0.05, 0.01, 0.002])
    man = Maneuver("m", t, u, z, [0.0, 0.0])
    start = {n: {"start": TRUE[n] * 1.1, "free": n != "Zq"} for n in m.parameters}
    return build_problem(m, [man], start, process_noise={"w": 0.05, "q": 0.01})


def _smooth_cubic_problem():
    """``_problem`` on a smooth input under the cubic rule: its mid-step inputs leave the chord (a doublet's do not:
    the limited cubic gives the linear rule's values next to steps), so the parabola block's τ² term is exercised."""
    from toolkit.estimation.input_rule import midpoints

    p = _problem()
    m = p.maneuvers[0]
    u = 0.05 * np.sin(2.0 * m.time)[:, None]
    cubic = replace(m, u=u, input_rule="cubic")
    assert np.max(np.abs(cubic.u_mid - midpoints(u))) > 1e-6
    return replace(p, maneuvers=(cubic,))


@pytest.mark.parametrize("cubic", [False, True])
def test_analytic_sensitivities_match_finite_differences(cubic: bool) -> None:
    p = _smooth_cubic_problem() if cubic else _problem()
    fe = LinearFilterError(p, FEMOptions())
    values = p.values
    RI = 1.0 / fe.evaluate(values, None).R
    ev = fe.evaluate(values, RI)
    S, grad_kc = fe.sensitivities(values, ev, RI, 0)
    for col, i in enumerate(p.free_index):
        h = 1e-6 * max(abs(values[i]), 1e-3)
        vp, vm = values.copy(), values.copy()
        vp[i] += h
        vm[i] -= h
        yp = fe.evaluate(vp, RI).Y[0]
        ym = fe.evaluate(vm, RI).Y[0]
        fd = (yp - ym) / (2 * h)
        scale = np.abs(fd).max() + 1e-12
        assert np.abs(S[:, :, col] - fd).max() < TOL_FD * scale, p.names[i]
    # ∂diag(KC)/∂θ against differences of the gain
    for col, i in enumerate(p.free_index):
        h = 1e-6 * max(abs(values[i]), 1e-3)
        vp, vm = values.copy(), values.copy()
        vp[i] += h
        vm[i] -= h
        kcp = np.einsum("ij,ji->i", *[a[0] for a in fe.gains(vp[None], RI, 0)])
        kcm = np.einsum("ij,ji->i", *[a[0] for a in fe.gains(vm[None], RI, 0)])
        fd = (kcp - kcm) / (2 * h)
        assert np.abs(grad_kc[:, col] - fd).max() < TOL_FD * (np.abs(fd).max() + 1e-9), p.names[i]


def test_linear_rk4_recursion_equals_the_generic_rk4_loop() -> None:
    """simulate_states' matrix form of RK4 for linear models reproduces the generic RK4 step to rounding."""
    from toolkit.estimation.simulate import _states_one

    p = _problem()
    m0 = p.maneuvers[0]
    rows = np.repeat(p.values[None], 3, 0)
    rows[1, 0] *= 1.05
    rows[2, 3] *= 0.9
    theta, _, x0 = p.split(rows, 0)
    x0 = x0 + np.array([0.3, -0.01])
    for m in (m0, replace(m0, input_rule="cubic")):  # either rule's mid-step inputs (toolkit.estimation.input_rule)
        fast = simulate_outputs(p.model, m.time, m.u, x0, theta, m.u_mid)
        slow = np.array([p.model.g(0.0, _states_one(p.model, m.time, m.u, x0[i], theta[i], m.dt, m.u_mid), m.u,
                                   theta[i]) for i in range(3)])
        np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-14)
