"""Physical plausibility: modes of the identified linearised model and signs of the primary derivatives.

The state matrix is A = ∂f/∂x at the first estimation maneuver's x0 and first input sample (central
differences, as the filter error linearises). A lateral model with states (p, r), the side velocity v as an
input and ay as an output (the DHC-2 form, book Eqs. 5.83/5.84) is completed with the side-force and roll-angle
equations about the trim (U0, W0, θ0), so that the dutch roll and spiral appear:
    v̇ = ay(p, r, v) − U0 r + W0 p + g cos θ0 φ,   φ̇ = p + tan θ0 r
(small-perturbation lateral equations, Etkin & Reid, Dynamics of Flight, 3rd ed., 1996, Ch. 4; ay is the
specific force at the c.g.).

Naming: lateral complex pair = dutch roll; lateral real roots = roll (largest |λ|) and spiral (smallest |λ|,
with a φ state) or yaw (the r-dominated root of a (p, r) model); longitudinal complex pairs by natural
frequency = short period (highest) and phugoid (lowest, with a speed state); a real longitudinal root is
"short_period_real" / "longitudinal_real".
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation.problem import Problem
from toolkit.estimation.riccati import linearise
from toolkit.units import G0

LON_STATES = {"V", "u", "w", "alpha", "theta", "q", "h"}
LAT_STATES = {"v", "beta", "eta", "p", "r", "phi", "psi"}  # eta: lat_gust's side-velocity state
LINEARISATION_STEP = 1e-4  # as the filter error (book Sec. 5.5)


@dataclass(frozen=True)
class IdentifiedMode:
    name: str
    eigenvalue: complex
    omega_n: float  # |λ| [rad/s]
    zeta: float  # −Re λ / |λ| (1 for a stable real root, −1 for an unstable one)

    @property
    def time_constant(self) -> float:
        return -1.0 / self.eigenvalue.real if self.eigenvalue.real != 0 else math.inf

    def to_dict(self) -> dict:
        return {"name": self.name, "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
                "omega_n": self.omega_n, "zeta": self.zeta}


def _mode(name: str, lam: complex) -> IdentifiedMode:
    wn = abs(lam)
    return IdentifiedMode(name, complex(lam), float(wn), float(-lam.real / wn) if wn > 0 else 0.0)


def participation(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues λ_i of A and participation factors P[k, i] = |r_ki l_ik| / Σ_k |r_ki l_ik| of state k in mode i
    (right eigenvectors r, left eigenvectors l = rows of R⁻¹; Pérez-Arriaga, Verghese & Schweppe, IEEE Trans. PAS
    101(9), 1982, Eq. 5). Unlike the right eigenvector alone, a participation factor is scale-free and zero for a
    state that does not take part in the mode: for a gust filter that drives the aircraft but is not driven by it
    (A block-triangular) the filter's poles have no participation of the aircraft states and vice versa."""
    lam, R = np.linalg.eig(np.asarray(A, float))
    L = np.linalg.inv(R)
    P = np.abs(R * L.T)
    return lam, P / np.maximum(P.sum(axis=0, keepdims=True), 1e-300)


def name_modes(A: np.ndarray, states: Sequence[str]) -> tuple[IdentifiedMode, ...]:
    """Eigenvalues of A named by mode (module docstring); one entry per complex pair (Im λ > 0).

    Each eigenvalue goes to the axis whose states take the larger part in it (participation factors). Poles in
    which the aircraft states (LON_STATES ∪ LAT_STATES) take less than half the part — gust shaping filters,
    actuator or sensor states — are not aircraft modes and are left out. Lateral real roots: roll is the one in
    which p takes the largest part, spiral (with a φ state) the one in which φ does of the others."""
    lam, P = participation(A)
    states = list(states)
    lat_idx = [i for i, s in enumerate(states) if s in LAT_STATES]
    lon_idx = [i for i, s in enumerate(states) if s in LON_STATES]
    lon_c: list[tuple[complex, np.ndarray]] = []
    lon_r: list[tuple[complex, np.ndarray]] = []
    lat_c: list[tuple[complex, np.ndarray]] = []
    lat_r: list[tuple[complex, np.ndarray]] = []
    for i, lm in enumerate(lam):
        if lm.imag < -1e-12 * max(abs(lm), 1.0):
            continue  # the conjugate of a listed pair
        w = P[:, i]
        p_lat, p_lon = float(np.sum(w[lat_idx])), float(np.sum(w[lon_idx]))
        if p_lat + p_lon < 0.5:
            continue  # a shaping-filter (or other auxiliary) pole
        lat = p_lat >= p_lon
        complex_ = abs(lm.imag) > 1e-12 * max(abs(lm), 1.0)
        (lat_c if lat and complex_ else lat_r if lat else lon_c if complex_ else lon_r).append((lm, w))
    out = []
    lon_c.sort(key=lambda e: -abs(e[0]))
    for k, (lm, _) in enumerate(lon_c):
        out.append(_mode("short_period" if k == 0 else ("phugoid" if k == len(lon_c) - 1 else f"longitudinal_{k}"),
                         lm))
    for lm, _ in lon_r:
        out.append(_mode("short_period_real" if not lon_c else "longitudinal_real", lm))
    for k, (lm, _) in enumerate(sorted(lat_c, key=lambda e: -abs(e[0]))):
        out.append(_mode("dutch_roll" if k == 0 else f"lateral_oscillation_{k}", lm))
    out.extend(_name_lateral_real(lat_r, states))
    return tuple(out)


