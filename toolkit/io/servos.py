"""Servo calibration: ArduPilot servo PWM [µs] ⇄ surface deflection [rad] through ``servos.toml``.

File layout (``aircraft_models/<name>/servos.toml``; docs/logs.md has the full description)::

    [[servo]]
    output = 2            # SERVO2_* parameters, RCOU.C2
    function = 19         # SERVOn_FUNCTION (4 aileron, 19 elevator, 21 rudder, 70 throttle, ...)
    channel = "de"        # toolkit channel it drives: de, da, dr (rad) or throttle (0..1)
    min_us = 1000         # SERVOn_MIN / _TRIM / _MAX / _REVERSED as set in the autopilot
    trim_us = 1500
    max_us = 2000
    reversed = true
    deg_per_us = 0.04     # linear calibration about trim, sign included, deflection = k·(pwm − trim) ...
    # ... or a measured table (monotonic in µs):  table_us = [...]  table_deg = [...]

The calibration maps PWM to the physical deflection as measured on the aircraft, so ``reversed`` does not
enter the deflection; it is part of the set-up the calibration was measured with and is checked against
the log's SERVOn_REVERSED. Any difference between this file and the log's SERVOn_FUNCTION/MIN/TRIM/MAX/
REVERSED is an error naming the output (the calibration would not describe the logged servos).

Normalised command (ArduPilot SRV_Channel::pwm_from_angle inverted; ../shared/notes/mavlink.md section 5):
u = (pwm − TRIM)/(MAX − TRIM) above trim, (pwm − TRIM)/(TRIM − MIN) below, negated when reversed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from toolkit.errors import InputError, LogError
from toolkit.paths import aircraft_dir
from toolkit.tomlfile import read_toml
from toolkit.units import DEG

FUNCTIONS: dict[int, str] = {4: "aileron", 19: "elevator", 21: "rudder", 70: "throttle", 2: "flap",
                             3: "flap_auto", 24: "flaperon_left", 25: "flaperon_right", 77: "elevon_left",
                             78: "elevon_right", 79: "vtail_left", 80: "vtail_right"}
SURFACE_CHANNELS = ("de", "da", "dr")
ELEVONS = ("elevon_left", "elevon_right")  # each surface's own deflection, trailing edge down positive
_CHANNEL_FUNCTION = {"da": 4, "de": 19, "dr": 21, "throttle": 70, "elevon_left": 77, "elevon_right": 78}


def demix_elevons(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elevator and aileron equivalents of two elevons (trailing edge down positive each):
    de = (δL + δR)/2, da = (δL − δR)/2, so +da (left down, right up) rolls right wing down, as for ailerons
    (toolkit.simulate sign conventions)."""
    return 0.5 * (left + right), 0.5 * (left - right)


