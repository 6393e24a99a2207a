"""Parts the study's model structures are composed of, each written once: reading a record's channels, the
longitudinal coefficient block, the lateral moment block, the rigid-body kinematics, the inertia coupling, the
trim's gravity, the surface smoother.

Floating-point order matters here: the study's ``estimates.json`` is compared byte for byte across refactors, so
each expression keeps the order of operations of the structures it came from.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from toolkit import milspec
from toolkit.errors import InputError
from toolkit.estimation import unpack
from toolkit.timehistory import TimeHistory
from toolkit.units import G0

# Taken from the simulator when the suite does not measure them: thrust is a known input of the rehearsal (the
# aerodynamic truth excludes propulsion; jsbsim.md section 6). Nothing else ever comes from the true record.
KNOWN_INPUTS = ("thrust",)
# Angles a sensor reports modulo 2π (the heading, 0-360°; JSBSim's psi-rad too): unwrapped before a model takes them.
# A model input is interpolated between samples (RK4's ½(u_k + u_k+1)); a heading held at north whose noise
# crosses 0 jumped between 0 and 2π (13 times in the trainer's 3-2-1-1 record), and the midpoint π turned the
# north gust round for half a step in lon_gust's gust rotation. The log ingest unwraps ATT.Yaw the same way.
CIRCULAR = ("psi",)
# Start value of every free process-noise entry F_<state> (state units/√s): small, so that the filter error starts
# next to the output-error solution and raises F as far as the data ask (from 0.05 the trainer's filter error went
# astray in its first Gauss-Newton steps; docs/notes/2026-12-study.md).
F_START = 0.005
# A sample is left as measured where its second difference exceeds this many σ of what white noise alone gives
# (√6·σ): a servo's kink at a step, which smoothing would round (4σ: 6e-5 of noise samples are left unsmoothed).
KINK_SIGMAS = 4.0


# ---------------------------------------------------------------------------------------------- record channels
def derivative(th: TimeHistory, name: str) -> np.ndarray:
    """Central-difference time derivative of a measured channel (second order inside, first order at the ends)."""
    return np.gradient(th[name], th.time)


def side_velocity(meas: TimeHistory) -> np.ndarray:
    """The side velocity the aerodynamics is linear in, V·β [m/s] — not the body v = V·sin β: the derivatives are
    per rad of β, and β reaches 12° in the trainer's rudder doublets, where V·sin β is 0.7 % short (it biased Lv,
    Nv, Yv by +0.35 % on noise-free data)."""
    return meas["V"] * meas["beta"]


def knows_thrust(meas: TimeHistory) -> bool:
    """Whether the data system of a measured record knows the thrust (its suite's ``thrust``, toolkit.sensors): one
    that logs only the throttle never gets the simulator's thrust (the study's engine model replaces it)."""
    return (meas.meta.get("sensors") or {}).get("thrust", "known") == "known"


def pick(record: Any, name: str) -> np.ndarray:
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
    if name in KNOWN_INPUTS and name in record.true and knows_thrust(meas):  # a rehearsal knows it without a sensor
        return np.interp(meas.time, record.true.time, record.true[name])
    raise InputError(f"maneuver '{record.maneuver}': channel '{name}' is neither measured nor derivable "
                     f"(measured: {', '.join(meas.names)})")


def quiet_mean(record: Any, name: str, seconds: float = 0.5) -> float:
    """Mean of a channel over the record's first ``seconds`` (its quiet start)."""
    meas: TimeHistory = record.aligned if record.aligned is not None else record.measured
    v = pick(record, name)
    n = max(1, int(np.searchsorted(meas.time, meas.time[0] + seconds)))
    return float(np.mean(v[:n]))


def sample_interval(record: Any) -> float:
    """The measured record's sample interval [s] (the median step of its time grid)."""
    meas: TimeHistory = record.aligned if record.aligned is not None else record.measured
    return float(np.median(np.diff(meas.time)))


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


