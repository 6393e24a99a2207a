"""The study's calls into the other stages, one small function each (trim, prediction, truth, input design,
simulation, sensors), so the pipeline and the experiment see one stable interface.

SI and radians throughout; the maneuver's full input (quiet time, the design, free response, repeats with
alternating polarity) is assembled here from one designed repeat.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolkit.errors import ToolkitError
from toolkit.inputs import OMEGA_DT, Constraints, InputDesign, design_input
from toolkit.study import alignment
from toolkit.study.alignment import Acquisition
from toolkit.study.records import SERVO_PROPERTY
from toolkit.study.scenario import Scenario
from toolkit.study.schema import SCHEMA, SPECTRAL_DESIGNS
from toolkit.study.spec import Condition, ManeuverSpec, StudySpec
from toolkit.timehistory import TimeHistory
from toolkit.units import G0

SURFACE_CHANNEL = {"elevator": "de", "aileron": "da", "rudder": "dr"}
AUTO_MODE = {"elevator": "short_period", "aileron": "roll", "rudder": "dutch_roll"}
# Sweeps/multisines without a band: from half the lowest to three times the highest mode of the axis
# (input_design.md §2: ω_min ≈ ½–⅓ of the lowest mode, ω_max ≈ 2–3× the highest).
BAND_LOW, BAND_HIGH = 0.5, 3.0
# Record at least 4 periods of the lowest frequency (Tischler & Remple 2012, restated in input_design.md §2).
MIN_PERIODS = 4.0
# Integration rate of the rehearsal. JSBSim integrates the body rates by rectangular Euler: for a mode λ the
# simulated eigenvalue is ln(1 + λΔt)/Δt ≈ λ(1 − λΔt/2), a relative error |λ|Δt/2 that scales every moment
# derivative identified from the record. Trainer roll mode |λ| ≈ 11 /s: 1.1 % at the model's 480 Hz (the
# lateral filter error's "Lδa 2 % low" was mostly this), 0.11 % at 4800 Hz. The rate is also a multiple of the
# sensor rate so that the designed input steps (on the sensor grid) fall on integration steps.
STUDY_MIN_RATE_HZ = 4800.0
# Record rate ceiling: high enough that the anti-alias filters (fti 30 Hz) run well below the record's Nyquist
# frequency, low enough to keep the records small.
MAX_RECORD_HZ = 500.0


@dataclass(frozen=True)
class StudyMode:
    name: str  # "short_period", "phugoid", "dutch_roll", "roll", "spiral"
    omega_n: float  # rad/s (break frequency |λ| for a real root)
    zeta: float
    source: str = "prediction"


def trim(aircraft: str, cond: Condition) -> Any:
    """Trim at the condition, with the aircraft's servo model switched on when it has one."""
    from toolkit.simulate.trim import trim as sim_trim

    if has_servo_model(aircraft):
        return sim_trim(aircraft, cond.airspeed_mps, cond.altitude_m, cond.flight_path_rad,
                        parameters={SERVO_PROPERTY: 1.0})
    return sim_trim(aircraft, cond.airspeed_mps, cond.altitude_m, cond.flight_path_rad)


def has_servo_model(aircraft: str) -> bool:
    from toolkit.aircraft import find_aircraft

    xml = find_aircraft(aircraft).xml_path
    return xml is not None and xml.is_file() and SERVO_PROPERTY in xml.read_text(encoding="utf-8")


def integration_rate(aircraft_hz: float, sensor_hz: float) -> float:
    """The smallest multiple of the sensor rate that is at least the aircraft's rate and STUDY_MIN_RATE_HZ."""
    need = max(aircraft_hz, STUDY_MIN_RATE_HZ)
    return sensor_hz * math.ceil(need / sensor_hz - 1e-9)


def predict(aircraft: str, trim_point: Any) -> tuple[dict[str, float], list[StudyMode], list[str]]:
    """DATCOM-style prediction at the trim point: derivatives (non-dimensional and dimensional) and modes."""
    from toolkit.predict.model import predict as datcom

    res = datcom(aircraft, trim_point.speed_mps, trim_point.altitude_m, weight_n=trim_point.mass_kg * G0)
    values = {**res.nondimensional, **res.dimensional}
    return values, modes_of(res.modes, "prediction"), []


def modes_of(table: Mapping[str, Mapping[str, Any]], source: str) -> list[StudyMode]:
    """Modes from a {name: {wn_rad_s, zeta} | {eigenvalue: [re, im]} | {real: [...]}} table."""
    out = []
    for name, m in table.items():
        if "wn_rad_s" in m:
            out.append(StudyMode(name, float(m["wn_rad_s"]), float(m["zeta"]), source))
        elif "eigenvalue" in m and m["eigenvalue"][0] != 0:
            out.append(StudyMode(name, abs(float(m["eigenvalue"][0])), 1.0, source))
    return out


