"""The model structures a study identifies, built for one aircraft at one trim point.

``lon_nonlinear``: point-mass longitudinal motion in stability axes, as the HFB-320 model (Jategaonkar 2015,
Eqs. 5.86-5.89) but with the trainer's constants from the trim (mass, Iyy, S, c̄, ρ) and the rate term made
non-dimensional with the actual speed, q·c̄/(2V). Thrust along body x through the c.g. is a known input.
States (V, α, θ, q); inputs (δe, T); outputs (V, α, θ, q, ax, az) and q̇ when it is measured.
CL = CL0 + CLα·α + CLq·q̂ + CLα̇·α̇̂ + CLδe·δe; CD = CD0 + CDα·α + CDα²·(α − α_trim)²;
Cm = Cm0 + Cmα·α + Cmq·q̂ + Cmα̇·α̇̂ + Cmδe·δe.

``lat_linear``: dimensional linear lateral-directional model as the DHC-2 case (book Eqs. 5.83/5.84): states
(p, r); inputs (δa, δr, v) about trim, v = V·β the sideslip as a side velocity [m/s]; outputs (ṗ, ṙ, ay, p, r) with
state and output biases. Derivatives are the primed (inertia-coupled) L', N' of the simulator truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import Model, pack, unpack
from toolkit.spec import PriorSpec, StudySpec
from toolkit.timehistory import TimeHistory
from toolkit.units import G0

LON_PARAMETERS = ("CD0", "CDalpha", "CDalpha2", "CL0", "CLalpha", "CLq", "CLadot", "CLde", "Cm0", "Cmalpha", "Cmq",
                  "Cmadot", "Cmde")
# With multistep elevator inputs the α̇ terms can hardly be told from the q terms (α̇ ≈ q in the short period) and
# CLq is swamped by CLα: they are estimated with the DATCOM-style prediction as a priori information
# (Jategaonkar 2015, Sect. 4.17: a priori weighting), σ = 30 % of the predicted value — the band the prediction
# meets for the dynamic derivatives (../shared/notes/prediction.md, acceptance bands of issue 5). These are the
# defaults of a [[models]] block without [models.priors]; the shipped specs state them (docs/study.md, Priors).
LON_PRIORS = ("CLq", "CLadot", "Cmadot")
PRIOR_REL_STD = 0.3
LON_FIXED: tuple[str, ...] = ()
LAT_DERIVATIVES = ("Lp", "Lr", "Lda", "Ldr", "Lv", "Np", "Nr", "Nda", "Ndr", "Nv", "Yp", "Yr", "Yda", "Ydr", "Yv")

# Generic light-aircraft start values, used only when the prediction lacks a name (equation error refines them).
GENERIC_START = {"CD0": 0.03, "CDalpha": 0.3, "CDalpha2": 1.0, "CL0": 0.3, "CLalpha": 4.5, "CLq": 5.0, "CLadot": 1.5,
                 "CLde": 0.4, "Cm0": 0.0, "Cmalpha": -0.8, "Cmq": -10.0, "Cmadot": -4.0, "Cmde": -1.0}
# Equation-error start values are accepted when they have the sign of the prediction and lie within this factor of
# it: equation error on noisy, turbulent data can be far off; the ML methods only need a start in the right basin.
PLAUSIBLE_FACTOR = 5.0


# Taken from the simulator when the suite does not measure them: thrust is a known input of the rehearsal (the
# aerodynamic truth excludes propulsion; jsbsim.md section 6). Nothing else ever comes from the true record.
KNOWN_INPUTS = ("thrust",)
# Angles a sensor reports modulo 2π (the heading, 0-360°; JSBSim's psi-rad too): unwrapped before a model takes them.
# A model input is interpolated between samples (RK4's ½(u_k + u_k+1)); a heading held at north whose noise
# crosses 0 jumped between 0 and 2π (13 times in the trainer's 3-2-1-1 record), and the midpoint π turned the
# north gust round for half a step in lon_gust's gust rotation. The log ingest unwraps ATT.Yaw the same way.
CIRCULAR = ("psi",)
# Start value of every free process-noise entry F_<state> (state units/√s): small, so that the filter error starts
# next to the output-error solution and raises F as far as the data ask. From 0.05 the first Gauss-Newton steps of
# the trainer's filter error went 50 % astray (lateral, no turbulence: Lp −54 % in one step, then "no improvement
# after 10 step halvings"; longitudinal in turbulence: stalled after 4 iterations with Cmq −20 %); from 0.005 both
# converge (lateral in 4–6 iterations to the output-error values within 0.5 %, longitudinal in 9).
F_START = 0.005


def derivative(th: TimeHistory, name: str) -> np.ndarray:
    """Central-difference time derivative of a measured channel (second order inside, first order at the ends)."""
    return np.gradient(th[name], th.time)


@dataclass(frozen=True)
class Structure:
    """A model plus how to feed it from a measured record at a trim point."""

    model: Model
    channel: Callable[[Any, str], np.ndarray]  # (FlightRecord, model variable) -> samples
    x0: Callable[[Any], np.ndarray]
    process_noise: Mapping[str, Any]
    defaults: Mapping[str, float]
    display_units: Mapping[str, str] = field(default_factory=dict)
    fixed: tuple[str, ...] = ()
    priors: tuple[str, ...] = ()  # default a priori names: the prediction, σ = PRIOR_REL_STD of it
    prior_specs: tuple[PriorSpec, ...] | None = None  # from the spec's [models.priors]; None: the defaults
    # the structure whose equation error gives the start values when this one has unmeasured states (None: self)
    start_with: Structure | None = None
    fem_options: Mapping[str, Any] = field(default_factory=dict)  # FEMOptions fields this structure needs

    def a_priori(self) -> tuple[PriorSpec, ...]:
        """The a priori information of this structure: the spec's, else the defaults."""
        if self.prior_specs is not None:
            return self.prior_specs
        return tuple(PriorSpec(n, "prediction", rel_std=PRIOR_REL_STD) for n in self.priors)

    def with_priors(self, specs: tuple[PriorSpec, ...] | None) -> Structure:
        """This structure with the spec's priors (None keeps the defaults)."""
        return self if specs is None else replace(self, prior_specs=tuple(specs))

    def prior_values(self, prediction: Mapping[str, float]) -> dict[str, tuple[float, float]]:
        """(value, σ) per free parameter with a prior; one whose predicted value is missing or 0 gets none."""
        out = {}
        for p in self.a_priori():
            if p.name in self.model.parameters and p.name not in self.fixed:
                got = p.resolve(prediction)
                if got is not None:
                    out[p.name] = got
        return out

    def parameter_table(self, values: Mapping[str, float], prior: Mapping[str, float] | None = None,
                        ) -> dict[str, Any]:
        """Start values for build_problem: fixed ones marked, a priori ones with their value and σ (``prior``: the
        prediction; None: no a priori information, as for the equation-error start)."""
        table = {} if prior is None else self.prior_values(prior)
        out: dict[str, Any] = {}
        for n in self.model.parameters:
            if n in self.fixed:
                out[n] = {"start": float(values[n]), "free": False}
            elif n in table:
                out[n] = {"start": float(values[n]), "prior": table[n][0], "prior_std": table[n][1]}
            else:
                out[n] = float(values[n])
        return out

    def measure(self, record: Any, name: str, trim: Any) -> np.ndarray:
        return self.channel(record, name)

    def initial_state(self, record: Any, trim: Any) -> np.ndarray:
        return self.x0(record)

    def start_values(self, prediction: Mapping[str, float]) -> dict[str, float]:
        out = {}
        for name in self.model.parameters:
            v = prediction.get(name)
            out[name] = float(v) if v is not None and math.isfinite(v) else float(self.defaults.get(name, 0.0))
        return out

    def plausible(self, name: str, value: float, base: float | None) -> bool:
        if name.startswith(("bx_", "by_")) or not base:
            return True
        return value * base > 0 and abs(value) <= PLAUSIBLE_FACTOR * abs(base) and abs(base) <= PLAUSIBLE_FACTOR * abs(
            value)