def _name_lateral_real(roots: list[tuple[complex, np.ndarray]], states: list[str]) -> list[IdentifiedMode]:
    """roll: the real root in which p takes the largest part (else the fastest); spiral: of the rest, the one in
    which φ does; yaw: an r-dominated root of a (p, r) model; others lateral_real_k."""
    left = sorted(roots, key=lambda e: -abs(e[0]))
    out = []

    def take(state: str) -> tuple[complex, np.ndarray] | None:
        if state not in states or not left:
            return None
        k = states.index(state)
        best = max(range(len(left)), key=lambda i: left[i][1][k])
        return left.pop(best) if left[best][1][k] > 0 else None

    roll = take("p") or (left.pop(0) if left else None)
    if roll is not None:
        out.append(_mode("roll", roll[0]))
    spiral = take("phi") if "phi" in states else None
    if spiral is not None:
        out.append(_mode("spiral", spiral[0]))
    for k, (lm, w) in enumerate(left, start=1):
        name = "yaw" if "r" in states and w[states.index("r")] == w.max() else f"lateral_real_{k}"
        out.append(_mode(name, lm))
    return out


def state_matrix(problem: Problem, values: np.ndarray) -> np.ndarray:
    """A = ∂f/∂x of the identified model at the first maneuver's x0 and u(1)."""
    m = problem.maneuvers[0]
    theta, _, x0 = problem.split(np.asarray(values, float)[None], 0)
    A, _ = linearise(problem.model, x0, m.u[0], theta, float(m.time[0]), LINEARISATION_STEP)
    return A[0]


def lateral_completion(problem: Problem, values: np.ndarray, trim: Mapping[str, float]) -> tuple[np.ndarray,
                                                                                                 list[str]]:
    """The (v, p, r, φ) state matrix of a (p, r) model with input v and output ay (module docstring).

    ``trim``: "V" [m/s], "alpha" [rad] (default 0), "theta" [rad] (default 0).
    """
    model = problem.model
    if tuple(model.states) != ("p", "r") or "v" not in model.inputs or "ay" not in model.outputs:
        raise InputError(f"model '{model.name}': lateral completion needs states (p, r), input v, output ay")
    m = problem.maneuvers[0]
    theta, _, x0 = problem.split(np.asarray(values, float)[None], 0)
    h = LINEARISATION_STEP
    iv, iay = model.inputs.index("v"), model.outputs.index("ay")
    z = np.concatenate([x0[0], [m.u[0][iv]]])  # (p, r, v)

    def fg(zz: np.ndarray) -> tuple[np.ndarray, float]:
        u = m.u[0].copy()
        u[iv] = zz[2]
        xx = zz[:2][None]
        return model.f(0.0, xx, u[None], theta)[0], float(model.g(0.0, xx, u[None], theta)[0][iay])

    J = np.zeros((3, 3))  # rows ṗ, ṙ, ay; columns p, r, v
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        (fp, ap), (fm, am) = fg(z + e), fg(z - e)
        J[:2, j] = (fp - fm) / (2 * h)
        J[2, j] = (ap - am) / (2 * h)
    V = float(trim["V"])
    al, th = float(trim.get("alpha", 0.0)), float(trim.get("theta", 0.0))
    U0, W0 = V * math.cos(al), V * math.sin(al)
    A = np.zeros((4, 4))  # (v, p, r, phi)
    A[0] = [J[2, 2], J[2, 0] + W0, J[2, 1] - U0, G0 * math.cos(th)]
    A[1] = [J[0, 2], J[0, 0], J[0, 1], 0.0]
    A[2] = [J[1, 2], J[1, 0], J[1, 1], 0.0]
    A[3] = [0.0, 1.0, math.tan(th), 0.0]
    return A, ["v", "p", "r", "phi"]


