"""numba kernels (toolkit.estimation.accel.jit): the numpy path's numbers on the published cases and the study's
structures, for the constant-gain filter pass, the open-loop simulation of output error and the EKF of fem_ekf; the
on-disk cache: a fresh process loads, never recompiles, and two processes writing one kernel leave one file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from toolkit.estimation.accel import jit, kernel
from toolkit.estimation.fem_ekf import ekf_pass
from toolkit.estimation.model import Model
from toolkit.estimation.problem import Maneuver
from toolkit.estimation.simulate import filter_pass, simulate_outputs

ROOT = Path(__file__).resolve().parents[2]
# numba vs numpy, relative to each output's largest magnitude over the record: both are IEEE double in the same
# order of operations; libm's sin/cos/exp and the summation order of numpy's small matrix products differ in the
# last bit, amplified by the filter dynamics over ~2000 samples to 1e-12 at most (measured: 2e-15 constant gain,
# 6e-11 of the innovations' scale for the EKF on HFB-320). The issue's bound.
AGREE_RTOL = 1e-10
# The EKF's time-mean gain, per state row, is held to this instead: K_k = P_k C_kᵀ B_k⁻¹ is formed from small matrix
# products that numpy hands to OpenBLAS (fused multiply-add) and numba sums without, and (for a model without analytic
# Jacobians, accel.derivative) from central-difference Jacobians (step 1e-5: a last-bit difference of g becomes 1e-11
# of C); measured 1.6e-10 on lon_gust with central differences, <= 1e-12 on the other structures and cases. The gain
# is reported only (it enters no likelihood); the outputs and B_k that the likelihood uses are held to AGREE_RTOL.
GAIN_RTOL = 1e-9
ROWS = 4  # parameter rows per pass (a Gauss-Newton batch in miniature)
CASES = {"hfb320_lon": "flight_test/hfb320_lon/hfb320_1_10.asc",
         "dhc2_lat": "flight_test/dhc2_lat_turbulence/y13aus_da1.asc",
         "unstable_ac": "flight_test/unstable_ac_sim/unStabAC_sim.asc"}
STRUCTURES = (("lon_gust", "longitudinal", "wings_level"), ("lat_gust", "lateral", ""),
              ("lon_nonlinear", "longitudinal", "wings_level"), ("lat_linear", "lateral", ""))



def _rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.nanmax(np.abs(b), axis=tuple(range(b.ndim - 1))) + 1e-300
    return float(np.nanmax(np.abs(a - b) / scale))


def _rel_cov(a: np.ndarray, b: np.ndarray) -> float:
    """Covariances (..., ny, ny): the error of entry ij relative to sqrt(B_ii B_jj), its scale (an off-diagonal
    entry near zero carries the rounding of the diagonal ones it is formed from)."""
    d = np.sqrt(np.nanmax(np.abs(np.diagonal(b, axis1=-2, axis2=-1)), axis=tuple(range(b.ndim - 2))))
    return float(np.nanmax(np.abs(a - b) / (d[:, None] * d[None, :] + 1e-300)))


def _rows(theta: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return theta * (1.0 + 0.01 * rng.standard_normal((ROWS, theta.size)))


def _compare(model: Model, m: Maneuver, theta: np.ndarray, seed: int) -> None:
    """Filter pass (with a gain), open-loop outputs and EKF: numba against numpy on the same rows."""
    rng = np.random.default_rng(seed)
    th = _rows(theta, rng)
    zs = np.std(m.z, axis=0) + 1e-6
    xs = np.std(np.atleast_2d(m.x0), axis=0) + 1e-3
    gain = 1e-3 * rng.standard_normal((ROWS, model.nx, model.ny)) * xs[None, :, None] / zs[None, None, :]
    F = np.full((ROWS, model.nx), 1e-3)
    F[:, 0] = 0.0  # a state without process noise (the kernel's Qd skips it; lon_gust has noise on 2 of 7)
    sigma = np.broadcast_to(0.05 * zs, (ROWS, model.ny))
    x0 = np.atleast_2d(m.x0)
    jk = jit.jit_for(model)
    assert jk is not None, f"{model.name} is not traced"
    um = m.u_mid  # the maneuver's input rule: linear on the published cases, the study's cubic on its structures
    with jit.use_jit(True):
        fast = (filter_pass(model, m.time, m.u, m.z, x0, th, gain, um),
                simulate_outputs(model, m.time, m.u, x0, th, um), ekf_pass(model, m.time, m.u, m.z, x0, th, F, sigma,
                                                                           1e-5, um))
    with kernel.use_kernels(False):
        ref = (filter_pass(model, m.time, m.u, m.z, x0, th, gain, um), simulate_outputs(model, m.time, m.u, x0, th, um),
               ekf_pass(model, m.time, m.u, m.z, x0, th, F, sigma, 1e-5, um))
    assert np.all(np.isfinite(ref[0])) and np.all(np.isfinite(ref[1]))
    assert _rel(fast[0], ref[0]) < AGREE_RTOL, "constant-gain filter pass"
    assert _rel(fast[1], ref[1]) < AGREE_RTOL, "open-loop outputs"
    y_ekf, e_ekf, b_ekf, k_ekf = fast[2]
    assert np.array_equal(np.isnan(e_ekf), np.isnan(ref[2][1])), "the same EKF rows fail"
    assert _rel(y_ekf, ref[2][0]) < AGREE_RTOL, "EKF outputs"
    assert _rel_cov(b_ekf, ref[2][2]) < AGREE_RTOL, "EKF innovation covariances"
    # the gain (B, nx, ny) per state row: an entry's error relative to the largest entry of its row, the scale of that
    # state's correction (an entry 1e-4 of its row is a near-cancellation of the P Cᵀ B⁻¹ sum)
    row = np.max(np.abs(ref[2][3]), axis=(0, 2))[None, :, None] + 1e-300
    assert float(np.max(np.abs(k_ekf - ref[2][3]) / row)) < GAIN_RTOL, "EKF mean gain"


@pytest.mark.parametrize("name", CASES)
def test_published_cases_agree_with_the_numpy_path(name: str, shared_file: Any) -> None:
    from toolkit.cases import load_case

    shared_file(CASES[name])
    case = load_case(ROOT / "maneuvers" / "reference" / f"{name}.toml")
    p = case.problem
    theta, _, _ = p.split(p.values, 0)
    _compare(case.model, p.maneuvers[0], theta[0], seed=len(name))


@pytest.fixture(scope="module")
def study_maneuvers() -> dict[str, tuple[Model, Maneuver, np.ndarray]]:
    """One turbulent JSBSim flight per structure (a doublet), measured and cut as the study does."""
    pytest.importorskip("jsbsim")
    from toolkit.design.plants import plant_from_mapping

    out = {}
    for structure, model, other_axes in STRUCTURES:
        given = {"type": "study", "spec": str(ROOT / "maneuvers" / "trainer.toml"), "model": model,
                 "structure": structure, "turbulence": "moderate", "sensors": "fti_white", "integration_hz": 1000.0}
        plant = plant_from_mapping({**given, "other_axes": other_axes} if other_axes else given, 0.01)
        n = 1801
        u = np.zeros((n, len(plant.input_names)))  # a lateral plant takes aileron and rudder: doublet on the first
        u[100:150, 0], u[150:200, 0] = 0.03, -0.03
        rec = plant._fly(u, np.random.SeedSequence(3))
        st = plant._structure(rec.measured.names)
        man = st.segment(rec, plant._trim())
        values = {**dict(st.defaults), **plant.truth()}
        theta = np.array([values.get(p, 0.0) for p in st.model.parameters])
        out[structure] = (st.model, man, theta)
    return out


@pytest.mark.parametrize("structure", [s for s, _, _ in STRUCTURES])
def test_study_structures_agree_with_the_numpy_path(structure: str, study_maneuvers: dict) -> None:
    model, man, theta = study_maneuvers[structure]
    assert man.time.size >= jit.JIT_MIN_SAMPLES  # the study's records take the numba path by default
    assert man.input_rule == "cubic"  # the study's rule between samples (registry.STUDY_INPUT_RULE)
    _compare(model, man, theta, seed=len(structure))


def test_clipped_models_are_traced_and_agree() -> None:
    """np.clip (lat_gust's sideslip) traces; both kernels give numpy's numbers inside and on the bounds."""
    from toolkit.estimation.model import pack, unpack

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), (uu,), (a, b) = unpack(x), unpack(u), unpack(th)
        return pack(-a * np.arcsin(np.clip(xx, -0.5, 0.5)) + b * uu)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (xx,), _, _ = unpack(x), unpack(u), unpack(th)
        return pack(xx, np.clip(xx, -0.5, 0.5))

    m = Model("clipped", ("x",), ("u",), ("x", "xc"), ("a", "b"), f, g)
    t = np.linspace(0.0, 10.0, 1001)
    u = np.sign(np.sin(t))[:, None] * 2.0
    th = np.array([[0.5, 1.0], [0.3, 1.5]])
    with kernel.use_kernels(False):
        ref = simulate_outputs(m, t, u, np.zeros((1, 1)), th)
    assert np.max(np.abs(ref[..., 0])) > 0.5  # the clip is active
    assert kernel.kernel_for(m) is not None and jit.jit_for(m) is not None
    with jit.use_jit(False):
        assert _rel(simulate_outputs(m, t, u, np.zeros((1, 1)), th), ref) < AGREE_RTOL
    with jit.use_jit(True):
        assert _rel(simulate_outputs(m, t, u, np.zeros((1, 1)), th), ref) < AGREE_RTOL


_CHILD = """
import sys, time
import numpy as np
from toolkit.estimation.accel import jit
from tests.unit.test_est_kernel import _hfb_inputs, HFB_START
from toolkit.estimation.models.hfb320 import model
m = model()
k = jit.jit_for(m)
t, u, z, x0 = _hfb_inputs(101)
k.filter_outputs(t, u, z, x0, HFB_START[None], np.full((1, 4, m.ny), 1e-4))
sig = {name: len(v) for name, v in jit.compiled_signatures(k).items()}
stats = k.mod.filter_pass.stats
print(len(stats.cache_hits), len(stats.cache_misses), sig["filter_pass"])
"""


def _child(cache: Path) -> list[int]:
    env = {**os.environ, "SYSID_CACHE": str(cache), "SYSID_JIT": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", _CHILD], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return [int(v) for v in proc.stdout.split()]


def test_a_fresh_process_loads_the_compiled_kernel_from_disk(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    hits, misses, compiled = _child(cache)
    assert (hits, misses, compiled) == (0, 1, 1)  # the first process compiles ...
    files = sorted(p.name for p in (cache / "kernels").glob("k_*.py"))
    assert len(files) == 1
    hits, misses, compiled = _child(cache)
    assert (hits, misses, compiled) == (1, 0, 1)  # ... the next one loads
    assert sorted(p.name for p in (cache / "kernels").glob("k_*.py")) == files


def test_two_writers_of_one_kernel_leave_one_complete_file(tmp_path: Path) -> None:
    path = tmp_path / "kernels" / "k_test.py"
    jit._write_once(path, "x = 1\n")
    stamp = path.stat().st_mtime
    jit._write_once(path, "x = 2\n")  # a second writer finds the file there and leaves it alone
    assert path.read_text() == "x = 1\n" and path.stat().st_mtime == stamp == jit.FILE_STAMP
    assert [p.name for p in path.parent.iterdir()] == ["k_test.py"]  # no temporary file left behind


def test_the_automatic_choice_is_by_record_length() -> None:
    with jit.use_jit(True):
        assert jit.wanted(10)
    with jit.use_jit(False):
        assert not jit.wanted(10**6)
    before = jit._mode
    try:
        jit._mode = "auto"
        assert not jit.wanted(jit.JIT_MIN_SAMPLES - 1) and jit.wanted(jit.JIT_MIN_SAMPLES)
    finally:
        jit._mode = before


def test_a_problem_of_short_segments_takes_the_numba_path_as_a_whole() -> None:
    """Issue 20: the trainer study's segments are 649-1598 samples; estimated jointly they are one problem above
    JIT_MIN_SAMPLES, and ``for_problem`` gives every pass of it the numba kernels (``SYSID_JIT=0`` still rules)."""
    before = jit._mode
    try:
        jit._mode = "auto"
        with jit.for_problem(jit.JIT_MIN_SAMPLES - 1):
            assert not jit.wanted(649)
        with jit.for_problem(jit.JIT_MIN_SAMPLES):
            assert jit.wanted(649)
        assert not jit.wanted(649) and jit._mode == "auto"  # restored after the block
        jit._mode = "0"
        with jit.for_problem(10**6):
            assert not jit.wanted(10**6)
    finally:
        jit._mode = before


def test_the_study_estimates_its_short_segments_on_the_numba_kernels(monkeypatch: pytest.MonkeyPatch) -> None:
    """``study.estimate`` passes the problem's total samples: every pass over two 800-sample segments asks for
    numba (one segment alone is below ``JIT_MIN_SAMPLES``), and after the estimate the automatic choice is back."""
    from toolkit.estimation import linear_model
    from toolkit.study.estimate import estimate
    from toolkit.study.registry import Structure

    model = linear_model("sp", ["w", "q"], ["de"], ["w", "q"], {"A": {"w": ["Zw", 20.0], "q": ["Mw", "Mq"]},
                                                                "B": {"w": ["Zde"], "q": ["Mde"]},
                                                                "C": {"w": [1, 0], "q": [0, 1]}})
    truth = {"Zw": -1.2, "Mw": -0.05, "Mq": -2.5, "Zde": -4.0, "Mde": -12.0}
    n = 800
    assert 2 * n >= jit.JIT_MIN_SAMPLES > n
    rng = np.random.default_rng(20)
    t = 0.01 * np.arange(n)
    segs = []
    for k in range(2):
        u = np.zeros((n, 1))
        u[100 + 50 * k:150 + 50 * k, 0], u[150 + 50 * k:200 + 50 * k, 0] = 0.03, -0.03
        y = simulate_outputs(model, t, u, np.zeros((1, 2)), np.array([truth[p] for p in model.parameters])[None])[0]
        segs.append(Maneuver(f"doublet{k}", t, u, y + 1e-3 * rng.standard_normal(y.shape), [0.0, 0.0]))
    structure = Structure(model=model, channel=lambda rec, name: rec[name], x0=lambda rec: np.zeros(2),
                          process_noise={}, defaults={k: 0.8 * v for k, v in truth.items()})
    asked: list[tuple[int, bool]] = []
    real = jit.wanted
    monkeypatch.setattr(jit, "_mode", "auto")
    monkeypatch.setattr(jit, "wanted", lambda m: asked.append((m, real(m))) or real(m))
    estimate(structure, segs, structure.defaults, "oem", 5, 1e-4)
    assert asked and all(m == n and w for m, w in asked)
    assert not jit.wanted(n)  # outside the estimate: per segment again


def test_a_model_built_again_reuses_its_generated_source() -> None:
    """Issue 20: the study builds its structures anew for every flight; the same model text gets the module source
    derived once (the same string object), a changed constant a source of its own."""
    from toolkit.estimation import linear_model

    def sp(zq: float) -> Model:
        return linear_model("sp", ["w", "q"], ["de"], ["w", "q"],
                            {"A": {"w": ["Zw", zq], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde"], "q": ["Mde"]},
                             "C": {"w": [1, 0], "q": [0, 1]}})

    jit._SOURCES.clear()
    a, b, c = jit.model_source(sp(20.0)), jit.model_source(sp(20.0)), jit.model_source(sp(21.0))
    assert a is b and a != c and len(jit._SOURCES) == 2
    jit._SOURCES.clear()
    assert jit.model_source(sp(20.0)) == a  # derived afresh: the same text
