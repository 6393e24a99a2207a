"""The input between samples (toolkit.estimation.input_rule): a sine's mid-step error O((ωΔt)⁴) with the cubic rule
against the linear rule's O((ωΔt)²), the propagation's gain, no ringing at steps, the rule carried by maneuvers,
case files, delay shifts and the linear filter error's discretisation, and the numpy paths against the compiled ones
(numba == numpy: tests/unit/test_est_kernel_jit.py, whose study structures carry the study's cubic rule)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolkit.errors import InputError, SpecError
from toolkit.estimation import Maneuver, build_problem, linear_model, with_input_rule
from toolkit.estimation.accel import jit, kernel
from toolkit.estimation.input_rule import CUBIC, LINEAR, midpoints
from toolkit.estimation.simulate import filter_pass, simulate_outputs

DT = 0.01
# The cubic mid-point's gain on a sine, 1 − (3/128)(ωΔt)⁴ + O((ωΔt)⁶) (module docstring): its error bounded by the
# leading term with 5 % for the O((ωΔt)⁶) rest at ωΔt ≤ 0.16 (2.5 Hz at 100 Hz; the next term is (ωΔt)²·0.14 of it)
CUBIC_GAIN = 3.0 / 128.0
SIXTH_ORDER_MARGIN = 1.05
# The linear filter error's exact discretisation against RK4 on the same input: RK4's local truncation (‖A‖Δt)⁵/5! =
# 2e-10 at ‖A‖Δt = 0.03, carried over the lag's memory of 1/(‖A‖Δt) ≈ 33 steps: ≈ 7e-9 of the output's scale
RK4_RTOL = 1e-8
KERNEL_RTOL = 1e-9  # compiled against numpy loop (simulate.VERIFY_RTOL)


def _sine(f_hz: float, n: int = 2001) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = DT * np.arange(n)
    w = 2 * np.pi * f_hz
    return t, np.sin(w * t + 0.3), np.sin(w * (t[:-1] + 0.5 * DT) + 0.3)


@pytest.mark.parametrize("f_hz", [0.5, 1.0, 2.5])
def test_cubic_mid_point_error_is_fourth_order_on_a_sine(f_hz: float) -> None:
    _, u, exact = _sine(f_hz)
    a = 2 * np.pi * f_hz * DT
    inner = slice(1, -1)  # the first and last interval take the 3-point quadratic
    gain = (9 * np.cos(a / 2) - np.cos(1.5 * a)) / 8  # the unlimited cubic's; the limiter only moves it closer
    err = np.max(np.abs(midpoints(u, CUBIC) - exact)[inner])
    assert err <= (1 - gain) * (1 + 1e-9) + 1e-15
    assert 1 - gain <= CUBIC_GAIN * a**4 * SIXTH_ORDER_MARGIN
    # the linear rule: exactly the gain cos(ωΔt/2) on every interval
    assert np.allclose(midpoints(u, LINEAR), np.cos(a / 2) * exact, rtol=0, atol=1e-13)  # time rounding


def test_mid_point_error_orders_from_halving_the_step() -> None:
    """Halving ωΔt divides the cubic rule's error by 16 (within the O((ωΔt)⁶) rest), the linear rule's by 4."""
    errs = {}
    for rule in (LINEAR, CUBIC):
        e = []
        for f in (2.0, 1.0):
            _, u, exact = _sine(f)
            e.append(np.max(np.abs(midpoints(u, rule) - exact)[1:-1]))
        errs[rule] = e[0] / e[1]
    assert errs[LINEAR] == pytest.approx(4.0, rel=0.01)
    assert errs[CUBIC] == pytest.approx(16.0, rel=0.02)


def _lag_model() -> object:
    """ẋ = a x + b u, y = x (a first-order lag, 1.6 Hz corner)."""
    return linear_model("lag", ["x"], ["u"], ["x"], {"A": {"x": ["a"]}, "B": {"x": ["b"]}, "C": {"x": [1.0]}})


def test_propagation_gain_on_a_sine_input() -> None:
    """The RK4 propagation of a lag driven by a 2.5 Hz sine against its exact response: the linear rule's amplitude
    error ≈ (ωΔt)²/12 of the input's share (−0.21 %), the cubic rule's about 100 times smaller."""
    f = 2.5
    t, u, _ = _sine(f, 4001)
    a, b = -10.0, 10.0
    w = 2 * np.pi * f
    resp = b / (1j * w - a) * np.exp(1j * (w * t + 0.3))  # steady state of ẋ = a x + b e^{j(ωt + 0.3)}
    exact = resp.imag
    model = _lag_model()
    m = Maneuver("s", t, u[:, None], exact[:, None], np.array([exact[0]]))
    tail = slice(1000, None)  # the start transient (x0 exact, so small) decays with 0.1 s
    amp = np.sqrt(2 * np.mean(exact[tail] ** 2))
    errs = {}
    for rule in (LINEAR, CUBIC):
        mr = replace(m, input_rule=rule)
        y = simulate_outputs(model, t, mr.u, mr.x0[None], np.array([[a, b]]), mr.u_mid)[0, :, 0]
        errs[rule] = np.sqrt(2 * np.mean((y[tail] - exact[tail]) ** 2)) / amp
    assert errs[LINEAR] == pytest.approx((w * DT) ** 2 / 12, rel=0.25)
    assert errs[CUBIC] < errs[LINEAR] / 100


def test_steps_and_doublets_do_not_ring() -> None:
    u = np.r_[np.zeros(10), np.ones(20), -np.ones(20), np.zeros(10)]
    mid = midpoints(u, CUBIC)
    lo, hi = np.minimum(u[:-1], u[1:]), np.maximum(u[:-1], u[1:])
    assert np.all(mid >= lo) and np.all(mid <= hi)  # every mid value between its two samples
    assert mid[9] == 0.5 and mid[29] == 0.0  # the steps' own intervals: half way
    assert np.all(mid[:9] == 0.0) and np.all(mid[10:29] == 1.0)
    # unlimited, the 4-point cubic would give -1/16 next to a step
    assert (9 * (u[8] + u[9]) - (u[7] + u[10])) / 16 == -1 / 16


def test_rule_on_columns_and_short_records() -> None:
    rng = np.random.default_rng(1)
    u = rng.standard_normal((50, 3))
    both = midpoints(u, CUBIC)
    for j in range(3):
        assert np.array_equal(both[:, j], midpoints(u[:, j], CUBIC))
    two = np.array([[0.0], [1.0]])
    assert np.array_equal(midpoints(two, CUBIC), [[0.5]])
    with pytest.raises(InputError, match="one of"):
        midpoints(u, "spline")


def test_maneuver_carries_the_rule_and_computes_its_mid_inputs_once() -> None:
    t = DT * np.arange(20)
    u = np.sin(t)[:, None]
    m = Maneuver("m", t, u, u, np.zeros(1))
    assert m.input_rule == LINEAR and np.array_equal(m.u_mid, 0.5 * (u[:-1] + u[1:]))
    assert m.u_mid is m.u_mid
    c = replace(m, input_rule=CUBIC)
    assert np.array_equal(c.u_mid, midpoints(u, CUBIC))
    with pytest.raises(InputError, match="input_rule"):
        Maneuver("m", t, u, u, np.zeros(1), "cubic-spline")
    p = build_problem(_lag_model(), [m], {"a": -1.0, "b": 1.0})
    assert all(x.input_rule == CUBIC for x in with_input_rule(p, CUBIC).maneuvers)
    assert with_input_rule(p, LINEAR) is p


def test_delay_shift_takes_the_rule_per_shift() -> None:
    from toolkit.estimation import delays

    t = DT * np.arange(200)
    m = Maneuver("m", t, np.sin(3 * t)[:, None], np.zeros((200, 1)), np.zeros(1), CUBIC)
    p = delays.with_delays(build_problem(_lag_model(), [m], {"a": -1.0, "b": 1.0}), {"u": 0.004})
    seen = []
    delays.per_input(p, p.values[None], 0, lambda sel, u, um: seen.append((u, um)) or np.zeros((sel.size, 1)))
    (u, um), = seen
    assert not np.array_equal(u, m.u)
    assert np.array_equal(um, midpoints(u, CUBIC))


@pytest.mark.parametrize("rule", [LINEAR, CUBIC])
def test_linear_filter_error_discretises_the_rule(rule: str) -> None:
    """fem_linear's exact discretisation (first-order hold, or the parabola through the cubic rule's mid-step input)
    against the RK4 propagation of the same model on the same inputs: the same outputs to RK4's truncation."""
    from toolkit.estimation.fem_linear import LinearFilterError
    from toolkit.estimation.fem_options import FEMOptions

    rng = np.random.default_rng(4)
    t = DT * np.arange(600)
    u = np.cumsum(rng.standard_normal(600)) * 0.05  # a rough input: the rules differ by O(1) of its increments
    m = Maneuver("m", t, u[:, None], np.zeros((600, 1)), np.array([0.2]), rule)
    p = build_problem(_lag_model(), [m], {"a": -3.0, "b": 2.0}, process_noise={"x": 0.01})
    fe = LinearFilterError(p, FEMOptions())
    mt = fe._matrices(p.values, 0)
    _, _, y, _ = fe._pass(mt, np.zeros((1, 1)), 0)
    ref = simulate_outputs(p.model, t, m.u, m.x0[None], np.array([[-3.0, 2.0]]), m.u_mid)[0]
    other = simulate_outputs(p.model, t, m.u, m.x0[None], np.array([[-3.0, 2.0]]),
                             midpoints(m.u, CUBIC if rule == LINEAR else LINEAR))[0]
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(y - ref)) < RK4_RTOL * scale
    assert np.max(np.abs(other - ref)) > 1e-4 * scale  # the other rule is 10⁴ times farther: the rule tells them apart


