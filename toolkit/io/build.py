"""From a read log (LogData) to the toolkit's TimeHistory: one uniform grid, canonical channels, SI units.

Time: the log's own clock (DataFlash TimeUS, tlog time_boot_ms/time_usec) in seconds since boot; never the
GCS receive time. Grid: uniform, step 1/rate (default: the primary IMU's rate), starting at the first IMU
sample inside the span every required stream covers. Resampling (written into ``meta["resampled"]``):
linear interpolation for sensors and estimates (heading unwrapped first), zero-order hold (the last logged
value) for servo outputs, pilot inputs and AETR demands, which the autopilot holds between log records.
A sensor stream with at least two samples per grid step (``--rate`` below the IMU rate) is first averaged over
one grid step (centred moving average, no delay, zeros at multiples of the grid rate) so vibration does not
alias into the record.

Channel sources (``meta["sources"]`` says which one a log used):
p q r ← IMU Gyr (rad/s); ax ay az ← IMU Acc (specific force, m/s²); phi theta psi ← ATT (deg);
V ← ARSP Airspeed (EAS) × EAS2TAS (CTUN.E2T, else from BARO pressure with ISA temperature), CTUN.As
when there is no ARSP; qbar ← ½ ρ0 EAS²; h ← BARO.Alt + ORGN.Alt (EKF origin), else pressure altitude;
u v w, alpha beta ← EKF velocity (XKF1/NKF1 VN VE VD) minus EKF wind (XKF2/NKF2 VWN VWE) rotated to body
axes with ATT, else AOA/SSA (either way the flow angles of the inertial velocity less a wind estimate that does not
follow the gusts, not a vane's: a model that carries gusts must output those, as the study's gust structures do
for the ``ardupilot`` suite's ``alpha_inertial``/``beta_inertial``, docs/study.md "Data systems");
de da dr throttle ← RCOU through servos.toml (``pwm_<n>`` [µs] without one),
or with ``input_source="aetr"`` AETR demands through ArduPilot's forward map and servos.toml;
``aetr_*`` AETR demands (−1..1), ``rcin_<n>`` RCIN [µs], ``sid_targ``/``sid_freq`` SIDD when present.
"""

from __future__ import annotations

import math
import re
import warnings
from typing import Any

import numpy as np
from scipy.ndimage import uniform_filter1d

from toolkit import limits
from toolkit.channels import unit_of
from toolkit.errors import LimitError, LogError, ToolkitWarning
from toolkit.io import airdata
from toolkit.io.logdata import LogData, Stream
from toolkit.io.servos import FUNCTIONS, ServoSet, demix_elevons
from toolkit.timehistory import TimeHistory

ANTI_ALIAS_RATIO = 2  # average a stream over one grid step when it has at least this many samples per step
ZOH_TOL_S = 1e-6  # a grid point within 1 µs of a record's time stamp takes that record (log stamps are µs)
PWM_FIELDS = tuple(f"C{i}" for i in range(1, 15))
INPUT_SOURCES = ("rcou", "aetr")  # servo outputs (µs, after mixing and overrides) or AETR demands (pre-mixer)
_AETR_FIELD = {"da": ("Ail", 4500.0), "de": ("Elev", 4500.0), "dr": ("Rudd", 4500.0), "throttle": ("Thr", 100.0)}
SWEEP_GAP_S = 1.0  # SIDD records further apart than this belong to different SystemID sweeps


