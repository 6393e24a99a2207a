"""Trim an aircraft at (true airspeed, altitude, flight-path angle) with JSBSim's FULL trim.

Recipe (jsbsim.md section 1): set the IC, start the engines, set the mixture, ``run_ic()``, FULL trim
(u̇→throttle, ẇ→α, q̇→pitch trim, v̇→φ, ṗ→aileron, ṙ→rudder). A failed trim raises ``TrimError`` naming the
condition and the axis whose acceleration stayed largest (relative to FGTrim's tolerance) and any control at
its limit. The trimmed state is returned as a plain, picklable ``TrimPoint``; ``simulate`` and ``truth`` redo
the same deterministic trim in their own FDM.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import jsbsim

from toolkit.aircraft import Aircraft, find_aircraft
from toolkit.errors import InputError, TrimError
from toolkit.simulate.fdm import (
    Props,
    apply_parameters,
    captured_log,
    jsbsim_version,
    model_source,
    new_fdm,
    surface_map,
)
from toolkit.simulate.trimcheck import controls_at_limit, describe, free_flight
from toolkit.simulate.turboprop import balance_with_torque, running_increment, zero_time_engines
from toolkit.units import DEG, FT, G0, KT, LBF, PSF, SLUG, SLUG_FT2

# The wind azimuth ψw [rad] every flight's turbulence is generated with (``atmosphere/psiw-rad``, set by
# ``simulate`` when it switches the turbulence on): north, as calm air. The flights have no mean wind, so JSBSim's own
# value would be atan2 of the trim's 1e-13 fps round-off wind, 0 or π by chance (issue 19).
TURBULENCE_WIND_AZIMUTH_RAD = 0.0

# FGTrim tolerances: 1e-3 ft/s^2 on translational, 1e-4 rad/s^2 on angular accelerations (FGTrim.cpp).
_AXES: tuple[tuple[str, str, float], ...] = (
    ("accelerations/udot-ft_sec2", "udot (throttle / thrust)", 1e-3),
    ("accelerations/wdot-ft_sec2", "wdot (angle of attack / lift)", 1e-3),
    ("accelerations/qdot-rad_sec2", "qdot (pitch trim / elevator)", 1e-4),
    ("accelerations/vdot-ft_sec2", "vdot (bank angle)", 1e-3),
    ("accelerations/pdot-rad_sec2", "pdot (aileron)", 1e-4),
    ("accelerations/rdot-rad_sec2", "rdot (rudder)", 1e-4),
)
# A trimmed state must hold these accelerations (10x FGTrim's tolerance, which it meets on success).
_RESIDUAL_FACTOR = 10.0


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed flight condition (SI, rad). Plain data: picklable, JSON-able through ``to_dict()``."""

    aircraft: str
    speed_mps: float  # requested true airspeed
    altitude_m: float  # above sea level
    gamma_rad: float  # flight-path angle
    rate_hz: float  # integration rate used for the trim (and default for simulate)
    parameters: dict[str, float]  # model parameter overrides applied before the trim
    state: dict[str, float]  # V alpha beta phi theta psi p q r u v w h qbar (SI)
    controls: dict[str, float]  # de da dr [rad] (measured positions), throttle [0..1]
    commands: dict[str, float]  # JSBSim trim command properties -> value (to rebuild the trim)
    thrust_N: float
    mass_kg: float
    inertia_kgm2: dict[str, float]  # Ixx Iyy Izz Ixz; Ixz = ∫xz dm (tensor element −Ixz), = −JSBSim's ixz
    geometry: dict[str, float]  # S_m2, b_m, cbar_m
    rho_kgm3: float
    residuals: dict[str, float]  # trim accelerations at the solution (JSBSim units)
    # apparent gravity at the trim [m/s²]: the specific force of the unaccelerated trimmed flight, i.e. JSBSim's
    # gravitation less the rotating Earth's centrifugal part (and the Coriolis part of the trim's velocity);
    # 9.764 on the equator at 100 m where standard gravity is 9.807 (docs/notes/2026-12-study.md, item 18)
    gravity_mps2: float = G0
    # FGWinds' wind azimuth ψw (``atmosphere/psiw-rad``) the flights fly their turbulence with: its Milspec gusts
    # are the filters' rotated by it. With no wind JSBSim leaves it atan2 of the trim's round-off wind (0 on the
    # trainer, π on the c172p: the pitch gust flipped against the down gust, issue 19); ``simulate`` holds it at
    # TURBULENCE_WIND_AZIMUTH_RAD, and the gust structures rotate by this field
    wind_azimuth_rad: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)

    def condition(self) -> dict[str, Any]:
        """The requested flight condition, for metadata and error messages."""
        return {
            "aircraft": self.aircraft,
            "speed_mps": self.speed_mps,
            "speed_kts": self.speed_mps / KT,
            "altitude_m": self.altitude_m,
            "altitude_ft": self.altitude_m / FT,
            "gamma_rad": self.gamma_rad,
        }

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrimPoint:
        """Inverse of ``to_dict`` (e.g. after a JSON round trip)."""
        try:
            return cls(**{k: data[k] for k in cls.__dataclass_fields__ if k in data})
        except TypeError as exc:
            raise InputError(f"not a trim point: {exc}") from None