def _pick(record: Any, name: str) -> np.ndarray:
    """A channel from the measured record, else derived (rates' derivatives), else the simulator's own."""
    meas: TimeHistory = record.aligned if record.aligned is not None else record.measured
    if name in CIRCULAR and name in meas:
        return np.unwrap(meas[name])
    if name in meas:
        return meas[name]
    if name in ("pdot", "qdot", "rdot") and name[0] in meas:
        return derivative(meas, name[0])
    if name == "v" and "beta" in meas and "V" in meas:
        return side_velocity(meas)
    if name in KNOWN_INPUTS and name in record.true:  # inputs a rehearsal knows without a sensor
        return np.interp(meas.time, record.true.time, record.true[name])
    raise InputError(f"maneuver '{record.maneuver}': channel '{name}' is neither measured nor derivable "
                     f"(measured: {', '.join(meas.names)})")


def side_velocity(meas: TimeHistory) -> np.ndarray:
    """The side velocity the aerodynamics is linear in, V·β [m/s] — not the body v = V·sin β: the derivatives are
    per rad of β, and β reaches 12° in the trainer's rudder doublets, where V·sin β is 0.7 % short (it biased Lv,
    Nv, Yv by +0.35 % on noise-free data)."""
    return meas["V"] * meas["beta"]


