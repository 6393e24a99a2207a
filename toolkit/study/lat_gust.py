"""``lat_gust_ned``: the lateral-directional model with JSBSim's Milspec gusts as states in the frame it draws them.

Why (issue 19; measured on the c172p study, light turbulence, from the true records: ``benchmarks/lat_gust_frame.py``):
- FGWinds forms JSBSim's yaw gust ξr from the east gust (ξ̇r = −ξr/τr + (π/3b)·v̇g) and its pitch gust from the
  down gust, then rotates u, v and p, q (not r) by the mean wind's azimuth ``atmosphere/psiw-rad`` and (ξp, ξq, ξr)
  north-east-down into body axes. After the trim the calm mean wind is 1e-13 fps of round-off and psiw 0 or π by
  chance (0.008, 6.283, 3.141, 3.145 rad on four c172p trims at 1500-3000 ft): with π the yaw and pitch gusts are
  correlated with the side and vertical gusts the wrong way round (the regression factor of the NED yaw gust on
  the east gust's lag −0.98 to −1.00 instead of +1.00; ``rotary_gust_regression``). That, not the heading, was
  the c172p study's lateral miss (``lat_gust`` FE Nv +20 %, +15 σ; Ndr −5 σ): ``toolkit.simulate.run`` now sets
  psiw = 0 (north) with the turbulence, and the factor is +0.98 to +1.02 on every flight.
- An aircraft without a wing leveller wanders 9-32° in heading and 6-18° in bank during the aileron and rudder
  doublets (the trainer 12-49° and 10-19°: its hold serves the elevator maneuvers only), so the body side gust is
  not the east gust alone: the north and down gusts put 0.12-0.44 m/s rms into it (1-9 % of its variance), and
  ψ, φ mix the roll and pitch gusts into the body yaw gust (0.004-0.005 of 0.04 rad/s). This structure carries the
  gusts in the frame JSBSim draws them (north-east-down, psiw = 0) and rotates them with the measured attitude; r_y,
  the NED→body rows (Etkin & Reid 1996, Eq. 4.5,4).

The structure: the derivatives, biases and moment equations of ``lat_gust`` (``blocks.lateral_moments``), and
- states (v, p, r, ug, vg, wg, pg, zq, zr): v the inertial body side velocity about the trim [m/s], kinematic
  v̇ = ay + g cosθ sinφ − r u + p w (Etkin & Reid 1996, Eq. 4.7,1; ``blocks.body_side_acceleration``);
  ug, vg, wg the gusts north, east, down [m/s]; pg JSBSim's roll gust ξp [rad/s]; zq = ξq − (π/4b)·wg and
  zr = ξr − (π/3b)·vg the noise-free parts of its pitch and yaw gusts (the device of ``lon_gust``);
- Milspec's first-order filters (Yeager 1998, NASA CR-206937, Eqs. 30-35; FGWinds.cpp): u̇g = −(V/Lu)·ug,
  v̇g = −(2V/Lu)·vg, ẇg = −(2V/Lw)·wg, ṗg = −(V/Lp)·pg, each plus white noise; ζ̇q = −ξq/τq, ζ̇r = −ξr/τr; the
  scale lengths of the scenario's gust height (``milspec.scale_lengths``: low, medium, high altitude), b the
  aircraft's span;
- the measured φ, θ, ψ (ψ absolute: the gusts are north-framed) rotate the gusts into body axes; the aerodynamics
  sees the side velocity v − r_y·(ug, vg, wg), the rates p − pg_body, r − rg_body;
- outputs (β, ay, p, r) as ``lat_gust``; β = asin(v_air/V) about the trim's β, or with β measured inertially
  (``Scenario.inertial``: ArduPilot's SSA) asin(v/V) of the inertial side velocity (V the measured airspeed).
Process noise: free on vg (start: the spec's intensity, ``blocks.gust_noise``), pg, v and r (model error); the
north and down gusts reach the lateral outputs only through sin ψ and sin φ, so their F is held at the spec's
turbulence (a priori information, as ``lon_gust`` holds the gusts it carries but cannot identify). Without
turbulence the structure is ``lat_gust`` (no gust states).

``lat_gust_slipstream`` (issue 19, the c172p at 300 ft AGL; ``benchmarks/bench_lat_gust_low_altitude.py``) is
``lat_gust`` with the rudder in the propeller slipstream. Diagnosed on the true records of the 300 ft test's flights
(seed 19300) against the simulator's own gust signals (``atmosphere/p-turb-rad_sec`` etc.): JSBSim's Milspec gusts
at 300 ft are exactly milspec's (pooled over 12 flights: roll gust τp 0.236 s vs √(Lw·b)/(2.6V) 0.234 s, σp 0.047
vs 0.047 rad/s; side and vertical gusts within their sampling error), and with the true gusts the moment equations
give Lp, Lδa, Nv within 0.7 % of the truth by regression — but Nδr +1.5 % (+2.8 % at 3000 ft; the spec's own
flights +1.0 %, +1.7 %), because a model like the c172p's puts the rudder on ``qbar-induced`` (the slipstream's
q̄_s = ½ρu² + T/A, McCormick 1995, Eqs. 6.6-6.9; ``propulsion.slipstream_dynamic_pressure``) while ``lat_gust``
scales it with (V/V0)²: in turbulence the airspeed swings ±5-7 % with the throttle fixed, and q̄_s/q̄ moves against
it (thrust up as the speed drops). With δr·(q̄_s/q̄)/(q̄_s0/q̄0) the regression gives Nδr −0.5 % at both heights
(the spec's flights +0.3 %, +0.6 %). The other miss was the filter error's: the textbook relaxation (diagonal R) on
lat_gust's correlated innovations gave Lp +3.4σ, Nv +4.1σ on that flight, the exact likelihood
(``structures.LAT_GUST_FEM_OPTIONS``, as ``lon_gust``) +1.8σ, +2.4σ. Needs the model's propeller
(``propulsion.propellers``) and the thrust (a known input of the rehearsal, as ``lon_slipstream``'s).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from toolkit import milspec
from toolkit.errors import InputError
from toolkit.estimation import Model, pack, unpack
from toolkit.study.blocks import (
    F_START,
    LAT_DERIVATIVES,
    body_side_acceleration,
    gust_noise,
    inertia_coupling,
    lateral_moments,
    local_gravity,
)
from toolkit.study.propulsion import propellers, slipstream_dynamic_pressure
from toolkit.study.registry import ModelStructure, Structure
from toolkit.study.structures import (
    GUST_F_START,
    LAT_GUST_BIASES,
    LAT_GUST_INPUTS,
    LatGust,
)

NED_GUST_STATES = ("ug", "vg", "wg", "pg", "zq", "zr")
LAT_NED_INPUTS = (*LAT_GUST_INPUTS, "psi")
# Gust states whose F is held at the spec's turbulence (module docstring: not identifiable from lateral outputs).
HELD_GUSTS = ("ug", "wg")
def ned_to_body_rows(phi: Any, theta: Any, psi: Any) -> tuple[tuple[Any, Any, Any], ...]:
    """Rows x, y, z of the NED→body rotation (Etkin & Reid 1996, Eq. 4.5,4)."""
    sf, cf, st, ct, sp, cp = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)
    return ((ct * cp, ct * sp, -st),
            (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
            (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct))


def to_ned(rows: tuple[tuple[Any, Any, Any], ...], x: Any, y: Any, z: Any) -> tuple[Any, Any, Any]:
    """Body components (x, y, z) to north-east-down with the transpose of ``ned_to_body_rows``."""
    return tuple(rows[0][j] * x + rows[1][j] * y + rows[2][j] * z for j in range(3))


def rotary_gust_regression(true: Any, b_m: float) -> tuple[float, float]:
    """Measured sign and size of JSBSim's rotary gusts against the translational ones in a true record (body gusts
    ug, vg, wg, pg, qg, rg, attitude φ, θ, ψ, airspeed V): the least-squares factor of the NED yaw gust ξr on the
    east gust through ξ̇r = −ξr/τr + (π/3b)·v̇g and of ξq on the down gust through ξ̇q = −ξq/τq + (π/4b)·ẇg, each
    lag integrated as FGWinds does (Euler, the record's step): +1 when the simulation flies Yeager's form."""
    rows = ned_to_body_rows(true["phi"], true["theta"], true["psi"])
    _, east, down = to_ned(rows, true["ug"], true["vg"], true["wg"])
    _, xq, xr = to_ned(rows, true["pg"], true["qg"], true["rg"])
    dt = float(true.time[1] - true.time[0])

    def lag(src: np.ndarray, k: float) -> np.ndarray:
        out = np.zeros_like(src)
        for i in range(1, src.size):
            out[i] = out[i - 1] * (1.0 - dt * true["V"][i] * k) + k * (src[i] - src[i - 1])
        return out

    pr, pq = lag(east, milspec.yaw_gust_wavenumber(b_m)), lag(down, milspec.pitch_gust_wavenumber(b_m))
    return float(np.dot(xr, pr) / np.dot(pr, pr)), float(np.dot(xq, pq) / np.dot(pq, pq))


def _dot(row: tuple[Any, Any, Any], a: Any, b: Any, c: Any) -> Any:
    return row[0] * a + row[1] * b + row[2] * c


class LatGustNed(ModelStructure):
    """Lateral-directional model with the Milspec gusts as states in JSBSim's north-east-down frame (module
    docstring); in calm air ``lat_gust``."""

    name = "lat_gust_ned"
    axis = "lateral"
    surfaces = ("aileron", "rudder")
    derivatives = LAT_DERIVATIVES
    biases = LAT_GUST_BIASES
    needs = ("beta", "ay", "p", "r", "phi", "theta", "psi", "alpha", "V", "q", "da", "dr")

    def build(self) -> Structure:
        trim, scenario = self.trim, self.scenario
        if scenario.turbulence.calm:
            return LatGust(trim, scenario, self.measured).build()
        self.need(self.needs)
        V0 = trim.state["V"]
        beta0 = trim.state.get("beta", 0.0)
        g0 = local_gravity(trim)
        coupling = inertia_coupling(trim.inertia_kgm2)
        b_span = trim.geometry["b_m"]
        height = scenario.gust_height_m
        lu, lw = milspec.scale_lengths(height)
        lp = milspec.roll_gust_scale_length(b_span, height)
        k_q, k_r = milspec.pitch_gust_wavenumber(b_span), milspec.yaw_gust_wavenumber(b_span)
        states = ("v", "p", "r", *NED_GUST_STATES)
        inertial = scenario.inertial("beta")  # the output: β of v (inertial) instead of v_air (module docstring)

        def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
            v, p, r, ug, vg, wg, xp, zq, zr = unpack(x)
            da, dr, V, q, phi, theta, alpha, psi = unpack(u)
            bxp, bxr, bb, bay, bp, br = unpack(th)[15:]
            rx, ry, rz = ned_to_body_rows(phi, theta, psi)
            xq, xr = zq + k_q * wg, zr + k_r * vg
            v_air = v - _dot(ry, ug, vg, wg)
            sb = np.clip(np.sin(beta0) + v_air / V, -0.99, 0.99)
            beta = np.arcsin(sb)
            beta_out = np.arcsin(np.clip(np.sin(beta0) + v / V, -0.99, 0.99)) if inertial else beta
            k1 = V / V0
            pa, ra = p - _dot(rx, xp, xq, xr), r - _dot(rz, xp, xq, xr)
            pdot, rdot, ay = lateral_moments(th, k1, pa, ra, V * (beta - beta0), da, dr, p, q, r, coupling)
            vdot = body_side_acceleration(ay, g0, theta, phi, V, np.sqrt(1.0 - sb * sb), alpha, p, r)
            rates = (-(V / lu) * ug, -(2.0 * V / lu) * vg, -(2.0 * V / lw) * wg, -(V / lp) * xp,
                     -k_q * V * xq, -k_r * V * xr)
            return (vdot, pdot + bxp, rdot + bxr, *rates), (beta_out + bb, ay + bay, p + bp, r + br)

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            return pack(*parts(x, u, th)[0])

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            return pack(*parts(x, u, th)[1])

        model = Model(name=f"{scenario.aircraft}_lat", states=states, inputs=LAT_NED_INPUTS,
                      outputs=("beta", "ay", "p", "r"), parameters=self.parameters(), f=f, g=g,
                      constants={"V0": V0, "g": g0, "b": b_span},
                      description="lateral-directional, Milspec gusts north-east-down as states")
        def x0(rec: Any) -> np.ndarray:
            return np.zeros(len(states))

        known = gust_noise(scenario, height, V0, b_span)
        noise: dict[str, Any] = {"v": {"start": F_START, "lower": 0.0}, "p": {"start": 0.0, "free": False},
                                 "r": {"start": F_START, "lower": 0.0},
                                 "vg": {"start": known["vg"], "lower": 0.0},
                                 "pg": {"start": GUST_F_START, "lower": 0.0},
                                 "zq": {"start": 0.0, "free": False}, "zr": {"start": 0.0, "free": False}}
        noise.update({n: {"start": known[n], "free": False} for n in HELD_GUSTS})
        # the record's channels (surfaces about trim), the sensed surfaces, defaults and equation-error start values
        # are lat_gust's (the same derivatives and measured channels)
        base = LatGust(trim, scenario, self.measured).build()
        return Structure(model, base.channel, x0, noise, base.defaults, start_with=base.start_with,
                         fem_options=base.fem_options, sensed=base.sensed)


class LatGustSlipstream(LatGust):
    """``lat_gust`` with the rudder working on the propeller slipstream's dynamic pressure (module docstring,
    ``lat_gust_slipstream``): Nδr, Lδr, Yδr multiply δr·q̄_s/q̄_s0 where ``lat_gust`` has δr·q̄/q̄0 — the whole fin in
    the slipstream; the c172p's and J3Cub's models put only Cnδr on ``qbar-induced``, their Clδr and CYδr on q̄, so
    the ratio's 2-5 % swing in turbulence also reaches their small Lδr, Yδr terms (measured: no change of Lp, Lδa beyond
    0.01σ against ``lat_gust``)."""

    name = "lat_gust_slipstream"
    extra_inputs = ("thrust",)
    terms = "δr on the propeller slipstream's dynamic pressure"

    def rudder_model(self) -> Any:
        trim = self.trim
        props = propellers(self.scenario.aircraft)
        if not props:
            raise InputError(f"structure '{self.name}' needs a propeller in the model of '{self.scenario.aircraft}' "
                             "(its XML names no <thruster> with a <diameter>)")
        area = sum(p.disk_area_m2 for p in props)
        half_rho, V0, alpha0 = 0.5 * trim.rho_kgm3, trim.state["V"], trim.state["alpha"]
        sigma0 = float(slipstream_dynamic_pressure(half_rho * (V0 * np.cos(alpha0)) ** 2, trim.thrust_N, area)) / (
            half_rho * V0 * V0)

        def rudder(dr: Any, V: Any, alpha: Any, extra: Any) -> Any:
            # the moment equations scale δr with (V/V0)²; the slipstream's ratio q̄_s/q̄ over its trim value on top
            u = V * np.cos(alpha)
            return dr * slipstream_dynamic_pressure(half_rho * u * u, extra[0], area) / (half_rho * V * V) / sigma0
        return rudder


__all__ = ["LatGustNed", "LatGustSlipstream", "ned_to_body_rows", "rotary_gust_regression", "to_ned"]
