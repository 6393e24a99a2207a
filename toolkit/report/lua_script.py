"""The ArduPilot Lua script that flies a test card's input on a switch (one script per card).

The script overrides one servo output at the loop rate with the designed sequence about the trim PWM it reads at
the switch press, one pass per press: the build-up pass at reduced amplitude first, then the full-amplitude
passes with the briefed polarity. It holds the surface at trim (stick fixed) for the free response, hands the
surface back when the switch is released (an abort during the input) and switches to the recovery mode when a
knock-it-off limit it can see is broken (bank, pitch, airspeed, load factor). Every loop it logs its own
DataFlash message ``SIDX`` (maneuver id, pass, step, state, commanded deflection, PWM) so that the maneuvers can
be found and aligned in the log by id (``toolkit.io`` reads ``SIDX``).

Bindings used (ArduPilot ``libraries/AP_Scripting/docs/docs.lua``): ``millis``, ``rc:get_pwm``,
``SRV_Channels:find_channel``, ``SRV_Channels:get_output_pwm``, ``SRV_Channels:set_output_pwm_chan_timeout``,
``ahrs:get_roll``, ``ahrs:get_pitch``, ``ahrs:airspeed_estimate``, ``ahrs:get_accel``, ``vehicle:get_mode``,
``vehicle:set_mode``, ``logger:write``, ``gcs:send_text``. ArduPilot runs Lua 5.3; the script uses nothing beyond
it (checked with ``luac -p`` of Lua 5.4 in the tests).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import jinja2
import numpy as np

from toolkit.atomic import write_text
from toolkit.channels import SURFACE_CHANNELS
from toolkit.errors import InputError
from toolkit.report.cards import card_mode, signal_runs
from toolkit.report.content import StudyReport
from toolkit.units import G0

# ArduPlane flight-mode numbers (ArduPlane/mode.h, enum Mode::Number).
PLANE_MODES = {"MANUAL": 0, "CIRCLE": 1, "STABILIZE": 2, "TRAINING": 3, "ACRO": 4, "FBWA": 5, "FBWB": 6,
               "CRUISE": 7, "AUTOTUNE": 8, "AUTO": 10, "RTL": 11, "LOITER": 12}
# SERVOn_FUNCTION of the surfaces the toolkit designs inputs for (SRV_Channel.h, enum Aux_servo_function_t).
SERVO_FUNCTIONS = {"aileron": 4, "elevator": 19, "rudder": 21}
MAX_STEPS = 400  # table entries per pass: a 8 s continuous input at 50 Hz; keeps the script's heap small
LOG_NAME = "SIDX"  # not one of ArduPilot's own names (SIDS/SIDD are the SystemID mode's)
STATES = {"idle": 0, "input": 1, "free": 2, "abort": 3, "done": 4}


class PwmMap(Protocol):
    """A servo calibration: trim PWM [µs] and the PWM of a deflection [rad] (``toolkit.io.servos.Servo``)."""

    @property
    def output(self) -> int: ...

    @property
    def trim_us(self) -> float: ...

    def pwm(self, value: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class ScriptLimits:
    """Knock-it-off limits the autopilot can see (SI; load factor in g)."""

    bank_max_rad: float
    pitch_max_rad: float
    nz_min: float
    nz_max: float
    airspeed_min_mps: float
    airspeed_max_mps: float


@dataclass(frozen=True)
class CardScript:
    """Everything the script of one card needs, already in the autopilot's units (ms, µs, degrees)."""

    card_id: str
    maneuver_id: int  # 1..255, the SIDX Id of this card
    name: str
    surface: str
    servo_function: int
    servo_output: int  # SERVOn of the calibration, for the comments and the set-up check
    step_end_ms: tuple[int, ...]  # end of each step from the start of the input
    pass_factors: tuple[float, ...]  # signed amplitude factor per pass (0.5 build-up, +1, −1 ...)
    pass_pwm: tuple[tuple[int, ...], ...]  # per pass, per step: PWM offset from trim [µs]
    pass_deg: tuple[tuple[float, ...], ...]  # per pass, per step: commanded deflection about trim [deg]
    free_response_ms: int
    limits: ScriptLimits
    control_mode: str
    recovery_mode: str
    switch_rc: int
    switch_high_us: int
    loop_ms: int
    source: str  # run id and design hash, written into the header

    @property
    def input_ms(self) -> int:
        return self.step_end_ms[-1] if self.step_end_ms else 0


def _steps(time: np.ndarray, signal: np.ndarray, loop_s: float) -> list[tuple[float, float]]:
    """(duration [s], deflection [rad]) runs from the first to the last non-zero sample (``cards.signal_runs``); a
    continuous signal with more runs than the table holds is sampled at the loop period first."""
    runs = signal_runs(time, signal)
    if len(runs) <= MAX_STEPS:
        return runs
    dt = float(np.median(np.diff(np.asarray(time, dtype=float))))
    s = np.asarray(signal, dtype=float)
    nz = np.flatnonzero(np.abs(s) > 1e-12)
    s = s[nz[0]:nz[-1] + 1]
    grid = np.arange(0.0, s.size * dt, loop_s)
    vals = np.interp(grid, np.arange(s.size) * dt, s)
    if vals.size > MAX_STEPS:
        raise InputError(f"input of {grid[-1] + loop_s:.1f} s needs {vals.size} table entries at the "
                         f"{1 / loop_s:.0f} Hz loop: more than the {MAX_STEPS} a script holds")
    return [(loop_s, float(v)) for v in vals]


