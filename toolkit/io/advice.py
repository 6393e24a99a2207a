"""The ArduPilot (ArduPlane 4.x) logging set-up a system-identification flight needs, as briefing lines.

``logging_advice(spec)`` returns the lines for the test card's "Set-up and logging" block;
``logging_parameters(spec)`` the parameter values behind them. Facts used (checked against ArduPlane sources,
../shared/notes/mavlink.md sections 2 and 6):

- IMU is written in ``Plane::ahrs_update`` (a fast task, once per main loop) when LOG_BITMASK has IMU (bit 7);
  ATT once per loop with ATTITUDE_FULLRATE (bit 20), else at 25 Hz (ATTITUDE_FAST, bit 0) or 10 Hz (MED, bit 1).
  The main loop runs at SCHED_LOOP_RATE (50 Hz by default on a plane without VTOL motors).
- RCIN, RCOU and AETR are written in ``Plane::update_logging25`` (RC, bit 13): 25 Hz whatever the loop rate;
  CTUN (bit 4) there too.
- SystemID (``AP_SystemID`` in ArduPlane builds with AP_PLANE_SYSTEMID_ENABLED; started from an RCx_OPTION
  switch; SID_AXIS 10-12 add the chirp at the roll/pitch/yaw actuators) writes SIDD every loop when
  ATTITUDE_FAST and ATTITUDE_MED are both set, every 2nd loop with FAST only, every 4th with MED only.
- The batch sampler (INS_LOG_BAT_*) writes ISBH/ISBD bursts of raw IMU samples with gaps between them: for
  vibration spectra, not a continuous time history.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

# ArduPlane LOG_BITMASK bits (ArduPlane/defines.h, MASK_LOG_*)
LOG_BITS: dict[str, int] = {"ATTITUDE_FAST": 0, "ATTITUDE_MED": 1, "GPS": 2, "PM": 3, "CTUN": 4, "IMU": 7,
                            "RC": 13, "ATTITUDE_FULLRATE": 20}
SCHED_LOOP_RATES_HZ = (50, 100, 200, 250, 300, 400)  # the values SCHED_LOOP_RATE offers
SERVO_LOG_RATE_HZ = 25.0  # RCIN/RCOU/AETR/CTUN: Plane::update_logging25
DEFAULT_LOOP_RATE_HZ = 50  # SCHEDULER_DEFAULT_LOOP_RATE for vehicles other than Copter/Sub
DEFAULT_IMU_FILTER_HZ = 20.0  # INS_GYRO_FILTER default: the group delay quoted in the advice
SWEEP_DESIGNS = frozenset({"sweep", "schroeder", "multisine"})  # toolkit.study.schema.SPECTRAL_DESIGNS
RATE_SLACK = 0.9  # a logged rate within 10 % of the asked one passes (scheduler jitter: 23.5 Hz RCOU in a real log)


def log_bitmask(bits: tuple[str, ...] = tuple(LOG_BITS)) -> int:
    """LOG_BITMASK value with the named bits set."""
    return sum(1 << LOG_BITS[b] for b in bits)


def loop_rate_for(rate_hz: float) -> int:
    """The smallest SCHED_LOOP_RATE that logs IMU/ATT at least at ``rate_hz``."""
    return next((r for r in SCHED_LOOP_RATES_HZ if r >= rate_hz - 1e-9), SCHED_LOOP_RATES_HZ[-1])


def lowpass_delay_s(cutoff_hz: float) -> float:
    """Low-frequency group delay of a 2nd-order Butterworth low-pass, √2/(2π·fc) [s] (as
    toolkit.study.stages.channel_delays uses for the rehearsal's anti-alias filters)."""
    return math.sqrt(2.0) / (2.0 * math.pi * cutoff_hz)


def setup_bits(rates: Mapping[str, float]) -> tuple[str, ...]:
    """LOG_BITMASK bits under which ArduPlane would write the messages at ``rates`` [Hz] (IMU and ATT at least):
    ATT at the IMU (loop) rate needs ATTITUDE_FULLRATE, at 25 Hz ATTITUDE_FAST, else ATTITUDE_MED (10 Hz)."""
    imu, att = float(rates["IMU"]), float(rates["ATT"])
    bits = ["GPS", "CTUN", "IMU", "RC"]
    if att >= imu * 0.999:
        bits += ["ATTITUDE_FULLRATE", "ATTITUDE_FAST", "ATTITUDE_MED"]
    elif att >= SERVO_LOG_RATE_HZ * 0.999:
        bits += ["ATTITUDE_FAST", "ATTITUDE_MED"]
    else:
        bits += ["ATTITUDE_MED"]
    return tuple(bits)


def setup_params(rates: Mapping[str, float]) -> dict[str, int]:
    """LOG_BITMASK and SCHED_LOOP_RATE for ``rates`` (:func:`setup_bits`): what an exported log states in PARM."""
    return {"LOG_BITMASK": log_bitmask(setup_bits(rates)), "SCHED_LOOP_RATE": loop_rate_for(float(rates["IMU"]))}


def _grid_rate(spec: Any) -> float:
    rates = [float(getattr(spec, "sensor_rate_hz", 0.0) or 0.0)]
    br = getattr(spec, "briefing", None)
    if br is not None:
        rates.append(float(getattr(br, "log_rate_hz", 0.0) or 0.0))
    return max([r for r in rates if r > 0] or [float(DEFAULT_LOOP_RATE_HZ)])


def logging_parameters(spec: Any) -> dict[str, int]:
    """ArduPlane parameters for the flight the study rehearsed (``spec``: a StudySpec, or anything with
    ``sensor_rate_hz`` and optionally ``briefing.log_rate_hz``)."""
    return {"LOG_BITMASK": log_bitmask(), "SCHED_LOOP_RATE": loop_rate_for(_grid_rate(spec)),
            "LOG_FILE_RATEMAX": 0, "INS_LOG_BAT_MASK": 0}


def logging_advice(spec: Any, compact: bool = False) -> list[str]:
    """Briefing lines: the ArduPlane logging set-up the identification needs, for the study ``spec``.

    ``compact``: two lines for a test card (parameters; the input-logging caveat); else the full list.
    """
    rate = _grid_rate(spec)
    par = logging_parameters(spec)
    loop = par["SCHED_LOOP_RATE"]
    if compact:
        return [f"LOG_BITMASK {par['LOG_BITMASK']} (IMU, ATTITUDE_FULLRATE/FAST/MED, RC, CTUN, GPS, PM), "
                f"SCHED_LOOP_RATE {loop} (IMU/ATT ≥ {rate:g} Hz), LOG_FILE_RATEMAX 0, INS_LOG_BAT_MASK 0; "
                "airspeed sensor on and calibrated; note INS_GYRO_FILTER/INS_ACCEL_FILTER.",
                f"RCOU/AETR are logged at {SERVO_LOG_RATE_HZ:.0f} Hz only (steps placed within "
                f"{1e3 / SERVO_LOG_RATE_HZ:.0f} ms): mark each input; AETR for pilot inputs, RCOU for scripts."]
    structures = [str(getattr(m, "structure", "")) for m in getattr(spec, "models", ())]
    mans = list(getattr(spec, "maneuvers", ()))
    surfaces = sorted({str(getattr(m, "surface", "")) for m in mans} - {""})
    sweeps = any(str(getattr(m, "design", "")) in SWEEP_DESIGNS for m in mans)
    bits = ", ".join(f"{k} {v}" for k, v in LOG_BITS.items())
    lines = [
        f"LOG_BITMASK = {par['LOG_BITMASK']} or a superset (bits {bits}): IMU and ATT once per main loop, "
        f"RCIN/RCOU/AETR and CTUN at {SERVO_LOG_RATE_HZ:.0f} Hz, PM for the loop-time check.",
        f"SCHED_LOOP_RATE = {loop} (ArduPlane's default is {DEFAULT_LOOP_RATE_HZ} Hz): the model is identified "
        f"on a {rate:g} Hz grid and IMU/ATT are written once per loop. Check on the ground that the board "
        "keeps up (PM.NLon long loops near 0) and that the log does (DSF.Dp dropped blocks = 0).",
        "LOG_FILE_RATEMAX = 0 (no rate limit on streaming messages); the SERVOn_* parameters of the servo "
        "calibration unchanged during the flight.",
        f"Note INS_GYRO_FILTER and INS_ACCEL_FILTER (and any INS_HNTCH notch): the logged IMU is filtered; a "
        f"low-pass at fc delays it by about √2/(2π·fc) ({1e3 * lowpass_delay_s(DEFAULT_IMU_FILTER_HZ):.0f} ms at "
        f"{DEFAULT_IMU_FILTER_HZ:.0f} Hz), to be entered as the IMU delay when the channels are aligned.",
        f"Inputs ({', '.join(surfaces) or 'surfaces'}): ArduPlane writes RCOU/AETR at {SERVO_LOG_RATE_HZ:.0f} Hz "
        f"only, so a logged step is placed within {1e3 / SERVO_LOG_RATE_HZ:.0f} ms; in the rehearsal that alone "
        "biased the derivatives by tens of σ (docs/logs.md). Prefer long input steps, mark each input (trigger "
        "switch, script MSG), and plan to estimate the input time shift.",
        "AETR holds the pre-mixer demands as floats (4.1 and later) and is blind to servo overrides; RCOU is "
        "the mixed output in whole µs. Pilot-flown in MANUAL: ingest with --inputs aetr; inputs from a Lua "
        "script that overrides servos (e.g. AP_Scripting's plane-doublets.lua; with its 500 ms doublet it runs "
        "every 50 ms, so its steps fall on that grid): --inputs rcou.",
        "Leave INS_LOG_BAT_MASK = 0 on the identification runs: the batch sampler writes bursts of raw samples "
        "with gaps (for vibration spectra); fly one separate pass with INS_LOG_BAT_MASK = 1 to check vibration "
        "before the test flight.",
    ]
    if sweeps:
        lines.append(
            "Frequency sweeps: SystemID where the firmware has it (parameter SID_AXIS present; started from an "
            "RCx_OPTION SystemID switch; SID_AXIS 10-12 sweep the roll/pitch/yaw actuators). SIDD (waveform "
            "and IMU) is written every loop only with both ATTITUDE_FAST and ATTITUDE_MED set.")
    if any(s.startswith("lat") for s in structures):
        lines.append(
            "The lateral model needs β: ArduPilot logs no vane, so β comes from the EKF (XKF1 velocity − XKF2 "
            "wind, rotated with ATT; AOA/SSA at 10 Hz is the same estimate). Fly airspeed-fused (ARSPD_USE = 1) "
            "and a full circle before the first card so that the EKF wind has settled; leave EK3_LOG_LEVEL at 0.")
    if any(s.startswith("lon") for s in structures):
        lines.append("The longitudinal model needs airspeed and α: a calibrated pitot (ARSP at 10 Hz, "
                     "ARSPD_RATIO checked) and the EKF wind as for β; CTUN.E2T gives the EAS-to-TAS ratio.")
    return lines


def check_logging(log: Any, spec: Any = None, rate_hz: float | None = None, measured: bool = True) -> list[str]:
    """What a log's own set-up lacks against :func:`logging_advice` (empty when nothing does).

    ``log``: a :class:`toolkit.io.LogData`; the grid rate is ``rate_hz``, else the spec's, else 100 Hz.
    Checked: the LOG_BITMASK bits (PM and ATTITUDE_MED excepted), SCHED_LOOP_RATE and, with ``measured``, the
    IMU/ATT/RCOU rates the log actually has.
    """
    rate = float(rate_hz) if rate_hz else (_grid_rate(spec) if spec is not None else 100.0)
    out: list[str] = []
    params = dict(getattr(log, "params", {}))
    mask = params.get("LOG_BITMASK")
    if mask is None:
        out.append("LOG_BITMASK is not in the log (no PARM records): set-up unknown")
    else:
        missing = [b for b in LOG_BITS if b not in ("PM", "ATTITUDE_MED") and not int(mask) >> LOG_BITS[b] & 1]
        if missing:
            out.append(f"LOG_BITMASK = {int(mask)} lacks {', '.join(f'{b} (bit {LOG_BITS[b]})' for b in missing)}; "
                       f"recommended {log_bitmask()}")
    loop = params.get("SCHED_LOOP_RATE")
    if loop is not None and loop < rate - 1e-9:
        out.append(f"SCHED_LOOP_RATE = {loop:g} Hz is below the {rate:g} Hz grid; recommended {loop_rate_for(rate)}")
    if not measured:
        return out
    imu = log.stream("IMU[0]", "IMU")
    if imu is None:
        out.append("no IMU messages (LOG_BITMASK bit 7)")
    elif imu.rate_hz < RATE_SLACK * rate:
        out.append(f"IMU logged at {imu.rate_hz:.1f} Hz, below the {rate:g} Hz grid")
    att = log.stream("ATT")
    if att is not None and imu is not None and att.rate_hz < RATE_SLACK * imu.rate_hz:
        out.append(f"ATT logged at {att.rate_hz:.1f} Hz, slower than the IMU ({imu.rate_hz:.1f} Hz): set "
                   f"ATTITUDE_FULLRATE (bit {LOG_BITS['ATTITUDE_FULLRATE']})")
    servo = log.stream("RCOU", "AETR")
    if servo is None:
        out.append(f"no RCOU/AETR messages (LOG_BITMASK bit {LOG_BITS['RC']}): the inputs are not in the log")
    elif servo.rate_hz < RATE_SLACK * SERVO_LOG_RATE_HZ:
        out.append(f"{servo.name} logged at {servo.rate_hz:.1f} Hz, below ArduPlane's {SERVO_LOG_RATE_HZ:.0f} Hz")
    return out