def describe_condition(aircraft: str, speed_mps: float, altitude_m: float, gamma_rad: float) -> str:
    return (
        f"aircraft '{aircraft}' at {speed_mps / KT:.1f} kt TAS ({speed_mps:.2f} m/s), "
        f"{altitude_m / FT:.0f} ft ({altitude_m:.1f} m), flight-path angle {gamma_rad / DEG:.2f} deg"
    )


_NAMES = {p.split("/")[-1].split("-")[0]: name for p, name, _ in _AXES}
_SORRY = re.compile(r"(\w+) doesn't appear to be trimmable")
_ROW = re.compile(r"^\s*(.+?)\s*:\s*(\S+)\s+(\w+)\s*:\s*(\S+)\s+Tolerance:\s*(\S+)\s+Failed", re.M)


def _failing_axes(log: str) -> str:
    """Name the failing axis from FGTrim's own report (its 'not trimmable' line and its axis table)."""
    parts = [f"{_NAMES.get(a, a)} is not trimmable" for a in dict.fromkeys(_SORRY.findall(log))]
    rows = [f"{_NAMES.get(m[2], m[2])} = {m[3]} with {m[0].lower()} at {m[1]}" for m in _ROW.findall(log)]
    if rows:
        parts.append("failed axes: " + "; ".join(rows))
    return ". ".join(parts) if parts else "the trim solver did not converge"


def trimmed_fdm(
    aircraft: str | Aircraft,
    speed_mps: float,
    altitude_m: float,
    gamma_rad: float = 0.0,
    *,
    rate_hz: float | None = None,
    parameters: Mapping[str, float] | None = None,
    frozen_rates: bool = False,
) -> tuple[jsbsim.FGFDMExec, Props, Aircraft]:
    """An FDM trimmed at the condition (internal to toolkit.simulate; the FDM does not leave this package).

    ``frozen_rates``: the model copy whose α̇, β̇ are properties of ours, at 0 (the truth's FDM, ``new_fdm``).
    """
    ac = find_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    for label, value in (("speed", speed_mps), ("altitude", altitude_m), ("flight-path angle", gamma_rad)):
        if not math.isfinite(value):
            raise InputError(f"trim {label} is not finite: {value}")
    if speed_mps <= 0:
        raise InputError(f"trim speed must be positive, got {speed_mps} m/s")
    if abs(gamma_rad) > math.radians(30):
        raise InputError(f"trim flight-path angle {math.degrees(gamma_rad):.1f} deg is outside ±30 deg")
    cond = describe_condition(ac.name, speed_mps, altitude_m, gamma_rad)
    params = {**ac.settings.get("parameters", {}), **dict(parameters or {})}
    mixtures = _mixtures(ac)
    fdm, props = _fgtrim(ac, speed_mps, altitude_m, gamma_rad, rate_hz, params, mixtures, frozen_rates, cond)
    n1 = zero_time_engines(props)
    if n1:  # turboprops: the torque FGTrim cannot see (toolkit.simulate.turboprop)
        other, other_props = _fgtrim(ac, speed_mps, altitude_m, gamma_rad, rate_hz, params, mixtures, frozen_rates,
                                     cond)
        inc = running_increment(other, other_props)
        balance_with_torque(fdm, props, read_state(props), inc, cond)
        props.resume = n1
        props.increment = {p: float(v) for p, v in zip(_INCREMENT_AXES, inc, strict=True)}
    bad = [name for p, name, tol in _AXES if not abs(_residual(props, p)) <= _RESIDUAL_FACTOR * tol]
    if bad:
        raise TrimError(f"trim for {cond} left residual accelerations on {', '.join(bad)}")
    return fdm, props, ac


