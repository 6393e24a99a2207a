"""``lon_gust``: the longitudinal model with the gusts of JSBSim's Milspec turbulence as states.

Why: in turbulence the point-mass model ``lon_nonlinear`` puts white process noise on α and q. JSBSim's
"Milspec" turbulence (FGWinds.cpp, the MIL-STD-1797A form of Yeager 1998, NASA CR-206937, Eqs. 30-35) is not
that: the pitch gust is the lagged derivative of the vertical gust, q̇g = (−qg + ẇg/V)/τq with τq = 4b/(πV), so
the pitching moment's disturbance is correlated with the α equation's (−ẇg/V), which a diagonal white F cannot
represent (``lon_nonlinear``'s filter error misses Cmq by 46-132 % in moderate turbulence). The measurements
behind every choice below: docs/notes/2026-12-study.md, "Longitudinal model in turbulence".

The structure (body axes at the c.g., x forward, z down; Etkin & Reid 1996, Eqs. 4.5,4 and 4.7,1-4.7,3):
- states (u, w, θ, q, ug, wg, zq): u, w the inertial body velocities [m/s]; ug, wg the gust velocities north and
  down [m/s] at the trim's speed (next items), rotated into body axes by the measured φ, θ, ψ; zq = ξq − (π/4b)·wg
  (the physical wg) with ξq JSBSim's pitch gust
  (north-east-down components: FGWinds applies vTurbPQR = Tl2b·(ξp, ξq, ξr)). zq carries no noise — ζ̇q = −ξq/τq,
  exactly JSBSim's difference equation (Yeager Eq. 34) — so the one white noise of the vertical gust sits on wg
  alone (F_wg), the device of ``lat_gust``'s η.
- gusts first-order Markov as JSBSim's Milspec: u̇g = −(V/Lu)·ug + w_u, ẇg = −(2V/Lw)·wg + w_w with the
  MIL-F-8785C scale lengths of the height (``milspec.scale_lengths``: low, medium and high altitude as FGWinds takes
  them; the F start values from the intensities of the height, ``gust_noise``). V in these time constants and in
  τq is the inertial speed, as FGWinds takes it (docs/notes/2026-12-study.md, item 9). The gust height is the
  scenario's (``Scenario.gust_height_m``: the condition's altitude ASL, as JSBSim takes it).
- the noise-driven gust states (``SCALED_GUSTS``) are the gusts *at the trim's speed* V0: the physical gust is
  √(V/V0) times the state, V = √(u² + w²) of the inertial body velocities (the side velocity, β ≤ 0.01 rad with the
  wings held, is left out of the scale to keep it free of the gusts it scales; the decay rates take the full speed).
  The MIL-F-8785C spectra are spatial (frozen field), so in time the white noise grows with √V: FGWinds draws
  σ·√(4Δt/τw) with τw = Lw/V (Yeager Eqs. 30-33). The scaled state has the constant intensity F of the trim,
  ĝ̇ = −(V/L + ½V̇/V)·ĝ + F·w (factor 2 on V/L for v, w), which the constant-gain filter needs (the unscaled states
  biased Cmq by 0.6 σ_CRB: item 16 of the notes).
- the east gust, the roll gust and the yaw gust (``GUST_STATES`` vg, pg, zr) reach the longitudinal outputs only
  through sinφ and sinψ: as states their F is not identifiable (free it ran to 30-130 on 3 of 4 seeds) and the
  constant-gain filter pushed them 10 m/s astray; they are not carried (``LON_GUST_STATES``). With the wings and
  the heading held (maneuver option ``other_axes = "wings_level"``: bank and heading rms 0.004-0.007 rad) what they
  leave is small; a heading error ψ turns JSBSim's north-framed roll gust, larger than its pitch gust, into the
  body pitch gust −sin ψ·ξp (at ψ rms 0.055 rad 8 % of it; item 11 of the notes), and in free flight the heading
  wanders by up to 150° in 18 s: no longitudinal model fits that. Carried as states with the constant gain they do
  not help: it is linearised where ψ ≈ 0, so it cannot see them. With the time-varying EKF (``fem_ekf``) and their
  F held at the spec's turbulence they do, on an aircraft flown wings-free at a constant heading (the c172p's
  bank and heading wander rms ≈ 0.1 rad): ``lon_gust_power``'s subclass ``lon_gust6_power`` carries all six.
- air-relative velocity (u − Wx, VUW·tanβ, w − Wz); V and α from it; the aerodynamics sees q − qg.
- the gust states are FGWinds' filter outputs; FGWinds rotates them by its wind azimuth ψw into north-east-down
  (``TrimPoint.wind_azimuth_rad``; with no wind ψw is atan2 of round-off: 0 on the trainer, π on the c172p, where
  leaving it out flipped the pitch gust against the down gust: docs/study.md, "The longitudinal axis in turbulence").
- u̇ = X/m − g sinθ + r v − q w,  ẇ = Z/m + g cosθ cosφ + q u − p v,  θ̇ = q cosφ − r sinφ (g the trim's
  apparent gravity, ``blocks.local_gravity``),
  q̇ = M/Iyy + ((Izz − Ixx) p r + Ixz (r² − p²))/Iyy, with the measured p, r, φ, ψ, β as inputs.
- α̇ of the CLα̇, Cmα̇ terms is JSBSim's: (u_a·ẇ − w_a·u̇)/(u_a² + w_a²) with the inertial accelerations (the air's
  own acceleration is not in it), solved for in closed form as in ``lon_nonlinear``.
- process noise on the gusts only (F_ug, F_wg free, from the spec's turbulence): free F_u, F_w traded with F_wg
  and moved Cmα by up to 60 % on near-noise-free data. The filter error uses the discrete steady-state gain
  (``FEMOptions.riccati = "discrete"``: the textbook gain gave diag(KC) = 2.8 for wg and diverged) and then the
  exact likelihood with the measurement noise estimated (``formulation = "exact"``, ``fem_exact``: one gust step
  moves α, az and q together, innovation correlations 0.9, which the textbook's diagonal R misweights; on the
  structure's own data it halved F_wg and biased Cmα by 1.7σ, the exact pass recovers both).
Outputs (V, α, θ, q, ax, az) as in ``lon_nonlinear``; the same coefficients and parameter names. With the flow
angles measured inertially (``Scenario.inertial``: ArduPilot's AOA/SSA, no vanes) the α output is atan2(w, u) of the
inertial states, and the β input gives the inertial side velocity √(u² + w²)·tan β (the air's, less the gust).
Any altitude: the filters are those of ``atmosphere/turb-type`` 3 (Milspec, what the study flies); type 4 (Tustin)
has second-order v, w filters the structure does not carry (``toolkit.milspec``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from toolkit import milspec
from toolkit.estimation import Model, pack, unpack
from toolkit.study.blocks import (
    F_START,
    LON_PARAMETERS,
    alpha_dot,
    body_specific_force,
    body_translation,
    gust_noise,
    local_gravity,
    pick,
)
from toolkit.study.registry import ModelStructure, Structure
from toolkit.study.structures import GENERIC_START, LON_FIXED, LON_PRIORS, LonHooks

# JSBSim's gusts in model order: north, east, down [m/s], roll [rad/s], ζq, ζr [rad/s] (module docstring); the
# model equations take all six, the structure carries LON_GUST_STATES (the others are 0).
GUST_STATES = ("ug", "vg", "wg", "pg", "zq", "zr")
LON_GUST_STATES = ("ug", "wg", "zq")
SCALED_GUSTS = ("ug", "vg", "wg", "pg")  # driven by white noise, so carried at the trim's speed (module docstring)
LON_GUST_INPUTS = ("de", "thrust", "phi", "psi", "p", "r", "beta")
# Samples averaged for the initial state: the record starts from calm air (the gust states are 0 there) but the
# vertical gust grows at once — over 0.5 s the record's α mean already carried 0.5σw/V of gust.
X0_SAMPLES = 5
# The inertial sensors' constant biases (every IMU has them: the fti suite's q −0.0005 rad/s, ax, az 0.01 m/s²; the
# ardupilot suite's 5-6 times those), output biases of the q, ax, az the structure compares with: unmodelled, taking
# them out of the suite moved Cmα by −0.45 σ_emp on the trainer's comparison (docs/inputs.md, "The trainer's
# longitudinal biases"; carried: "The fti acquisition in the pre-processing"). Not
# carried: biases of V, α, θ (air data and attitude: an α or V offset is the trim's CL0, CD0 to a single-condition
# record, the suites give them none), and of the inputs p, r (they reach the outputs only through p·r, r·sinφ and
# p·v: at the fti's 0.0005 rad/s below 1e-5 of the q̇, θ̇ and ẇ terms).
LON_GUST_BIASES = ("by_q", "by_ax", "by_az")


class LonGust(LonHooks, ModelStructure):
    """Longitudinal model with the gusts as states (module docstring); without turbulence it is ``lon_nonlinear``
    with the measured bank and lateral rates as inputs and no gust states."""

    name = "lon_gust"
    axis = "longitudinal"
    surfaces = ("elevator",)
    derivatives: ClassVar[tuple[str, ...]] = LON_PARAMETERS
    biases = LON_GUST_BIASES
    default_priors = LON_PRIORS
    needs = ("V", "alpha", "theta", "q", "ax", "az", "phi", "psi", "p", "r", "beta", "de")
    # the gust states carried (a subset of GUST_STATES) and the filter-error formulation in turbulence
    carried_gusts: ClassVar[tuple[str, ...]] = LON_GUST_STATES
    fem_formulation: ClassVar[str] = "exact"

    def build(self) -> Structure:
        self.need(self.needs)
        trim, scenario = self.trim, self.scenario
        m, inertia = trim.mass_kg, trim.inertia_kgm2
        iyy = inertia["Iyy"]
        c_pr = (inertia["Izz"] - inertia["Ixx"]) / iyy
        c_p2 = inertia.get("Ixz", 0.0) / iyy
        alpha0 = trim.state["alpha"]
        v0 = trim.state["V"]  # the trim's inertial speed (calm air at the trim)
        g0 = local_gravity(trim)  # the trim's apparent gravity (blocks.local_gravity)
        S, cbar, rho, b_span = trim.geometry["S_m2"], trim.geometry["cbar_m"], trim.rho_kgm3, trim.geometry["b_m"]
        sm, scy = S / m, S * cbar / iyy
        gusts = not scenario.turbulence.calm
        height = scenario.gust_height_m  # the one gust height of the scenario (toolkit.study.scenario)
        lu, lw = milspec.scale_lengths(height)  # any altitude, as FGWinds (toolkit.milspec)
        k_q, k_r = milspec.pitch_gust_wavenumber(b_span), milspec.yaw_gust_wavenumber(b_span)  # 1/(V τq), 1/(V τr)
        lp = milspec.roll_gust_scale_length(b_span, height)  # Lp [m]: τp·V
        # FGWinds rotates its filters' gusts (ξu, ξv, ξw, ξp, ξq, ξr) by the wind azimuth ψw into north-east-down:
        # north = cosψw ξu + sinψw ξv, east = −sinψw ξu + cosψw ξv, and the rotary (ξp, ξq) the same way; the states
        # are the filters' (with no wind ψw is atan2 of round-off: 0 for the trainer, π for the c172p, where the
        # pitch gust's sign against the down gust flips; bench_c172p_lon_gust_terms)
        psiw = float(getattr(trim, "wind_azimuth_rad", 0.0))
        cw, sw = math.cos(psiw), math.sin(psiw)
        rotate = not (cw == 1.0 and sw == 0.0)
        gust_states = tuple(n for n in GUST_STATES if n in self.carried_gusts) if gusts else ()
        states = ("u", "w", "theta", "q", *gust_states)
        outputs = ("V", "alpha", "theta", "q", "ax", "az")
        i_bias = len(self.derivatives)  # the output biases follow a subclass's added derivatives
        biased = bool(self.biases)
        pitch, forces, side_drag = self.pitch_model(), self.force_model(), self.sideslip_drag()
        alpha_in, beta_in = scenario.inertial("alpha"), scenario.inertial("beta")  # module docstring

        def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
            xs = dict(zip(states, unpack(x), strict=True))
            ui, wi, the, q = xs["u"], xs["w"], xs["theta"], xs["q"]
            # the noise-driven gust states are the gusts at the trim's speed (module docstring):
            # physical = √(V/V0)·state
            scale = np.sqrt(np.sqrt(ui * ui + wi * wi) / v0)
            gu, gv, wg, xp = (scale * xs.get(n, 0.0) for n in SCALED_GUSTS)
            zq, zr = xs.get("zq", 0.0), xs.get("zr", 0.0)
            ug, vg = (cw * gu + sw * gv, -sw * gu + cw * gv) if rotate else (gu, gv)  # north, east
            de, T, phi, psi, p, r, beta = unpack(u)
            c = unpack(th)
            st, ct, sf, cf = np.sin(the), np.cos(the), np.sin(phi), np.cos(phi)
            cp, sp = np.cos(psi), np.sin(psi)
            # NED -> body rows (Etkin & Reid 1996, Eq. 4.5,4): the gusts (ug, vg, wg) north, east, down
            r_y = (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct)
            wx = ct * cp * ug + ct * sp * vg - st * wg
            wy = r_y[0] * ug + r_y[1] * vg + r_y[2] * wg
            wz = (cf * st * cp + sf * sp) * ug + (cf * st * sp - sf * cp) * vg + cf * ct * wg
            ua, wa = ui - wx, wi - wz
            vuw2 = ua * ua + wa * wa
            vuw = np.sqrt(vuw2)
            tb = np.tan(beta)
            # side velocity from the vane's β, or from the inertial β less the gust
            if beta_in:
                va = np.sqrt(ui * ui + wi * wi) * tb - wy
                V = np.sqrt(vuw2 + va * va)
            else:
                va = vuw * tb
                V = vuw * np.sqrt(1.0 + tb * tb)
            al = np.arctan2(wa, ua)
            # JSBSim's rotary gusts have north-east-down components (FGWinds: vTurbPQR = Tl2b·(ξp, ξq, ξr)): roll xp,
            # pitch xq = ζq + (π/4b)·wg, yaw xr = ζr + (π/3b)·vg; their body-y component is the pitch gust the tail
            # sees (with the heading wandering by 0.3 rad in moderate turbulence, −sinψ·xp is a third of it)
            xq = zq + k_q * wg
            xr = zr + k_r * gv
            pn, qn = (cw * xp + sw * xq, -sw * xp + cw * xq) if rotate else (xp, xq)  # north, east components
            qg = r_y[0] * pn + r_y[1] * qn + r_y[2] * xr
            qa = q - qg
            qbar = 0.5 * rho * V * V
            k = cbar / (2.0 * V)
            sa, ca = wa / vuw, ua / vuw
            CD, CL_rest = forces(c, al, qa, de, k)
            if side_drag is not None:  # on the air-relative sideslip (the inertial β less the gust, or the vane's)
                CD = CD + side_drag(c, np.arctan2(va, vuw) if beta_in else beta)
            # inertial accelerations without the α̇ term, then α̇ = (ua ẇ − wa u̇)/VUW² solved with CL's α̇ share
            X0, Z0 = body_specific_force(sm, qbar, CL_rest, CD, sa, ca, T, m)
            vi = va + wy  # inertial side velocity
            udot0, wdot0 = body_translation(X0, Z0, g0, st, ct, cf, ui, vi, wi, p, q, r)
            a0 = (ua * wdot0 - wa * udot0) / vuw2
            aldot = alpha_dot(a0, sm, qbar, c[6], k, vuw)
            CL = CL_rest + c[6] * aldot * k
            ax, az = body_specific_force(sm, qbar, CL, CD, sa, ca, T, m)
            udot, wdot = body_translation(ax, az, g0, st, ct, cf, ui, vi, wi, p, q, r)
            qdot = scy * qbar * pitch(c, al, qa, aldot, de, k, V, T) + c_pr * p * r + c_p2 * (r * r - p * p)
            vin = np.sqrt(ui * ui + vi * vi + wi * wi)  # inertial speed: FGWinds' τ = L/V takes it (module docstring)
            al_out = np.arctan2(wi, ui) if alpha_in else al
            return V, al_out, the, q, ax, az, udot, wdot, qdot, q * cf - r * sf, (xq, xr), vin

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            _, _, _, _, _, _, udot, wdot, qdot, thetadot, (xq, xr), V = parts(x, u, th)
            xs = dict(zip(states, unpack(x), strict=True))
            ui, wi = xs["u"], xs["w"]
            half_vdot = 0.5 * (ui * udot + wi * wdot) / (ui * ui + wi * wi)  # ½·V̇/V of the scale √(V/V0)
            # Milspec: u, v, w first-order with τu, τu/2, τw/2, p with τp, each scaled state also −½(V̇/V)·itself;
            # ζ̇q = −xq/τq, ζ̇r = −xr/τr
            decay = {"ug": V / lu, "vg": 2.0 * V / lu, "wg": 2.0 * V / lw, "pg": V / lp}
            rates = {n: -(decay[n] + half_vdot) * xs[n] for n in gust_states if n in decay}
            rates.update({"zq": -k_q * V * xq, "zr": -k_r * V * xr})
            return pack(udot, wdot, thetadot, qdot, *(rates[n] for n in gust_states))

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            V, al, the, q, ax, az, *_ = parts(x, u, th)
            bq, bax, baz = unpack(th)[i_bias:i_bias + 3] if biased else (0.0, 0.0, 0.0)
            every = {"V": V, "alpha": al, "theta": the, "q": q + bq, "ax": ax + bax, "az": az + baz}
            return pack(*(every[n] for n in outputs))

        model = Model(name=f"{scenario.aircraft}_lon", states=states, inputs=LON_GUST_INPUTS, outputs=outputs,
                      parameters=self.parameters(), f=f, g=g,
                      constants={"m": m, "Iyy": iyy, "S": S, "cbar": cbar, "rho": rho, "alpha0": alpha0, "b": b_span,
                                 "g": g0},
                      description="longitudinal, body axes, gusts (ug, wg) and the pitch gust as states")

        def x0(rec: Any) -> np.ndarray:
            meas = rec.aligned if rec.aligned is not None else rec.measured
            n = min(X0_SAMPLES, meas.time.size)
            V, al, the = (float(np.mean(pick(rec, c)[:n])) for c in ("V", "alpha", "theta"))
            start = [V * math.cos(al), V * math.sin(al), the, 0.0]
            return np.array(start + [0.0] * len(gust_states))

        if not gusts:  # calm air: lon_nonlinear's small free noise on the velocities absorbs model error
            noise: dict[str, Any] = {"u": {"start": F_START, "lower": 0.0}, "w": {"start": F_START, "lower": 0.0},
                                     "theta": {"start": 0.0, "free": False}, "q": {"start": 0.0, "free": False}}
        else:
            noise = {n: {"start": 0.0, "free": False} for n in ("u", "w", "theta", "q", "zq")}
            known = gust_noise(scenario, height, trim.state["V"], b_span)
            noise.update({n: {"start": known[n], "lower": 0.0} for n in ("ug", "wg")})
            # carried only when carried_gusts asks (lon_gust_power): held at the spec's turbulence
            noise.update({n: {"start": known.get(n, 0.0), "free": False} for n in gust_states if n not in noise})
        starts = {**GENERIC_START, **dict.fromkeys(self.biases, 0.0), **self.extra_start}
        return Structure(model, pick, x0, noise, starts,
                         fixed=LON_FIXED + self.extra_fixed(), priors=self.default_priors,
                         start_with=self.start_structure(),
                         fem_options={"riccati": "discrete", "formulation": self.fem_formulation} if gusts else {})


__all__ = ["LonGust", "gust_noise"]
