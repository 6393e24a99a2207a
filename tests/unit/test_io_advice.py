"""ArduPilot logging advice (toolkit.io.advice): the set-up lines for the briefing and the check of a log's set-up.

Facts tested against: ArduPlane's LOG_BITMASK bits (defines.h MASK_LOG_*: ATTITUDE_FAST 0, ATTITUDE_MED 1, GPS 2,
PM 3, CTUN 4, IMU 7, RC 13, ATTITUDE_FULLRATE 20), SCHED_LOOP_RATE's values, the real ArduPlane 3.8.2 log's
parameters (../shared/data/logs/README.md: LOG_BITMASK 65535, SCHED_LOOP_RATE 50, IMU 45 Hz, ATT 23.6 Hz).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import signal

from toolkit.io import check_logging, export_record, format_listing, logging_advice, logging_parameters, read_log
from toolkit.io.advice import LOG_BITS, log_bitmask, loop_rate_for, lowpass_delay_s, setup_params
from toolkit.io.demo import synthetic_record
from toolkit.study.spec import load_study_spec


def test_bitmask_sets_exactly_the_named_bits() -> None:
    # 1 + 2 + 4 + 8 + 16 + 128 + 8192 + 1048576 (bits 0 1 2 3 4 7 13 20)
    assert log_bitmask() == 1056927
    assert [b for b in range(32) if log_bitmask(("IMU", "RC")) >> b & 1] == [LOG_BITS["IMU"], LOG_BITS["RC"]]


@pytest.mark.parametrize(("rate", "loop"), [(25.0, 50), (50.0, 50), (100.0, 100), (120.0, 200), (400.0, 400),
                                            (1000.0, 400)])
def test_loop_rate_is_the_smallest_setting_at_or_above_the_grid(rate: float, loop: int) -> None:
    assert loop_rate_for(rate) == loop


def test_lowpass_delay_is_the_butterworth_group_delay() -> None:
    # analytic: 2nd-order Butterworth H(s) = ωc²/(s² + √2 ωc s + ωc²) has group delay √2/ωc at ω → 0
    fc = 20.0
    b, a = signal.butter(2, 2 * np.pi * fc, analog=True)
    w = np.array([2 * np.pi * 0.01])
    phase = np.unwrap(np.angle(signal.freqs(b, a, worN=np.concatenate([w, 1.001 * w]))[1]))
    tau = -(phase[1] - phase[0]) / (0.001 * w[0])
    assert lowpass_delay_s(fc) == pytest.approx(tau, rel=1e-4)  # finite-difference slope at 0.01 Hz


def test_trainer_advice_follows_the_study(project_root) -> None:
    spec = load_study_spec(project_root / "maneuvers" / "trainer.toml")
    par = logging_parameters(spec)
    assert par["SCHED_LOOP_RATE"] == loop_rate_for(spec.sensor_rate_hz) == 100
    lines = logging_advice(spec)
    text = "\n".join(lines)
    assert f"LOG_BITMASK = {log_bitmask()}" in text and "SCHED_LOOP_RATE = 100" in text
    assert "25 Hz" in text and "40 ms" in text  # the servo-logging limit and what it does to a step
    assert "β" in text  # the study has a lateral model
    assert "SID_AXIS" not in text  # no frequency sweep in the trainer study
    lat_only = dataclasses.replace(spec, models=tuple(m for m in spec.models if m.structure.startswith("lat")))
    assert len(logging_advice(lat_only)) == len(lines) - 1  # the longitudinal (pitot, α) line goes
    card = logging_advice(spec, compact=True)
    assert len(card) == 2 and f"LOG_BITMASK {log_bitmask()}" in card[0] and "SCHED_LOOP_RATE 100" in card[0]
    sweep = dataclasses.replace(spec, maneuvers=(dataclasses.replace(spec.maneuvers[0], design="sweep"),))
    assert "SID_AXIS" in "\n".join(logging_advice(sweep))


def test_real_log_set_up_is_checked(shared_file) -> None:
    with pytest.warns(Warning):  # the fixture log ends inside a record
        log = read_log(shared_file("logs/ardupilot_plane_test.BIN"))
    found = check_logging(log, rate_hz=100.0)
    # 65535 = bits 0-15: all but ATTITUDE_FULLRATE; loop 50 Hz; IMU 45 Hz; ATT 23.6 Hz vs IMU 45 Hz
    assert found[0].startswith("LOG_BITMASK = 65535 lacks ATTITUDE_FULLRATE (bit 20)")
    assert any("SCHED_LOOP_RATE = 50 Hz" in f for f in found)
    assert any(f.startswith("IMU logged at 45.") for f in found)
    assert any(f.startswith("ATT logged at 23.6 Hz") for f in found)
    assert not any(f.startswith("RCOU") for f in found)  # 23.5 Hz is ArduPlane's 25 Hz with scheduler jitter
    assert len(found) == 4
    assert len(check_logging(log, rate_hz=40.0)) == 2  # a 40 Hz grid: only the bitmask and ATT remain
    assert check_logging(log, rate_hz=100.0, measured=False) == found[:2]  # the parameters only
    text = format_listing(log, [])  # --list-segments shows the parameter checks at its 50 Hz advice rate
    assert f"set-up: {found[0]}" in text and "set-up: SCHED_LOOP_RATE" not in text
    assert log.summary()["logging_setup"] == [found[0]]  # and the --json listing carries them


def test_export_states_the_set_up_of_its_rates(tmp_path) -> None:
    rec = synthetic_record(duration_s=10.0, rate_hz=100.0, seed=5)
    fast = {"IMU": 100.0, "ATT": 100.0}
    log = read_log(export_record(rec, "dataflash", tmp_path / "fast.bin", rates=fast))
    assert log.params["LOG_BITMASK"] == setup_params(fast)["LOG_BITMASK"]
    assert int(log.params["LOG_BITMASK"]) >> LOG_BITS["ATTITUDE_FULLRATE"] & 1
    assert log.params["SCHED_LOOP_RATE"] == 100
    assert check_logging(log, rate_hz=100.0) == []
    default = read_log(export_record(rec, "dataflash", tmp_path / "default.bin"))  # IMU 50, ATT 25 Hz
    assert default.params["SCHED_LOOP_RATE"] == 50
    assert not int(default.params["LOG_BITMASK"]) >> LOG_BITS["ATTITUDE_FULLRATE"] & 1
    assert len(check_logging(default, rate_hz=100.0)) == 4