def test_generated_python_kernel_reads_the_given_mid_inputs() -> None:
    """The generated-Python kernel (accel.kernel) and the numpy loop on the cubic rule's mid-step inputs."""
    from toolkit.estimation.model import pack, unpack

    def f(t: object, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), (uu,), (a, b) = unpack(x), unpack(u), unpack(th)
        return pack(a * np.sin(xx) + b * uu)

    def g(t: object, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), _, _ = unpack(x), unpack(u), unpack(th)
        return pack(xx)

    from toolkit.estimation.model import Model

    model = Model("sin", ("x",), ("u",), ("x",), ("a", "b"), f, g)
    t = DT * np.arange(300)
    u = np.sign(np.sin(4 * t))[:, None]
    um = midpoints(u, CUBIC)
    th = np.array([[-2.0, 1.0], [-2.1, 1.1]])
    z = np.zeros((300, 1))
    gain = np.full((2, 1, 1), 0.01)
    with jit.use_jit(False):
        fast = filter_pass(model, t, u, z, np.zeros((1, 1)), th, gain, um)
    with kernel.use_kernels(False):
        ref = filter_pass(model, t, u, z, np.zeros((1, 1)), th, gain, um)
        lin = filter_pass(model, t, u, z, np.zeros((1, 1)), th, gain)
    assert np.max(np.abs(fast - ref)) <= KERNEL_RTOL * np.max(np.abs(ref))
    assert not np.allclose(ref, lin, rtol=0, atol=1e-9)