def truth(aircraft: str, trim_point: Any) -> tuple[dict[str, float], list[StudyMode]]:
    """The simulator's derivatives at the trim point, and the modes of its linear model (for the report)."""
    from toolkit.simulate.linear import truth_modes
    from toolkit.simulate.truth import truth as sim_truth

    t = sim_truth(trim_point)
    modes = [StudyMode(m.name, float(m.omega_n), float(m.zeta), "truth") for m in truth_modes(t).values()]
    return {**t.nondimensional, **t.dimensional}, modes


def target_mode(m: ManeuverSpec, modes: Sequence[StudyMode]) -> StudyMode | None:
    want = AUTO_MODE[m.surface] if m.target_mode == "auto" else m.target_mode
    for mode in modes:
        if mode.name == want:
            return mode
    return None


def design(m: ManeuverSpec, modes: Sequence[StudyMode], rate_hz: float) -> tuple[InputDesign, tuple]:
    """One repeat of the maneuver's input, timed from the predicted mode; (design, (Δt, ω_n, rule text))."""
    mode = target_mode(m, modes)
    if mode is None and not m.step_s and m.design not in SPECTRAL_DESIGNS:
        raise ToolkitError(f"maneuver '{m.name}': no predicted {m.target_mode} mode to time the {m.design} from; "
                           "give step_s in the spec")
    omega = mode.omega_n if mode else math.nan
    ch = SURFACE_CHANNEL[m.surface]
    cons = Constraints(quiet_before_s=m.quiet_before_s, quiet_after_s=m.free_response_s)
    dt = 1.0 / rate_hz
    if m.design in SPECTRAL_DESIGNS:
        axis = [x for x in modes if x.name in _AXIS_MODES[m.surface]] or list(modes)
        lo = m.f_min_hz or BAND_LOW * min(x.omega_n for x in axis) / (2 * math.pi)
        hi = m.f_max_hz or BAND_HIGH * max(x.omega_n for x in axis) / (2 * math.pi)
        dur = m.duration_s or max(MIN_PERIODS / lo, 10.0)
        d = design_input(m.design, amplitude=m.amplitude_rad, dt=dt, surfaces=(ch,), band_hz=(lo, hi),
                         duration_s=dur, constraints=cons, name=m.name, seed=0)
        return d, (0.0, omega, f"band {lo:.2f}–{hi:.2f} Hz over {dur:.0f} s")
    kind = "multistep" if m.design == "multistep" else m.design
    d = design_input(kind, amplitude=m.amplitude_rad, dt=dt, surfaces=(ch,), omega_n=None if m.step_s else omega,
                     step_s=m.step_s or None, sequence=list(m.sequence) or None, constraints=cons, name=m.name)
    step = float(d.settings.get("step_s", m.step_s or OMEGA_DT.get(kind, 1.6) / omega))
    if mode is None:  # only with a given step (checked above)
        return d, (step, omega, f"Δt given: {step:.2f} s")
    rule = (f"Δt given: {step:.2f} s" if m.step_s else
            f"ω_n·Δt = {OMEGA_DT.get(kind, 1.6):g} on the {mode.name.replace('_', ' ')} ({omega:.2f} rad/s)")
    return d, (step, omega, rule)


_AXIS_MODES = {"elevator": ("short_period", "phugoid"), "aileron": ("roll", "dutch_roll"),
               "rudder": ("dutch_roll", "roll")}


def full_input(d: InputDesign, m: ManeuverSpec) -> TimeHistory:
    """The flown sequence: the designed repeat ``m.repeats`` times, polarity alternating when asked."""
    ch = SURFACE_CHANNEL[m.surface]
    one = d.signals[ch]
    signs = [-1.0 if (m.alternate_polarity and k % 2) else 1.0 for k in range(m.repeats)]
    sig = np.concatenate([one * k for k in signs])
    t = d.dt * np.arange(sig.size)
    # a design on several surfaces (the input-design comparison's lateral designs) flies all of them
    chans = {c: (np.concatenate([d.signals[c] * k for k in signs]) if c in d.signals else np.zeros_like(sig))
             for c in ("de", "da", "dr")}
    return TimeHistory(t, chans, {c: "rad" for c in chans},
                       {"maneuver": m.name, "repeats": m.repeats, "deflection": "perturbation from trim"})


