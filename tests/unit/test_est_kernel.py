"""Compiled filter kernels (toolkit.estimation.accel.kernel, trace, parallel): same numbers as the numpy loop."""

from __future__ import annotations

import math
import os
import warnings
from typing import Any

import numpy as np
import pytest

from toolkit.estimation.accel import jit, kernel, parallel
from toolkit.estimation.accel.trace import Graph, P, T, U, UntraceableError, X, trace
from toolkit.estimation.model import Model, pack, unpack
from toolkit.estimation.models.hfb320 import model as hfb320
from toolkit.estimation.simulate import filter_pass, simulate_outputs

# Kernel vs numpy loop over a few hundred RK4 steps: both are IEEE double in the same order; only sin/cos may
# differ by an ulp between libm and numpy, amplified by the filter dynamics to well below this.
AGREE_RTOL = 1e-11
SAME_ESTIMATE_SIGMAS = 1e-4  # kernel vs numpy estimates: a negligible fraction of the Cramér-Rao σ
HFB_START = np.array([5.67516e-3, 7.72612e-3, 6.74256e-1, -3.18267e-1, 2.60317e-1, 5.37576, 4.98218e-2,
                      1.89182e-2, -4.98586e-1, -25.8439, -9.90687e-1])  # case file start values


def _hfb_inputs(n: int = 301, dt: float = 0.1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A 3-2-1-1 elevator input at constant thrust, and 'measurements' from a perturbed model with noise."""
    t = np.arange(n) * dt
    de = np.zeros(n)
    for start, width, sign in ((1.0, 0.6, 1), (1.6, 0.4, -1), (2.0, 0.2, 1), (2.2, 0.2, -1)):
        de[(t >= start) & (t < start + width)] = sign * 0.02
    u = np.column_stack([de - 0.05, np.full(n, 12000.0)])
    x0 = np.array([[106.0, 0.11, 0.105, 0.0]])
    rng = np.random.default_rng(7)
    z = simulate_outputs(hfb320(), t, u, x0, (HFB_START * 1.05)[None])[0]
    z = z + rng.normal(scale=1e-3, size=z.shape) * np.abs(z).max(axis=0)
    return t, u, z, x0


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / (np.abs(b).max(axis=(0, 1)) + 1e-300)))


def test_hfb320_is_traced_and_agrees_with_numpy_filter_loop() -> None:
    m = hfb320()
    assert kernel.kernel_for(m) is not None
    t, u, z, x0 = _hfb_inputs()
    rng = np.random.default_rng(3)
    theta = HFB_START * (1.0 + 0.01 * rng.standard_normal((6, HFB_START.size)))
    gain = 1e-3 * rng.standard_normal((6, m.nx, m.ny))
    fast = filter_pass(m, t, u, z, x0, theta, gain)
    with kernel.use_kernels(False):
        ref = filter_pass(m, t, u, z, x0, theta, gain)
        ref1 = filter_pass(m, t, u, z, x0, theta[:1], gain[:1])
    assert fast.shape == ref.shape == (6, t.size, m.ny)
    assert _rel(fast, ref) < AGREE_RTOL
    assert _rel(filter_pass(m, t, u, z, x0, theta[:1], gain[:1]), ref1) < AGREE_RTOL


def test_open_loop_outputs_agree_and_converge_to_the_analytic_solution() -> None:
    """ẋ = −a x + b u, y = (x, ẋ): the kernel's RK4 equals the numpy RK4 and the exact step response."""

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), (uu,), (a, b) = unpack(x), unpack(u), unpack(th)
        return pack(-a * xx + b * uu)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), (uu,), (a, b) = unpack(x), unpack(u), unpack(th)
        return pack(xx, -a * xx + b * uu)

    m = Model("first_order", ("x",), ("u",), ("x", "xdot"), ("a", "b"), f, g)
    assert kernel.kernel_for(m) is not None
    t = np.linspace(0.0, 5.0, 501)
    u = np.ones((t.size, 1))
    th = np.array([[2.0, 3.0]])
    y = simulate_outputs(m, t, u, np.zeros((1, 1)), th)[0]
    with kernel.use_kernels(False):
        ref = simulate_outputs(m, t, u, np.zeros((1, 1)), th)[0]
    np.testing.assert_allclose(y, ref, rtol=AGREE_RTOL, atol=1e-14)
    exact = 1.5 * (1.0 - np.exp(-2.0 * t))
    # RK4 global error ~ (a dt)^4 / 120 relative; with a dt = 0.02 that is ~1e-9
    np.testing.assert_allclose(y[:, 0], exact, atol=1e-9)


