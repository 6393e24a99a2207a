"""Excitation-segment detection (issue 7): the doublets of a synthetic export are found where they were put."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.io import export_record, find_segments, format_listing, ingest, read_log, servos_for
from toolkit.io.demo import DOUBLET_HALF_S, doublet_starts, synthetic_record
from toolkit.io.segments import PAD_AFTER_S, PAD_BEFORE_S

RCOU_PERIOD_S = 0.04 + 1e-6  # 25 Hz servo logging: detection edges are quantized to one record (+ float slack)


@pytest.fixture(scope="module")
def log_and_record(tmp_path_factory):
    rec = synthetic_record(duration_s=80.0, rate_hz=50.0, seed=5)
    path = export_record(rec, "dataflash", tmp_path_factory.mktemp("seg") / "seg.bin")
    return read_log(path), rec, path


def test_every_doublet_is_one_segment_with_its_axis(log_and_record) -> None:
    log, rec, _ = log_and_record
    segs = find_segments(log)
    t0, t1 = rec.time[0], rec.time[-1]
    expected = sorted([(s, "elevator") for s in doublet_starts(t0, t1, "de")] +
                      [(s, "aileron") for s in doublet_starts(t0, t1, "da")])
    assert len(segs) == len(expected)
    for seg, (start, axis) in zip(segs, expected, strict=True):
        assert seg.inputs == (axis,)
        assert seg.t0 == pytest.approx(max(t0, start - PAD_BEFORE_S), abs=RCOU_PERIOD_S)
        end = start + 2 * DOUBLET_HALF_S
        assert seg.t1 == pytest.approx(min(log.time_span[1], end + PAD_AFTER_S), abs=RCOU_PERIOD_S)
        assert seg.mode == "MANUAL"
    # peak normalised deviation of the elevator doublet: ±0.06 rad about −0.03 rad through the elevator table
    servo = servos_for("trainer").by_channel()["de"]
    u = servo.normalised(np.round(servo.pwm(np.array([-0.03, 0.03, -0.09]))))
    want = max(abs(u[1] - u[0]), abs(u[2] - u[0]))
    for seg in (s for s in segs if s.inputs == ("elevator",)):
        assert seg.peak["elevator"] == pytest.approx(want, abs=1e-12)


def test_listing_and_segment_pick(log_and_record) -> None:
    log, _, path = log_and_record
    segs = find_segments(log)
    text = format_listing(log, segs)
    assert "IMU[0] 50.0" in text and "RCOU 25.0" in text and f"{segs[1].t0:.3f}" in text
    th = ingest(path, "trainer", segment=2)
    assert th.time[0] >= segs[1].t0 - 0.02 and th.time[-1] <= segs[1].t1 + 1e-9  # 0.02 s: one 50 Hz grid step
    assert np.ptp(th["de"]) > 0.1 or np.ptp(th["da"]) > 0.1  # the doublet: 0.12 rad (de) or 0.16 rad (da) p-p


def test_quiet_log_has_no_segment(shared_file) -> None:
    with pytest.warns(Warning):
        log = read_log(shared_file("logs/ardupilot_plane_test.BIN"))
    assert find_segments(log) == []
    text = format_listing(log, [])
    assert "no excitation segments found" in text
    # servo set-up as in ../shared/data/logs/README.md (SERVO1..4 table)
    assert "1 aileron 1000/1557/2000 r; 2 elevator 1000/1401/2000 r; 3 throttle 1100/1100/1900; " \
           "4 rudder 1100/1200/1900 r" in text


def test_systemid_sweep_is_written_read_and_listed(tmp_path) -> None:
    """A SystemID chirp on the elevator: SIDS/SIDD round trip, SIDD span listed as a segment."""
    rec = synthetic_record(duration_s=30.0, rate_hz=50.0, seed=6)
    t = rec.time
    on = (t >= 20.0) & (t < 30.0)
    f = np.where(on, 0.5 + 0.3 * (t - 20.0), 0.0)  # 0.5 → 3.5 Hz linear chirp
    targ = np.where(on, np.sin(2 * np.pi * (0.5 * (t - 20.0) + 0.15 * (t - 20.0) ** 2)), 0.0)
    rec = rec.with_channels({"sid_targ": targ, "sid_freq": f, "de": -0.03 + 0.04 * targ},
                            {"sid_targ": "-", "sid_freq": "Hz", "de": "rad"}).with_meta(sysid_axis=2)
    path = export_record(rec, "dataflash", tmp_path / "sid.bin")
    log = read_log(path)
    assert log.counts["SIDS"] == 1 and log.counts["SIDD"] == int(on.sum())  # IMU rate = record rate here
    sysid = [s for s in find_segments(log) if s.source == "SystemID"]
    assert len(sysid) == 1
    assert sysid[0].t0 == pytest.approx(20.0) and sysid[0].t1 == pytest.approx(29.98)
    th = ingest(path, "trainer")
    np.testing.assert_allclose(th["sid_targ"], np.interp(th.time, t, targ), atol=2.0**-24)  # float32
    assert np.all(th["sid_freq"][th.time < 19.99] == 0.0)
    assert th.meta["systemid"][0]["Ax"] == 2 and th.meta["systemid"][0]["FSp"] == pytest.approx(f.max(), rel=1e-6)
    # ATT at 10 Hz is ATTITUDE_MED only, under which AP_SystemID writes SIDD every 4th loop
    slow = read_log(export_record(rec, "dataflash", tmp_path / "sid_med.bin", rates={"ATT": 10.0}))
    assert slow.counts["SIDD"] == pytest.approx(on.sum() / 4, abs=1)


def test_trigger_switch_defines_the_segments(tmp_path) -> None:
    """The test card's trigger (RC6 > 1700 µs held during the input) marks the segments when asked for."""
    from toolkit.cli import main
    from toolkit.io import parse_switch

    rec = synthetic_record(duration_s=60.0, rate_hz=50.0, seed=9)
    t = rec.time
    starts = doublet_starts(t[0], t[-1], "de")
    held = np.zeros_like(t, dtype=bool)
    for s in starts:
        held |= (t >= s - 0.2) & (t < s + 2 * DOUBLET_HALF_S + 0.2)
    rec = rec.with_channels({"rcin_6": np.where(held, 1900.0, 1100.0)}, {"rcin_6": "us"})
    path = export_record(rec, "dataflash", tmp_path / "switch.bin")
    log = read_log(path)
    segs = find_segments(log, parse_switch("6:1700"))
    assert len(segs) == len(starts)
    for seg, s in zip(segs, starts, strict=True):
        assert seg.source == "switch RC6" and seg.inputs == ("elevator",)
        assert seg.t0 == pytest.approx(s - 0.2 - PAD_BEFORE_S, abs=RCOU_PERIOD_S)
        assert seg.t1 == pytest.approx(s + 2 * DOUBLET_HALF_S + 0.2 + PAD_AFTER_S, abs=RCOU_PERIOD_S)
    assert len(find_segments(log)) > len(starts)  # the input detector also finds the aileron doublets
    assert find_segments(log, (9, 1700.0)) == []  # an unused channel (logged as 0 µs) triggers nothing
    out = tmp_path / "seg2.npz"
    assert main(["ingest", str(path), "--aircraft", "trainer", "--switch", "RC6:1700", "--segment", "2",
                 "--out", str(out)]) == 0
    from toolkit.timehistory import TimeHistory

    th = TimeHistory.load(out)
    assert th.time[0] == pytest.approx(segs[1].t0, abs=0.021) and th.time[-1] <= segs[1].t1 + 1e-9
    assert main(["ingest", str(path), "--switch", "6-1700", "--list-segments"]) == 2
