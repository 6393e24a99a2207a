"""Round trip export → ingest of a synthetic record (issue 7): every channel equals the original within the
logging quantization at the instants the log holds it, for DataFlash and tlog; pymavlink reads our files.

Quantization bounds (each half a logged step, from the message formats in toolkit/io/dfwrite.py, tlog.py):
"""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.io import export_record, ingest, read_log, servos_for
from toolkit.io.demo import synthetic_record
from toolkit.units import DEG, G0

CENTIDEG = 0.005 * DEG  # ATT/XKF1 angles are int16/uint16 centidegrees: half a step
F32 = 2.0**-24  # float32 relative rounding (half an ulp)
PWM_HALF_US = 0.5  # RCOU is uint16 µs
ATT_ANGLE_SUM = 3 * CENTIDEG  # α, β rotate the EKF velocity with three quantized Euler angles
V_MAX = 20.0  # m/s, above the record's airspeed: turns angle bounds into velocity bounds
WIND = (3.0, -2.0, 0.0)  # m/s NED, whole centimetres: XKF2 stores it exactly


@pytest.fixture(scope="module")
def record():
    return synthetic_record(duration_s=40.0, rate_hz=50.0, seed=3, wind_ned_mps=WIND)


@pytest.fixture(scope="module")
def exported(record, tmp_path_factory):
    d = tmp_path_factory.mktemp("rt")
    return export_record(record, "dataflash", d / "sim.bin"), export_record(record, "tlog", d / "sim.tlog")


def _at(th, ref, times):
    """Values of th and of the reference record at ``times`` (both must hold those instants to 1 µs)."""
    ti = np.round(th.time * 1e6).astype(np.int64)
    tr = np.round(ref.time * 1e6).astype(np.int64)
    tq = np.round(np.asarray(times) * 1e6).astype(np.int64)
    tq = tq[np.isin(tq, ti) & np.isin(tq, tr)]
    return np.searchsorted(ti, tq), np.searchsorted(tr, tq)


def _bounds(ref, servos) -> dict[str, np.ndarray | float]:
    cal = servos.by_channel()
    return {
        "p": F32 * np.abs(ref["p"]) + 1e-12, "q": F32 * np.abs(ref["q"]) + 1e-12, "r": F32 * np.abs(ref["r"]) + 1e-12,
        "ax": F32 * np.abs(ref["ax"]) + 1e-12, "ay": F32 * np.abs(ref["ay"]) + 1e-12,
        "az": F32 * np.abs(ref["az"]) + 1e-12,
        "phi": CENTIDEG, "theta": CENTIDEG, "psi": CENTIDEG,
        "V": 4 * F32 * ref["V"],  # EAS and E2T, each float32, and their product
        "h": F32 * 8.0 + 1e-9,  # BARO.Alt float32 of |h − origin| < 8 m; ORGN.Alt exact (whole cm)
        "alpha": ATT_ANGLE_SUM, "beta": ATT_ANGLE_SUM,
        "de": PWM_HALF_US * cal["de"].quantum(), "da": PWM_HALF_US * cal["da"].quantum(),
        "dr": PWM_HALF_US * cal["dr"].quantum(), "throttle": PWM_HALF_US * cal["throttle"].quantum(),
    }