def test_perturbation_rows_split_over_two_processes_are_bit_identical(monkeypatch: pytest.MonkeyPatch) -> None:
    if not hasattr(os, "fork"):
        pytest.skip("no os.fork on this platform")
    m = hfb320()
    t, u, z, x0 = _hfb_inputs(201)
    rng = np.random.default_rng(11)
    theta = HFB_START * (1.0 + 0.01 * rng.standard_normal((9, HFB_START.size)))
    gain = 1e-3 * rng.standard_normal((9, m.nx, m.ny))
    monkeypatch.setenv("SYSID_WORKERS", "1")
    with jit.use_jit(False):  # the generated-Python kernels split rows; the numba ones run in one process
        serial = filter_pass(m, t, u, z, x0, theta, gain)
        monkeypatch.setenv("SYSID_WORKERS", "2")
        monkeypatch.setattr(parallel, "workers", lambda: 2)  # also on a 1-core runner
        split = filter_pass(m, t, u, z, x0, theta, gain)
    assert np.array_equal(serial, split)
    assert parallel._worker is not None and parallel._worker.owner == os.getpid()


def test_linear_models_get_a_kernel_from_their_named_entries() -> None:
    """Models from linear_model (matrix products, not traceable) get their sums built from the A, B, C, D,
    bias entries; the filter pass agrees with the numpy matrix loop."""
    from toolkit.estimation.linear import linear_model

    spec = {"A": {"p": ["Lp", "Lr"], "r": ["Np", "-Nr"]}, "B": {"p": ["Lda", 0.5], "r": [0.0, "Ndr"]},
            "C": {"p": [1.0, 0.0], "r": [0.0, 1.0], "ay": ["Yp", "Yr"]}, "D": {"ay": [0.0, "Ydr"]},
            "bx": {"p": "bx_p"}, "by": {"ay": ["by_ay", 0.01]}}
    m = linear_model("lat", ("p", "r"), ("da", "dr"), ("p", "r", "ay"), spec)
    assert kernel.kernel_for(m) is not None
    rng = np.random.default_rng(5)
    t = np.arange(200) * 0.05
    u = np.column_stack([np.sin(t), np.cos(2 * t)]) * 0.05
    z = rng.normal(scale=0.01, size=(t.size, 3))
    theta = rng.normal(scale=0.5, size=(5, len(m.parameters))) - np.eye(5, len(m.parameters))
    gain = 0.05 * rng.standard_normal((5, m.nx, m.ny))
    fast = filter_pass(m, t, u, z, np.zeros((1, 2)), theta, gain)
    with kernel.use_kernels(False):
        ref = filter_pass(m, t, u, z, np.zeros((1, 2)), theta, gain)
    assert _rel(fast, ref) < AGREE_RTOL


def test_untraceable_models_keep_the_numpy_path() -> None:
    def f_branch(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,) = unpack(x)
        return pack(np.where(xx > 0, -th[..., 0] * xx, 0.0))  # data-dependent: not traceable

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        return x

    m = Model("branching", ("x",), ("u",), ("x",), ("a",), f_branch, g)
    assert kernel.kernel_for(m) is None
    t = np.linspace(0.0, 1.0, 11)
    y = simulate_outputs(m, t, np.zeros((11, 1)), np.ones((1, 1)), np.array([[1.0]]))[0]
    np.testing.assert_allclose(y[-1, 0], math.exp(-1.0), rtol=1e-5)  # RK4, dt = 0.1: ~1e-6 relative


def test_float_exceptions_fall_back_to_numpy_inf() -> None:
    """c/x at x = 0 raises ZeroDivisionError on floats; the pass then runs in numpy (inf for a batch of rows, as
    before the kernels; a single row ran on floats there too and raises as it did)."""

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), (c,) = unpack(x), unpack(th)
        return pack(c / xx)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        return x

    m = Model("singular", ("x",), ("u",), ("x",), ("c",), f, g)
    k = kernel.kernel_for(m)
    assert k is not None
    t = np.linspace(0.0, 1.0, 6)
    assert k.filter_outputs(t, np.zeros((6, 1)), None, np.zeros((1, 1)), np.array([[1.0]]), None) is None
    with np.errstate(all="ignore"):
        y = simulate_outputs(m, t, np.zeros((6, 1)), np.zeros((1, 1)), np.array([[1.0], [2.0]]))
    assert y.shape == (2, 6, 1) and not np.all(np.isfinite(y))