def _lin(s: Stream, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation onto the grid; a stream faster than ``ANTI_ALIAS_RATIO`` × the grid rate is first
    averaged over one grid interval (centred moving average: no delay, zeros at multiples of the grid rate)."""
    x = np.asarray(x, dtype=float)
    if t.size > 1 and s.n > 2:
        n = round((t[1] - t[0]) * s.rate_hz)
        if n >= ANTI_ALIAS_RATIO:
            x = _centred_mean(x, n)
    return np.interp(t, s.time, x)


def _centred_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Moving average over n samples without delay: odd n directly; even n as the mean of the two half-sample
    shifted boxcars (window [½, 1, …, 1, ½]/n), which keeps the boxcar's zeros at multiples of fs/n."""
    if n % 2:
        return uniform_filter1d(x, size=n, mode="nearest")
    return 0.5 * (uniform_filter1d(x, size=n, mode="nearest") + uniform_filter1d(x, size=n, mode="nearest", origin=-1))


def _zoh(s: Stream, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    k = np.searchsorted(s.time, t + ZOH_TOL_S, side="right") - 1
    return np.asarray(x)[np.clip(k, 0, s.n - 1)]


GRID_CHANNELS = 24  # channels of an ingested record (rates, attitudes, accelerations, air data, surfaces)


def _check_rate(log: LogData, imu: Stream, rate_hz: float, span_s: float) -> None:
    """``--rate`` against the IMU's own rate (at most MAX_UPSAMPLING times it) and the record's memory."""
    limits.rate(rate_hz, "--rate")
    imu_hz = imu.rate_hz
    if imu_hz > 0 and rate_hz > limits.MAX_UPSAMPLING * imu_hz:
        raise LimitError(f"--rate {rate_hz:g} Hz: more than {limits.MAX_UPSAMPLING:g} x the rate of {imu.name} in "
                         f"{log.path} ({imu_hz:.4g} Hz); the limit is {limits.MAX_UPSAMPLING * imu_hz:.4g} Hz")
    limits.record_memory(span_s * rate_hz, GRID_CHANNELS, "--rate", f"the record of {log.path}")


def make_grid(log: LogData, rate_hz: float | None, required: list[Stream],
              window: tuple[float, float] | None) -> tuple[np.ndarray, float]:
    imu = required[0]
    if imu.n < 2:
        raise LogError(f"{log.path}: {imu.name} has {imu.n} record(s); at least two are needed")
    rate = rate_hz or 1.0 / float(np.median(np.diff(imu.time)))
    if not rate > 0 or not math.isfinite(rate):
        raise LogError(f"{log.path}: cannot infer a sample rate from {imu.name}")
    t0 = max(float(s.time[0]) for s in required)
    t1 = min(float(s.time[-1]) for s in required)
    if window is not None:
        if window[0] >= window[1]:
            raise LogError(f"segment {window[0]:g}:{window[1]:g} is empty (T0 must be below T1)")
        if window[1] < t0 or window[0] > t1:
            raise LogError(f"segment {window[0]:g}:{window[1]:g} s lies outside the log's data "
                           f"({t0:.3f}..{t1:.3f} s since boot)")
        t0, t1 = max(t0, window[0]), min(t1, window[1])
    start_k = int(np.searchsorted(imu.time, t0 - ZOH_TOL_S))
    start = float(imu.time[min(start_k, imu.n - 1)])
    if rate_hz is not None:
        _check_rate(log, imu, rate_hz, t1 - start)
    n = math.floor((t1 - start) * rate + 1e-6) + 1
    if n < 2:
        raise LogError(f"{log.path}: fewer than two samples between {t0:.3f} and {t1:.3f} s")
    step_us = 1e6 / rate
    if abs(step_us - round(step_us)) < 1e-3:  # whole microseconds: grid instants are exact log time stamps
        start_us = round(start * 1e6)
        return (start_us + round(step_us) * np.arange(n)) * 1e-6, 1e6 / round(step_us)
    return start + np.arange(n) / rate, float(rate)


def to_timehistory(log: LogData, servos: ServoSet | None = None, rate_hz: float | None = None,
                   window: tuple[float, float] | None = None, require_airspeed: bool = True,
                   imu_instance: int = 0, input_source: str = "rcou") -> TimeHistory:
    """Resample a log onto a uniform grid as a TimeHistory (see the module docstring for every source)."""
    imu = log.require(f"IMU[{imu_instance}]", what=f"IMU (instance {imu_instance}) data")
    att = log.require("ATT", what="attitude (ATT)")
    arsp = log.stream("ARSP[0]")
    ctun = log.stream("CTUN")
    air = arsp if arsp is not None else (ctun if ctun is not None and ctun.has("As") else None)
    if air is None and require_airspeed:
        raise LogError(f"{log.path}: no airspeed in the log (no ARSP/ASP2 messages and CTUN has no 'As' field); "
                       "V, qbar, alpha and beta cannot be formed. Use --no-airspeed to ingest without them")
    baro = log.stream("BARO[0]")
    required = [imu, att] + ([air] if air is not None else []) + ([baro] if baro is not None else [])
    t, rate = make_grid(log, rate_hz, required, window)
    if window is not None:
        for sp in log.lost:
            if np.isfinite(sp.t0) and sp.t0 < t[-1] and sp.t1 > t[0]:
                warnings.warn(f"{log.path}: segment {window[0]:g}:{window[1]:g} s includes lost data "
                              f"({sp.describe()}); the grid interpolates across it", ToolkitWarning, stacklevel=3)
    ch: dict[str, np.ndarray] = {}
    src: dict[str, str] = {}
    where = f"{log.path}: "
    for c, f in (("p", "GyrX"), ("q", "GyrY"), ("r", "GyrZ")):
        ch[c], src[c] = _lin(imu, imu.si(f, "rad/s", where), t), f"{imu.name}.{f}"
    for c, f in (("ax", "AccX"), ("ay", "AccY"), ("az", "AccZ")):
        ch[c], src[c] = _lin(imu, imu.si(f, "m/s^2", where), t), f"{imu.name}.{f}"
    ch["phi"] = _lin(att, att.si("Roll", "rad", where), t)
    ch["theta"] = _lin(att, att.si("Pitch", "rad", where), t)
    psi = np.unwrap(att.si("Yaw", "rad", where))
    ch["psi"] = _lin(att, psi, t)
    src.update(phi="ATT.Roll", theta="ATT.Pitch", psi="ATT.Yaw (unwrapped)")
    alt = _altitude(log, baro, t, where)
    if alt is not None:
        ch["h"], src["h"] = alt
    if air is not None:
        eas_f = "Airspeed" if air.name.startswith("ARSP") else "As"
        eas = _lin(air, air.si(eas_f, "m/s", where), t)
        if ctun is not None and ctun.has("E2T"):
            e2t, e2t_src = _lin(ctun, ctun.fields["E2T"], t), "CTUN.E2T"
        elif baro is not None:
            e2t = _lin(baro, airdata.eas2tas_from_pressure(baro.si("Press", "Pa", where)), t)
            e2t_src = "BARO.Press with ISA temperature"
        else:
            e2t, e2t_src = np.ones_like(t), "none (EAS2TAS = 1: no BARO, no CTUN.E2T)"
        ch["V"], src["V"] = eas * e2t, f"{air.name}.{eas_f} × {e2t_src}"
        ch["qbar"], src["qbar"] = 0.5 * airdata.RHO0 * eas * eas, f"½ ρ0 {air.name}.{eas_f}²"
        _air_angles(log, t, ch, src, where)
    if input_source not in INPUT_SOURCES:
        raise LogError(f"input source '{input_source}': use one of {', '.join(INPUT_SOURCES)}")
    extras, xunits = _commands(log, servos, t, src, input_source)
    units = {c: unit_of(c) for c in ch}
    ch.update(extras)
    units.update(xunits)
    meta: dict[str, Any] = {
        "source": str(log.path), "log_kind": log.kind, "firmware": log.firmware, "schema": dict(log.schema),
        "time_base": "seconds since autopilot boot (log time stamps)",
        "resampled": {"dt_s": 1.0 / rate, "rate_hz": rate,
                      "method": "linear interpolation for sensors and estimates (heading unwrapped; a stream with "
                                "at least 2 samples per grid step is first averaged over one step, centred); "
                                "zero-order hold for RCOU, RCIN and AETR"},
        "sources": src, "rates_hz": {k: round(s.rate_hz, 3) for k, s in log.streams.items() if s.n > 1},
        "channel_rates_hz": channel_rates(log, src),
        "lost": [sp.describe() for sp in log.lost], "log_notes": list(log.notes),
    }
    if servos is not None:
        meta["servo_calibration"] = str(servos.path)
    sids = log.stream("SIDS")
    if sids is not None:
        meta["systemid"] = [{"t_s": float(sids.time[k]), **{f: float(v[k]) for f, v in sids.fields.items()}}
                            for k in range(sids.n)]
    if window is not None:
        meta["window_s"] = [float(window[0]), float(window[1])]
    return TimeHistory(t, ch, units, meta)


def channel_rates(log: LogData, sources: dict[str, str]) -> dict[str, float]:
    """Per channel, the logged rate [Hz] of the slowest message behind it (e.g. V from ARSP at 10 Hz on a
    100 Hz grid): between those instants the grid value is interpolated or held, not measured."""
    names = sorted((n for n, s in log.streams.items() if s.n > 1), key=len, reverse=True)
    out: dict[str, float] = {}
    for ch, text in sources.items():
        found = [n for n in names if any(re.search(rf"(?<![\w\[]){re.escape(k)}(?![\w\[])", text)
                                         for k in (n, n.removesuffix("[0]")))]  # "BARO.Alt" is BARO[0]
        rates = [log.streams[n].rate_hz for n in found]
        if rates:
            out[ch] = round(min(rates), 3)
    return out


def _altitude(log: LogData, baro: Stream | None, t: np.ndarray, where: str) -> tuple[np.ndarray, str] | None:
    orgn = log.stream("ORGN")
    if orgn is not None and baro is not None and orgn.has("Alt") and baro.has("Alt"):
        types = orgn.fields.get("Type", np.zeros(orgn.n))
        k = int(np.flatnonzero(types == 0)[0]) if np.any(types == 0) else 0
        alt0 = float(orgn.si("Alt", "m", where)[k])
        return _lin(baro, baro.si("Alt", "m", where), t) + alt0, "BARO.Alt + ORGN.Alt"
    gpos = log.stream("GPOS")
    if gpos is not None and gpos.has("Alt"):
        return _lin(gpos, gpos.si("Alt", "m", where), t), "GLOBAL_POSITION_INT.alt (AMSL)"
    if baro is None or not baro.has("Press"):
        return None
    return _lin(baro, airdata.isa_altitude(baro.si("Press", "Pa", where)), t), "pressure altitude of BARO.Press"


def _air_angles(log: LogData, t: np.ndarray, ch: dict, src: dict, where: str) -> None:
    ekf = log.stream("XKF1[0]", "NKF1[0]", "GPOS")
    wind = log.stream("XKF2[0]", "NKF2[0]", "WIND")
    if ekf is not None and all(ekf.has(f) for f in ("VN", "VE", "VD")):
        vn, ve, vd = (_lin(ekf, ekf.si(f, "m/s", where), t) for f in ("VN", "VE", "VD"))
        wn = _lin(wind, wind.si("VWN", "m/s", where), t) if wind is not None else 0.0 * t
        we = _lin(wind, wind.si("VWE", "m/s", where), t) if wind is not None else 0.0 * t
        u, v, w = airdata.body_from_ned(vn - wn, ve - we, vd, ch["phi"], ch["theta"], ch["psi"])
        ch["u"], ch["v"], ch["w"] = u, v, w
        ch["alpha"], ch["beta"] = airdata.alpha_beta(u, v, w)
        wsrc = f"{wind.name}.VWN/VWE" if wind is not None else "no wind estimate (calm assumed)"
        for c in ("u", "v", "w", "alpha", "beta"):
            src[c] = f"{ekf.name}.VN/VE/VD − {wsrc}, rotated with ATT"
        return
    aoa = log.stream("AOA")
    if aoa is not None:
        ch["alpha"], ch["beta"] = _lin(aoa, aoa.si("AOA", "rad", where), t), _lin(aoa, aoa.si("SSA", "rad", where), t)
        src["alpha"], src["beta"] = "AOA.AOA", "AOA.SSA"


def _commands(log: LogData, servos: ServoSet | None, t: np.ndarray, src: dict,
              input_source: str = "rcou") -> tuple[dict, dict]:
    ch: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    rcou = log.stream("RCOU")
    if servos is not None:
        if rcou is None:
            raise LogError(f"{log.path}: no servo outputs (RCOU) in the log, but a calibration {servos.path} "
                           "was given")
        logged = max(int(f[1:]) for f in rcou.fields if f.startswith("C"))
        # the set-up in effect over the grid: a SERVOn change inside it would make one calibration wrong
        changed = [n for n, ch in log.param_history.items()
                   if n.startswith("SERVO") and any(t[0] < tc <= t[-1] for tc, _ in ch)]
        if changed:
            raise LogError(f"{log.path}: {', '.join(sorted(changed))} changed between {t[0]:.3f} and {t[-1]:.3f} s; "
                           "ingest a segment before or after the change")
        servos.check_against(log.params_at(float(t[0])), log.path, logged)
        aetr = log.stream("AETR") if input_source == "aetr" else None  # the demands the inputs come from
        if input_source == "aetr" and aetr is None:
            raise LogError(f"{log.path}: --inputs aetr, but the log has no AETR messages")
        if input_source == "aetr" and "elevon_left" in servos.by_channel():
            raise LogError(f"{log.path}: --inputs aetr is not supported with elevons ({servos.path}); use RCOU")
        for channel, group in servos.groups().items():
            parts = []
            for s in group:  # several servos on one channel (split elevator): the mean deflection
                if aetr is not None:  # input_source == "aetr"
                    f, scale = _AETR_FIELD[s.channel]
                    u = _zoh(aetr, aetr.fields[f] / scale, t)
                    parts.append(u if s.channel == "throttle" else s.deflection(s.pwm_from_normalised(u)))
                else:
                    parts.append(s.deflection(_zoh(rcou, rcou.fields[f"C{s.output}"], t)))
            ch[channel] = parts[0] if len(parts) == 1 else np.mean(parts, axis=0)
            outs = "+".join(str(s.output) for s in group)
            src[channel] = (f"AETR.{_AETR_FIELD[channel][0]} through SERVO{outs} parameters and {servos.path.name}"
                            if input_source == "aetr" else f"RCOU.C{outs} through {servos.path.name}")
            src[channel] += " (zero-order hold" + (", mean of the servos)" if len(group) > 1 else ")")
            units[channel] = "-" if channel == "throttle" else "rad"
        if "elevon_left" in ch:
            ch["de"], ch["da"] = demix_elevons(ch["elevon_left"], ch["elevon_right"])
            units["de"] = units["da"] = "rad"
            src["de"] = src["da"] = "elevon_left/right de-mixed: de = (L + R)/2, da = (L − R)/2"
    elif rcou is not None:
        for k in range(1, 15):
            fn = int(log.params.get(f"SERVO{k}_FUNCTION", -1))
            if fn in FUNCTIONS and f"C{k}" in rcou.fields:
                ch[f"pwm_{k}"], units[f"pwm_{k}"] = _zoh(rcou, rcou.fields[f"C{k}"], t), "us"
                src[f"pwm_{k}"] = f"RCOU.C{k} (SERVO{k}_FUNCTION {fn}: {FUNCTIONS[fn]})"
    aetr = log.stream("AETR")
    if aetr is not None:
        for f, scale in (("Ail", 4500.0), ("Elev", 4500.0), ("Rudd", 4500.0), ("Thr", 100.0)):
            if aetr.has(f):
                name = f"aetr_{f.lower()}"
                ch[name], units[name], src[name] = _zoh(aetr, aetr.fields[f] / scale, t), "-", f"AETR.{f}/{scale:g}"
    rcin = log.stream("RCIN")
    if rcin is not None:
        for k in range(1, 9):
            if f"C{k}" in rcin.fields and np.any(rcin.fields[f"C{k}"] > 0):  # unused inputs are logged as 0
                ch[f"rcin_{k}"], units[f"rcin_{k}"] = _zoh(rcin, rcin.fields[f"C{k}"], t), "us"
    sidd = log.stream("SIDD")
    if sidd is not None:
        for name, f, unit in (("sid_targ", "Targ", "-"), ("sid_freq", "F", "Hz")):  # zero outside the sweeps
            x = np.interp(t, sidd.time, sidd.fields[f], left=0.0, right=0.0)
            gaps = np.flatnonzero(np.diff(sidd.time) > SWEEP_GAP_S)
            for g in gaps:
                x[(t > sidd.time[g] + ZOH_TOL_S) & (t < sidd.time[g + 1] - ZOH_TOL_S)] = 0.0
            ch[name], units[name], src[name] = x, unit, f"SIDD.{f} (0 outside the sweeps)"
    return ch, units