def test_case_file_input_rule(tmp_path: Path) -> None:
    from toolkit.cases import load_case

    t = DT * np.arange(100)
    np.savetxt(tmp_path / "d.csv", np.column_stack([t, np.sin(t), np.cos(t)]), delimiter=",",
               header="time,u,x", comments="")
    text = """
[model]
type = "linear"
states = ["x"]
inputs = ["u"]
outputs = ["x"]
[model.A]
x = ["a"]
[model.B]
x = ["b"]
[model.C]
x = [1.0]
[data]
file = "d.csv"
{rule}
[parameters]
a = -1.0
b = 1.0
"""
    (tmp_path / "c.toml").write_text(text.format(rule=""), encoding="utf-8")
    assert load_case(tmp_path / "c.toml").problem.maneuvers[0].input_rule == LINEAR  # a user's file: the textbook's
    (tmp_path / "c.toml").write_text(text.format(rule='input_rule = "cubic"'), encoding="utf-8")
    assert load_case(tmp_path / "c.toml").problem.maneuvers[0].input_rule == CUBIC
    (tmp_path / "c.toml").write_text(text.format(rule='input_rule = "spline"'), encoding="utf-8")
    with pytest.raises(SpecError, match="input_rule"):
        load_case(tmp_path / "c.toml")


def test_study_spec_takes_the_cubic_rule_unless_it_asks(tmp_path: Path) -> None:
    """Study specs: [estimation] input_rule, default "cubic" (registry.STUDY_INPUT_RULE), validated."""
    from toolkit.paths import project_root
    from toolkit.study.registry import STUDY_INPUT_RULE
    from toolkit.study.spec import load_study_spec

    src = project_root() / "maneuvers" / "trainer.toml"
    assert load_study_spec(src).estimation.input_rule == STUDY_INPUT_RULE == CUBIC
    text = src.read_text(encoding="utf-8")
    for rule, ok in (("linear", True), ("spline", False)):
        p = tmp_path / f"{rule}.toml"
        p.write_text(text.replace('start = "eem"\n', f'start = "eem"\ninput_rule = "{rule}"\n', 1), encoding="utf-8")
        if ok:
            assert load_study_spec(p).estimation.input_rule == rule
            # the linear rule (what a spec written before the key ran) hashes as that spec did; the cubic default
            # gives other numbers and another hash
            assert load_study_spec(p).sha256 != load_study_spec(src).sha256
        else:
            with pytest.raises(SpecError, match="input_rule"):
                load_study_spec(p)


def test_result_states_the_rule() -> None:
    from toolkit.estimation import output_error

    t = DT * np.arange(300)
    u = np.sin(5 * t)[:, None]
    model = _lag_model()
    for rule in (LINEAR, CUBIC):
        m = Maneuver("m", t, u, np.zeros((300, 1)), np.zeros(1), rule)
        z = simulate_outputs(model, t, u, m.x0[None], np.array([[-3.0, 2.0]]), m.u_mid)[0]
        res = output_error(build_problem(model, [replace(m, z=z)], {"a": -2.5, "b": 1.5}))
        assert res.settings["input_rule"] == rule
        assert np.allclose([res.value("a"), res.value("b")], [-3.0, 2.0], rtol=1e-6)  # its own rule: exact


def test_spec_hash_leaves_out_the_linear_rule_only() -> None:
    from toolkit.study.spec import _hashed

    est = {"start": "eem", "max_iterations": 30}
    assert _hashed({"estimation": {**est, "input_rule": "linear"}}) == {"estimation": est}
    assert _hashed({"estimation": {**est, "input_rule": "cubic"}}) == {"estimation": {**est, "input_rule": "cubic"}}