def test_trace_shares_subexpressions_and_folds_constants() -> None:
    gr = Graph()
    t, x, u, th = gr.input("t", T), gr.inputs("x", 2, X), gr.inputs("u", 1, U), gr.inputs("p", 1, P)

    def f(t: Any, x: Any, u: Any, th: Any) -> Any:
        a, b = unpack(x)
        return pack(np.sin(a) * 6.0 + th[0] * u[0], np.sin(a) * 1.0 + b * 0.0 + 0.0)

    out = trace(f, gr, t, x, u, th, 2)
    sins = [n for n in gr.nodes if n.op == "sin"]
    assert len(sins) == 1 and out[1].op == "+" and out[1].args[0] is sins[0]  # sin(a)·1 = sin(a), shared
    folded = gr.apply("*", gr.const(2.0), 3.0)
    assert folded.op == "const" and folded.value == 6.0 and folded is gr.const(6.0)  # folded and shared
    assert out[0].dep == X | P | U
    with pytest.raises(UntraceableError):
        trace(lambda t, x, u, th: pack(x[0] if x[0] > 0 else x[1]), gr, t, x, u, th, 1)


HEAVY = ("scipy", "matplotlib", "jinja2", "jsbsim", "pymavlink", "dask", "distributed")


def test_estimate_cli_imports_none_of_the_heavy_packages(shared_file: Any, project_root: Any) -> None:
    """`python -m toolkit estimate` (filter error, Potter's method) loads no scipy, plotting, templating, JSBSim,
    MAVLink or Dask module: they cost start-up time the 1 s target (issue 2, line 6) cannot spare."""
    import subprocess
    import sys

    shared_file("flight_test/hfb320_lon/hfb320_1_10.asc")
    case = project_root / "maneuvers" / "reference" / "hfb320_lon.toml"
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "toolkit", "estimate", str(case), "--method",
                           "fem"], cwd=project_root, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(project_root)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "converged after 12 iterations" in proc.stdout
    log = [ln for ln in proc.stderr.splitlines() if ln.startswith("import time:")]
    loaded = {ln.split("|")[-1].strip().split(".")[0] for ln in log}
    assert "numpy" in loaded and "toolkit" in loaded  # the import log was read
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_filter_error_on_two_maneuvers_is_the_same_with_and_without_kernels() -> None:
    """Truth recovery is the estimators' business; here: two segments of different length (per-maneuver data
    cached and sent to the worker separately, one initial state free) give the same estimates either way."""
    from toolkit.errors import ToolkitWarning
    from toolkit.estimation import FEMOptions, Maneuver, build_problem, filter_error
    from toolkit.estimation.models.hfb320 import PARAMETERS

    m = hfb320()
    t, u, z, x0 = _hfb_inputs(301)
    segs = [Maneuver("a", t[:181], u[:181], z[:181], x0[0]), Maneuver("b", t[:120], u[181:], z[181:], z[181, :4])]
    start = dict(zip(PARAMETERS, HFB_START, strict=True))
    noise = {"V": 0.02, "alpha": 0.002, "theta": {"start": 0.0, "free": False}, "q": 0.002}
    prob = build_problem(m, segs, start, process_noise=noise, x0_free=["V"])
    opt = FEMOptions(max_iterations=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)  # short synthetic record: correlation warnings
        fast = filter_error(prob, opt)
        with kernel.use_kernels(False):
            ref = filter_error(prob, opt)
    # the outputs agree to ~1e-15; forward differences (step 1e-4) and the Gauss-Newton solve amplify that to
    # ~1e-7 relative in the weakly identified F entries of this short record: still 1e-4 of their CRB σ
    assert fast.iterations == ref.iterations
    free = prob.free
    assert np.all(np.abs(fast.values - ref.values)[free] <= SAME_ESTIMATE_SIGMAS * ref.std[free])
    assert fast.cost == pytest.approx(ref.cost, rel=1e-8)