def _err(name: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a - b
    return np.abs(np.angle(np.exp(1j * d))) if name == "psi" else np.abs(d)


def test_dataflash_round_trip_within_quantization(record, exported) -> None:
    th = ingest(exported[0], "trainer")
    log = read_log(exported[0])
    bounds = _bounds(record, servos_for("trainer"))
    streams = {"p": "IMU[0]", "q": "IMU[0]", "r": "IMU[0]", "ax": "IMU[0]", "ay": "IMU[0]", "az": "IMU[0]",
               "phi": "ATT", "theta": "ATT", "psi": "ATT", "V": "ARSP[0]", "h": "BARO[0]", "alpha": "XKF1[0]",
               "beta": "XKF1[0]", "de": "RCOU", "da": "RCOU", "dr": "RCOU", "throttle": "RCOU"}
    for name, sname in streams.items():
        i, j = _at(th, record, log.streams[sname].time)
        assert i.size >= 0.9 * log.streams[sname].n, f"{name}: too few common instants"
        b = bounds[name]
        b = b[j] if isinstance(b, np.ndarray) else b
        err = _err(name, th[name][i], record[name][j])
        assert np.all(err <= b), f"{name}: max error {err.max():.3g} above quantization {np.max(b):.3g}"
    # derived channels agree with their definitions
    u, w = th["u"], th["w"]
    np.testing.assert_allclose(th["alpha"], np.arctan2(w, u))
    i, j = _at(th, record, log.streams["XKF1[0]"].time)
    assert np.max(np.abs(th["u"][i] - record["V"][j] * np.cos(record["alpha"][j]) * np.cos(record["beta"][j]))) \
        <= V_MAX * ATT_ANGLE_SUM + 1e-4  # + float32 velocity rounding
    assert th.meta["sources"]["V"].endswith("CTUN.E2T")


def test_tlog_round_trip_within_telemetry_quantization(record, exported) -> None:
    th = ingest(exported[1], "trainer")
    i, j = _at(th, record, th.time)
    assert i.size == th.n  # 10 Hz telemetry grid: every instant is a record sample
    tol = {"p": 0.5e-3, "q": 0.5e-3, "r": 0.5e-3,  # SCALED_IMU gyro in mrad/s
           "ax": 0.5e-3 * G0, "ay": 0.5e-3 * G0, "az": 0.5e-3 * G0,  # accelerations in mG
           "phi": 1e-6, "theta": 1e-6, "psi": 1e-6,  # ATTITUDE float32 rad
           "h": 0.5e-3,  # GLOBAL_POSITION_INT alt in mm
           "V": 1e-5,  # VFR_HUD float32 EAS × EAS2TAS from float32 hPa
           "alpha": 0.005 / 15.0 * 2, "beta": 0.005 / 15.0 * 2,  # vx, vy, vz in cm/s over V > 15 m/s, two terms
           "de": 0.5 * servos_for("trainer").by_channel()["de"].quantum()}
    for name, b in tol.items():
        err = _err(name, th[name][i], record[name][j])
        assert err.max() <= b, f"{name}: max error {err.max():.3g} above {b:.3g}"
    assert th.meta["log_kind"] == "tlog"


def test_pymavlink_reads_the_export_like_a_flight_log(exported) -> None:
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(exported[0]))
    counts: dict[str, int] = {}
    while (msg := m.recv_msg()) is not None:
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
    try:
        _check_pymavlink_view(m, counts, exported)
    finally:
        m.close()


def _check_pymavlink_view(m, counts: dict[str, int], exported) -> None:
    log = read_log(exported[0])
    for name in ("IMU", "ATT", "ARSP", "BARO", "GPS", "RCOU", "RCIN", "AETR", "XKF1", "CTUN", "PARM", "MODE"):
        assert counts[name] == log.counts[name], name
    duration = 40.0
    for name, rate in {"IMU": 50, "ATT": 25, "RCOU": 25, "ARSP": 10, "GPS": 5}.items():
        assert counts[name] == rate * duration, name
    imu_fmt = m.formats[m.name_to_id["IMU"]]
    assert imu_fmt.instance_field == "I" and imu_fmt.get_unit("GyrX") == "rad/s"
    assert m.formats[m.name_to_id["GPS"]].get_unit("GMS") == "ms"  # MULT applied to the unit by pymavlink
    assert [fm[0] for fm in m.flightmode_list()][-1] == "MANUAL"
    assert m.param("SERVO2_REVERSED") == 1


def test_export_is_deterministic(record, tmp_path) -> None:
    a = export_record(record, "dataflash", tmp_path / "a.bin").read_bytes()
    b = export_record(record, "dataflash", tmp_path / "b.bin").read_bytes()
    assert a == b


def test_csv_and_mat_exports(record, tmp_path) -> None:
    from scipy.io import loadmat

    from toolkit.timehistory import TimeHistory

    back = TimeHistory.load(export_record(record, "csv", tmp_path / "r.csv"))
    np.testing.assert_array_equal(back["de"], record["de"])
    mat = loadmat(export_record(record, "mat", tmp_path / "r.mat"))
    np.testing.assert_array_equal(mat["q"].ravel(), record["q"])


def test_gusts_go_into_the_ekf_wind_and_alpha_still_reconstructs(record, tmp_path) -> None:
    """With gust channels the exported EKF wind varies; α, β come back within attitude + wind quantization."""
    rng = np.random.default_rng(7)
    n = record.n
    gust = {c: np.convolve(rng.standard_normal(n), np.ones(25) / 5.0, mode="same") for c in ("ug", "vg", "wg")}
    rec = record.with_channels(gust, {c: "m/s" for c in gust})
    path = export_record(rec, "dataflash", tmp_path / "gust.bin")
    log = read_log(path)
    wind = log.streams["XKF2[0]"]
    assert np.ptp(wind.fields["VWN"]) > 1.0  # the gusts are in the logged wind
    th = ingest(path, "trainer")
    i, j = _at(th, rec, log.streams["XKF1[0]"].time)
    wind_q = 0.005 * np.sqrt(2)  # XKF2 VWN/VWE in cm/s, half a step on each horizontal component
    bound = ATT_ANGLE_SUM + wind_q / rec["V"][j].min() + 1e-6
    for name in ("alpha", "beta"):
        err = np.abs(th[name][i] - rec[name][j])
        assert err.max() <= bound, f"{name}: {err.max():.3g} > {bound:.3g}"


