"""Acceptance line 6: sensor models — noise σ and bias within 5 % of the configuration on 10⁵ samples;
quantization and latency exact; plus the anti-alias filter against its analytic response and the suites."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from toolkit.errors import InputError, SpecError
from toolkit.sensors import (
    ChannelSensor,
    SensorSuite,
    available_suites,
    butter2_coefficients,
    load_suite,
    lowpass,
    measure,
)
from toolkit.timehistory import TimeHistory

N = 100_000  # acceptance line 6
STAT_REL = 0.05  # acceptance line 6; the 1σ sampling error of σ̂ on 1e5 samples is 0.22 %, of the mean 0.3 % σ
FS = 100.0


def _record(x: np.ndarray, name: str = "q", unit: str = "rad/s") -> TimeHistory:
    return TimeHistory(np.arange(x.size) / FS, {name: x}, {name: unit})


def test_noise_and_bias_statistics() -> None:
    truth = np.sin(np.arange(N) / FS)
    suite = SensorSuite("t", 0.0, {"q": ChannelSensor("q", noise_std=0.02, bias=0.01)})
    err = measure(_record(truth), suite, np.random.default_rng(3))["q"] - truth
    assert err.std() == pytest.approx(0.02, rel=STAT_REL)
    assert err.mean() == pytest.approx(0.01, rel=STAT_REL)


def test_scale_factor_and_random_bias() -> None:
    truth = np.linspace(-1, 1, 1000)
    out = measure(_record(truth), SensorSuite("t", 0.0, {"q": ChannelSensor("q", scale=1.02)}), 0)["q"]
    np.testing.assert_allclose(out, 1.02 * truth, rtol=0, atol=1e-15)
    draws = [measure(_record(truth), SensorSuite("t", 0.0, {"q": ChannelSensor("q", bias_std=0.1)}), s)["q"][0]
             - truth[0] for s in range(400)]
    assert np.std(draws) == pytest.approx(0.1, rel=0.15)  # 400 draws: 1σ of σ̂ is 3.5 %


def test_quantization_exact() -> None:
    q = 0.001065
    truth = np.random.default_rng(1).normal(0, 0.3, N)
    out = measure(_record(truth), SensorSuite("t", 0.0, {"q": ChannelSensor("q", quantum=q, noise_std=0.01)}), 2)["q"]
    k = np.round(out / q)
    np.testing.assert_array_equal(out, k * q)  # every value is (bit for bit) an integer multiple of the quantum
    assert np.max(np.abs(out - truth)) > q / 4


def test_latency_exact() -> None:
    truth = np.random.default_rng(4).normal(0, 1, 5000)
    out = measure(_record(truth), SensorSuite("t", 0.0, {"q": ChannelSensor("q", latency_s=0.07)}), 0)["q"]
    np.testing.assert_array_equal(out[7:], truth[:-7])  # 0.07 s = 7 samples at 100 Hz
    np.testing.assert_array_equal(out[:7], np.full(7, truth[0]))
    # a latency between samples interpolates linearly
    out2 = measure(_record(np.arange(100.0)), SensorSuite("t", 0.0, {"q": ChannelSensor("q", latency_s=0.025)}),
                   0)["q"]
    np.testing.assert_allclose(out2[10:], np.arange(100.0)[10:] - 2.5, atol=1e-9)


def test_sample_rate_and_hold() -> None:
    truth = np.arange(1000.0)
    suite = SensorSuite("t", 50.0, {"q": ChannelSensor("q", rate_hz=10.0)}, passthrough=("r",))
    rec = TimeHistory(np.arange(1000) / FS, {"q": truth, "r": -truth}, {"q": "rad/s", "r": "rad/s"})
    out = measure(rec, suite, 0)
    assert out.dt == pytest.approx(0.02)
    np.testing.assert_array_equal(out["r"], -truth[::2])
    np.testing.assert_array_equal(out["q"][:10], [0, 0, 0, 0, 0, 10, 10, 10, 10, 10])  # 10 Hz updates, held


def test_antialias_filter_matches_analytic_response() -> None:
    """2nd-order Butterworth by the bilinear transform without pre-warping: unit DC gain, |H| = 1/√2 where the
    transform maps the digital frequency onto the analog cut-off, (2/Δt)·tan(ωΔt/2) = ωc, and the analog filter's
    low-frequency group delay √2/(2π·fc) (what the pre-processing undoes)."""
    fc = 10.0
    b, a = butter2_coefficients(fc, FS)
    def response(f: float) -> complex:
        z = np.exp(-1j * 2 * math.pi * f / FS * np.arange(3))
        return complex(np.dot(b, z) / np.dot(a, z))
    def gain(f: float) -> float:
        return abs(response(f))
    assert gain(0.0) == pytest.approx(1.0, abs=1e-12)
    assert gain(FS / math.pi * math.atan(math.pi * fc / FS)) == pytest.approx(1 / math.sqrt(2), abs=1e-12)
    df = 1e-3  # Hz: the phase slope at DC
    tau = -np.angle(response(df)) / (2 * math.pi * df)
    assert tau == pytest.approx(math.sqrt(2.0) / (2 * math.pi * fc), rel=1e-6)
    t = np.arange(4000) / FS
    y = lowpass(np.sin(2 * math.pi * 30.0 * t), fc, FS)
    assert np.max(np.abs(y[1000:])) == pytest.approx(gain(30.0), rel=0.01)
    assert np.all(lowpass(np.full(100, 3.0), fc, FS) == pytest.approx(3.0))  # starts at steady state


def test_suites_load_and_apply() -> None:
    assert {"ideal", "hobby", "fti"} <= set(available_suites())
    t = np.arange(2000) / 400.0
    names = ["V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "ax", "ay", "az", "h", "qbar", "de", "da",
             "dr", "throttle"]
    rec = TimeHistory(t, {n: np.sin(t + i) for i, n in enumerate(names)}, {n: "-" for n in names})
    ideal = measure(rec, "ideal", 0)
    assert ideal.equals(rec.with_meta(**ideal.meta))
    for name in ("hobby", "fti"):
        s = load_suite(name)
        out = measure(rec, s, np.random.default_rng(0))
        assert out.dt == pytest.approx(1 / s.rate_hz)
        assert out.meta["sensors"]["name"] == name


def test_bad_suites(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown sensor suite"):
        load_suite("nonesuch")
    bad = tmp_path / "bad.toml"
    bad.write_text("rate_hz = 50\n[channels.q]\nnoise = 0.1\n")
    with pytest.raises(SpecError, match=r"bad\.toml.*noise"):
        load_suite(bad)
    bad.write_text("rate_hz = 50\n[channels.q]\nnoise_std = -1\n")
    with pytest.raises(SpecError, match="noise_std"):
        load_suite(bad)
    with pytest.raises(InputError, match="not in the record"):
        measure(_record(np.zeros(10), "p"), SensorSuite("t", 0.0, {"q": ChannelSensor("q")}), 0)
