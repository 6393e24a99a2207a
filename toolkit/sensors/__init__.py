"""Sensor models (numpy only): turn a true simulated record into a measured one.

Per channel, in this order: optional anti-alias filter (2nd-order Butterworth by the bilinear transform, run
at the record rate: ``butter2_coefficients``), latency (pure delay), sampling (the channel's own rate, held onto
the suite's output grid), scale factor and bias, white Gaussian noise, quantization (round to the nearest multiple
of the quantum). All values in the channel's SI unit. Random draws come only from the ``numpy.random.Generator``
passed in (independent from the JSBSim turbulence seed); same generator state ⇒ bit-identical output.

Named suites live in ``toolkit/sensors/suites/<name>.toml``::

    name = "hobby"
    description = "..."
    rate_hz = 50.0                 # output grid (0: keep the record's grid)
    passthrough = ["de", "da"]      # channels copied unchanged ("all": every channel not listed below)
    [channels.p]                    # one table per measured channel; keys optional
    noise_std = 0.005               # σ of white noise [SI unit of the channel]
    bias = 0.002                    # constant bias
    bias_std = 0.0                  # random per-run bias σ (drawn once per call)
    scale = 1.0                     # scale factor (measured = scale·true + bias + noise)
    quantum = 0.001                 # quantization step (0: none)
    latency_s = 0.01                # pure delay
    rate_hz = 50.0                  # the sensor's own update rate (held between updates; default: suite rate)
    antialias_hz = 20.0             # 2nd-order Butterworth cut-off (absent: no filter)
    jitter_s = 0.001                # σ of the time stamp's error (DataFlash TimeUS stamps the write, not the
                                    # sample): each value is the channel at t_k + e_k, e_k ~ N(0, jitter_s)
    scale_std = 0.05                # random per-run scale-factor error σ (drawn once per call)
    servo_lag_s = 0.04              # the channel logs a servo command (RCOU); the surface follows it through a
                                    # first-order lag of this time constant, which the pre-processing applies
    source = "alpha_inertial"       # the true channel it measures (default: its own name), or a derived one

A suite may start from another (``base = "ardupilot"``) and state only what it changes: its ``[channels.X]`` keys
replace the base's keys of X.

Derived sources (``DERIVED``), computed from the true record: ``alpha_inertial``, ``beta_inertial`` (the flow
angles of the inertial velocity, aero + wind: what an EKF without vanes reconstructs from its velocity and a wind
estimate that does not follow the gusts, ArduPilot's AOA/SSA), ``thrust_model`` (the propeller thrust at constant
power and efficiency, T = T0·(δt/δt0)·(V0/V), McCormick, Aerodynamics, Aeronautics and Flight Mechanics, 2nd ed.
1995, Sect. 6.2: T·V = η·P, P ∝ throttle; T0, δt0, V0 at the record's trimmed start), ``thrust_trim`` (the trim
thrust T0, the record's start thrust held constant: what a performance flight tells the engine model of
``toolkit.study.engine``; with ``scale_std`` it is known to that fraction), ``<surface>_cmd`` is the simulator's
servo command when the record has it.

A suite's top-level ``thrust`` says how its data system knows the thrust (``THRUST_KINDS``): "known" (default: a
thrust balance, or the rehearsal handing the estimator the simulator's thrust — the ideal), "throttle" (the log
records the throttle only: the study's estimation model carries an engine model, ``toolkit.study.engine``).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import InputError, SpecError
from toolkit.timehistory import TimeHistory

SUITES_DIR = Path(__file__).resolve().parent / "suites"
_KEYS = {"noise_std", "bias", "bias_std", "scale", "quantum", "latency_s", "rate_hz", "antialias_hz", "source",
         "jitter_s", "scale_std", "servo_lag_s"}
_NON_NEGATIVE = ("noise_std", "bias_std", "quantum", "latency_s", "jitter_s", "scale_std", "servo_lag_s")
DERIVED = ("alpha_inertial", "beta_inertial", "thrust_model", "thrust_trim")
THRUST_KINDS = ("known", "throttle")


@dataclass(frozen=True)
class ChannelSensor:
    """One sensor channel; all values in the SI unit of ``channel`` (``source``: true channel it measures)."""

    channel: str
    noise_std: float = 0.0
    bias: float = 0.0
    bias_std: float = 0.0
    scale: float = 1.0
    quantum: float = 0.0
    latency_s: float = 0.0
    rate_hz: float | None = None
    antialias_hz: float | None = None
    source: str | None = None
    jitter_s: float = 0.0
    scale_std: float = 0.0
    servo_lag_s: float = 0.0


@dataclass(frozen=True)
class SensorSuite:
    name: str
    rate_hz: float  # output grid; 0 keeps the record's grid
    sensors: dict[str, ChannelSensor]
    passthrough: tuple[str, ...] | str = ()
    description: str = ""
    path: str | None = None
    thrust: str = "known"  # THRUST_KINDS: how the data system knows the thrust (module docstring)

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "rate_hz": self.rate_hz, "description": self.description,
               "passthrough": self.passthrough, "sensors": {k: asdict(v) for k, v in self.sensors.items()}}
        return out if self.thrust == "known" else {**out, "thrust": self.thrust}


def available_suites() -> list[str]:
    return sorted(p.stem for p in SUITES_DIR.glob("*.toml"))


def load_suite(name_or_path: str | Path) -> SensorSuite:
    """A named suite (``ideal``, ``hobby``, ``fti`` …) or a TOML file; errors name the file and key."""
    p = Path(name_or_path)
    if p.suffix != ".toml":
        p = SUITES_DIR / f"{name_or_path}.toml"
        if not p.is_file():
            raise InputError(f"unknown sensor suite '{name_or_path}' (available: {', '.join(available_suites())})")
    if not p.is_file():
        raise InputError(f"{p}: no such sensor-suite file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{p}: {exc}") from exc
    data = _with_base(p, data, ())
    rate = data.get("rate_hz", 0.0)
    if not isinstance(rate, (int, float)) or rate < 0:
        raise SpecError(f"{p}: rate_hz must be a non-negative number, got {rate!r}")
    sensors: dict[str, ChannelSensor] = {}
    for ch, spec in data.get("channels", {}).items():
        unknown = set(spec) - _KEYS
        if unknown:
            raise SpecError(f"{p}: [channels.{ch}] unknown key(s) {', '.join(sorted(unknown))}")
        for k, v in spec.items():
            if k != "source" and (not isinstance(v, (int, float)) or not math.isfinite(v)):
                raise SpecError(f"{p}: [channels.{ch}] {k} must be a number, got {v!r}")
            if k in _NON_NEGATIVE and v < 0:
                raise SpecError(f"{p}: [channels.{ch}] {k} must be >= 0, got {v}")
            if k in ("rate_hz", "antialias_hz") and v <= 0:
                raise SpecError(f"{p}: [channels.{ch}] {k} must be > 0, got {v}")
        values: dict[str, Any] = {k: (v if k == "source" else float(v)) for k, v in spec.items()}
        sensors[ch] = ChannelSensor(ch, **values)
    passthrough = data.get("passthrough", [])
    pt: tuple[str, ...] | str = passthrough if passthrough == "all" else tuple(passthrough)
    thrust = data.get("thrust", "known")
    if thrust not in THRUST_KINDS:
        raise SpecError(f"{p}: thrust = {thrust!r} is not one of {', '.join(THRUST_KINDS)}")
    return SensorSuite(str(data.get("name", p.stem)), float(rate), sensors, pt, str(data.get("description", "")),
                       str(p), thrust)


def _with_base(p: Path, data: dict[str, Any], seen: tuple[str, ...]) -> dict[str, Any]:
    """A suite that names ``base`` (another suite) is that suite with this file's keys: its top-level keys replace
    the base's, and each ``[channels.X]`` table replaces or adds keys of the base's channel X (a changed logging
    set-up written as the change alone)."""
    base = data.get("base")
    if base is None:
        return data
    bp = SUITES_DIR / f"{base}.toml"
    if not isinstance(base, str) or not bp.is_file() or base in seen:
        raise SpecError(f"{p}: base = {base!r} is not another suite (available: {', '.join(available_suites())})")
    try:
        parent = _with_base(bp, tomllib.loads(bp.read_text(encoding="utf-8")), (*seen, base))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{bp}: {exc}") from exc
    channels = {k: dict(v) for k, v in parent.get("channels", {}).items()}
    for ch, spec in data.get("channels", {}).items():
        channels[ch] = {**channels.get(ch, {}), **spec}
    return {**parent, **{k: v for k, v in data.items() if k != "base"}, "channels": channels}


def butter2_coefficients(cutoff_hz: float, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """2nd-order Butterworth low-pass by the bilinear transform s = (2/Δt)(z − 1)/(z + 1) without pre-warping
    (Oppenheim & Schafer, Discrete-Time Signal Processing, 3rd ed., 2010, section 7.2.3): the digital response at
    ω is the analog one at (2/Δt)·tan(ωΔt/2) = ω·(1 + (ωΔt)²/12 + ...), so the low band keeps the analog filter's
    phase (its group delay √2/(2π·fc) at DC exactly), which is what the pre-processing undoes
    (``toolkit.study.alignment``). Pre-warping at fc puts the −3 dB point on fc but scales the low band's delay by
    tan(πfc/fs)/(πfc/fs): +1.2 % (0.09 ms) for 30 Hz at 500 Hz, a skew between filtered and unfiltered channels of
    the size that biases the derivatives (docs/inputs.md, "The fti acquisition in the pre-processing")."""
    if not 0 < cutoff_hz < fs_hz / 2:
        raise InputError(f"anti-alias cut-off {cutoff_hz} Hz must be between 0 and Nyquist ({fs_hz / 2} Hz)")
    k = math.pi * cutoff_hz / fs_hz
    q = math.sqrt(2.0)
    norm = 1.0 / (1.0 + q * k + k * k)
    b = np.array([k * k, 2 * k * k, k * k]) * norm
    a = np.array([1.0, 2 * (k * k - 1) * norm, (1 - q * k + k * k) * norm])
    return b, a


def lowpass(x: np.ndarray, cutoff_hz: float, fs_hz: float) -> np.ndarray:
    """Filter ``x`` (initialised at steady state on x[0], so a trimmed record does not ring).

    ``scipy.signal.lfilter`` (transposed direct form II, compiled) with the steady-state initial conditions for
    x[0]; it agrees with the direct-form-I recursion ``lowpass_reference`` to rounding (≤ 1e-14 relative), 25×
    faster on a 15 000-sample record."""
    from scipy.signal import lfilter, lfilter_zi

    b, a = butter2_coefficients(cutoff_hz, fs_hz)
    x = np.asarray(x, float)
    if x.size == 0:
        return x.copy()
    y, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
    return y


def lowpass_reference(x: np.ndarray, cutoff_hz: float, fs_hz: float) -> np.ndarray:
    """The same filter as an explicit direct-form-I recursion (the reference of ``lowpass``; slow)."""
    b, a = butter2_coefficients(cutoff_hz, fs_hz)
    y = np.empty_like(x)
    x1 = x2 = y1 = y2 = float(x[0])
    b0, b1, b2, a1, a2 = float(b[0]), float(b[1]), float(b[2]), float(a[1]), float(a[2])
    for i, xi in enumerate(x.tolist()):
        yi = b0 * xi + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
        x2, x1, y2, y1 = x1, xi, y1, yi
        y[i] = yi
    return y


def _delay(t: np.ndarray, x: np.ndarray, latency: float) -> np.ndarray:
    """x(t − latency) on the record grid; exact index shift when latency is a multiple of the step."""
    if latency == 0:
        return x.copy()
    dt = (t[-1] - t[0]) / (t.size - 1)
    shift = latency / dt
    if abs(shift - round(shift)) < 1e-9:
        n = round(shift)
        return np.concatenate([np.full(min(n, x.size), x[0]), x[: max(x.size - n, 0)]])
    return np.interp(t - latency, t, x, left=x[0])


def _sample(t_rec: np.ndarray, x: np.ndarray, t_out: np.ndarray) -> np.ndarray:
    """Values at output times: exact picks where the output grid falls on record samples, else interpolation."""
    idx = np.searchsorted(t_rec, t_out)
    idx = np.clip(idx, 0, t_rec.size - 1)
    exact = np.isclose(t_rec[idx], t_out, rtol=0, atol=1e-9)
    out = np.interp(t_out, t_rec, x)
    out[exact] = x[idx[exact]]
    return out


DERIVED_UNITS = {"alpha_inertial": "rad", "beta_inertial": "rad", "thrust_model": "N", "thrust_trim": "N"}


def derived(record: TimeHistory, name: str) -> np.ndarray:
    """A derived source channel of the true record (``DERIVED``; the module docstring says what each is)."""
    need = {"alpha_inertial": ("u", "w", "ug", "wg"), "beta_inertial": ("u", "v", "w", "ug", "vg", "wg"),
            "thrust_model": ("thrust", "throttle", "V"), "thrust_trim": ("thrust",)}[name]
    missing = [c for c in need if c not in record]
    if missing:
        raise InputError(f"derived sensor source '{name}' needs the record channels {', '.join(missing)}")
    if name == "thrust_model":
        thr, v = record["throttle"], record["V"]
        return float(record["thrust"][0]) * (thr / thr[0]) * (float(v[0]) / v)
    if name == "thrust_trim":
        return np.full(record.time.size, float(record["thrust"][0]))
    # the inertial velocity in body axes: the air-relative one plus the wind (JSBSim: v_aero = v − wind)
    u, v, w = record["u"] + record["ug"], record["v"] + record["vg"], record["w"] + record["wg"]
    if name == "alpha_inertial":
        return np.arctan2(w, u)
    return np.arcsin(v / np.sqrt(u * u + v * v + w * w))


def _jittered(t: np.ndarray, jitter_s: float, rng: np.random.Generator) -> np.ndarray:
    """Sample times with the time stamp's error: the value logged at t_k is the channel at t_k + e_k."""
    if jitter_s <= 0:
        return t
    return t + rng.normal(0.0, jitter_s, size=t.size)