def test_aetr_inputs_avoid_the_pwm_quantization(record, exported) -> None:
    """AETR (float demands) through the SERVOn forward map and the calibration: float32 precision, not 1 µs."""
    th = ingest(exported[0], "trainer", input_source="aetr")
    log = read_log(exported[0])
    i, j = _at(th, record, log.streams["AETR"].time)
    cal = servos_for("trainer").by_channel()
    for c in ("de", "da", "dr"):
        err = np.abs(th[c][i] - record[c][j])
        assert err.max() <= 1e-3 * cal[c].quantum(), c  # 4500·u in float32: ~1e-4 µs, far below 1 µs
    np.testing.assert_allclose(th["throttle"][i], record["throttle"][j], atol=1e-6)
    assert th.meta["sources"]["de"].startswith("AETR.Elev")


def test_downsampling_averages_vibration_instead_of_aliasing_it(tmp_path) -> None:
    """IMU at 400 Hz with 150 Hz vibration, ingested at 50 Hz: the one-step average removes it (150 Hz is a
    multiple of 50 Hz, so plain sampling would alias it to a constant offset of up to its full amplitude)."""
    vib_amp, vib_hz = 0.5, 150.0  # rad/s: propeller-vibration-like gyro noise far above the rigid-body band
    rec = synthetic_record(duration_s=20.0, rate_hz=400.0, seed=12)
    clean = rec["q"].copy()
    rec = rec.with_channels({"q": clean + vib_amp * np.sin(2 * np.pi * vib_hz * rec.time + 0.7)}, {"q": "rad/s"})
    path = export_record(rec, "dataflash", tmp_path / "vib.bin", rates={"IMU": 400.0})
    th = ingest(path, "trainer", rate_hz=50.0)
    i = np.searchsorted(np.round(rec.time * 1e6), np.round(th.time * 1e6))
    inner = slice(2, -2)  # away from the ends, where the average sees the held edge value
    smooth_err = np.abs(th["q"][inner] - clean[i][inner]).max()
    # the synthetic q has 5e-3 rad/s white noise on top of its 0.5 Hz motion: averaging 8 samples changes a
    # sample by about that noise level, far below the vibration amplitude that aliasing would leave
    assert smooth_err < 0.05 * vib_amp
    raw = np.abs(rec["q"][i] - clean[i]).max()  # what plain sampling at the grid instants would give
    assert raw > 0.5 * vib_amp
    assert "averaged over one step" in th.meta["resampled"]["method"]


def test_through_log_keeps_the_record_grid_and_channels(record) -> None:
    from toolkit.io import through_log

    fast = dict.fromkeys(("IMU", "ATT", "RCOU", "RCIN", "AETR", "CTUN", "XKF1", "XKF2", "ARSP", "BARO", "AOA",
                          "GPS"), 50.0)  # every message at the record's rate
    back = through_log(record, rates=fast)
    np.testing.assert_array_equal(np.round(back.time * 1e6), np.round(record.time * 1e6))
    assert back.names == record.names and back.meta["seed"] == record.meta["seed"]
    assert back.meta["through_log"]["missing"] == []
    bounds = _bounds(record, servos_for("trainer"))
    for name in ("q", "theta", "V", "alpha", "de"):
        b = bounds[name]
        assert np.all(_err(name, back[name], record[name]) <= b), name
    tl = through_log(record, fmt="tlog")  # 10 Hz telemetry, resampled back to 50 Hz: a coarse copy
    # the grid ends at the last 10 Hz sample (up to 4 record samples early); θ (0.45 rad/s, 0.04 rad) is smooth
    # enough that linear interpolation between 10 Hz samples stays far inside 0.01 rad
    assert tl.n == pytest.approx(record.n, abs=5) and np.abs(tl["theta"] - record["theta"][: tl.n]).max() < 0.01


def test_each_channel_states_the_rate_it_was_logged_at(exported) -> None:
    # default export rates (toolkit/io/dfwrite.py RATES_HZ): IMU 50, ATT/XKF/RCOU/AETR/CTUN 25, ARSP/BARO 10 Hz;
    # a channel takes its slowest source (V = ARSP × CTUN.E2T: 10 Hz; β from XKF1/XKF2 and ATT: 25 Hz)
    rates = ingest(exported[0], "trainer").meta["channel_rates_hz"]
    want = {"p": 50.0, "az": 50.0, "phi": 25.0, "beta": 25.0, "da": 25.0, "V": 10.0, "qbar": 10.0, "h": 10.0}
    assert {k: rates[k] for k in want} == pytest.approx(want, rel=1e-3)
