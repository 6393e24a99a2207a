"""Issue 20, acceptance 5: the sensor layer's parts of the flight's own data system (the ``ardupilot`` suite) —
time-stamp jitter, per-run scale error, the derived sources (inertial flow angles, the propeller thrust model), the
servo commands the study adds to the true record and the servo lag that turns a logged command into the surface."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.errors import InputError, SpecError
from toolkit.sensors import ChannelSensor, SensorSuite, derived, load_suite, measure
from toolkit.simulate.actuator import lag_rate_limited
from toolkit.study.stages import servo_lags, surfaces_from_commands, with_commands
from toolkit.timehistory import TimeHistory

FS = 500.0  # the study's record rate for the trainer (4800 Hz / 9.6 → 500 Hz)
N = 100_000
# σ̂ of 1e5 samples has a 0.22 % 1σ sampling error; 5 % as the sensor-model acceptance line 6 (test_sensors_models)
STAT_REL = 0.05


def _record(chans: dict[str, np.ndarray], fs: float = FS) -> TimeHistory:
    n = next(iter(chans.values())).size
    return TimeHistory(np.arange(n) / fs, chans, {k: "rad" for k in chans})


def test_time_stamp_jitter_moves_each_sample_along_the_signal() -> None:
    slope = 2.0  # rad/s: on a ramp a time error e becomes slope·e
    t = np.arange(N) / FS
    suite = SensorSuite("t", 100.0, {"q": ChannelSensor("q", jitter_s=0.001)})
    out = measure(_record({"q": slope * t}), suite, np.random.default_rng(1))
    err = out["q"] - slope * out.time
    assert err[1:-1].std() == pytest.approx(slope * 0.001, rel=STAT_REL)
    plain = measure(_record({"q": slope * t}), SensorSuite("t", 100.0, {"q": ChannelSensor("q")}),
                    np.random.default_rng(1))
    assert np.array_equal(plain["q"], slope * plain.time)  # no jitter: exact picks


def test_scale_error_is_drawn_once_per_record() -> None:
    suite = SensorSuite("t", 0.0, {"q": ChannelSensor("q", scale_std=0.05)})
    x = np.ones(10)
    scales = [measure(_record({"q": x}), suite, np.random.default_rng(k))["q"] for k in range(2000)]
    assert all(np.ptp(s) == 0 for s in scales)  # one factor per call
    assert np.std([s[0] for s in scales]) == pytest.approx(0.05, rel=0.1)  # 2000 draws: 1.6 % 1σ


def test_inertial_flow_angles_are_the_air_angles_plus_the_wind() -> None:
    u, v, w = np.full(4, 18.0), np.array([0.0, 1.0, -1.0, 0.5]), np.array([1.0, 1.0, 0.0, -2.0])
    calm = {"u": u, "v": v, "w": w, "ug": 0 * u, "vg": 0 * u, "wg": 0 * u}
    rec = _record(calm)
    assert np.allclose(derived(rec, "alpha_inertial"), np.arctan2(w, u), rtol=0, atol=1e-15)
    assert np.allclose(derived(rec, "beta_inertial"), np.arcsin(v / np.sqrt(u**2 + v**2 + w**2)), atol=1e-15)
    gust = _record({**calm, "wg": np.full(4, 0.9), "vg": np.full(4, -0.3)})
    # JSBSim: v_aero = v_inertial − wind, so the inertial flow angle carries the gust back in
    assert np.allclose(derived(gust, "alpha_inertial"), np.arctan2(w + 0.9, u), atol=1e-15)
    with pytest.raises(InputError, match="needs the record channels"):
        derived(_record({"u": u}), "alpha_inertial")


def test_thrust_model_keeps_power_constant_at_constant_throttle() -> None:
    V = np.linspace(17.0, 19.0, 5)
    rec = _record({"thrust": np.full(5, 6.0), "throttle": np.full(5, 0.5), "V": V})
    T = derived(rec, "thrust_model")
    assert T[0] == 6.0 and np.allclose(T * V, 6.0 * V[0], rtol=1e-14)  # T·V = ηP (McCormick Sect. 6.2)
    rec2 = _record({"thrust": np.full(2, 6.0), "throttle": np.array([0.5, 0.6]), "V": np.full(2, 18.0)})
    assert derived(rec2, "thrust_model")[1] == pytest.approx(7.2, rel=1e-14)  # P ∝ throttle


def first_order_lag(t: np.ndarray, u: np.ndarray, tau: float) -> np.ndarray:
    """The servo of the pre-processing (``surfaces_from_commands``): the lag without a rate limit."""
    return lag_rate_limited(u, float(t[1] - t[0]), 1.0 / tau, math.inf)


def test_servo_lag_of_a_held_step_is_exact_at_the_samples() -> None:
    dt, tau = 0.01, 0.04
    t = dt * np.arange(50)
    u = np.where(np.arange(50) >= 10, 1.0, 0.0)
    y = first_order_lag(t, u, tau)
    n = np.arange(50) - 10
    want = np.where(n > 0, 1.0 - np.exp(-np.clip(n, 0, None) * dt / tau), 0.0)
    assert np.allclose(y, want, rtol=0, atol=1e-14)
    assert np.allclose(first_order_lag(t, np.full(50, 0.3), tau), 0.3, atol=1e-15)  # from rest at trim


def test_commands_are_trim_plus_the_held_input() -> None:
    inputs = TimeHistory(np.arange(4) * 0.01, {"de": np.array([0.0, 0.1, 0.1, 0.0]), "da": np.zeros(4),
                                               "dr": np.zeros(4)}, {"de": "rad", "da": "rad", "dr": "rad"})
    true = _record({"de": np.zeros(20), "da": np.full(20, 0.02), "dr": np.zeros(20)})  # 500 Hz: 5 per input
    out = with_commands(true, inputs, {"de": -0.05, "da": 0.0, "dr": 0.0}, held=("da",))
    assert np.allclose(out["de_cmd"][:5], -0.05) and np.allclose(out["de_cmd"][5:15], 0.05)
    assert np.array_equal(out["da_cmd"], true["da"])  # the wings-level hold's command: the surface stands in


def test_ardupilot_suite_logs_the_briefed_rates() -> None:
    s = load_suite("ardupilot")
    rates = {n: c.rate_hz for n, c in s.sensors.items()}
    assert s.rate_hz == 100.0  # SCHED_LOOP_RATE 100: IMU and ATT (FULLRATE) once per loop
    assert all(rates[n] is None for n in ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi"))
    assert rates["de"] == rates["da"] == rates["dr"] == rates["throttle"] == 25.0  # RCOU, update_logging25
    assert rates["V"] == 10.0 and rates["alpha"] == rates["beta"] == 10.0  # ARSP, AOA/SSA
    assert s.sensors["de"].source == "de_cmd" and s.sensors["alpha"].source == "alpha_inertial"
    assert s.thrust == "throttle" and s.sensors["thrust_trim"].source == "thrust_trim"  # no thrust: the engine model
    assert servo_lags("ardupilot") == {"de": 0.04, "da": 0.04, "dr": 0.04}  # trainer.xml: 25 /s
    assert servo_lags("fti") == {}


def test_ardupilot_record_holds_rcou_at_25_hz_and_reconstructs_the_surface() -> None:
    t = np.arange(5 * int(FS)) / FS
    cmd = np.where((t >= 1.013) & (t < 2.0), 0.05, 0.0)  # a step between two RCOU samples
    pos = first_order_lag(t, cmd, 0.04)
    z = np.zeros_like(t)
    rec = TimeHistory(t, {"de": pos, "de_cmd": cmd, "da": z, "da_cmd": z, "dr": z, "dr_cmd": z},
                      {k: "rad" for k in ("de", "de_cmd", "da", "da_cmd", "dr", "dr_cmd")})
    suite = SensorSuite("rc", 100.0, {"de": ChannelSensor("de", source="de_cmd", rate_hz=25.0, servo_lag_s=0.04)})
    out = measure(rec, suite, np.random.default_rng(0))
    steps = np.flatnonzero(np.diff(out["de"]))
    assert out.time[steps[0] + 1] == pytest.approx(1.04)  # logged at the next 25 Hz sample, 27 ms late
    surf = surfaces_from_commands(out, {"de": 0.04})["de"]
    true_on_grid = np.interp(out.time, t, pos)
    assert np.max(np.abs(surf - true_on_grid)) > 0.3 * 0.05  # the 25 Hz log misplaces the step
    assert math.isclose(surf[-1], 0.0, abs_tol=1e-6) and np.max(surf) == pytest.approx(0.05, rel=1e-3)


def test_a_suite_with_a_base_states_only_its_changes(tmp_path) -> None:
    base, vanes = load_suite("ardupilot"), load_suite("ardupilot_vanes")
    assert vanes.name == "ardupilot_vanes" and vanes.rate_hz == base.rate_hz
    changed = {n for n in base.sensors if vanes.sensors[n] != base.sensors[n]}
    assert changed == {"alpha", "beta"} and vanes.sensors["beta"].source == "beta"
    both = load_suite("ardupilot_vanes_fastlog")  # a base of a base
    assert both.sensors["alpha"] == vanes.sensors["alpha"] and both.sensors["de"].rate_hz == 100.0
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "no_such_suite"\n')
    with pytest.raises(SpecError, match="is not another suite"):
        load_suite(bad)


def test_a_surface_flown_behind_the_rehearsal_actuator_is_reconstructed_through_it() -> None:
    from toolkit.simulate.actuator import Actuator
    from toolkit.study.stages import servo_model

    act = Actuator(20.2, math.radians(60.0))
    meta = {**act.to_dict(), "surfaces": ["da", "dr"]}
    lags, limits = servo_model({"de": 0.04, "da": 0.04, "dr": 0.04}, meta)
    assert lags == {"de": 0.04, "da": 1 / 20.2, "dr": 1 / 20.2} and limits == pytest.approx(
        {"da": math.radians(60.0), "dr": math.radians(60.0)})
    assert servo_model({"de": 0.04}, None) == ({"de": 0.04}, {})
    dt = 0.01
    t = dt * np.arange(100)
    cmd = np.where(t >= 0.2, math.radians(5.0), 0.0)
    rec = TimeHistory(t, {"da": cmd}, {"da": "rad"})
    surf = surfaces_from_commands(rec, lags, limits)["da"]
    assert np.array_equal(surf, act.respond(cmd, dt))  # the surface the rehearsal flew, sample for sample
    assert np.max(np.diff(surf)) <= math.radians(60.0) * dt * (1 + 1e-12)  # the rate limit binds on a 5° step
    assert surfaces_from_commands(rec, lags, limits).meta["servo_rate_limit_rad_s"] == limits
