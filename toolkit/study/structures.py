"""The built-in model structures of a study (``lon_nonlinear``, ``lat_linear``, ``lat_gust``; ``lon_gust`` in
``toolkit.study.lon_gust``), each one ``ModelStructure`` class built for one aircraft at one trim point.

``lon_nonlinear``: point-mass longitudinal motion in stability axes, as the HFB-320 model (Jategaonkar 2015,
Eqs. 5.86-5.89) but with the aircraft's constants from the trim (mass, Iyy, S, c̄, ρ) and the rate term made
non-dimensional with the actual speed, q·c̄/(2V). Thrust along body x through the c.g. is a known input.
States (V, α, θ, q); inputs (δe, T); outputs (V, α, θ, q, ax, az) and q̇ when it is measured.

``lat_linear``: dimensional linear lateral-directional model as the DHC-2 case (book Eqs. 5.83/5.84): states
(p, r); inputs (δa, δr, v) about trim, v = V·β the sideslip as a side velocity [m/s]; outputs (ṗ, ṙ, ay, p, r) with
state and output biases. Derivatives are the primed (inertia-coupled) L', N' of the simulator truth.

``lat_gust``: the same derivatives with the sideslip as a state and, in turbulence, JSBSim's rotary gusts as
shaping-filter states (docs/study.md, "Model structures").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from toolkit import milspec
from toolkit.estimation import Model, pack, unpack
from toolkit.study.blocks import (
    F_START,
    LAT_DERIVATIVES,
    LON_PARAMETERS,
    alpha_dot,
    binomial_smooth,
    body_side_acceleration,
    body_specific_force,
    inertia_coupling,
    lateral_defaults,
    lateral_moments,
    local_gravity,
    lon_force_coefficients,
    pick,
    pitch_coefficient,
    quiet_mean,
    sample_interval,
)
from toolkit.study.irw_smoother import rts_smooth
from toolkit.study.registry import ModelStructure, Structure

# With multistep elevator inputs the α̇ terms can hardly be told from the q terms (α̇ ≈ q in the short period) and
# CLq is swamped by CLα: they are estimated with the DATCOM-style prediction as a priori information
# (Jategaonkar 2015, Sect. 4.17: a priori weighting), σ = PRIOR_REL_STD of the predicted value. These are the
# defaults of a [[models]] block without [models.priors]; the shipped specs state them (docs/study.md, Priors).
LON_PRIORS = ("CLq", "CLadot", "Cmadot")
LON_FIXED: tuple[str, ...] = ()
# Generic light-aircraft start values, used only when the prediction lacks a name (equation error refines them).
GENERIC_START = {"CD0": 0.03, "CDalpha": 0.3, "CDalpha2": 1.0, "CL0": 0.3, "CLalpha": 4.5, "CLq": 5.0, "CLadot": 1.5,
                 "CLde": 0.4, "Cm0": 0.0, "Cmalpha": -0.8, "Cmq": -10.0, "Cmadot": -4.0, "Cmde": -1.0}
# Rotary gusts as shaping-filter states of lat_linear when the spec flies in turbulence (off: lat_gust carries them).
GUST_STATES = False
# Use ṗ, ṙ differentiated from the rate gyros as outputs when the suite has no angular accelerometers.
DERIVED_RATE_OUTPUTS = True
LAT_BIASES = ("bx_p", "bx_r", "by_pdot", "by_rdot", "by_ay", "by_p", "by_r")
LAT_GUST_BIASES = ("bx_p", "bx_r", "by_beta", "by_ay", "by_p", "by_r")
LAT_GUST_INPUTS = ("da", "dr", "V", "q", "phi", "theta", "alpha")
# Start value of F_pg, F_rg [rad/s/√s], about the intensity of light low-altitude turbulence: σp = 1.9 σw/√(Lw b)
# (Yeager 1998 Eq. 8) is 0.045 rad/s for the trainer spec's σw = 0.3 m/s, F = σp·√(2/τp) = 0.12 (from 0.05 the
# filter error stalled on 2 of 5 seeds).
GUST_F_START = 0.1
# The filter error of lat_gust in turbulence: the discrete steady-state gain and the exact likelihood with the
# measurement noise estimated, as lon_gust (one gust moves β, ay, r or p, r together; the textbook's diagonal R
# misweights the correlated innovations). c172p at 300 ft, one aileron and one rudder doublet, seed 19300: Lp +3.4 →
# +1.8σ, Nv +4.1 → +2.5σ (docs/study.md, "Lateral gusts at low altitude").
LAT_GUST_FEM_OPTIONS = {"riccati": "discrete", "formulation": "exact"}
# (also in calm air with a sensed surface: on the synthetic roll case of tests/unit/test_study_surface_states.py the
# textbook relaxation estimated F_p 0.43 for the true 0.02, the exact likelihood 0.021; docs/inputs.md)
# Surfaces whose noisy potentiometer reading the filter error takes as a measurement, the surface a state
# (toolkit.study.surface_states: errors in variables; docs/inputs.md, "The aileron reading as a measurement"). An
# option, not the default: on the trainer's comparison it takes the multisine's Lδa from +3.0 to −1.3 σ_emp, but the
# t6texan2's light-turbulence study flight then diverges (lateral FE stopped after 10 step halvings, F_pg 210, Lp
# +12.6σ) and with the matched anti-alias gain on the reading instead the trainer's study flight misses Lδa by −4.0σ
# (session 14). The default stays the [1, 2, 1]/4 smoother of the reading (SMOOTHED_SURFACES), which attenuates a
# multisine by cos²(πfΔt) (Lδa +1.35 %) and cancels the doublets' errors-in-variables bias by accident.
SENSED_SURFACES: tuple[str, ...] = ()
SMOOTHED_SURFACES = ("da",)
# Surfaces whose noisy reading is smoothed once by the RTS smoother of the same integrated random walk, its intensity
# from the reading's likelihood, and then taken as a plain input (toolkit.study.irw_smoother; docs/inputs.md, "The
# aileron reading smoothed by the RTS smoother"): the non-causal alternative to SENSED_SURFACES, measured, not the
# default (empty): on the trainer's doublets in turbulence it biased Lδa −1.0 % against the state approach's −0.37 %.
# RTS_KINKS: the smoother allows a servo's kinks (rate jumps: irw_smoother.rts_smooth(kinks=True)); off, since there
# it gave Lδa −2.3 %.
RTS_SURFACES: tuple[str, ...] = ()
RTS_KINKS = False


class LonHooks:
    """The parts of the longitudinal coefficient block a structure may change (``lon_nonlinear``, ``lon_gust`` and
    the power-effect structures of ``toolkit.study.lon_power``): the pitching moment, the force coefficients, the
    start values and fixed values of added parameters, the structure giving equation-error start values."""

    trim: Any
    scenario: Any
    measured: tuple[str, ...]
    extra_start: ClassVar[Mapping[str, float]] = {}  # start values of parameters a subclass adds

    def extra_fixed(self) -> tuple[str, ...]:
        """Parameters a subclass holds at their start value (known from the aircraft's model)."""
        return ()

    def pitch_model(self) -> Any:
        """Cm(c, α, q, α̇, δe, k, V, T) of the model; here ``blocks.pitch_coefficient`` (the power-effect
        structures of ``toolkit.study.lon_power`` add their terms)."""
        n = len(LON_PARAMETERS)  # a structure's added parameters follow the block's

        def pitch(c: tuple, al: Any, q: Any, aldot: Any, de: Any, k: Any, V: Any, T: Any) -> Any:
            return pitch_coefficient(c[:n], al, q, aldot, de, k)
        return pitch

    def sideslip_drag(self) -> Any:
        """ΔCD(c, β) of the sideslip, or None (here: none); a structure with the measured β as an input adds it
        (``toolkit.study.lon_power.SideslipDrag``)."""
        return None

    def force_model(self) -> Any:
        """(CD, CL without the α̇ term) of (c, α, q, δe, k); here ``blocks.lon_force_coefficients``."""
        alpha0 = self.trim.state["alpha"]

        def forces(c: tuple, al: Any, q: Any, de: Any, k: Any) -> tuple[Any, Any]:
            return lon_force_coefficients(c, al, q, de, k, alpha0)
        return forces

    def start_structure(self) -> Structure:
        """The structure whose equation error starts one with unmeasured states (``lon_gust``)."""
        return LonNonlinear(self.trim, self.scenario, self.measured).build()


class LonNonlinear(LonHooks, ModelStructure):
    """Point-mass longitudinal model in stability axes (module docstring)."""

    name = "lon_nonlinear"
    axis = "longitudinal"
    surfaces = ("elevator",)
    derivatives: ClassVar[tuple[str, ...]] = LON_PARAMETERS
    default_priors = LON_PRIORS

    def build(self) -> Structure:
        trim, measured = self.trim, self.measured
        m, iyy = trim.mass_kg, trim.inertia_kgm2["Iyy"]
        g0 = local_gravity(trim)
        alpha0 = trim.state["alpha"]
        S, cbar, rho = trim.geometry["S_m2"], trim.geometry["cbar_m"], trim.rho_kgm3
        sm, scy = S / m, S * cbar / iyy
        with_qdot = "qdot" in measured
        # outputs: what the sensors measure of (V, α, θ, q, q̇, ax, az); α may be unmeasured (hobby suites)
        outputs = tuple(n for n in ("V", "alpha", "theta", "q", "qdot", "ax", "az") if n in measured or not measured)
        if not with_qdot:
            outputs = tuple(n for n in outputs if n != "qdot")
        pitch, forces = self.pitch_model(), self.force_model()

        def coefficients(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
            V, al, the, q = unpack(x)
            de, T = unpack(u)
            c = unpack(th)
            qbar = 0.5 * rho * V * V
            k = cbar / (2.0 * V)
            CD, CL_rest = forces(c, al, q, de, k)
            # α̇ enters CL: α̇ = a0 − (S/m)·q̄·CLα̇·k·α̇/V, solved for α̇ (no iteration)
            a0 = (-sm * qbar * CL_rest - T * np.sin(al) / m + g0 * np.cos(al - the)) / V + q
            aldot = alpha_dot(a0, sm, qbar, c[6], k, V)
            CL = CL_rest + c[6] * aldot * k
            qdot = scy * qbar * pitch(c, al, q, aldot, de, k, V, T)
            return V, al, q, T, qbar, CD, CL, qdot, aldot

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            _, al, q, T, qbar, CD, _, qdot, aldot = coefficients(x, u, th)
            the = x[..., 2]
            Vdot = -sm * qbar * CD + T * np.cos(al) / m + g0 * np.sin(al - the)
            return pack(Vdot, aldot, q, qdot)

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            V, al, q, T, qbar, CD, CL, qdot, _ = coefficients(x, u, th)
            ax, az = body_specific_force(sm, qbar, CL, CD, np.sin(al), np.cos(al), T, m)
            every = {"V": V, "alpha": al, "theta": x[..., 2], "q": q, "qdot": qdot, "ax": ax, "az": az}
            return pack(*(every[n] for n in outputs))
        model = Model(name=f"{self.scenario.aircraft}_lon", states=("V", "alpha", "theta", "q"),
                      inputs=("de", "thrust"), outputs=outputs, parameters=self.parameters(), f=f, g=g,
                      constants={"m": m, "Iyy": iyy, "S": S, "cbar": cbar, "rho": rho, "alpha0": alpha0, "g": g0},
                      description="longitudinal point-mass model, stability axes (HFB-320 form)")

        def x0(rec: Any) -> np.ndarray:
            alpha = quiet_mean(rec, "alpha") if "alpha" in rec.measured else trim.state["alpha"]
            return np.array([quiet_mean(rec, "V"), alpha, quiet_mean(rec, "theta"), 0.0])

        noise = {"V": {"start": F_START, "lower": 0.0}, "alpha": {"start": F_START, "lower": 0.0},
                 "theta": {"start": 0.0, "free": False}, "q": {"start": F_START, "lower": 0.0}}
        return Structure(model, pick, x0, noise, {**GENERIC_START, **self.extra_start},
                         fixed=LON_FIXED + self.extra_fixed(), priors=self.default_priors)


class LatLinear(ModelStructure):
    """DHC-2 form with the derivatives referred to the trim speed V0 and scaled with the measured airspeed:
    rate and sideslip terms ∝ V/V0 (q̄·b/(2V) and q̄/V), control terms ∝ (V/V0)² (q̄). Turbulence makes the
    trainer's airspeed wander by ±10 %; without the scaling every derivative would be an average over it."""

    name = "lat_linear"
    axis = "lateral"
    surfaces = ("aileron", "rudder")
    derivatives = LAT_DERIVATIVES
    biases = LAT_BIASES

    def build(self) -> Structure:
        trim, measured = self.trim, self.measured
        V0 = trim.state["V"]
        coupling = inertia_coupling(trim.inertia_kgm2)
        gusts = GUST_STATES and not self.scenario.turbulence.calm
        # Dryden rotary-gust filters of MIL-F-8785C (4b/(πV), 3b/(πV)) when GUST_STATES asks
        b_span = trim.geometry["b_m"]
        a_pg, a_rg = math.pi * V0 / (4.0 * b_span), V0 * milspec.yaw_gust_wavenumber(b_span)

        def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
            pg: Any
            rg: Any
            if gusts:
                p, r, pg, rg = unpack(x)
            else:
                p, r = unpack(x)
                pg = rg = 0.0
            da, dr, v, V, q = unpack(u)
            k1 = V / V0
            pa, ra = p - pg, r - rg  # the aerodynamics sees the rates relative to the rotating air
            pdot, rdot, ay = lateral_moments(th, k1, pa, ra, v, da, dr, p, q, r, coupling)
            return p, r, pdot, rdot, ay, unpack(th)[15:], pg, rg

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            _, _, pdot, rdot, _, b, pg, rg = parts(x, u, th)
            if gusts:  # first-order shaping filters driven by the process noise F_pg, F_rg
                return pack(pdot + b[0], rdot + b[1], -a_pg * pg, -a_rg * rg)
            return pack(pdot + b[0], rdot + b[1])

        # ṗ, ṙ are outputs only when measured (angular accelerometers): differentiated from the rate gyros their
        # noise is the gyro noise again, coloured (central difference) and correlated with the p, r outputs one
        # sample ahead and behind — the filter error's Kalman update then uses future gyro noise (docs/study.md).
        use_rate_derivs = DERIVED_RATE_OUTPUTS or not measured or ("pdot" in measured and "rdot" in measured)
        outputs = ("pdot", "rdot", "ay", "p", "r") if use_rate_derivs else ("ay", "p", "r")
        fixed = () if use_rate_derivs else ("by_pdot", "by_rdot")

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            p, r, pdot, rdot, ay, b, _, _ = parts(x, u, th)
            every = {"pdot": pdot + b[2], "rdot": rdot + b[3], "ay": ay + b[4], "p": p + b[5], "r": r + b[6]}
            return pack(*(every[n] for n in outputs))

        states = ("p", "r", "pg", "rg") if gusts else ("p", "r")
        model = Model(name=f"{self.scenario.aircraft}_lat", states=states, inputs=("da", "dr", "v", "V", "q"),
                      outputs=outputs, parameters=self.parameters(), f=f, g=g,
                      constants={"V0": V0}, description="lateral-directional, DHC-2 form, derivatives at V0 scaled "
                      "with the airspeed")
        trims = {"da": trim.controls.get("da", 0.0), "dr": trim.controls.get("dr", 0.0)}
        # The side velocity about the trim's V0·β0, not about the record's quiet start (in turbulence a gust sample,
        # different per maneuver, that the shared biases cannot absorb: docs/notes/2026-12-study.md, "Turbulence").
        v_trim = V0 * trim.state.get("beta", 0.0)

        def channel(rec: Any, name: str) -> np.ndarray:
            v = pick(rec, name)
            if name in trims:
                return v - trims[name]
            if name == "v":
                return v - v_trim
            return v

        def x0(rec: Any) -> np.ndarray:
            return np.zeros(len(states))

        noise = {"p": {"start": F_START, "lower": 0.0}, "r": {"start": F_START, "lower": 0.0}}
        if gusts:
            noise.update({"pg": {"start": 0.05, "lower": 0.0}, "rg": {"start": 0.05, "lower": 0.0}})
        return Structure(model, channel, x0, noise, lateral_defaults(V0), fixed=fixed)


class LatGust(ModelStructure):
    """Lateral-directional model with the sideslip as a state and, in turbulence, the rotary gusts as states.

    The moment and side-force equations are those of ``lat_linear`` (``blocks.lateral_moments``). Side velocity:
    the kinematic body-axis equation v̇ = ay + g cosθ sinφ − r u + p w (Etkin & Reid 1996, Eq. 4.7,1), with the
    model's ay, u = V cosα cosβ, w = V sinα cosβ and the measured φ, θ, α, V as inputs; the output is β = asin(v/V)
    from the vane. In turbulence (JSBSim "Milspec", Yeager 1998 Eqs. 33-35): ṗg = −pg/τp + w_p and
    ṙg = −rg/τr + (π/3b)·v̇g, the lateral gust vg entering the air-relative v̇ as −v̇g; with η = v + (3b/π)·rg as the
    state the one gust noise sits on rg alone (F_rg). States (η, p, r, pg, rg); without turbulence (η, p, r).
    Outputs (β, ay, p, r). The filter error takes a noisy potentiometer's aileron reading as one more output, the
    aileron a state (``SENSED_SURFACES``, ``toolkit.study.surface_states``).

    A β measured inertially (``Scenario.inertial``: ArduPilot's SSA, no vane) is the flow angle of the air-relative
    plus the gust side velocity, v_in = v + vg. In turbulence the structure then also carries zr = rg − vg·π/(3b),
    the noise-free part of the yaw gust (ζ̇r = −rg/τr exactly, the device of ``lat_gust_ned`` and ``lon_gust``), so
    vg = (3b/π)·(rg − zr), v_in = η − (3b/π)·zr and β = asin(v_in/V); with vg known the yaw gust's law is the exact
    ṙg = −rg/τr − (2V/Lv)·(rg − zr) + w/k (Milspec's v̇g = −(2V/Lv)·vg + w, Lv = Lu of the gust height), where the
    vane structure takes v̇g as white. States (η, p, r, pg, rg, zr). V is the measured airspeed where the EKF divides
    by the speed of its inertial velocity less the wind: β's error is β·(V_in − V)/V, second order in the gust.
    """

    name = "lat_gust"
    axis = "lateral"
    surfaces = ("aileron", "rudder")
    derivatives = LAT_DERIVATIVES
    biases = LAT_GUST_BIASES
    needs = ("beta", "ay", "p", "r", "phi", "theta", "alpha", "V", "q", "da", "dr")
    extra_inputs: ClassVar[tuple[str, ...]] = ()  # model inputs after LAT_GUST_INPUTS a subclass's rudder_model reads

    def rudder_model(self) -> Any:
        """δr as the moment equations take it, of (δr, V, α, the extra inputs); here δr (``toolkit.study.lat_gust``:
        the rudder on the propeller slipstream)."""
        return lambda dr, V, alpha, extra: dr

    def build(self) -> Structure:
        self.need(self.needs)
        trim, scenario = self.trim, self.scenario
        V0 = trim.state["V"]
        beta0 = trim.state.get("beta", 0.0)
        g0 = local_gravity(trim)
        coupling = inertia_coupling(trim.inertia_kgm2)
        gusts = not scenario.turbulence.calm
        inertial = gusts and scenario.inertial("beta")  # β of v + vg: the yaw gust's noise-free part zr as a state
        b_span = trim.geometry["b_m"]
        k_rg = milspec.yaw_gust_length(b_span)  # V·τr [m]
        a_pg = 1.0 / milspec.roll_gust_time_constant(b_span, scenario.gust_height_m, V0)
        a_rg = V0 / k_rg
        a_v = 2.0 * V0 / milspec.scale_lengths(scenario.gust_height_m)[0]  # Milspec's side gust: τv = Lu/(2V)
        states: tuple[str, ...] = ("eta", "p", "r", "pg", "rg") if gusts else ("eta", "p", "r")
        states = (*states, "zr") if inertial else states
        rudder = self.rudder_model()

        def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
            pg: Any
            rg: Any
            if gusts:
                eta, p, r, pg, rg, *zr = unpack(x)
            else:
                eta, p, r = unpack(x)
                pg = rg = 0.0
            da, dr, V, q, phi, theta, alpha, *extra = unpack(u)
            dr = rudder(dr, V, alpha, extra)
            bxp, bxr, bb, bay, bp, br = unpack(th)[15:]
            sb = np.clip((eta - k_rg * rg) / V, -0.99, 0.99)
            beta = np.arcsin(sb)
            # the output: the vane's β, or with inertial β that of v_in = η − k·zr (class docstring)
            beta_out = np.arcsin(np.clip((eta - k_rg * zr[0]) / V, -0.99, 0.99)) if inertial else beta
            v = V * (beta - beta0)  # the side velocity the aerodynamics is linear in, about the trim
            k1 = V / V0
            pa, ra = p - pg, r - rg
            pdot, rdot, ay = lateral_moments(th, k1, pa, ra, v, da, dr, p, q, r, coupling)
            cb = np.sqrt(1.0 - sb * sb)
            vdot = body_side_acceleration(ay, g0, theta, phi, V, cb, alpha, p, r)
            return p, r, pg, rg, beta_out, pdot + bxp, rdot + bxr, ay, vdot - V * rg, (bb, bay, bp, br)

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            _, _, pg, rg, _, pdot, rdot, _, etadot, _ = parts(x, u, th)
            if inertial:  # the exact yaw-gust law with vg = k·(rg − zr); ζ̇r = −rg/τr
                zr = unpack(x)[5]
                return pack(etadot, pdot, rdot, -a_pg * pg, -a_rg * rg - a_v * (rg - zr), -a_rg * rg)
            if gusts:
                return pack(etadot, pdot, rdot, -a_pg * pg, -a_rg * rg)
            return pack(etadot, pdot, rdot)

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            p, r, _, _, beta, _, _, ay, _, b = parts(x, u, th)
            return pack(beta + b[0], ay + b[1], p + b[2], r + b[3])

        model = Model(name=f"{scenario.aircraft}_lat", states=states, inputs=(*LAT_GUST_INPUTS, *self.extra_inputs),
                      outputs=("beta", "ay", "p", "r"), parameters=self.parameters(), f=f, g=g,
                      constants={"V0": V0, "g": g0},
                      description="lateral-directional, sideslip and rotary gusts as states")
        trims = {"da": trim.controls.get("da", 0.0), "dr": trim.controls.get("dr", 0.0)}
        smooth = {n: scenario.noise_std[n] for n in SMOOTHED_SURFACES if scenario.noise_std.get(n, 0.0) > 0}
        rts = {n: scenario.noise_std[n] for n in RTS_SURFACES
               if scenario.noise_std.get(n, 0.0) > 0 and n not in smooth}
        sensed = tuple(n for n in SENSED_SURFACES
                       if scenario.noise_std.get(n, 0.0) > 0 and n not in smooth and n not in rts)

        def channel(rec: Any, name: str) -> np.ndarray:
            v = pick(rec, name)
            if name in trims:
                v = v - trims[name]
                if name in rts:
                    return rts_smooth(v, sample_interval(rec), rts[name], kinks=RTS_KINKS)[0]
                return binomial_smooth(v, smooth[name]) if name in smooth else v
            return v

        def x0(rec: Any) -> np.ndarray:
            return np.zeros(len(states))

        noise: dict[str, Any] = {n: {"start": F_START, "lower": 0.0} for n in ("eta", "p", "r")}
        if gusts:  # the rolling disturbance enters through pg; a free F_p let the filter error stall (2 of 5 seeds)
            noise["p"] = {"start": 0.0, "free": False}
            noise.update({"pg": {"start": GUST_F_START, "lower": 0.0}, "rg": {"start": GUST_F_START, "lower": 0.0}})
        if inertial:
            noise["zr"] = {"start": 0.0, "free": False}
        # equation error needs every state measured: the start values come from lat_linear's (same derivatives)
        start = LatLinear(trim, scenario, self.measured).build() if self.measured else None
        return Structure(model, channel, x0, noise, lateral_defaults(V0), start_with=start,
                         fem_options=LAT_GUST_FEM_OPTIONS if gusts or sensed else {}, sensed=sensed)
