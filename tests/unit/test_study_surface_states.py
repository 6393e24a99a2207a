"""The noisy surface reading as a measurement (``toolkit.study.surface_states``; docs/inputs.md, "The aileron reading
as a measurement").

The augmented model against the plain one (the surface state equal to the input: the same f and g, the chain of
derivatives, the reading as the last output), on ``lat_gust`` of the trainer spec and on random batches; and the
errors-in-variables case it exists for, on a one-state roll model ṗ = Lp·p + Lδa·δa whose answer is known: an
aileron doublet behind a first-order servo read with white noise of 10 % of its amplitude, where the filter error
with the reading as its input attenuates Lδa by 13 % and with the reading as a measurement recovers the truth.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from toolkit.estimation import FEMOptions, Maneuver, Model, build_problem, filter_error, pack, unpack, validation
from toolkit.study import surface_states
from toolkit.study.estimate import estimate
from toolkit.study.registry import Structure
from toolkit.study.spec import load_study_spec
from toolkit.study.structures import LatGust

ROOT = Path(__file__).resolve().parents[2]
# Rounding level of double-precision model evaluations compared with each other.
ROUND_TOL = 1e-12
# Synthetic roll case: truth, record and noise (module docstring).
LP, LDA = -10.0, 150.0
DT, T_END, SUB, SERVO_TAU = 0.01, 20.0, 10, 0.03
DOUBLET, READ_STD, F_P, P_STD = 0.015, 0.0015, 0.02, 0.002
SEEDS = range(6)
# Truth recovery: |mean − truth| within 3 standard errors of the mean (mean CRB/√n), the common k of the suite.
K_SIGMA = 3.0
# The plain filter error's attenuation on this case: −13 % measured over 8 seeds (σ_emp 1 %); at least −8 %.
PLAIN_ATTENUATION = -0.08


def _trim() -> SimpleNamespace:
    return SimpleNamespace(state={"V": 17.9, "beta": 0.0, "alpha": 0.05, "theta": 0.05, "h": 100.0},
                           inertia_kgm2={"Ixx": 0.27, "Iyy": 0.37, "Izz": 0.60, "Ixz": 0.0},
                           geometry={"b_m": 1.575}, controls={"da": 0.0, "dr": 0.0})



@pytest.fixture(autouse=True)
def _sensed_aileron(monkeypatch: pytest.MonkeyPatch) -> None:
    """These tests are of the option (structures.SENSED_SURFACES, not the default since session 14): the aileron
    read as a measurement, no smoother."""
    from toolkit.study import structures

    monkeypatch.setattr(structures, "SENSED_SURFACES", ("da",))
    monkeypatch.setattr(structures, "SMOOTHED_SURFACES", ())

def _lat_gust(turbulence: str = "light") -> object:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    return LatGust(_trim(), dataclasses.replace(spec, turbulence_level=turbulence).scenario()).build()


@pytest.mark.parametrize("turbulence", ["light", "none"])
def test_lat_gust_reads_the_fti_aileron_as_a_measurement(turbulence: str) -> None:
    s = _lat_gust(turbulence)
    assert s.sensed == ("da",)  # the fti suite's aileron potentiometer is noisy; the smoother is gone
    assert s.fem_options["formulation"] == "exact"


@pytest.mark.parametrize("order", [1, 2, 3])
def test_augmented_lat_gust_is_the_plain_model_where_the_surface_state_is_the_input(order: int) -> None:
    m = _lat_gust().model
    a = surface_states.augment_model(m, ("da",), order)
    assert a.states == (*m.states, *surface_states.surface_state_names("da", order))
    assert a.outputs == (*m.outputs, "da") and a.inputs == m.inputs
    assert surface_states.sensed_inputs(a) == ("da",) and surface_states.sensed_inputs(m) == ()
    rng = np.random.default_rng(3)
    B = 50
    x = rng.normal(0.0, [0.5, 0.3, 0.2, 0.05, 0.05][:m.nx], (B, m.nx))
    u = np.array([[0.01, -0.02, 17.9, 0.01, 0.1, 0.05, 0.05]])
    th = np.tile(np.array([float(v) for v in np.linspace(-2.0, 2.0, len(m.parameters))]), (B, 1))
    chain = rng.normal(0.0, 0.03, (B, order))
    xa = np.column_stack([x, chain])
    ua = np.repeat(u, B, axis=0)
    ua[:, 0] = chain[:, 0]  # the plain model fed the surface state as its input
    fa, ga = a.f(0.0, xa, u, th), a.g(0.0, xa, u, th)
    assert np.allclose(fa[:, :m.nx], m.f(0.0, x, ua, th), rtol=ROUND_TOL, atol=ROUND_TOL)
    assert np.allclose(ga[:, :m.ny], m.g(0.0, x, ua, th), rtol=ROUND_TOL, atol=ROUND_TOL)
    assert np.array_equal(fa[:, m.nx:], np.column_stack([chain[:, 1:], np.zeros(B)]))  # ḋ_k = d_k+1, last 0
    assert np.array_equal(ga[:, m.ny], chain[:, 0])  # the reading measures the surface
    # one sample (the time loops' layout) as the batch; the segment: the reading appended to the outputs
    seg = Maneuver("m", np.arange(4) * DT, np.arange(28.0).reshape(4, 7), np.zeros((4, m.ny)), np.zeros(m.nx))
    aug = surface_states.like(a, [seg])[0]
    assert aug.z.shape == (4, m.ny + 1) and np.array_equal(aug.z[:, -1], seg.u[:, 0])
    assert np.array_equal(aug.x0, np.r_[np.zeros(m.nx), seg.u[0, 0], np.zeros(order - 1)])
    assert np.allclose(a.f(0.0, xa[0], u[0], th[0]), fa[0], rtol=ROUND_TOL, atol=ROUND_TOL)


def _roll_model() -> Model:
    def f(t: object, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        (p,), (da,), (lp, lda) = unpack(x), unpack(u), unpack(th)
        return pack(lp * p + lda * da)

    def g(t: object, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        return pack(unpack(x)[0])
    return Model("roll", ("p",), ("da",), ("p",), ("Lp", "Lda"), f, g)


def _roll_flight(seed: int) -> Maneuver:
    """Euler at DT/SUB: a doublet (1 s) behind the servo, every 10 s; white process noise on ṗ; p and δa sampled
    at DT with their noise."""
    rng = np.random.default_rng(seed)
    n = round(T_END / DT) + 1
    h = DT / SUB
    tf = np.arange((n - 1) * SUB + 1) * h
    phase = tf % 10.0
    cmd = DOUBLET * (((phase > 1.0) & (phase < 1.5)).astype(float) - ((phase >= 1.5) & (phase < 2.0)))
    da, p = np.zeros_like(tf), np.zeros_like(tf)
    w = rng.standard_normal(tf.size) * F_P / np.sqrt(h)
    for k in range(1, tf.size):
        da[k] = da[k - 1] + h / SERVO_TAU * (cmd[k - 1] - da[k - 1])
        p[k] = p[k - 1] + h * (LP * p[k - 1] + LDA * da[k - 1] + w[k - 1])
    z = p[::SUB] + P_STD * rng.standard_normal(n)
    reading = da[::SUB] + READ_STD * rng.standard_normal(n)
    return Maneuver("roll", np.arange(n) * DT, reading[:, None], z[:, None], np.zeros(1))


def _fit(sensed: bool, seed: int) -> tuple[float, float]:
    plain = _roll_model()
    m, mans, noise = plain, [_roll_flight(seed)], {"p": {"start": F_P, "lower": 0.0}}
    if sensed:
        m = surface_states.augment_model(plain, ("da",))
        mans = surface_states.like(m, mans)
        noise = surface_states.process_noise(noise, ("da",))
    res = filter_error(build_problem(m, mans, {"Lp": LP, "Lda": LDA}, process_noise=noise),
                       FEMOptions(max_iterations=30, formulation="exact", riccati="discrete"))
    assert res.converged
    i = res.names.index("Lda")
    return float(res.values[i]), float(res.std[i])


def test_errors_in_variables_the_reading_as_a_measurement_recovers_lda() -> None:
    plain = np.array([_fit(False, s) for s in SEEDS])
    sensed = np.array([_fit(True, s) for s in SEEDS])
    n = len(SEEDS)
    assert plain[:, 0].mean() / LDA - 1.0 < PLAIN_ATTENUATION  # the errors-in-variables bias this removes
    assert abs(sensed[:, 0].mean() - LDA) < K_SIGMA * sensed[:, 1].mean() / np.sqrt(n)


def _sensed_fit(seed: int) -> tuple[Structure, Maneuver, Any]:
    """The roll model as a study structure with δa sensed, and the filter error through ``study.estimate``."""
    s = Structure(_roll_model(), lambda rec, name: np.zeros(1), lambda rec: np.zeros(1),
                  {"p": {"start": F_P, "lower": 0.0}}, {}, fem_options={"formulation": "exact", "riccati": "discrete"},
                  sensed=("da",))
    man = _roll_flight(seed)
    return s, man, estimate(s, [man], {"Lp": LP, "Lda": LDA}, "fem", 30, 1e-4)


def test_estimate_gives_only_the_filter_error_the_augmented_model() -> None:
    s, man, fe = _sensed_fit(0)
    plain = s.model
    assert fe.problem.model.outputs == ("p", "da") and "F_da_rate" in fe.result.names
    seg = fe.problem.maneuvers[0]  # the reading as the second output
    assert np.array_equal(seg.z[:, 1], man.u[:, 0]) and np.array_equal(seg.u, man.u)
    oe = estimate(s, [man], {"Lp": LP, "Lda": LDA}, "oem", 30, 1e-4)
    assert oe.problem.model is plain


def test_the_filter_error_estimate_in_the_plain_layout_validates_on_the_plain_model() -> None:
    s, man, fe = _sensed_fit(1)
    res = surface_states.plain_result(fe.result, s.model)
    prob = surface_states.plain_problem(fe.result, fe.problem, s)
    assert res.names == prob.names and "F_da_rate" not in res.names and "x0_da_pos@roll" not in res.names
    assert res.output_names == ("p",) and res.state_names == ("p",) and np.shape(res.R) == (1,)
    assert all(np.shape(k) == (1, 1) for k in res.K) and res.outputs[0].shape == (man.time.size, 1)
    for n in ("Lp", "Lda", "F_p"):
        assert res.value(n) == fe.result.value(n)
    # the plain entries' information with the chain's estimated beside them: its inverse is the covariance block
    keep = [fe.result.free_names.index(n) for n in res.free_names]
    cov = np.linalg.inv(fe.result.information)[np.ix_(keep, keep)]
    np.testing.assert_allclose(np.linalg.inv(res.information), cov, rtol=1e-8, atol=0)
    rep = validation.validate(res, prob, [man])
    assert {m.mode for m in rep.matches} == {"open-loop", "filter"}
    assert all(m.output_names == ("p",) for m in rep.matches)


def test_a_warm_start_carries_the_chains_process_noise() -> None:
    """A Monte Carlo run starts where the study flight converged (experiment.warm_starts), the chain's F too: it
    started at F_START whatever the study flight had found; an F_-keyed entry names the state as a plain one does."""
    from toolkit.study.experiment import warm_starts

    s, _, fe = _sensed_fit(0)
    warm = {n: float(v) for n, v, f in zip(fe.result.names, fe.result.values, fe.result.free, strict=True) if f}
    assert "F_da_rate" in warm and "F_da_pos" not in warm  # order 2: the position's noise is held at 0
    _, noise = warm_starts(s, SimpleNamespace(prediction={}), warm)
    assert noise["da_rate"] == {"start": warm["F_da_rate"], "lower": 0.0} and noise["p"]["start"] == warm["F_p"]
    table = surface_states.process_noise(noise, s.sensed)
    assert table["da_rate"]["start"] == warm["F_da_rate"] and table["da_pos"] == {"start": 0.0, "free": False}
    keyed = surface_states.process_noise({"F_da_rate": 2.5}, s.sensed)
    assert keyed["F_da_rate"] == 2.5 and "da_rate" not in keyed


def test_lat_gust_with_the_rts_alternative_takes_the_smoothed_reading_as_its_input(monkeypatch: Any) -> None:
    """``structures.RTS_SURFACES`` (the measured alternative, docs/inputs.md): the aileron a plain input again, its
    reading about the trim smoothed once by ``irw_smoother.rts_smooth`` with the suite's σ."""
    from toolkit.study import structures
    from toolkit.study.irw_smoother import rts_smooth
    from toolkit.timehistory import TimeHistory

    monkeypatch.setattr(structures, "RTS_SURFACES", ("da",))
    s = _lat_gust()
    assert s.sensed == ()
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    sigma = spec.scenario().noise_std["da"]
    t = np.arange(801) * 0.01
    rng = np.random.default_rng(5)
    da = 0.02 * np.sin(2.0 * np.pi * 1.3 * t) + rng.normal(0.0, sigma, t.size)
    rec = SimpleNamespace(aligned=TimeHistory(t, {"da": da}, {"da": "rad"}, {}), maneuver="m")
    dt = float(np.median(np.diff(t)))  # the record's grid, as the structure reads it
    assert np.array_equal(s.channel(rec, "da"), rts_smooth(da, dt, sigma)[0])
    assert np.std(s.channel(rec, "da") - 0.02 * np.sin(2.0 * np.pi * 1.3 * t)) < 0.8 * sigma