# ---------------------------------------------------------------------------------------------- trim constants
def local_gravity(trim: Any) -> float:
    """The g [m/s²] of the flat-Earth structures: the trim's apparent gravity (``TrimPoint.gravity_mps2``, JSBSim's
    gravitation less its rotating Earth's centrifugal part: 9.764 on the equator, 0.43 % under standard gravity;
    with G0 the trim is no equilibrium of the model); standard gravity for a trim that does not carry it."""
    g = getattr(trim, "gravity_mps2", None)
    return float(g) if g else G0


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


def gust_noise(scenario: Any, height_m: float, V: float, b_m: float) -> dict[str, float]:
    """White-noise intensities F [unit/√s] of JSBSim's Milspec gust states at any height for the scenario's
    turbulence: σu = σv, σw of MIL-F-8785C at the height (``Turbulence.intensities``: the wind at 20 ft below
    1000 ft, the level's exceedance curve above 2000 ft), σp = 1.9 σw/√(Lw b) (Yeager 1998, Eq. 8); F = σ·√(2/τ)
    of a first-order process with time constant τ (τu = Lu/V, τv = Lu/(2V), τw = Lw/(2V), τp = Lp/V: FGWinds.cpp,
    Yeager 1998 Eqs. 30-33)."""
    su, sw = scenario.turbulence.intensities(height_m)
    lu, lw = milspec.scale_lengths(height_m)
    lp = milspec.roll_gust_scale_length(b_m, height_m)
    sp = 1.9 * sw / math.sqrt(lw * b_m)
    return {"ug": su * math.sqrt(2.0 * V / lu), "vg": su * math.sqrt(4.0 * V / lu), "wg": sw * math.sqrt(4.0 * V / lw),
            "pg": sp * math.sqrt(2.0 * V / lp)}


# ---------------------------------------------------------------------------------------------- longitudinal block
LON_PARAMETERS = ("CD0", "CDalpha", "CDalpha2", "CL0", "CLalpha", "CLq", "CLadot", "CLde", "Cm0", "Cmalpha", "Cmq",
                  "Cmadot", "Cmde")


def lon_force_coefficients(c: tuple, al: Any, q: Any, de: Any, k: Any, alpha0: float) -> tuple[Any, Any]:
    """(CD, CL without the α̇ term) of the longitudinal block (Jategaonkar 2015, Eqs. 5.86-5.89; ``c`` the
    LON_PARAMETERS in order, ``q`` the rate relative to the air, k = c̄/(2V)): CD = CD0 + CDα·α + CDα²·(α − α_trim)²
    (curvature about the trim α, so CD0 + CDα·α stays the tangent at trim, the truth's definition),
    CL = CL0 + CLα·α + CLq·q̂ + CLδe·δe."""
    CD0, CDal, CDal2, CL0, CLal, CLq, _, CLde = c[:8]
    dal = al - alpha0  # (a product, not **: a float power raises OverflowError on a diverging trial step)
    CD = CD0 + CDal * al + CDal2 * dal * dal
    return CD, CL0 + CLal * al + CLq * q * k + CLde * de


def alpha_dot(a0: Any, sm: float, qbar: Any, CLad: Any, k: Any, V: Any) -> Any:
    """α̇ solved in closed form where CL's α̇ term feeds back into α̇ = a0 − (S/m)·q̄·CLα̇·k·α̇/V."""
    return a0 / (1.0 + sm * qbar * CLad * k / V)


def pitch_coefficient(c: tuple, al: Any, q: Any, aldot: Any, de: Any, k: Any) -> Any:
    """Cm = Cm0 + Cmα·α + Cmq·q̂ + Cmα̇·α̇̂ + Cmδe·δe (``c`` the LON_PARAMETERS in order)."""
    Cm0, Cmal, Cmq, Cmad, Cmde = c[8:]
    return Cm0 + Cmal * al + Cmq * q * k + Cmad * aldot * k + Cmde * de