def pass_factors(repeats: int, alternate_polarity: bool, first_run_pct: float) -> tuple[float, ...]:
    """The passes a card flies: the build-up at ``first_run_pct`` % (when below 100), then ``repeats`` full
    passes, alternating polarity when briefed."""
    out = [first_run_pct / 100.0] if first_run_pct < 100.0 else []
    for k in range(max(1, repeats)):
        out.append(-1.0 if alternate_polarity and k % 2 == 1 else 1.0)
    return tuple(out)


def build_card_script(*, card_id: str, maneuver_id: int, name: str, surface: str, time: np.ndarray,
                      signal: np.ndarray, servo: PwmMap, passes: Sequence[float], free_response_s: float,
                      limits: ScriptLimits, control_mode: str, recovery_mode: str, switch_rc: int,
                      switch_high_us: int = 1700, loop_hz: float = 50.0, source: str = "") -> CardScript:
    """The card's script content from the designed input (``signal`` [rad] about trim on ``time`` [s])."""
    if surface not in SERVO_FUNCTIONS:
        raise InputError(f"card {card_id}: no ArduPilot servo function for surface '{surface}' "
                         f"(scripted inputs for {', '.join(SERVO_FUNCTIONS)})")
    for mode in (control_mode, recovery_mode):
        if mode not in PLANE_MODES:
            raise InputError(f"card {card_id}: unknown ArduPlane mode '{mode}' ({', '.join(PLANE_MODES)})")
    if not 1 <= maneuver_id <= 255:
        raise InputError(f"card {card_id}: maneuver id {maneuver_id} must be 1..255 (one byte in SIDX)")
    if not 1 <= switch_rc <= 16:
        raise InputError(f"card {card_id}: switch RC channel {switch_rc} must be 1..16")
    if not 1.0 <= loop_hz <= 100.0:
        raise InputError(f"card {card_id}: loop rate {loop_hz:g} Hz must be 1..100 Hz")
    loop_s = 1.0 / loop_hz
    steps = _steps(time, signal, loop_s)
    if not steps:
        raise InputError(f"card {card_id}: maneuver '{name}' has no input (the signal is zero)")
    ends = np.cumsum([d for d, _ in steps])
    defl = np.array([v for _, v in steps])
    pwm_rows, deg_rows = [], []
    for f in passes:
        pwm = np.asarray(servo.pwm(f * defl), dtype=float) - float(servo.trim_us)
        pwm_rows.append(tuple(round(x) for x in pwm))
        deg_rows.append(tuple(round(math.degrees(f * v), 3) for v in defl))
    return CardScript(
        card_id=card_id, maneuver_id=maneuver_id, name=name, surface=surface,
        servo_function=SERVO_FUNCTIONS[surface], servo_output=int(servo.output),
        step_end_ms=tuple(round(1000 * e) for e in ends), pass_factors=tuple(float(f) for f in passes),
        pass_pwm=tuple(pwm_rows), pass_deg=tuple(deg_rows), free_response_ms=round(1000 * free_response_s),
        limits=limits, control_mode=control_mode, recovery_mode=recovery_mode, switch_rc=switch_rc,
        switch_high_us=switch_high_us, loop_ms=round(1000 * loop_s), source=source)


_ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).with_name("templates")), autoescape=False,
                          keep_trailing_newline=True, undefined=jinja2.StrictUndefined)


def _lua_list(values: Sequence[float | int]) -> str:
    return "{" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values) + "}"


def render_lua(cs: CardScript) -> str:
    """The Lua source of the card's script."""
    lim = cs.limits
    return _ENV.get_template("card_script.lua.j2").render(
        cs=cs, lua_list=_lua_list, log_name=LOG_NAME, states=STATES, g0=G0,
        control_mode_number=PLANE_MODES[cs.control_mode], recovery_mode_number=PLANE_MODES[cs.recovery_mode],
        bank_max_deg=math.degrees(lim.bank_max_rad), pitch_max_deg=math.degrees(lim.pitch_max_rad))


def write_lua(cs: CardScript, path: Path) -> Path:
    write_text(path, render_lua(cs))
    return path


def card_scripts(rep: StudyReport, servos: Mapping[str, PwmMap], switch_rc: int = 6) -> dict[str, CardScript]:
    """The script of every maneuver card of the study report whose surface has a servo calibration, by file name
    (``<card id>.lua``).

    ``servos``: the aircraft's servo calibration by channel ("de", "da", "dr"; ``toolkit.io.servos``); the limits
    are the briefing's knock-it-off limits; the passes those of the card (build-up, repeats, polarity)."""
    br = rep.spec.briefing
    limits = ScriptLimits(br.bank_max_rad, br.pitch_max_rad, br.load_factor_min, br.load_factor_max,
                          br.airspeed_min_mps, br.airspeed_max_mps)
    out = {}
    for i, m in enumerate(rep.maneuvers, start=1):
        card_id = f"{br.card_prefix}-{i:02d}"
        channel = SURFACE_CHANNELS[m.spec.surface]
        if channel not in servos:  # the card says it has no script and is flown by hand
            continue
        mode = card_mode(m, br.control_mode)
        cs = build_card_script(
            card_id=card_id, maneuver_id=i, name=m.spec.name, surface=m.spec.surface, time=m.time, signal=m.signal,
            servo=servos[channel], passes=pass_factors(m.spec.repeats, m.spec.alternate_polarity,
                                                       br.first_run_amplitude_pct),
            free_response_s=m.spec.free_response_s, limits=limits, control_mode=mode,
            recovery_mode=br.recovery_mode, switch_rc=switch_rc, source=f"run {rep.run_id}, design "
                                                                          f"{rep.spec.sha256[:12]}")
        out[f"{card_id}.lua"] = cs
    return out