def _mixtures(ac: Aircraft) -> list[float | None]:
    """Piston engines: trim adjusts the throttle only, so a list of mixtures is tried in order (jsbsim.md §1)."""
    mix = ac.settings["jsbsim"].get("mixture")
    return [None] if mix is None else ([float(m) for m in mix] if isinstance(mix, list) else [float(mix)])


_INCREMENT_AXES = ("accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2", "accelerations/vdot-ft_sec2",
                   "accelerations/pdot-rad_sec2", "accelerations/rdot-rad_sec2")


def _residual(props: Props, path: str) -> float:
    """The trim's acceleration on one axis with the engines running (the zero-time value plus the turboprop's)."""
    return props.get(path) + props.increment.get(path, 0.0)


def _fgtrim(ac: Aircraft, speed_mps: float, altitude_m: float, gamma_rad: float, rate_hz: float | None,
            params: dict[str, float], mixtures: list[float | None], frozen_rates: bool, cond: str
            ) -> tuple[jsbsim.FGFDMExec, Props]:
    """JSBSim's FULL trim, one mixture after the other until one trims; ``TrimError`` names the failing axes."""
    first_error = ""
    for attempt, mixture in enumerate(mixtures):
        fdm = new_fdm(ac, rate_hz, frozen_rates=frozen_rates)
        props = Props(fdm)
        try:
            apply_parameters(fdm, params)
        except InputError as exc:
            raise InputError(f"parameter override for {ac.name}: {exc}") from None
        fdm["ic/h-sl-ft"] = altitude_m / FT
        fdm["ic/vt-fps"] = speed_mps / FT
        fdm["ic/gamma-deg"] = math.degrees(gamma_rad)
        fdm["ic/psi-true-deg"] = 0.0
        fdm["ic/beta-deg"] = 0.0
        fdm["ic/phi-deg"] = 0.0
        fdm["propulsion/set-running"] = -1
        if mixture is not None:
            fdm["fcs/mixture-cmd-norm"] = mixture  # after set-running, which forces 1
        fdm.run_ic()
        start_engines(fdm, props, mixture)
        with captured_log() as log:
            solver = jsbsim.FGTrim(fdm, jsbsim.TrimMode.FULL)
            failed = not solver.do_trim()
            if failed:
                solver.report()
        if not failed:
            break
        if attempt == 0:
            first_error = _failing_axes("".join(log)) + _engine_state(props)
    else:
        tried = f" (mixtures tried: {', '.join(f'{m:g}' for m in mixtures)})" if len(mixtures) > 1 else ""
        raise TrimError(f"trim failed for {cond}: {first_error}{tried}")
    return fdm, props


# How a failed trim's message marks an engine that did not run (``_engine_state``); the callers that explain a failed
# trim (commands.trim, study.template) look for it: an engine not running fails the trim at any speed.
ENGINE_STOPPED = "NOT RUNNING"


def _engines(props: Props) -> list[str]:
    out: list[str] = []
    while props.has(f"propulsion/engine[{len(out)}]/set-running"):
        out.append(f"propulsion/engine[{len(out)}]")
    return out