_SCALE_SRC = "def run(rows, _b, _c, scale):\n    return [[x / scale for x in r] for r in rows]\n"


def _scale_job(rows: list[list[float]], scale: float) -> parallel.Remote:
    return parallel.Remote("scale-test", _SCALE_SRC, kernel.namespace, "run", ("scale", scale), (scale,),
                           lambda lo, hi: (rows[lo:hi], None, None))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no os.fork on this platform")
def test_worker_protocol_errors_and_a_dead_worker(monkeypatch: pytest.MonkeyPatch) -> None:
    import signal

    monkeypatch.setattr(parallel, "workers", lambda: 2)
    rows = [[float(i + j) for j in range(3)] for i in range(6)]
    ns = kernel.namespace(_SCALE_SRC)

    def local(scale: float) -> Any:
        return lambda lo, hi: ns["run"](rows[lo:hi], None, None, scale)

    out = parallel.split_rows(local(2.0), 6, 3, (ArithmeticError,), _scale_job(rows, 2.0))
    np.testing.assert_array_equal(out, np.array(rows) / 2.0)
    # a float error in either process: None (the caller's numpy fallback), and the worker still serves
    assert parallel.split_rows(local(0.0), 6, 3, (ArithmeticError,), _scale_job(rows, 0.0)) is None
    w = parallel._worker
    assert w is not None
    os.kill(w.pid, signal.SIGKILL)  # not reaped here: the pool notices the broken pipe and reaps it
    out = parallel.split_rows(local(4.0), 6, 3, (ArithmeticError,), _scale_job(rows, 4.0))  # its rows done here
    np.testing.assert_array_equal(out, np.array(rows) / 4.0)
    out = parallel.split_rows(local(8.0), 6, 3, (ArithmeticError,), _scale_job(rows, 8.0))  # a new worker
    np.testing.assert_array_equal(out, np.array(rows) / 8.0)
    assert parallel._worker is not None and parallel._worker.pid != w.pid


def test_many_states_and_long_sums() -> None:
    """30 states (generated names must not collide: stage inputs vs loop variables) and 30-term sums (deeper
    than the parser's nesting limit allows inlined); the kernel agrees with the numpy matrix loop."""
    from toolkit.estimation.linear import linear_model

    n = 30
    states = [f"s{i}" for i in range(n)]
    spec = {"A": {s: [f"a{i}_{j}" if abs(i - j) < 20 else 0.0 for j in range(n)] for i, s in enumerate(states)},
            "B": {s: [1.0] for s in states}, "C": {"y": [1.0] * n}}
    m = linear_model("big", states, ["u"], ["y"], spec)
    assert kernel.kernel_for(m) is not None
    t = np.arange(40) * 0.01
    theta = np.random.default_rng(0).normal(scale=0.05, size=(2, len(m.parameters)))
    gain = np.full((2, n, 1), 1e-3)
    args = (m, t, np.ones((40, 1)), np.zeros((40, 1)), np.zeros((1, n)), theta, gain)
    fast = filter_pass(*args)
    with kernel.use_kernels(False):
        ref = filter_pass(*args)
    assert _rel(fast, ref) < AGREE_RTOL


def test_time_dependent_model_terms() -> None:
    """Terms in t (precomputed per step at t_k, t_k + Δt/2, t_k + Δt) agree with the numpy loop."""

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (v,), (a,) = unpack(x), unpack(th)
        return pack(-a * v + np.sin(3.0 * t))

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (v,) = unpack(x)
        return pack(v + 0.1 * t, v * np.cos(t))

    m = Model("forced", ("x",), ("u",), ("y", "z"), ("a",), f, g)
    assert kernel.kernel_for(m) is not None
    t = np.linspace(0.0, 3.0, 151)
    z = np.random.default_rng(0).normal(size=(151, 2))
    th = np.array([[0.7], [0.8], [0.9], [1.0], [1.1]])
    runs = (lambda: simulate_outputs(m, t, np.zeros((151, 1)), np.zeros((1, 1)), th),
            lambda: filter_pass(m, t, np.zeros((151, 1)), z, np.zeros((1, 1)), th, np.full((5, 1, 2), 0.05)))
    for run in runs:
        fast = run()
        with kernel.use_kernels(False):
            ref = run()
        assert _rel(fast, ref) < AGREE_RTOL
