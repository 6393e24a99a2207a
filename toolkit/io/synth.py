"""What an ArduPlane would have logged during a simulated record: the quantities behind every exported message.

From a TimeHistory in SI (canonical channels) this computes, at the record's own samples, the values the
DataFlash and tlog writers pack: EAS and EAS2TAS, ISA static pressure at h, baro altitude above the origin,
inertial (EKF/GPS) velocity = air-relative velocity + wind, NED position, servo PWM through the
aircraft's servo calibration, and ArduPilot's normalised surface demands (AETR).

Assumptions, written into docs/logs.md: the wind is the steady ``meta["wind_ned_mps"]`` (default calm) plus the
horizontal part of the record's gusts (``ug vg wg``, body axes) when present, and the EKF estimates it exactly
(XKF2 VWN/VWE); EAS2TAS is smooth (the record's q̄/½V² as a quadratic in h, ``air_density``) and EAS = V/EAS2TAS,
so V round-trips exactly and q̄ comes back as ½ρV²; the inertial velocity is air-relative + that wind (the
vertical gust is left out, because XKF2 logs no vertical wind, so α and β reconstruct exactly); the home/EKF
origin is at ``meta["origin"]`` (lat, lon deg) and at the first altitude rounded to 1 cm.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from toolkit.errors import InputError
from toolkit.io import airdata
from toolkit.io.servos import ServoSet, demix_elevons, mix_elevons
from toolkit.timehistory import TimeHistory
from toolkit.units import DEG

REQUIRED = ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "V", "h")
SIDX_CHANNELS = ("sidx_id", "sidx_pass", "sidx_step", "sidx_state")  # the card script's log message, per sample
DEFAULT_ORIGIN_DEG = (52.2646, 10.5217)  # lat, lon of the exported EKF origin when the record has none
EARTH_RADIUS_M = 6378137.0  # WGS-84 equatorial radius (small-area flat-earth position → lat/lon)


@dataclass(frozen=True)
class Flight:
    """Per-sample values in ArduPilot's logged units (deg, m/s, m, Pa, µs) on the record's time base."""

    time_us: np.ndarray
    values: dict[str, np.ndarray]
    pwm: dict[int, np.ndarray]  # servo output number → PWM [µs, float]
    normalised: dict[str, np.ndarray]  # de/da/dr → ArduPilot demand −1..1 (AETR ±4500 scale /4500)
    params: dict[str, float]
    origin: tuple[float, float, float]  # lat deg, lon deg, alt m
    wind_ned: tuple[float, float, float]
    sysid: tuple[np.ndarray, np.ndarray, int] | None = None  # SystemID waveform, frequency [Hz], axis number
    rcin: dict[int, np.ndarray] = field(default_factory=dict)  # extra pilot channels (record "rcin_<n>" [µs])
    # the card script's SIDX fields per sample (record channels "sidx_id", "sidx_pass", "sidx_step", "sidx_state",
    # optional "sidx_defl" [deg] and "sidx_pwm" [µs]; toolkit/report/lua_script.py): logged where state > 0
    sidx: dict[str, np.ndarray] | None = None


def _sidx(th: TimeHistory) -> dict[str, np.ndarray] | None:
    """The card script's SIDX fields from the record's sidx_* channels (None when the record has none)."""
    if "sidx_id" not in th:
        return None
    missing = [c for c in SIDX_CHANNELS if c not in th]
    if missing:
        raise InputError(f"record has sidx_id but lacks {', '.join(missing)} for the SIDX message")
    return {c[5:]: np.asarray(th[c], dtype=float) for c in (*SIDX_CHANNELS, "sidx_defl", "sidx_pwm") if c in th}


def flight_from_record(th: TimeHistory, servos: ServoSet | None) -> Flight:
    missing = [c for c in REQUIRED if c not in th]
    if missing:
        raise InputError(f"record lacks channel(s) {', '.join(missing)} needed for a log export")
    for c in (*REQUIRED, *(x for x in ("alpha", "beta", "qbar", "de", "da", "dr", "throttle", "ug", "vg", "wg")
                            if x in th)):
        bad = np.flatnonzero(~np.isfinite(th[c]))
        if bad.size:
            raise InputError(f"record channel '{c}' is not finite at sample {int(bad[0])} "
                             f"(t = {th.time[bad[0]]:.6g} s); a log cannot hold it")
    if th.time[0] < 0:
        raise InputError(f"record starts at t = {th.time[0]:g} s; a log's boot clock cannot be negative")
    t = th.time
    phi, theta, psi = th["phi"], th["theta"], th["psi"]
    V, h = th["V"], th["h"]
    rho_isa = airdata.density(airdata.isa_pressure(h), airdata.isa_temperature(h))
    e2t = np.sqrt(airdata.RHO0 / air_density(th, rho_isa))  # smooth, like ArduPilot's EAS2TAS
    eas = V / e2t  # so that ARSP.Airspeed × CTUN.E2T is the record's V at every logged instant
    alpha = th["alpha"] if "alpha" in th else np.zeros_like(V)
    beta = th["beta"] if "beta" in th else np.zeros_like(V)
    u, v, w = airdata.body_velocity(V, alpha, beta)
    an, ae, ad = airdata.ned_from_body(u, v, w, phi, theta, psi)
    wind_meta = [float(x) for x in th.meta.get("wind_ned_mps", (0.0, 0.0, 0.0))]
    if len(wind_meta) != 3:
        raise InputError(f"record meta wind_ned_mps needs 3 values (north, east, down m/s), got {wind_meta}")
    wind = (wind_meta[0], wind_meta[1], wind_meta[2])
    wn, we = np.full_like(V, wind[0]), np.full_like(V, wind[1])
    if all(c in th for c in ("ug", "vg", "wg")):  # gusts: body-axis wind velocity → its horizontal NED part
        gn, ge, _ = airdata.ned_from_body(th["ug"], th["vg"], th["wg"], phi, theta, psi)
        wn, we = wn + gn, we + ge
    vn, ve, vd = an + wn, ae + we, ad + wind[2]
    pn = _integrate(t, vn)
    pe = _integrate(t, ve)
    lat0, lon0 = (float(x) for x in th.meta.get("origin", DEFAULT_ORIGIN_DEG))
    alt0 = round(float(h[0]), 2)
    lat = lat0 + pn / EARTH_RADIUS_M / DEG
    lon = lon0 + pe / (EARTH_RADIUS_M * np.cos(lat0 * DEG)) / DEG
    press = airdata.isa_pressure(h)
    temp_c = airdata.isa_temperature(h) - 273.15
    vals = {
        "GyrX": th["p"], "GyrY": th["q"], "GyrZ": th["r"], "AccX": th["ax"], "AccY": th["ay"], "AccZ": th["az"],
        "Roll": phi / DEG, "Pitch": theta / DEG, "Yaw": np.mod(psi / DEG, 360.0),
        "EAS": eas, "E2T": e2t, "DiffPress": 0.5 * airdata.RHO0 * eas * eas, "Temp": temp_c,
        "Alt": h - alt0, "AltAMSL": h, "Press": press, "CRt": np.gradient(h, t) if t.size > 1 else 0 * h,
        "VN": vn, "VE": ve, "VD": vd, "PN": pn, "PE": pe, "PD": -(h - alt0), "Lat": lat, "Lng": lon,
        "Spd": np.hypot(vn, ve), "GCrs": np.mod(np.degrees(np.arctan2(ve, vn)), 360.0),
        "AOA": alpha / DEG, "SSA": beta / DEG, "VWN": wn, "VWE": we,
    }
    pwm: dict[int, np.ndarray] = {}
    norm: dict[str, np.ndarray] = {}
    params: dict[str, float] = {}
    surfaces = [c for c in ("de", "da", "dr", "throttle") if c in th]
    if surfaces:
        if servos is None:
            raise InputError(f"record has surface channels ({', '.join(surfaces)}) but no servo calibration "
                             "was given (--aircraft NAME with aircraft_models/NAME/servos.toml)")
        cal = servos.by_channel()
        want = {c: th[c] for c in surfaces}
        if "elevon_left" in cal and {"de", "da"} <= set(surfaces):  # a flying wing: mix de/da onto the elevons
            want["elevon_left"], want["elevon_right"] = mix_elevons(want.pop("de"), want.pop("da"))
        groups = servos.groups()
        for c, value in want.items():
            if c not in cal:
                raise InputError(f"{servos.path}: no servo calibrated for channel '{c}' of the record")
            for s in groups[c]:  # every servo of the channel moves its surface to the same deflection
                pwm[s.output] = np.clip(s.pwm(value), 800.0, 2200.0)
            s = cal[c]
            # AETR is the demand before the output stage: unrounded (RCOU is the rounded µs output)
            norm[c] = s.normalised(pwm[s.output]) if c != "throttle" else np.clip(value, 0.0, 1.0)
        if "elevon_left" in norm:  # AETR holds the pre-mixer elevator and aileron demands
            norm["de"], norm["da"] = demix_elevons(norm.pop("elevon_left"), norm.pop("elevon_right"))
        from toolkit.io.servos import servo_params

        params.update(servo_params(servos))
    sysid = None
    if "sid_targ" in th and "sid_freq" in th:  # a SystemID sweep: written as SIDS/SIDD (axis from meta)
        sysid = (th["sid_targ"], th["sid_freq"], int(th.meta.get("sysid_axis", 0)))
    rcin = {int(n[5:]): th[n] for n in th.names if n.startswith("rcin_") and n[5:].isdigit()
            and 1 <= int(n[5:]) <= 14}  # e.g. the test card's trigger switch
    return Flight(np.round(t * 1e6).astype(np.int64), vals, pwm, norm, params, (lat0, lon0, alt0), wind, sysid,
                  rcin, _sidx(th))


def air_density(th: TimeHistory, rho_isa: np.ndarray) -> np.ndarray:
    """The air density behind the exported EAS2TAS [kg/m³]: the record's own 2·q̄/V² as a quadratic in h.

    ArduPilot derives EAS2TAS from static pressure and temperature: a smooth function of altitude. A record
    with separately measured V and q̄ (an air-data boom) has independent noise on the two, which one pitot
    cannot reproduce; the fit keeps the density the record implies and drops the noise, so V round-trips
    exactly and q̄ comes back as ½ρV². For a simulator's own record (q̄ = ½ρ(h)V²) the quadratic in h is
    exact to ~1e-10 over a maneuver's altitude range. Without q̄ (or with V < 1 m/s) the ISA density.
    """
    if "qbar" not in th:
        return rho_isa
    V, h = th["V"], th["h"]
    ok = np.abs(V) > 1.0
    if np.count_nonzero(ok) < 3:
        return rho_isa
    rho = 2.0 * th["qbar"][ok] / (V[ok] * V[ok])
    span = float(np.ptp(h))
    x = (h - float(np.mean(h))) / max(span, 1.0)
    coef = np.polyfit(x[ok], rho, 2 if span > 1e-3 else 0)
    fit = np.polyval(coef, x)
    return fit if np.all(np.isfinite(fit)) and np.all(fit > 0) else rho_isa


def _integrate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    if t.size < 2:
        return np.zeros_like(v)
    out = np.zeros_like(v)
    out[1:] = np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))
    return out


def decimate(time_us: np.ndarray, rate_hz: float) -> np.ndarray:
    """Indices of the samples a logger running at ``rate_hz`` would write: the first sample of each period.

    No interpolation: every logged value is a value of the record (exact round trips at logged instants).
    """
    period_us = 1e6 / rate_hz
    slot = np.floor((time_us - time_us[0]) / period_us + 1e-6).astype(np.int64)
    first = np.ones(slot.size, dtype=bool)
    first[1:] = slot[1:] != slot[:-1]
    return np.flatnonzero(first)