def _engine_state(props: Props) -> str:
    """What the engines did at the failed trim, so a thrust axis failure names its cause."""
    engines = _engines(props)
    if not engines:
        return ". The model has no engine (no <propulsion>): the udot axis has no control"
    parts = []
    for e in engines:
        running = props.get(f"{e}/set-running") >= 0.5
        rpm = props.get(f"{e}/engine-rpm") if props.has(f"{e}/engine-rpm") else math.nan
        thrust = props.get(f"{e}/thrust-lbs") if props.has(f"{e}/thrust-lbs") else math.nan
        # JSBSim's electric engine (power-hp, no engine-rpm or n2) never sets its running flag, even at full thrust
        electric = props.has(f"{e}/power-hp") and not (props.has(f"{e}/engine-rpm") or props.has(f"{e}/n2"))
        state = "electric" if electric else ("running" if running else ENGINE_STOPPED)
        turning = f", {rpm:.0f} rpm" if math.isfinite(rpm) else ""
        parts.append(f"{e.split('/')[-1]} {state}{turning}, thrust {thrust * LBF:.0f} N")
    return ". Engines at the failed trim: " + "; ".join(parts)


def start_engines(fdm: jsbsim.FGFDMExec, props: Props, mixture: float | None) -> None:
    """Engines that ``run_ic()`` left stopped are started again (c182, c310: the IC pass stops a piston engine
    whose constant-speed propeller has not spun up), magnetos on, the mixture set again; a second ``run_ic()``
    brings them to steady state."""
    stopped = [e for e in _engines(props) if props.get(f"{e}/set-running") < 0.5]
    if not stopped:
        return
    fdm["propulsion/set-running"] = -1
    if props.has("propulsion/magneto_cmd"):
        props.set("propulsion/magneto_cmd", 3.0)
    if mixture is not None:
        fdm["fcs/mixture-cmd-norm"] = mixture
    fdm.run_ic()


def trim_commands(props: Props, ac: Aircraft) -> dict[str, float]:
    names = {ac.settings["throttle"]["command"]}
    for s in ac.settings.get("surfaces", {}).values():
        names.add(s["command"])
        names.update(s.get("sum_with", []))
    names.update(ac.settings.get("trim_commands", []))
    if ac.settings["jsbsim"].get("mixture") is not None:
        names.add("fcs/mixture-cmd-norm")
    return {n: props.get(n) for n in sorted(names) if props.node(n) is not None}


def read_state(props: Props) -> dict[str, float]:
    g = props.get
    return {
        "V": g("velocities/vt-fps") * FT,
        "alpha": g("aero/alpha-rad"),
        "beta": g("aero/beta-rad"),
        "phi": g("attitude/phi-rad"),
        "theta": g("attitude/theta-rad"),
        "psi": g("attitude/psi-rad"),
        "p": g("velocities/p-rad_sec"),
        "q": g("velocities/q-rad_sec"),
        "r": g("velocities/r-rad_sec"),
        "u": g("velocities/u-aero-fps") * FT,
        "v": g("velocities/v-aero-fps") * FT,
        "w": g("velocities/w-aero-fps") * FT,
        "h": g("position/h-sl-ft") * FT,
        "qbar": g("aero/qbar-psf") * PSF,
    }