def measure(record: TimeHistory, suite: SensorSuite | str | Path, rng: np.random.Generator | int) -> TimeHistory:
    """Apply the sensor suite to a true record. ``rng``: a Generator, or an int seed (recorded in the metadata)."""
    s = suite if isinstance(suite, SensorSuite) else load_suite(suite)
    seed = None
    if isinstance(rng, (int, np.integer)):
        seed = int(rng)
        rng = np.random.default_rng(seed)
    if not isinstance(rng, np.random.Generator):
        raise InputError("measure needs a numpy.random.Generator or an integer seed")
    t = record.time
    fs = 1.0 / record.dt
    if s.rate_hz > 0:
        if s.rate_hz > fs * (1 + 1e-9):
            raise InputError(f"sensor suite '{s.name}' rate {s.rate_hz} Hz exceeds the record rate {fs:g} Hz")
        n = math.floor((t[-1] - t[0]) * s.rate_hz + 1e-9) + 1
        t_out = t[0] + np.arange(n) / s.rate_hz
    else:
        t_out = t.copy()
    channels: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for name, sen in s.sensors.items():
        src = sen.source or name
        if src not in record and src not in DERIVED:
            raise InputError(f"sensor suite '{s.name}' measures channel '{src}' which is not in the record "
                             f"(channels: {', '.join(record.names)})")
        x = record[src] if src in record else derived(record, src)
        if sen.antialias_hz is not None:
            if not sen.antialias_hz < fs / 2:
                raise InputError(f"sensor suite '{s.name}', channel '{name}': anti-alias cut-off "
                                 f"{sen.antialias_hz:g} Hz is not below the record's Nyquist frequency {fs / 2:g} Hz "
                                 "(simulate with a higher record_hz)")
            x = lowpass(x, sen.antialias_hz, fs)
        x = _delay(t, x, sen.latency_s)
        if sen.rate_hz is not None and sen.rate_hz < (s.rate_hz or fs) * (1 - 1e-9):
            # the sensor updates at its own (lower) rate; the output grid holds the last update
            t_upd = t[0] + np.arange(math.floor((t[-1] - t[0]) * sen.rate_hz + 1e-9) + 1) / sen.rate_hz
            upd = _sample(t, x, _jittered(t_upd, sen.jitter_s, rng))
            k = np.searchsorted(t_upd, t_out + 1e-9, side="right") - 1
            y = upd[np.clip(k, 0, None)]
        else:
            y = _sample(t, x, _jittered(t_out, sen.jitter_s, rng))
        bias = sen.bias + (rng.normal(0.0, sen.bias_std) if sen.bias_std > 0 else 0.0)
        scale = sen.scale * (1.0 + rng.normal(0.0, sen.scale_std)) if sen.scale_std > 0 else sen.scale
        y = scale * y + bias
        if sen.noise_std > 0:
            y = y + rng.normal(0.0, sen.noise_std, size=y.size)
        if sen.quantum > 0:
            y = np.round(y / sen.quantum) * sen.quantum
        channels[name] = y
        units[name] = record.units[src] if src in record else DERIVED_UNITS[src]
    pt = [n for n in record.names if n not in s.sensors] if s.passthrough == "all" else list(s.passthrough)
    for n in pt:
        if n not in record:
            raise InputError(f"sensor suite '{s.name}' passes through channel '{n}' which is not in the record")
        channels[n] = _sample(t, record[n], t_out)
        units[n] = record.units[n]
    seeds = dict(record.meta.get("seeds", {}))
    seeds["sensors"] = seed if seed is not None else "generator supplied by caller"
    meta = {**record.meta, "kind": "measured", "sensors": s.to_dict(), "seeds": seeds}
    return TimeHistory(t_out, channels, units, meta)