def simulate(spec: StudySpec, trim_point: Any, d: InputDesign, m: ManeuverSpec, seed: int,
             rate_hz: float | None = None, integrators: Mapping[str, str] | None = None) -> TimeHistory:
    """Fly the maneuver from trim with the spec's turbulence; the true record at the sensor rate. ``rate_hz``:
    integration rate (default ``integration_rate``); ``integrators``: JSBSim integration methods
    (``toolkit.simulate.run``; default JSBSim's)."""
    from toolkit.simulate.run import simulate as sim

    inputs = full_input(d, m)
    rate = integration_rate(trim_point.rate_hz, spec.sensor_rate_hz) if rate_hz is None else rate_hz
    scenario = spec.scenario(m.condition)
    wings_level = getattr(m, "other_axes", "free") == "wings_level"
    actuator, actuated = actuator_of(spec, trim_point, rate)
    true = sim(trim_point, inputs, inputs.duration, turbulence=turbulence_of(scenario), seed=seed, rate_hz=rate,
               record_hz=record_rate(rate, spec.sensor_rate_hz), integrators=dict(integrators or {}) or None,
               wings_level=wings_level, actuator=actuator, actuated=actuated)
    return with_commands(true, inputs, trim_point.controls, held=("da", "dr") if wings_level else ())


def actuator_of(spec: StudySpec, trim_point: Any, rate_hz: float) -> tuple[Any, tuple[str, ...]]:
    """The rehearsal's actuator and the surfaces it moves (spec [actuator]): with model 'auto' the surfaces the
    aircraft's FCS moves to a step command within one frame (``simulate.actuator.instant_surfaces``, probed at the
    integration rate), none for 'none' or when every surface has its own actuator (the trainer's servo model)."""
    from toolkit.simulate.actuator import Actuator, instant_surfaces

    cfg = actuator_settings(spec)
    if cfg["model"] == "none":
        return None, ()
    surfaces = instant_surfaces(trim_point, rate_hz)
    if not surfaces:
        return None, ()
    limit = float(cfg["rate_limit_deg_s"])
    return Actuator(float(cfg["bandwidth_rad_s"]), math.radians(limit) if limit > 0 else math.inf), surfaces


def actuator_note(spec: StudySpec, trim_point: Any) -> str | None:
    """The report's line on the rehearsal's actuator at the study's integration rate (None: none flown)."""
    rate = integration_rate(trim_point.rate_hz, spec.sensor_rate_hz)
    act, surfaces = actuator_of(spec, trim_point, rate)
    if act is None:
        return None
    limit = act.to_dict()["rate_limit_rad_s"]
    return (f"actuator: the {spec.aircraft} FCS moves {', '.join(surfaces)} to a step command within one frame (no "
            f"actuator dynamics); the rehearsal flies them behind a first-order lag of {act.bandwidth_rad_s:g} rad/s"
            + (f" with a {math.degrees(limit):g} °/s rate limit" if limit else "")
            + " (spec [actuator]) and the estimators take their measured positions unshifted")


def actuator_settings(spec: StudySpec) -> dict[str, Any]:
    """The spec's [actuator] table over the schema's defaults (a spec object built without one gets them)."""
    return {**{k: key.default for k, key in SCHEMA["actuator"].items()}, **dict(spec.raw.get("actuator") or {})}


def with_commands(true: TimeHistory, inputs: TimeHistory, trim_controls: Mapping[str, float],
                  held: Sequence[str] = ()) -> TimeHistory:
    """The true record with the servo commands ``<surface>_cmd`` [rad]: trim plus the flown input, held between
    the input's samples as the simulator holds it (what ArduPilot's RCOU logs). On ``held`` surfaces the model's
    own hold (wings level) commands the servo and the record keeps no command: the surface position stands in for
    it (no study structure reads those surfaces on a wings-level maneuver)."""
    t = true.time
    idx = np.clip(np.floor(t / inputs.dt + 1e-9).astype(int), 0, inputs.time.size - 1)
    new = {}
    for ch in ("de", "da", "dr"):
        if ch not in true:
            continue
        if ch in held or ch not in inputs:
            new[f"{ch}_cmd"] = true[ch].copy()
        else:
            new[f"{ch}_cmd"] = trim_controls.get(ch, float(true[ch][0])) + inputs[ch][idx]
    return true.with_channels(new, {n: "rad" for n in new})