def identified_modes(problem: Problem, values: np.ndarray,
                     trim: Mapping[str, float] | None = None) -> tuple[IdentifiedMode, ...]:
    """Modes of the identified model; a (p, r) lateral model is completed when ``trim`` is given."""
    model = problem.model
    if trim is not None and tuple(model.states) == ("p", "r") and "v" in model.inputs and "ay" in model.outputs:
        A, states = lateral_completion(problem, values, trim)
        return name_modes(A, states)
    return name_modes(state_matrix(problem, values), model.states)


@dataclass(frozen=True)
class ModeComparison:
    name: str
    identified: IdentifiedMode
    source: str
    omega_n: float
    zeta: float
    omega_error: float  # relative |ω̂n − ωn| / ωn
    zeta_error: float  # absolute |ζ̂ − ζ|
    eigenvalue_error: float  # |λ̂ − λ| / |λ| with λ rebuilt from (ωn, ζ)

    @property
    def reference_eigenvalue(self) -> complex:
        """λ of the reference, rebuilt from (ω_n, ζ) (upper half-plane; ζ = ±1 a stable / divergent real root)."""
        return _eigenvalue(self.omega_n, self.zeta)

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "omega_n": self.omega_n, "zeta": self.zeta,
                "identified_omega_n": self.identified.omega_n, "identified_zeta": self.identified.zeta,
                "omega_error": self.omega_error, "zeta_error": self.zeta_error,
                "eigenvalue_error": self.eigenvalue_error}


def _eigenvalue(wn: float, zeta: float) -> complex:
    return complex(-zeta * wn, wn * math.sqrt(max(0.0, 1.0 - zeta * zeta)))


def compare_modes(identified: Sequence[IdentifiedMode], reference: Sequence[Any],
                  source: str | None = None) -> tuple[ModeComparison, ...]:
    """Match identified modes with reference modes by name (objects with name, omega_n, zeta[, source])."""
    by_name = {m.name: m for m in identified}
    out = []
    for ref in reference:
        key = str(ref.name).replace(" ", "_")
        if key not in by_name:
            continue
        idm = by_name[key]
        wn, z = float(ref.omega_n), float(ref.zeta)
        lam = _eigenvalue(wn, z)
        lam_hat = idm.eigenvalue if idm.eigenvalue.imag >= 0 else idm.eigenvalue.conjugate()
        out.append(ModeComparison(key, idm, source or str(getattr(ref, "source", "reference")), wn, z,
                                  abs(idm.omega_n - wn) / wn if wn > 0 else math.inf, abs(idm.zeta - z),
                                  abs(lam_hat - lam) / abs(lam) if abs(lam) > 0 else math.inf))
    return tuple(out)


# ---------------------------------------------------------------------------------------------- signs
@dataclass(frozen=True)
class SignCheck:
    name: str
    value: float
    expected: str  # "+" | "-"
    ok: bool
    reason: str

    def to_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "expected": self.expected, "ok": self.ok,
                "reason": self.reason}


def expected_signs(path: str | Path | None = None) -> dict[str, tuple[str, str]]:
    """name -> (sign, reason) from the CSV table (default: toolkit/estimation/data/expected_signs.csv)."""
    if path is None:
        text = resources.files("toolkit.estimation").joinpath("data/expected_signs.csv").read_text("utf-8")
        where = "expected_signs.csv"
    else:
        text = Path(path).read_text(encoding="utf-8")
        where = str(path)
    rows = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    out = {}
    for i, row in enumerate(csv.DictReader(rows)):
        sign = (row.get("sign") or "").strip()
        if sign not in ("+", "-") or not row.get("name"):
            raise InputError(f"{where}: data row {i + 1}: needs a name and a sign '+' or '-'")
        out[row["name"].strip()] = (sign, (row.get("reason") or "").strip())
    return out


def check_signs(names: Sequence[str], values: Sequence[float],
                table: Mapping[str, tuple[str, str]]) -> tuple[SignCheck, ...]:
    """Sign of every estimate named in the table (a per-maneuver copy NAME@M counts as NAME)."""
    out = []
    for n, v in zip(names, values, strict=True):
        base = n.split("@")[0]
        if base in table:
            sign, reason = table[base]
            out.append(SignCheck(n, float(v), sign, (v > 0) if sign == "+" else (v < 0), reason))
    return tuple(out)