def trim(
    aircraft: str,
    speed_mps: float,
    altitude_m: float,
    gamma_rad: float = 0.0,
    *,
    rate_hz: float | None = None,
    parameters: Mapping[str, float] | None = None,
) -> TrimPoint:
    """Trim ``aircraft`` at true airspeed [m/s], altitude ASL [m], flight-path angle [rad] (wings level, β = 0).

    ``parameters`` overrides model properties before the trim (``{"Cmq": -12}`` means ``aero/param/Cmq``).
    Raises ``TrimError`` (condition and failing axis named) or ``InputError`` (bad argument, unknown property).
    The trim is checked in ``trimcheck.DRIFT_S`` of free flight with the controls held: an axis that drifts more
    than its allowed residual explains is a ``TrimError`` naming the axis, its drift and the engines' power.
    """
    fdm, props, ac = trimmed_fdm(aircraft, speed_mps, altitude_m, gamma_rad, rate_hz=rate_hz, parameters=parameters)
    surfaces = surface_map_cached(fdm, ac)
    controls = {ch: props.get(s.position) for ch, s in surfaces.items()}
    controls["throttle"] = props.get(ac.settings["throttle"]["command"])
    g = props.get
    point = TrimPoint(
        aircraft=ac.name,
        speed_mps=float(speed_mps),
        altitude_m=float(altitude_m),
        gamma_rad=float(gamma_rad),
        rate_hz=1.0 / fdm.get_delta_t(),
        parameters={k: float(v) for k, v in (parameters or {}).items()},
        state=read_state(props),
        controls=controls,
        commands=trim_commands(props, ac),
        thrust_N=g("forces/fbx-prop-lbs") * LBF,
        mass_kg=g("inertia/mass-slugs") * SLUG,
        inertia_kgm2={
            "Ixx": g("inertia/ixx-slugs_ft2") * SLUG_FT2,
            "Iyy": g("inertia/iyy-slugs_ft2") * SLUG_FT2,
            "Izz": g("inertia/izz-slugs_ft2") * SLUG_FT2,
            "Ixz": -g("inertia/ixz-slugs_ft2") * SLUG_FT2,  # conventional ∫xz dm (JSBSim's ixz is its negative)
        },
        geometry={
            "S_m2": g("metrics/Sw-sqft") * FT**2,
            "b_m": g("metrics/bw-ft") * FT,
            "cbar_m": g("metrics/cbarw-ft") * FT,
        },
        rho_kgm3=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
        residuals={p.split("/")[-1]: _residual(props, p) for p, _, _ in _AXES},
        gravity_mps2=_apparent_gravity(props),
        wind_azimuth_rad=TURBULENCE_WIND_AZIMUTH_RAD,
        versions=_versions(),
    )
    # the trim checked in flight (toolkit.simulate.trimcheck): this FDM is not used again, so it flies the check
    drift = free_flight(fdm, props)
    if drift.exceeded():
        ranges = {ch: (s.min_rad, s.max_rad) for ch, s in surfaces.items()}
        raise TrimError(f"trim for {describe_condition(ac.name, speed_mps, altitude_m, gamma_rad)} is "
                        + describe(drift, controls_at_limit(controls, ranges)))
    return point


def _apparent_gravity(props: Props) -> float:
    """Apparent gravity [m/s²] of a trimmed FDM: |total non-gravitational force| / mass. In the unaccelerated trim it
    balances the gravitation less the centrifugal acceleration of JSBSim's rotating Earth (and the Coriolis term of
    the trim's velocity): the g of a flat-Earth model of the same flight. With ``simulation/gravity-model = 0`` at
    the equator and 100 m: GM/r² − Ω²r = 9.798 − 0.034 = 9.764 m/s² (WGS-84 GM and Ω: NIMA TR8350.2, 3rd ed.,
    Table 3.1)."""
    f = math.hypot(*(props.get(p) for p in ("forces/fbx-total-lbs", "forces/fby-total-lbs", "forces/fbz-total-lbs")))
    return f * LBF / (props.get("inertia/mass-slugs") * SLUG)


def _versions() -> dict[str, str]:
    import platform

    import numpy

    from toolkit import __version__

    return {"jsbsim": jsbsim_version(), "toolkit": __version__, "numpy": numpy.__version__,
            "python": platform.python_version()}


_SURFACE_CACHE: dict[tuple[str, str, int, float], dict[str, Any]] = {}


def surface_map_cached(fdm: jsbsim.FGFDMExec, ac: Aircraft) -> dict[str, Any]:
    """Surface map per aircraft (the probe runs run_ic(); do it on a separate FDM so the trim is untouched).
    Keyed by the model file and its modification time: an edited XML is probed again."""
    xml = model_source(ac)
    key = (ac.name, str(xml), xml.stat().st_mtime_ns, fdm.get_delta_t())
    if key not in _SURFACE_CACHE:
        probe = new_fdm(ac, 1.0 / fdm.get_delta_t())
        probe["propulsion/set-running"] = -1
        probe.run_ic()
        _SURFACE_CACHE[key] = surface_map(probe, ac)
    return _SURFACE_CACHE[key]