def record_rate(integration_hz: float, wanted_hz: float) -> float:
    """The highest record rate ≤ MAX_RECORD_HZ the simulator can decimate to (it divides the integration rate)
    on which the sensor grid ``wanted_hz`` falls exactly (an integer multiple of it); the integration rate
    itself when there is none."""
    for n in range(1, int(integration_hz // wanted_hz) + 1):
        rate = integration_hz / n
        if rate > max(MAX_RECORD_HZ, wanted_hz) + 1e-9:
            continue
        if abs(integration_hz - n * rate) < 1e-9 and abs(rate / wanted_hz - round(rate / wanted_hz)) < 1e-9:
            return rate
    return integration_hz


def turbulence_of(scenario: Scenario) -> Any:
    """The simulator's turbulence for the scenario's resolved turbulence: none in calm air (the structures' reading
    too), else JSBSim's Milspec at the level's or the spec's wind speed at 20 ft and the level's severity index."""
    from toolkit.simulate.run import Turbulence

    tu = scenario.turbulence
    if tu.calm:
        return None
    # the level names the exceedance curve JSBSim reads above 1000 ft, with the spec's W20 when it gave one
    return Turbulence(severity=tu.level, w20_mps=tu.w20_mps) if tu.override else Turbulence(severity=tu.level)


def measure(spec: StudySpec, true: TimeHistory, rng: np.random.Generator) -> TimeHistory:
    from toolkit import sensors

    return sensors.measure(true, spec.sensor_suite, rng)


def channel_delays(suite_name: str) -> dict[str, Acquisition]:
    """Known acquisition chain of each measured channel (``alignment.Acquisition``: latency, the anti-alias filter
    (2nd-order Butterworth), the hold interval of a channel sampled slower than the grid); its ``delay_s`` is the
    low-frequency delay τ + √2/(2π·fc) + half the hold."""
    from toolkit import sensors

    suite = sensors.load_suite(suite_name)
    out = {}
    for name, c in suite.sensors.items():
        hold = 1.0 / c.rate_hz if c.rate_hz and (not suite.rate_hz or c.rate_hz < suite.rate_hz) else 0.0
        a = Acquisition(c.latency_s, c.antialias_hz, hold)
        if a:
            out[name] = a
    return out


def servo_lags(suite_name: str) -> dict[str, float]:
    """The servo lag [s] of each channel that logs a servo command (``servo_lag_s`` of the suite)."""
    from toolkit import sensors

    return {n: c.servo_lag_s for n, c in sensors.load_suite(suite_name).sensors.items() if c.servo_lag_s > 0}


def surfaces_from_commands(th: TimeHistory, lags: Mapping[str, float],
                           rate_limits: Mapping[str, float] | None = None) -> TimeHistory:
    """Surface positions from logged servo commands through the known servo lag (channels in ``lags``; trainer.xml's
    servo: 25 /s) and, for the channels in ``rate_limits`` [rad/s], its rate limit: the held command through the
    zero-order-hold first-order lag from rest at u_0 (``simulate.actuator.lag_rate_limited``)."""
    from toolkit.simulate.actuator import lag_rate_limited

    lim = dict(rate_limits or {})
    dt = float(th.time[1] - th.time[0]) if th.time.size > 1 else 1.0
    new = {n: lag_rate_limited(th[n], dt, 1.0 / tau, lim.get(n, math.inf)) for n, tau in lags.items() if n in th}
    meta: dict[str, Any] = {"servo_lag_s": dict(lags)}
    if lim:
        meta["servo_rate_limit_rad_s"] = lim
    return th.with_channels(new, {n: th.units[n] for n in new}).with_meta(**meta) if new else th


def servo_model(lags: Mapping[str, float], actuator: Mapping[str, Any] | None
                ) -> tuple[dict[str, float], dict[str, float]]:
    """The servo the pre-processing reconstructs the surfaces through (lag [s] and rate limit [rad/s] per logged
    command): the suite's ``servo_lag_s``, except where the rehearsal flew a surface behind its own actuator (a
    true record's ``actuator`` meta, ``simulate.actuator``): that actuator is the rehearsal's servo, and the flight's
    pre-processing would know its servo as well (a bench step test), so its lag and rate limit are the ones used."""
    out, lim, act = dict(lags), {}, dict(actuator or {})
    for s in act.get("surfaces", ()):
        if s in out:
            out[s] = 1.0 / float(act["bandwidth_rad_s"])
            if act.get("rate_limit_rad_s"):
                lim[s] = float(act["rate_limit_rad_s"])
    return out, lim


def align(th: TimeHistory, delays: Mapping[str, float | Acquisition]) -> TimeHistory:
    """Time-skew correction (data compatibility, Jategaonkar 2015, Sect. 10.2): every channel corrected for its known
    acquisition chain (``channel_delays``; a number is a pure latency [s]) by ``alignment.align``: the exact phase of
    the latency and the anti-alias filter on the grid's channels, each of them with the gain of all the suite's
    filters (so all share it) but the surface readings the filter error takes as measurements
    (``structures.SENSED_SURFACES``: their noise stays white, as the filter error's measurement model has it), the
    held channels by linear interpolation."""
    from toolkit.study.structures import SENSED_SURFACES

    return alignment.align(th, delays, white=SENSED_SURFACES)


def matched_surfaces(th: TimeHistory, lags: Mapping[str, float], delays: Mapping[str, float | Acquisition]
                     ) -> TimeHistory:
    """The surfaces reconstructed from held servo commands (``surfaces_from_commands``, the channels of ``lags``)
    given the suite's filter gain as ``align`` gives its unfiltered channels (``alignment.matched``)."""
    names = [n for n in lags if n in th]
    return alignment.matched(th, names, delays) if names else th
