"""The pre-processing's time-skew correction (``toolkit.study.alignment``) against the sensor model's own chain: a
band-limited signal through the fti-like anti-alias filter and latency, sampled, then aligned, comes back as the
unfiltered channel; and ``lon_gust``'s output biases of the inertial sensors."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from toolkit import sensors
from toolkit.study import alignment, catalog, stages
from toolkit.study.alignment import Acquisition
from toolkit.study.lon_gust import LON_GUST_BIASES
from toolkit.study.scenario import Scenario, Turbulence
from toolkit.timehistory import TimeHistory

FS, GRID = 500.0, 100.0  # the comparison's record and sensor rates
# What the exact correction leaves of the chain, measured on the band 0.5-5 Hz: the sensor model's own latency by
# linear interpolation at the record rate (d(1 − d)·(ωΔt)²/2, 0.02 % at 3 Hz for half a 2 ms step) and the filter's
# gain departure 1 − 1/√(1 + x⁴) (0.04 % at 5 Hz): gain within 0.05 %, time within 0.01 ms.
GAIN_TOL, TIME_TOL_S = 5e-4, 1e-5
# The linear-interpolation treatment's gain error on the vane chain (12.5 ms: a quarter of a grid step beyond one):
# d(1 − d)(ωΔt)²/2 = 0.19·0.036/2 ≈ 0.3 % at 3 Hz; measured on the band, it must be above this.
LINEAR_GAIN_ERR = 2e-3


def _measured(latency_s: float, fc: float | None) -> tuple[TimeHistory, np.ndarray]:
    """A 0.5-5 Hz multisine (faded in and out) measured by one sensor channel 'y' beside an ideal one 'u'."""
    t = np.arange(0.0, 20.0, 1.0 / FS)
    phases = np.random.default_rng(1).uniform(0.0, 2 * math.pi, 10)
    x = sum(np.sin(2 * math.pi * f * t + p) for f, p in zip(np.linspace(0.5, 5.0, 10), phases, strict=True))
    x = x * np.minimum(1.0, t / 2.0) * np.minimum(1.0, (20.0 - t) / 2.0)
    rec = TimeHistory(t, {"y": x, "u": x}, {"y": "-", "u": "-"})
    suite = sensors.SensorSuite("t", GRID, {"y": sensors.ChannelSensor("y", latency_s=latency_s, antialias_hz=fc),
                                            "u": sensors.ChannelSensor("u")})
    return sensors.measure(rec, suite, np.random.default_rng(0)), x


def _gain_and_skew(aligned: TimeHistory) -> tuple[float, float]:
    """Relative gain error and time skew [s] of the aligned 'y' against 'u' (least squares on u and u̇)."""
    inner = slice(300, -300)
    u, y = aligned["u"][inner], aligned["y"][inner]
    A = np.column_stack([u, np.gradient(aligned["u"], 1.0 / GRID)[inner]])
    c = np.linalg.lstsq(A, y - u, rcond=None)[0]
    return float(c[0]), float(c[1])


@pytest.mark.parametrize("matched", [True, False])
@pytest.mark.parametrize(("latency", "fc"), [(0.002, 30.0), (0.005, 30.0), (0.0, 20.0), (0.013, None)])
def test_alignment_undoes_the_sensor_chain(latency: float, fc: float | None, matched: bool) -> None:
    """With the phase alone or the matched gains (the unfiltered 'u' then carries |B|: −0.04 % at 5 Hz at most)."""
    meas, _ = _measured(latency, fc)
    gain, skew = _gain_and_skew(alignment.align(meas, {"y": Acquisition(latency, fc)}, matched_gain=matched))
    assert abs(gain) < GAIN_TOL and abs(skew) < TIME_TOL_S


def test_linear_interpolation_of_the_delay_loses_gain() -> None:
    """What the exact phase replaces: the advance by the low-frequency delay with linear interpolation."""
    meas, _ = _measured(0.005, 30.0)
    tau = Acquisition(0.005, 30.0).delay_s
    lin = meas.with_channels({"y": np.interp(meas.time + tau, meas.time, meas["y"])}, {"y": "-"})
    assert _gain_and_skew(lin)[0] < -LINEAR_GAIN_ERR


def test_suite_chains_and_their_delays() -> None:
    chains = stages.channel_delays("fti")
    assert chains["q"] == Acquisition(0.002, 30.0, 0.0) and "de" not in chains and "theta" not in chains
    assert chains["alpha"].delay_s == pytest.approx(0.005 + math.sqrt(2) / (2 * math.pi * 30.0))
    ap = stages.channel_delays("ardupilot")
    assert ap["V"].hold_s == pytest.approx(0.1) and ap["V"].delay_s == pytest.approx(0.05 + 0.05)


def test_held_channel_is_advanced_by_linear_interpolation() -> None:
    t = np.arange(0.0, 1.0, 0.01)
    stair = np.floor(t * 10.0) / 10.0  # a 10 Hz hold on the 100 Hz grid
    th = TimeHistory(t, {"V": stair}, {"V": "m/s"})
    out = alignment.align(th, {"V": Acquisition(0.05, None, 0.1)})
    np.testing.assert_allclose(out["V"], np.interp(t + 0.1, t, stair))
    assert out.meta["time_aligned_s"] == {"V": pytest.approx(0.1)}


def test_matched_gain_filters_the_unfiltered_channels_with_the_suites_gain() -> None:
    meas, _ = _measured(0.0, 30.0)
    chains = {"y": Acquisition(0.0, 30.0)}
    out = stages.align(meas, chains)  # the study's: matched gains
    np.testing.assert_array_equal(out["y"], alignment.align(meas, chains, matched_gain=False)["y"])
    f = np.fft.rfftfreq(2 * meas.n, 1.0 / GRID)
    want = np.abs(alignment.butterworth_response(f, 30.0))
    ext = np.concatenate([meas["u"], meas["u"][::-1]])
    np.testing.assert_allclose(out["u"], np.fft.irfft(np.fft.rfft(ext) * want, ext.size)[: meas.n], atol=1e-12)
    # a surface reconstructed from held servo commands gets the same gain; a held channel none
    held = {"y": Acquisition(0.0, 30.0), "u": Acquisition(0.0, None, 0.04)}
    surf = stages.matched_surfaces(meas, {"u": 0.04}, held)
    np.testing.assert_allclose(surf["u"], out["u"], atol=1e-12)
    np.testing.assert_array_equal(stages.align(meas, held)["u"], np.interp(meas.time + 0.02, meas.time, meas["u"]))
    assert stages.matched_surfaces(meas, {}, held) is meas



def test_a_sensed_surface_reading_keeps_its_white_noise(monkeypatch: pytest.MonkeyPatch) -> None:
    """The reading the filter error takes as a measurement of a surface state (structures.SENSED_SURFACES, an option:
    the aileron) is left without the matched gain, so its noise stays the white noise the measurement model assumes;
    every other unfiltered channel gets the gain."""
    from toolkit.study import structures

    monkeypatch.setattr(structures, "SENSED_SURFACES", ("da",))
    meas, _ = _measured(0.0, 30.0)
    sensed = "da"
    rec = meas.with_channels({sensed: meas["u"]}, {sensed: "rad"})
    chains = {"y": Acquisition(0.0, 30.0)}
    out = stages.align(rec, chains)
    np.testing.assert_array_equal(out[sensed], rec[sensed])
    assert not np.array_equal(out["u"], rec["u"])
    np.testing.assert_array_equal(out["u"], alignment.align(rec, chains)["u"])


def _trim() -> SimpleNamespace:
    return SimpleNamespace(state={"V": 17.9, "beta": 0.0, "alpha": 0.05, "theta": 0.05, "h": 100.0, "u": 17.88,
                                  "w": 0.9}, mass_kg=2.3,
                           inertia_kgm2={"Ixx": 0.27, "Iyy": 0.37, "Izz": 0.60, "Ixz": 0.0},
                           geometry={"b_m": 1.575, "S_m2": 0.54, "cbar_m": 0.3}, rho_kgm3=1.213,
                           controls={"da": 0.0, "dr": 0.0, "de": -0.02}, thrust_N=3.0)


@pytest.mark.parametrize("turbulence", ["none", "light"])
def test_lon_gust_output_biases_shift_q_ax_az_only(turbulence: str) -> None:
    scenario = Scenario("trainer", 100.0, Turbulence.resolve(turbulence, None), "fti")
    s = catalog.build("lon_gust", _trim(), scenario)
    m = s.model
    assert m.parameters[-3:] == LON_GUST_BIASES and all(s.defaults[n] == 0.0 for n in LON_GUST_BIASES)
    th = np.array([s.start_values({})[n] for n in m.parameters])
    x = np.zeros(len(m.states))
    x[:3] = (17.88, 0.9, 0.05)
    u = np.array([-0.02, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    bias = np.array([-5e-4, 0.01, 0.02])
    th_b = th.copy()
    th_b[-3:] = bias
    dy = dict(zip(m.outputs, m.g(0.0, x, u, th_b) - m.g(0.0, x, u, th), strict=True))
    assert [dy[n] for n in ("q", "ax", "az")] == pytest.approx(bias.tolist(), abs=1e-15)
    assert [dy[n] for n in ("V", "alpha", "theta")] == [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(m.f(0.0, x, u, th_b), m.f(0.0, x, u, th))