def _quiet_mean(record: Any, name: str, seconds: float = 0.5, values: np.ndarray | None = None) -> float:
    meas: TimeHistory = record.aligned if record.aligned is not None else record.measured
    v = _pick(record, name) if values is None else values
    n = max(1, int(np.searchsorted(meas.time, meas.time[0] + seconds)))
    return float(np.mean(v[:n]))


def local_gravity(trim: Any) -> float:
    """The g [m/s²] of the flat-Earth structures: the trim's apparent gravity (``TrimPoint.gravity_mps2``, JSBSim's
    gravitation less its rotating Earth's centrifugal part: 9.764 on the equator, 0.43 % under standard gravity —
    with G0 the trim is not an equilibrium of the model: the 0.04 m/s² left in ẇ biased lon_gust's CLα, Cmα, Cmq by
    +0.28, −0.26, +0.26 σ_CRB on the 100 acceptance Monte Carlo flights, docs/study.md item 18); standard gravity for
    a trim that does not carry it."""
    g = getattr(trim, "gravity_mps2", None)
    return float(g) if g else G0


def lon_nonlinear(trim: Any, spec: StudySpec, measured: tuple[str, ...] = ()) -> Structure:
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

    def coefficients(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
        V, al, the, q = unpack(x)
        de, T = unpack(u)
        CD0, CDal, CDal2, CL0, CLal, CLq, CLad, CLde, Cm0, Cmal, Cmq, Cmad, Cmde = unpack(th)
        qbar = 0.5 * rho * V * V
        k = cbar / (2.0 * V)
        # drag polar: curvature about the trim α, so CD0 + CDα·α stays the tangent at trim (the truth's definition)
        dal = al - alpha0  # (a product, not **: a float power raises OverflowError on a diverging trial step)
        CD = CD0 + CDal * al + CDal2 * dal * dal
        CL_rest = CL0 + CLal * al + CLq * q * k + CLde * de
        # α̇ enters CL: α̇ = a0 − (S/m)·q̄·CLα̇·k·α̇/V, solved for α̇ (no iteration)
        a0 = (-sm * qbar * CL_rest - T * np.sin(al) / m + g0 * np.cos(al - the)) / V + q
        aldot = a0 / (1.0 + sm * qbar * CLad * k / V)
        CL = CL_rest + CLad * aldot * k
        qdot = scy * qbar * (Cm0 + Cmal * al + Cmq * q * k + Cmad * aldot * k + Cmde * de)
        return V, al, q, T, qbar, CD, CL, qdot, aldot

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        _, al, q, T, qbar, CD, _, qdot, aldot = coefficients(x, u, th)
        the = x[..., 2]
        Vdot = -sm * qbar * CD + T * np.cos(al) / m + g0 * np.sin(al - the)
        return pack(Vdot, aldot, q, qdot)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        V, al, q, T, qbar, CD, CL, qdot, _ = coefficients(x, u, th)
        sa, ca = np.sin(al), np.cos(al)
        ax = sm * qbar * (CL * sa - CD * ca) + T / m
        az = sm * qbar * (-CL * ca - CD * sa)
        every = {"V": V, "alpha": al, "theta": x[..., 2], "q": q, "qdot": qdot, "ax": ax, "az": az}
        return pack(*(every[n] for n in outputs))
    model = Model(name=f"{spec.aircraft}_lon", states=("V", "alpha", "theta", "q"), inputs=("de", "thrust"),
                  outputs=outputs, parameters=LON_PARAMETERS, f=f, g=g,
                  constants={"m": m, "Iyy": iyy, "S": S, "cbar": cbar, "rho": rho, "alpha0": alpha0, "g": g0},
                  description="longitudinal point-mass model, stability axes (HFB-320 form)")

    def x0(rec: Any) -> np.ndarray:
        alpha = _quiet_mean(rec, "alpha") if "alpha" in rec.measured else trim.state["alpha"]
        return np.array([_quiet_mean(rec, "V"), alpha, _quiet_mean(rec, "theta"), 0.0])

    noise = {"V": {"start": F_START, "lower": 0.0}, "alpha": {"start": F_START, "lower": 0.0},
             "theta": {"start": 0.0, "free": False}, "q": {"start": F_START, "lower": 0.0}}
    return Structure(model, _pick, x0, noise, GENERIC_START, fixed=LON_FIXED, priors=LON_PRIORS)


def inertia_coupling(inertia: Mapping[str, float]) -> tuple[float, float, float, float]:
    """Known gyroscopic (inertia-coupling) coefficients of the rolling and yawing equations.

    Euler's moment equations in body axes (Etkin & Reid 1996, Eq. 4.8,3 / Jategaonkar 2015, Eq. 3.2):
    Ixx ṗ − Ixz ṙ = L + (Iyy − Izz) q r + Ixz p q,  Izz ṙ − Ixz ṗ = N + (Ixx − Iyy) p q − Ixz q r, solved for
    ṗ, ṙ: ṗ ⊃ c_pq p q + c_qr q r, ṙ ⊃ d_pq p q + d_qr q r. Returns (c_pq, c_qr, d_pq, d_qr) [-].
    """
    ixx, iyy, izz, ixz = (float(inertia[k]) for k in ("Ixx", "Iyy", "Izz", "Ixz"))
    jinv = np.linalg.inv(np.array([[ixx, -ixz], [-ixz, izz]]))
    pq = jinv @ np.array([ixz, ixx - iyy])
    qr = jinv @ np.array([iyy - izz, -ixz])
    return float(pq[0]), float(qr[0]), float(pq[1]), float(qr[1])


# Rotary gusts as shaping-filter states of the lateral model when the spec flies in turbulence (docs/study.md).
GUST_STATES = False
# Use ṗ, ṙ differentiated from the rate gyros as outputs when the suite has no angular accelerometers.
DERIVED_RATE_OUTPUTS = True
LAT_BIASES = ("bx_p", "bx_r", "by_pdot", "by_rdot", "by_ay", "by_p", "by_r")


def lateral_defaults(V0: float) -> dict[str, float]:
    """Generic start values scaled by the trim speed V0 [m/s], used only where the prediction lacks a name: L and N
    per rad, per (rad/s) and per (m/s); Y in m/s² per unit."""
    return {"Lp": -10.0, "Lr": 2.0, "Lda": 30.0, "Ldr": 1.0, "Lv": -1.0 / V0, "Np": -0.5, "Nr": -2.0, "Nda": -1.0,
            "Ndr": -10.0, "Nv": 1.0 / V0, "Yp": 0.0, "Yr": 0.0, "Yda": 0.0, "Ydr": 2.0, "Yv": -0.5}


def lat_linear(trim: Any, spec: StudySpec, measured: tuple[str, ...] = ()) -> Structure:
    """DHC-2 form with the derivatives referred to the trim speed V0 and scaled with the measured airspeed:
    rate and sideslip terms ∝ V/V0 (q̄·b/(2V) and q̄/V), control terms ∝ (V/V0)² (q̄). Turbulence makes the
    trainer's airspeed wander by ±10 %; without the scaling every derivative would be an average over it."""
    V0 = trim.state["V"]
    cpq, cqr, dpq, dqr = inertia_coupling(trim.inertia_kgm2)
    gusts = GUST_STATES and spec.turbulence_level != "none"
    # Dryden rotary-gust time constants (MIL-F-8785C; Yeager 1998 Eqs. 33-35): pg 4b/(πV), rg 3b/(πV)
    b_span = trim.geometry["b_m"]
    a_pg, a_rg = math.pi * V0 / (4.0 * b_span), math.pi * V0 / (3.0 * b_span)

    def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
        if gusts:
            p, r, pg, rg = unpack(x)
        else:
            p, r = unpack(x)
            pg = rg = 0.0
        da, dr, v, V, q = unpack(u)
        Lp, Lr, Lda, Ldr, Lv, Np, Nr, Nda, Ndr, Nv, Yp, Yr, Yda, Ydr, Yv, bxp, bxr, bpd, brd, bay, bp, br = unpack(th)
        k1 = V / V0
        k2 = k1 * k1
        pa, ra = p - pg, r - rg  # the aerodynamics sees the rates relative to the rotating air
        pdot = k1 * (Lp * pa + Lr * ra + Lv * v) + k2 * (Lda * da + Ldr * dr) + cpq * p * q + cqr * q * r
        rdot = k1 * (Np * pa + Nr * ra + Nv * v) + k2 * (Nda * da + Ndr * dr) + dpq * p * q + dqr * q * r
        ay = k1 * (Yp * pa + Yr * ra + Yv * v) + k2 * (Yda * da + Ydr * dr)
        return p, r, pdot, rdot, ay, (bxp, bxr, bpd, brd, bay, bp, br), pg, rg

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
    model = Model(name=f"{spec.aircraft}_lat", states=states, inputs=("da", "dr", "v", "V", "q"),
                  outputs=outputs, parameters=LAT_DERIVATIVES + LAT_BIASES, f=f, g=g,
                  constants={"V0": V0}, description="lateral-directional, DHC-2 form, derivatives at V0 scaled "
                  "with the airspeed")
    trims = {"da": trim.controls.get("da", 0.0), "dr": trim.controls.get("dr", 0.0)}
    # The side velocity about the trim's V0·β0. Once it was about the mean of the record's first 0.5 s, which in
    # turbulence is a gust sample, different per maneuver, that the shared biases cannot absorb: with every channel
    # true and the rotary gusts known, output error gave Nr −5 % (r residual 0.005 rad/s against 0.001 of noise).
    v_trim = V0 * trim.state.get("beta", 0.0)

    def channel(rec: Any, name: str) -> np.ndarray:
        v = _pick(rec, name)
        if name in trims:
            return v - trims[name]
        if name == "v":  # about the trim (not the record's quiet start: docs/study.md, Turbulence)
            return v - v_trim
        return v

    def x0(rec: Any) -> np.ndarray:
        return np.zeros(len(states))

    defaults = lateral_defaults(V0)
    noise = {"p": {"start": F_START, "lower": 0.0}, "r": {"start": F_START, "lower": 0.0}}
    if gusts:
        noise.update({"pg": {"start": 0.05, "lower": 0.0}, "rg": {"start": 0.05, "lower": 0.0}})
    return Structure(model, channel, x0, noise, defaults, fixed=fixed)


def roll_gust_time_constant(b_m: float, height_agl_m: float, V: float) -> float:
    """Time constant of the rotary gust p_g [s] of JSBSim's "Milspec" turbulence: the MIL-STD-1797A form in
    Yeager 1998 (NASA CR-206937), Eqs. 9-10 and 33: τp = Lp/V with Lp = √(Lw·b)/2.6 and, below 1000 ft,
    Lw = h (MIL-F-8785C, Sect. 3.7.2.1); 1750 ft above 2000 ft, linear between. (The MIL-F-8785C Dryden
    filter has 4b/(πV) instead: 0.11 s for the trainer, where the simulator's p_g decorrelates in 0.2-0.27 s.)"""
    ft = 0.3048
    h_ft = max(height_agl_m / ft, 10.0)
    lw = h_ft if h_ft <= 1000.0 else (1750.0 if h_ft >= 2000.0 else 1000.0 + 0.75 * (h_ft - 1000.0))
    return math.sqrt(lw * ft * b_m) / 2.6 / V


# A sample is left as measured where its second difference exceeds this many σ of what white noise alone gives
# (√6·σ): a servo's kink at a step, which smoothing would round (4σ: 6e-5 of noise samples are left unsmoothed).
KINK_SIGMAS = 4.0


def binomial_smooth(x: np.ndarray, noise_std: float | None = None) -> np.ndarray:
    """One pass of the zero-phase [1, 2, 1]/4 smoother (ends kept): white-noise variance × 0.375.

    With ``noise_std`` the samples whose second difference exceeds KINK_SIGMAS·√6·noise_std keep their value:
    the noise is smoothed, the kinks of a surface moving behind its servo are not (rounding them biased Lδa).
    """
    out = x.copy()
    smooth = 0.25 * x[:-2] + 0.5 * x[1:-1] + 0.25 * x[2:]
    if noise_std is None:
        out[1:-1] = smooth
        return out
    d2 = x[:-2] - 2.0 * x[1:-1] + x[2:]
    out[1:-1] = np.where(np.abs(d2) < KINK_SIGMAS * math.sqrt(6.0) * noise_std, smooth, x[1:-1])
    return out


LAT_GUST_BIASES = ("bx_p", "bx_r", "by_beta", "by_ay", "by_p", "by_r")
LAT_GUST_INPUTS = ("da", "dr", "V", "q", "phi", "theta", "alpha")


def lat_gust(trim: Any, spec: StudySpec, measured: tuple[str, ...] = ()) -> Structure:
    """Lateral-directional model with the sideslip as a state and, in turbulence, the rotary gusts as states.

    The moment and side-force equations are those of ``lat_linear`` (primed L′, N′ at V0, scaled with V/V0).
    Side velocity: the kinematic body-axis equation v̇ = ay + g cosθ sinφ − r u + p w (Etkin & Reid 1996,
    Eq. 4.7,1), with the model's ay, u = V cosα cosβ, w = V sinα cosβ and the measured φ, θ, α, V as inputs; the
    output is β = asin(v/V) from the vane (its noise is measurement noise now, not noise on an input — the
    errors-in-variables of ``lat_linear``). In turbulence (JSBSim "Milspec", Yeager 1998 Eqs. 33-35):
    ṗg = −pg/τp + w_p and ṙg = −rg/τr + (π/3b)·v̇g with τr = 3b/(πV), the lateral gust vg entering the air-relative
    v̇ as −v̇g. Both through the one noise v̇g: with η = v + (3b/π)·rg as the state, η̇ = v̇_kin − V·rg carries no
    noise and the gust noise sits on rg alone (F_rg). States (η, p, r, pg, rg); without turbulence (η, p, r).
    Outputs (β, ay, p, r): ṗ, ṙ differentiated from the gyros are not used — their noise is the gyro noise,
    coloured and correlated with the p, r outputs one sample ahead, and with gust states the filter error then
    scaled every L derivative by 0.8 (docs/study.md). The aileron position from a noisy potentiometer is smoothed
    (``binomial_smooth``, ``SMOOTHED_SURFACES``).
    """
    need = ("beta", "ay", "p", "r", "phi", "theta", "alpha", "V", "q", "da", "dr")
    missing = [n for n in need if measured and n not in measured]
    if missing:
        raise InputError(f"structure 'lat_gust' needs the measured channel(s) {', '.join(missing)}")
    V0 = trim.state["V"]
    beta0 = trim.state.get("beta", 0.0)
    g0 = local_gravity(trim)
    cpq, cqr, dpq, dqr = inertia_coupling(trim.inertia_kgm2)
    gusts = spec.turbulence_level != "none"
    b_span = trim.geometry["b_m"]
    k_rg = 3.0 * b_span / math.pi  # V·τr [m]
    agl = spec.conditions[0].height_agl_m if spec.conditions else trim.state["h"]
    a_pg = 1.0 / roll_gust_time_constant(b_span, agl, V0)
    a_rg = V0 / k_rg
    states = ("eta", "p", "r", "pg", "rg") if gusts else ("eta", "p", "r")

    def parts(x: np.ndarray, u: np.ndarray, th: np.ndarray) -> tuple:
        if gusts:
            eta, p, r, pg, rg = unpack(x)
        else:
            eta, p, r = unpack(x)
            pg = rg = 0.0
        da, dr, V, q, phi, theta, alpha = unpack(u)
        Lp, Lr, Lda, Ldr, Lv, Np, Nr, Nda, Ndr, Nv, Yp, Yr, Yda, Ydr, Yv, bxp, bxr, bb, bay, bp, br = unpack(th)
        sb = np.clip((eta - k_rg * rg) / V, -0.99, 0.99)
        beta = np.arcsin(sb)
        v = V * (beta - beta0)  # the side velocity the aerodynamics is linear in, about the trim (side_velocity)
        k1 = V / V0
        k2 = k1 * k1
        pa, ra = p - pg, r - rg
        pdot = k1 * (Lp * pa + Lr * ra + Lv * v) + k2 * (Lda * da + Ldr * dr) + cpq * p * q + cqr * q * r
        rdot = k1 * (Np * pa + Nr * ra + Nv * v) + k2 * (Nda * da + Ndr * dr) + dpq * p * q + dqr * q * r
        ay = k1 * (Yp * pa + Yr * ra + Yv * v) + k2 * (Yda * da + Ydr * dr)
        cb = np.sqrt(1.0 - sb * sb)
        vdot = ay + g0 * np.cos(theta) * np.sin(phi) - V * cb * (r * np.cos(alpha) - p * np.sin(alpha))
        return p, r, pg, rg, beta, pdot + bxp, rdot + bxr, ay, vdot - V * rg, (bb, bay, bp, br)

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        _, _, pg, rg, _, pdot, rdot, _, etadot, _ = parts(x, u, th)
        if gusts:
            return pack(etadot, pdot, rdot, -a_pg * pg, -a_rg * rg)
        return pack(etadot, pdot, rdot)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        p, r, _, _, beta, _, _, ay, _, b = parts(x, u, th)
        return pack(beta + b[0], ay + b[1], p + b[2], r + b[3])

    model = Model(name=f"{spec.aircraft}_lat", states=states, inputs=LAT_GUST_INPUTS,
                  outputs=("beta", "ay", "p", "r"), parameters=LAT_DERIVATIVES + LAT_GUST_BIASES, f=f, g=g,
                  constants={"V0": V0, "g": g0}, description="lateral-directional, sideslip and rotary gusts as states")
    trims = {"da": trim.controls.get("da", 0.0), "dr": trim.controls.get("dr", 0.0)}
    smooth = _noisy_surfaces(spec)

    def channel(rec: Any, name: str) -> np.ndarray:
        v = _pick(rec, name)
        if name in trims:
            v = v - trims[name]
            return binomial_smooth(v, smooth[name]) if name in smooth else v
        return v

    def x0(rec: Any) -> np.ndarray:
        return np.zeros(len(states))

    defaults = lateral_defaults(V0)
    noise: dict[str, Any] = {n: {"start": F_START, "lower": 0.0} for n in ("eta", "p", "r")}
    if gusts:  # the rolling disturbance enters through pg; a free F_p let the filter error stall (2 of 5 seeds)
        noise["p"] = {"start": 0.0, "free": False}
        noise.update({"pg": {"start": GUST_F_START, "lower": 0.0}, "rg": {"start": GUST_F_START, "lower": 0.0}})
    # equation error needs every state measured: the start values come from lat_linear's (same derivatives)
    start = lat_linear(trim, spec, measured) if measured else None
    return Structure(model, channel, x0, noise, defaults, start_with=start)


# Start value of F_pg, F_rg [rad/s/√s], about the intensity of light low-altitude turbulence: σp = 1.9 σw/√(Lw b)
# (Yeager 1998 Eq. 8) is 0.045 rad/s for the trainer spec's σw = 0.3 m/s, F = σp·√(2/τp) = 0.12. From 0.05 the
# filter error stalled on 2 of 5 seeds with F_pg ≈ 0.04 ("no improvement after 10 step halvings", Lp +6 %).
GUST_F_START = 0.1
# Surfaces whose noisy potentiometer reading is smoothed (kinks kept). The aileron: σ 0.0005 rad times Lδa ≈ 150 /s²
# is a white rolling disturbance of 0.07 rad/s² that pg absorbs (unsmoothed, 4 seeds: Lδa −1.1 to −3.1 %, to
# −3.1σ; smoothed with the kinks rounded +0.7 to +2.9 %, to 3.2σ; kinks kept: −3.1 to +0.3 %, within 2.1σ on 7
# seeds). Not the rudder: its noise costs little (Nδr σ ≈ 0.013 rad/s²); smoothing it with its kinks rounded gave
# Nδr −0.5 to −1.5 % (up to −4σ).
SMOOTHED_SURFACES = ("da",)


def _noisy_surfaces(spec: StudySpec) -> dict[str, float]:
    """The SMOOTHED_SURFACES the spec's sensor suite measures with noise, with their noise σ."""
    from toolkit.sensors import load_suite

    try:
        suite = load_suite(spec.sensor_suite)
    except (InputError, OSError):
        return {}
    return {n: suite.sensors[n].noise_std for n in SMOOTHED_SURFACES
            if n in suite.sensors and suite.sensors[n].noise_std > 0}


def _lon_gust(trim: Any, spec: StudySpec, measured: tuple[str, ...] = ()) -> Structure:
    from toolkit.study_lon_gust import lon_gust  # it builds on this module

    return lon_gust(trim, spec, measured)


STRUCTURES: dict[str, Callable[..., Structure]] = {"lon_nonlinear": lon_nonlinear, "lat_linear": lat_linear,
                                                   "lat_gust": lat_gust, "lon_gust": _lon_gust}
__all__ = ["LAT_DERIVATIVES", "LON_PARAMETERS", "STRUCTURES", "Structure", "binomial_smooth", "derivative",
           "lat_gust", "lat_linear", "lon_nonlinear", "roll_gust_time_constant"]