def mix_elevons(de: np.ndarray, da: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`demix_elevons`: δL = de + da, δR = de − da."""
    return de + da, de - da


@dataclass(frozen=True)
class Servo:
    output: int
    function: int
    channel: str
    min_us: float
    trim_us: float
    max_us: float
    reversed: bool
    deg_per_us: float | None = None
    table_us: tuple[float, ...] = ()
    table_deg: tuple[float, ...] = ()

    def _slope(self) -> float:
        """``deg_per_us`` of a linear calibration (InputError when the servo has neither it nor a table)."""
        if self.deg_per_us is None:
            raise InputError(f"servo output {self.output} ({self.channel}): no deg_per_us and no table_us/table_deg")
        return float(self.deg_per_us)

    def deflection(self, pwm: np.ndarray) -> np.ndarray:
        """Surface deflection [rad] (or throttle 0..1) from PWM [µs]."""
        pwm = np.asarray(pwm, dtype=float)
        if self.channel == "throttle":
            return np.clip((pwm - self.min_us) / (self.max_us - self.min_us), 0.0, 1.0)
        if self.table_us:
            return np.interp(pwm, self.table_us, self.table_deg) * DEG
        return (pwm - self.trim_us) * self._slope() * DEG

    def pwm(self, value: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`deflection`: PWM [µs, float] for a deflection [rad] or throttle 0..1."""
        v = np.asarray(value, dtype=float)
        if self.channel == "throttle":
            return self.min_us + np.clip(v, 0.0, 1.0) * (self.max_us - self.min_us)
        if self.table_us:
            deg, us = np.asarray(self.table_deg), np.asarray(self.table_us)
            order = np.argsort(deg)
            return np.interp(v / DEG, deg[order], us[order])
        return self.trim_us + v / DEG / self._slope()

    def normalised(self, pwm: np.ndarray) -> np.ndarray:
        """ArduPilot's normalised command u ∈ [−1, 1] (mavlink.md section 5)."""
        d = np.asarray(pwm, dtype=float) - self.trim_us
        up = max(self.max_us - self.trim_us, 1e-9)
        down = max(self.trim_us - self.min_us, 1e-9)
        u = np.where(d > 0, d / up, d / down)
        return -u if self.reversed else u

    def pwm_from_normalised(self, u: np.ndarray) -> np.ndarray:
        """ArduPilot's forward map (SRV_Channel::pwm_from_angle, mavlink.md section 5), unrounded [µs]."""
        u = -np.asarray(u, dtype=float) if self.reversed else np.asarray(u, dtype=float)
        return np.where(u > 0, self.trim_us + u * (self.max_us - self.trim_us),
                        self.trim_us + u * (self.trim_us - self.min_us))

    def quantum(self) -> float:
        """Deflection [rad] of one logged PWM step (1 µs): the logging quantization of this channel."""
        if self.channel == "throttle":
            return 1.0 / (self.max_us - self.min_us)
        if self.table_us:
            slopes = np.abs(np.diff(self.table_deg) / np.diff(self.table_us))
            return float(slopes.max()) * DEG
        return abs(self._slope()) * DEG


@dataclass(frozen=True)
class ServoSet:
    path: Path
    servos: tuple[Servo, ...]

    def by_channel(self) -> dict[str, Servo]:
        """The first servo of every channel (a channel may have several, e.g. split elevator halves)."""
        out: dict[str, Servo] = {}
        for s in self.servos:
            out.setdefault(s.channel, s)
        return out

    def groups(self) -> dict[str, list[Servo]]:
        """Every servo of every channel; the channel's deflection is the mean of theirs."""
        out: dict[str, list[Servo]] = {}
        for s in self.servos:
            out.setdefault(s.channel, []).append(s)
        return out

    def check_against(self, params: Mapping[str, float], log: Path, outputs_logged: int) -> None:
        """LogError naming the first SERVOn setting of the log that differs from this calibration."""
        for s in self.servos:
            if s.output > outputs_logged:
                raise LogError(f"{self.path}: servo output {s.output} ({s.channel}) is not in the log {log} "
                               f"(RCOU has C1..C{outputs_logged})")
            expect = {"FUNCTION": s.function, "MIN": s.min_us, "TRIM": s.trim_us, "MAX": s.max_us,
                      "REVERSED": int(s.reversed)}
            for key, want in expect.items():
                name = f"SERVO{s.output}_{key}"
                if name not in params:
                    old = f"RC{s.output}_{'REV' if key == 'REVERSED' else key}"  # pre-3.8 parameter names
                    if key == "FUNCTION" or old not in params:
                        continue
                    got = params[old]
                    if key == "REVERSED":
                        got = 1.0 if got < 0 else 0.0
                else:
                    got = params[name]
                if not math.isclose(float(got), float(want), abs_tol=0.5):
                    raise LogError(
                        f"{self.path}: servo output {s.output} ({s.channel}) does not match the log {log}: "
                        f"{name} is {got:g} in the log, {want:g} in the calibration")


def load_servos(path: str | Path) -> ServoSet:
    p = Path(path)
    data = read_toml(p, "servo calibration file")
    entries = data.get("servo")
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{p}: no [[servo]] tables")
    servos = []
    seen: set[str] = set()
    outputs: set[int] = set()
    for k, e in enumerate(entries, start=1):
        where = f"{p}, [[servo]] #{k}"
        try:
            s = Servo(
                output=int(e["output"]), function=int(e["function"]), channel=str(e["channel"]),
                min_us=float(e["min_us"]), trim_us=float(e["trim_us"]), max_us=float(e["max_us"]),
                reversed=bool(e.get("reversed", False)),
                deg_per_us=None if "deg_per_us" not in e else float(e["deg_per_us"]),
                table_us=tuple(float(x) for x in e.get("table_us", ())),
                table_deg=tuple(float(x) for x in e.get("table_deg", ())),
            )
        except KeyError as exc:
            raise InputError(f"{where}: missing key {exc}") from None
        except (TypeError, ValueError) as exc:
            raise InputError(f"{where}: {exc}") from None
        _validate(s, where)
        if s.output in outputs:
            raise InputError(f"{where}: servo output {s.output} is calibrated twice")
        outputs.add(s.output)
        seen.add(s.channel)
        servos.append(s)
    if seen & set(ELEVONS):
        if not set(ELEVONS) <= seen:
            raise InputError(f"{p}: elevons need both elevon_left and elevon_right")
        if seen & {"de", "da"}:
            raise InputError(f"{p}: elevons and a separate elevator/aileron servo cannot both give de/da")
    return ServoSet(p, tuple(servos))


def _validate(s: Servo, where: str) -> None:
    if s.channel not in _CHANNEL_FUNCTION:
        raise InputError(f"{where}: channel '{s.channel}' is not one of {', '.join(_CHANNEL_FUNCTION)}")
    if _CHANNEL_FUNCTION.get(s.channel) != s.function:
        raise InputError(f"{where}: function {s.function} ({FUNCTIONS.get(s.function, '?')}) does not drive "
                         f"channel '{s.channel}' (expected {_CHANNEL_FUNCTION[s.channel]})")
    if not s.min_us < s.max_us or not s.min_us <= s.trim_us <= s.max_us:
        raise InputError(f"{where}: needs min_us <= trim_us <= max_us with min < max")
    if s.channel == "throttle":
        return
    if s.table_us:
        if len(s.table_us) != len(s.table_deg) or len(s.table_us) < 2:
            raise InputError(f"{where}: table_us and table_deg need the same length (at least 2)")
        if np.any(np.diff(s.table_us) <= 0):
            raise InputError(f"{where}: table_us must increase")
        d = np.diff(s.table_deg)
        if not (np.all(d > 0) or np.all(d < 0)):
            raise InputError(f"{where}: table_deg must be strictly monotonic (one deflection per PWM)")
    elif s.deg_per_us is None or s.deg_per_us == 0:
        raise InputError(f"{where}: give a non-zero deg_per_us or a table_us/table_deg pair")


def servos_for(aircraft: str) -> ServoSet:
    """The calibration of ``aircraft`` (``aircraft_models/<name>/servos.toml``)."""
    p = aircraft_dir(aircraft) / "servos.toml"
    if not p.is_file():
        raise InputError(f"aircraft '{aircraft}' has no servo calibration ({p} is missing)")
    return load_servos(p)


def servo_params(servos: ServoSet) -> dict[str, float]:
    """The SERVOn_* parameters an autopilot with this set-up would log (used by the exporters)."""
    out: dict[str, float] = {}
    for s in servos.servos:
        out.update({f"SERVO{s.output}_FUNCTION": s.function, f"SERVO{s.output}_MIN": s.min_us,
                    f"SERVO{s.output}_TRIM": s.trim_us, f"SERVO{s.output}_MAX": s.max_us,
                    f"SERVO{s.output}_REVERSED": int(s.reversed)})
    return out


_TEMPLATE_CHANNEL = {4: "da", 19: "de", 21: "dr", 70: "throttle", 77: "elevon_left", 78: "elevon_right"}


def servo_template(params: Mapping[str, float], source: str) -> str:
    """A servos.toml skeleton with the log's SERVOn set-up; deflections must still be measured (``deg_per_us``
    is left at 0, which load_servos refuses until it is filled in or replaced by a table)."""
    lines = [f"# Servo calibration skeleton written from {source} (SERVOn_* parameters of that log).",
             "# Measure each surface's deflection against PWM and fill in deg_per_us (sign included, toolkit",
             "# conventions: elevator trailing edge down positive) or a table_us/table_deg pair.", ""]
    found = 0
    for k in range(1, 17):
        fn = int(params.get(f"SERVO{k}_FUNCTION", -1))
        if fn not in _TEMPLATE_CHANNEL:
            continue
        found += 1
        ch = _TEMPLATE_CHANNEL[fn]
        lines += ["[[servo]]", f"output = {k}", f"function = {fn}          # {FUNCTIONS[fn]}", f'channel = "{ch}"',
                  f"min_us = {params.get(f'SERVO{k}_MIN', 1100):g}",
                  f"trim_us = {params.get(f'SERVO{k}_TRIM', 1500):g}",
                  f"max_us = {params.get(f'SERVO{k}_MAX', 1900):g}",
                  f"reversed = {'true' if params.get(f'SERVO{k}_REVERSED', 0) else 'false'}"]
        if ch != "throttle":
            lines.append("deg_per_us = 0.0      # MEASURE")
        lines.append("")
    if not found:
        raise LogError(f"{source}: no SERVOn_FUNCTION with a surface or throttle function in the log's parameters")
    return "\n".join(lines)
