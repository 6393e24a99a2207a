"""Modes from the truth's linear model and from ``jsbsim.FGLinearization`` (a cross-check, not a truth).

The truth model (body axes, trim with p = q = r = 0, wings level), states [u, w, q, θ] and [v, p, r, φ]:
    u̇ = Xu u + Xw w + (Xq − W0) q − g cos θ0 θ
    ẇ = (Zu u + Zw w + (Zq + U0) q − g sin θ0 θ) / (1 − Zwdot)
    q̇ = Mu u + Mw w + Mq q + Mwdot ẇ
    v̇ = Yv v + (Yp + W0) p + (Yr − U0) r + g cos θ0 φ;  ṗ = L'v v + L'p p + L'r r;  ṙ = N'v v + N'p p + N'r r
    φ̇ = p + tan θ0 r
(Etkin & Reid, Dynamics of Flight, 3rd ed., 1996, eqs 4.9,18 and 4.9,19, aerodynamic terms only: thrust is not
part of the truth). FGLinearization linearises the whole simulation (thrust, engine, kinematics) in its states
(Vt, α, θ, Q, [Rpm], β, φ, P, ψ, R, ...); its longitudinal block [Vt, α, θ, Q] and lateral block [β, φ, P, R] are
compared by the frequency and damping of their oscillatory modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jsbsim
import numpy as np

from toolkit.simulate.trim import TrimPoint, trimmed_fdm
from toolkit.simulate.truth import Truth


@dataclass(frozen=True)
class Mode:
    name: str
    omega_n: float  # rad/s
    zeta: float
    eigenvalue: complex


def _oscillatory(eig: np.ndarray) -> list[tuple[float, float, complex]]:
    out = []
    for ev in eig:
        if ev.imag > 1e-6:
            wn = abs(ev)
            out.append((wn, -ev.real / wn, complex(ev)))
    return sorted(out, reverse=True)


def truth_matrices(t: Truth) -> tuple[np.ndarray, np.ndarray]:
    d = t.dimensional
    U0, W0 = t.trim_state["u"], t.trim_state["w"]
    th = t.trim_state["theta"]
    g = t.gravity_mps2  # JSBSim's rotating Earth: the trim's apparent gravity, not G0 (study_structures.local_gravity)
    den = 1.0 - d["Zwdot"]
    zu, zw, zq, zth = d["Zu"] / den, d["Zw"] / den, (d["Zq"] + U0) / den, -g * math.sin(th) / den
    lon = np.array([
        [d["Xu"], d["Xw"], d["Xq"] - W0, -g * math.cos(th)],
        [zu, zw, zq, zth],
        [d["Mu"] + d["Mwdot"] * zu, d["Mw"] + d["Mwdot"] * zw, d["Mq"] + d["Mwdot"] * zq, d["Mwdot"] * zth],
        [0.0, 0.0, 1.0, 0.0],
    ])
    lat = np.array([
        [d["Yv"], d["Yp"] + W0, d["Yr"] - U0, g * math.cos(th)],
        [d["Lv"], d["Lp"], d["Lr"], 0.0],
        [d["Nv"], d["Np"], d["Nr"], 0.0],
        [0.0, 1.0, math.tan(th), 0.0],
    ])
    return lon, lat


def truth_modes(t: Truth) -> dict[str, Mode]:
    lon, lat = truth_matrices(t)
    return _name_modes(np.linalg.eigvals(lon), np.linalg.eigvals(lat))


def _name_modes(lon_eig: np.ndarray, lat_eig: np.ndarray) -> dict[str, Mode]:
    out: dict[str, Mode] = {}
    lo = _oscillatory(lon_eig)
    if lo:
        out["short_period"] = Mode("short_period", *lo[0])
    if len(lo) > 1:
        out["phugoid"] = Mode("phugoid", *lo[-1])
    la = _oscillatory(lat_eig)
    if la:
        out["dutch_roll"] = Mode("dutch_roll", *la[0])
    real = sorted((complex(ev) for ev in lat_eig if abs(ev.imag) <= 1e-6), key=abs)
    if len(real) == 2:  # the lateral block [v, p, r, φ] of a stable or unstable aircraft: spiral and roll subsidence
        for name, ev in (("spiral", real[0]), ("roll", real[1])):
            wn = abs(ev)
            out[name] = Mode(name, wn, -ev.real / wn if wn > 0 else 0.0, ev)  # ζ = +1 stable, −1 divergent
    return out


def linearization_modes(trim: TrimPoint) -> dict[str, Mode]:
    """Modes of ``jsbsim.FGLinearization`` at the trim point (longitudinal and lateral blocks)."""
    fdm, _, _ = trimmed_fdm(trim.aircraft, trim.speed_mps, trim.altitude_m, trim.gamma_rad, rate_hz=trim.rate_hz,
                            parameters=trim.parameters)
    lin = jsbsim.FGLinearization(fdm)
    A = np.array(lin.system_matrix)
    names = list(lin.x_names)
    ilon = [names.index(n) for n in ("Vt", "Alpha", "Theta", "Q")]
    ilat = [names.index(n) for n in ("Beta", "Phi", "P", "R")]
    return _name_modes(np.linalg.eigvals(A[np.ix_(ilon, ilon)]), np.linalg.eigvals(A[np.ix_(ilat, ilat)]))