def body_specific_force(sm: float, qbar: Any, CL: Any, CD: Any, sa: Any, ca: Any, T: Any, m: float,
                        ) -> tuple[Any, Any]:
    """(ax, az) [m/s²] of lift and drag in stability axes rotated into body axes by α, thrust along body x."""
    return sm * qbar * (CL * sa - CD * ca) + T / m, sm * qbar * (-CL * ca - CD * sa)


def body_translation(ax: Any, az: Any, g: float, st: Any, ct: Any, cf: Any, u: Any, v: Any, w: Any, p: Any,
                     q: Any, r: Any) -> tuple[Any, Any]:
    """(u̇, ẇ) of the rigid body in body axes (Etkin & Reid 1996, Eq. 4.7,1): u̇ = ax − g sinθ + r v − q w,
    ẇ = az + g cosθ cosφ + q u − p v."""
    return ax - g * st + r * v - q * w, az + g * ct * cf + q * u - p * v


def body_side_acceleration(ay: Any, g: float, theta: Any, phi: Any, V: Any, cb: Any, alpha: Any, p: Any,
                           r: Any) -> Any:
    """v̇ of the rigid body in body axes (Etkin & Reid 1996, Eq. 4.7,1): v̇ = ay + g cosθ sinφ − r u + p w with
    u = V cosβ cosα, w = V cosβ sinα (``cb`` = cosβ), written V·cosβ·(r cosα − p sinα)."""
    return ay + g * np.cos(theta) * np.sin(phi) - V * cb * (r * np.cos(alpha) - p * np.sin(alpha))


# ---------------------------------------------------------------------------------------------- lateral block
LAT_DERIVATIVES = ("Lp", "Lr", "Lda", "Ldr", "Lv", "Np", "Nr", "Nda", "Ndr", "Nv", "Yp", "Yr", "Yda", "Ydr", "Yv")


def lateral_moments(th: Any, k1: Any, pa: Any, ra: Any, v: Any, da: Any, dr: Any, p: Any, q: Any, r: Any,
                    coupling: tuple[float, float, float, float]) -> tuple[Any, Any, Any]:
    """(ṗ, ṙ, ay) of the primed dimensional derivatives at V0 (DHC-2 form, Jategaonkar 2015, Eqs. 5.83/5.84; the
    first 15 parameters of ``th`` in LAT_DERIVATIVES order) scaled with k1 = V/V0: rate and sideslip terms × k1,
    control terms × k1²; pa, ra the rates relative to the air, v the side velocity, plus the inertia coupling."""
    Lp, Lr, Lda, Ldr, Lv, Np, Nr, Nda, Ndr, Nv, Yp, Yr, Yda, Ydr, Yv = unpack(th)[:15]
    cpq, cqr, dpq, dqr = coupling
    k2 = k1 * k1
    pdot = k1 * (Lp * pa + Lr * ra + Lv * v) + k2 * (Lda * da + Ldr * dr) + cpq * p * q + cqr * q * r
    rdot = k1 * (Np * pa + Nr * ra + Nv * v) + k2 * (Nda * da + Ndr * dr) + dpq * p * q + dqr * q * r
    ay = k1 * (Yp * pa + Yr * ra + Yv * v) + k2 * (Yda * da + Ydr * dr)
    return pdot, rdot, ay


def lateral_defaults(V0: float) -> dict[str, float]:
    """Generic start values scaled by the trim speed V0 [m/s], used only where the prediction lacks a name: L and N
    per rad, per (rad/s) and per (m/s); Y in m/s² per unit."""
    return {"Lp": -10.0, "Lr": 2.0, "Lda": 30.0, "Ldr": 1.0, "Lv": -1.0 / V0, "Np": -0.5, "Nr": -2.0, "Nda": -1.0,
            "Ndr": -10.0, "Nv": 1.0 / V0, "Yp": 0.0, "Yr": 0.0, "Yda": 0.0, "Ydr": 2.0, "Yv": -0.5}
