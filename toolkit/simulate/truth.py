"""The simulator's truth: stability and control derivatives at a trim point by central finite differences.

Method (jsbsim.md section 6): trim; for each ± perturbation of one variable write the ``ic/*`` state (or the
surface command) and call ``run_ic()`` — the models are evaluated at the perturbed state with time frozen;
read the aerodynamic forces ``forces/fb?-aero-lbs`` (body axes) and moments ``moments/?-aero-lbsft`` (about the
actual c.g.); difference. The α̇ and β̇ terms: after ``run_ic`` JSBSim's ``aero/alphadot-rad_sec`` is not zero (it
comes from the previous pass's u̇, ẇ), so the truth flies a copy of the model whose every reading of JSBSim's α̇
and β̇ reads a property of ours instead (``modelxml.frozen_rate_copy``), held at 0 for all other differences and
moved ± on its own for CLadot, Cmadot, CYbetadot ... — any function, table or nesting, on every axis, the
transfer to the c.g. done by JSBSim itself. ``Truth.rate_terms`` names the functions found.

Definitions (stated in ``Truth.axes``):
- CL, CD: stability axes (CL = (X sin α − Z cos α)/(q̄S), CD = −(X cos α + Z sin α)/(q̄S), α of the evaluation);
  CY, Cl, Cm, Cn: body axes at the c.g.; per rad for α, β and surfaces (measured ``*-pos-rad``);
  rates non-dimensional with p̂ = pb/2V, q̂ = qc̄/2V, r̂ = rb/2V, α̇ with α̇c̄/2V; V true airspeed.
- CL0, CD0, Cm0: intercepts of the tangent linear model at the trim point (coefficient − Σ derivative·value).
- Dimensional (SI; v, w, u in m/s): X, Y, Z derivatives are (1/m) ∂F/∂x (ay-equation form); lateral moment
  derivatives INCLUDE the inertia coupling: [L'; N'] = [[Ixx, −Ixz], [−Ixz, Izz]]⁻¹ [∂L; ∂N] (ṗ, ṙ equations of
  the linear lateral model, DHC-2 style); M derivatives (1/Iyy) ∂M/∂x; Zwdot, Mwdot from the α̇ terms.
- Only the aerodynamic model: thrust, propeller torque, p-factor and gyroscopic moments are excluded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.simulate.fdm import model_source, set_frozen_rates, settle_fcs
from toolkit.simulate.modelxml import rate_terms
from toolkit.simulate.trim import TrimPoint, surface_map_cached, trimmed_fdm
from toolkit.units import FT, G0, LBF, SLUG, SLUG_FT2

_FORCES = ("forces/fbx-aero-lbs", "forces/fby-aero-lbs", "forces/fbz-aero-lbs",
           "moments/l-aero-lbsft", "moments/m-aero-lbsft", "moments/n-aero-lbsft")
SERVO_PROPERTY = "fcs/servo/enabled"  # the trainer's optional servo model (trainer.xml)
# Default central-difference steps: angles and surfaces [rad], non-dimensional rates, relative speed.
DEFAULT_STEP = 1e-3
# surface steps tried in turn (x DEFAULT_STEP): c172x's actuators have a hysteresis wider than 2e-3 rad
SURFACE_STEP_GROWTH = (1.0, 10.0, 40.0)


@dataclass(frozen=True)
class Truth:
    """Derivatives at one trim point, with the definitions needed to compare estimates against them."""

    aircraft: str
    condition: dict[str, Any]
    axes: dict[str, str]
    nondimensional: dict[str, float]
    dimensional: dict[str, float]
    mass_kg: float
    inertia_kgm2: dict[str, float]
    geometry: dict[str, float]
    trim_state: dict[str, float]
    trim_controls: dict[str, float]
    step: float
    notes: list[str] = field(default_factory=list)
    gravity_mps2: float = G0  # the trim's apparent gravity (TrimPoint.gravity_mps2), for the linear model's g terms
    # the model's functions reading α̇ / β̇, per XML axis: {"alphadot": {"LIFT": [names]}, "betadot": {...}}
    rate_terms: dict[str, dict[str, list[str]]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "aircraft": self.aircraft, "condition": self.condition, "axes": self.axes,
            "nondimensional": self.nondimensional, "dimensional": self.dimensional, "mass_kg": self.mass_kg,
            "inertia_kgm2": self.inertia_kgm2, "geometry": self.geometry, "trim_state": self.trim_state,
            "trim_controls": self.trim_controls, "step": self.step, "notes": self.notes,
            "gravity_mps2": self.gravity_mps2, "rate_terms": self.rate_terms,
        }


AXES = {
    "CL, CD": "stability axes (lift normal to the relative wind in the body x-z plane, drag opposite to it)",
    "CY, Cl, Cm, Cn": "body axes at the actual c.g. (x forward, y right, z down)",
    "reference point": "actual c.g. (inertia/cg-*-in), not the XML aerodynamic reference point",
    "normalisation": "per rad; p̂ = pb/2V, q̂ = qc̄/2V, r̂ = rb/2V, α̇c̄/2V; V true airspeed; q̄ freestream",
    "dimensional": "SI, per m/s for u v w, per rad/s for p q r, per rad for surfaces; force derivatives are "
                   "(1/m)∂F/∂x; L', N' include the inertia coupling (Ixz); thrust excluded",
    "controls": "+de trailing edge down; +da right-wing-down rolling moment; +dr nose-left yawing moment",
}


class _Evaluator:
    """Evaluates the aerodynamic model (forces in lbf, moments in lbf ft about the c.g.) at perturbed states."""

    def __init__(self, trim: TrimPoint) -> None:
        self.fdm, self.props, self.ac = trimmed_fdm(trim.aircraft, trim.speed_mps, trim.altitude_m, trim.gamma_rad,
                                                    rate_hz=trim.rate_hz, parameters=trim.parameters,
                                                    frozen_rates=True)
        self.trim = trim
        if trim.parameters.get(SERVO_PROPERTY):
            # the servo lag would hold the surfaces at their trim positions through run_ic(); the truth is the
            # aerodynamic model at the measured positions, so the servos are bypassed (position = command)
            self.props.set(SERVO_PROPERTY, 0.0)
        self.surfaces = surface_map_cached(self.fdm, self.ac)
        g = self.props.get
        # the state of the trim point itself (the frozen-rate copy trims within FGTrim's tolerance of it, not on it)
        st = trim.state
        self.base_ic = {
            "ic/h-sl-ft": st["h"] / FT, "ic/vt-fps": st["V"] / FT,
            "ic/gamma-rad": g("flight-path/gamma-rad"), "ic/psi-true-rad": st["psi"],
            "ic/phi-rad": st["phi"], "ic/alpha-rad": st["alpha"], "ic/beta-rad": st["beta"],
            "ic/p-rad_sec": 0.0, "ic/q-rad_sec": 0.0, "ic/r-rad_sec": 0.0,
        }
        self.base_cmd = dict(trim.commands)
        for s in self.surfaces.values():
            if s.kind == "rad":
                self.base_cmd[s.command] = 0.0
        self.rate_terms = rate_terms(model_source(self.ac).parent, self.ac.model)
        self.base = self.evaluate({})

    def evaluate(self, ic: dict[str, float], surface: tuple[str, float] | None = None,
                 rates: tuple[float, float] = (0.0, 0.0), settle: bool = False) -> dict[str, Any]:
        """The aerodynamic model at the trim with ``ic`` overrides, one surface moved, and α̇, β̇ = ``rates``
        [rad/s] (the frozen-rate copy of the model: JSBSim's own α̇ after ``run_ic`` is not seen). ``settle``:
        ``run_ic()`` until the surface positions stop moving (rate-limited actuators: c172x)."""
        p = self.props
        for k, v in {**self.base_ic, **ic}.items():
            self.fdm[k] = v
        for k, v in self.base_cmd.items():
            p.set(k, v)
        if surface is not None:
            ch, pos = surface
            s = self.surfaces[ch]
            if s.kind == "rad":
                p.set(s.command, pos - self.trim.controls[ch])
            else:
                others = sum(self.base_cmd.get(x, 0.0) for x in s.sum_with)
                p.set(s.command, s.command_for(pos, others))
        set_frozen_rates(self.fdm, *rates)
        if settle:
            settle_fcs(self.fdm, p, [x.position for x in self.surfaces.values()])
        else:
            self.fdm.run_ic()
        out = {
            "F": np.array([p.get(n) for n in _FORCES]), "alphadot": rates[0], "betadot": rates[1],
            "alpha": p.get("aero/alpha-rad"), "beta": p.get("aero/beta-rad"), "V": p.get("velocities/vt-fps"),
            "qbar": p.get("aero/qbar-psf"), "p": p.get("velocities/p-aero-rad_sec"),
            "q": p.get("velocities/q-aero-rad_sec"), "r": p.get("velocities/r-aero-rad_sec"),
            "u": p.get("velocities/u-aero-fps"), "w": p.get("velocities/w-aero-fps"),
        }
        for ch, s in self.surfaces.items():
            out[ch] = p.get(s.position)
        return out


def _coeffs(e: dict[str, Any], S: float, b: float, c: float) -> dict[str, float]:
    X, Y, Z, L, M, N = e["F"]
    qs = e["qbar"] * S
    a = e["alpha"]
    return {"CL": (X * math.sin(a) - Z * math.cos(a)) / qs, "CD": -(X * math.cos(a) + Z * math.sin(a)) / qs,
            "CY": Y / qs, "Cl": L / (qs * b), "Cm": M / (qs * c), "Cn": N / (qs * b)}


def truth(trim: TrimPoint, *, step: float | None = None) -> Truth:
    """Derivatives of the aerodynamic model at ``trim`` about the actual c.g. (see the module docstring)."""
    h = float(step if step is not None else DEFAULT_STEP)
    if not (0 < h < 0.05):
        raise InputError(f"truth step must be in (0, 0.05), got {h}")
    ev = _Evaluator(trim)
    g = ev.props.get
    S, b, c = g("metrics/Sw-sqft"), g("metrics/bw-ft"), g("metrics/cbarw-ft")
    m = g("inertia/mass-slugs")
    Ixx, Iyy, Izz, Ixz_js = (g(f"inertia/i{k}-slugs_ft2") for k in ("xx", "yy", "zz", "xz"))
    base = ev.base
    V = base["V"]
    bic = ev.base_ic
    nd: dict[str, float] = {}
    dim_raw: dict[str, np.ndarray] = {}

    def central(key: str, plus: dict[str, Any], minus: dict[str, Any], var: str, scale: float = 1.0) -> None:
        dx = (plus[var] - minus[var]) * scale
        if dx == 0:
            raise InputError(f"truth: perturbation of {var} had no effect (step {h})")
        cp, cm = _coeffs(plus, S, b, c), _coeffs(minus, S, b, c)
        for name in cp:
            nd[f"{name}{key}"] = (cp[name] - cm[name]) / dx
        dim_raw[var] = (plus["F"] - minus["F"]) / (plus[var] - minus[var])

    pairs = {
        "alpha": ("alpha", "ic/alpha-rad", h, 1.0),
        "beta": ("beta", "ic/beta-rad", h, 1.0),
        "p": ("p", "ic/p-rad_sec", h * 2 * V / b, b / (2 * V)),
        "q": ("q", "ic/q-rad_sec", h * 2 * V / c, c / (2 * V)),
        "r": ("r", "ic/r-rad_sec", h * 2 * V / b, b / (2 * V)),
    }
    evals: dict[str, tuple[dict, dict]] = {}
    for key, (var, prop, dv, scale) in pairs.items():
        plus = ev.evaluate({prop: bic[prop] + dv})
        minus = ev.evaluate({prop: bic[prop] - dv})
        evals[key] = (plus, minus)
        central(key, plus, minus, var, scale)
    for ch in ev.surfaces:
        # through the FCS until the surface settles; a larger step when an actuator's hysteresis swallows this one
        x0 = trim.controls[ch]
        for grow in SURFACE_STEP_GROWTH:
            plus = ev.evaluate({}, (ch, x0 + h * grow), settle=True)
            minus = ev.evaluate({}, (ch, x0 - h * grow), settle=True)
            if plus[ch] != minus[ch]:
                break
        central(ch, plus, minus, ch)
    if ev.surfaces:
        ev.evaluate({}, settle=True)  # the surfaces back at their trim positions before the other differences
    # speed (for the dimensional u derivatives): relative step
    vplus = ev.evaluate({"ic/vt-fps": bic["ic/vt-fps"] * (1 + h)})
    vminus = ev.evaluate({"ic/vt-fps": bic["ic/vt-fps"] * (1 - h)})
    dim_raw["V"] = (vplus["F"] - vminus["F"]) / (vplus["V"] - vminus["V"])

    # α̇ and β̇ terms: the frozen-rate properties moved about 0 at the trim state (non-dimensional step h)
    for key, var, dv, scale in (("adot", "alphadot", h * 2 * V / c, c / (2 * V)),
                                ("betadot", "betadot", h * 2 * V / b, b / (2 * V))):
        plus = ev.evaluate({}, rates=(dv, 0.0) if var == "alphadot" else (0.0, dv))
        minus = ev.evaluate({}, rates=(-dv, 0.0) if var == "alphadot" else (0.0, -dv))
        central(key, plus, minus, var, scale)
    G = dim_raw["alphadot"]
    a0 = base["alpha"]

    # keep the conventional names only
    keep = {"CLalpha", "CDalpha", "Cmalpha", "CLq", "Cmq", "CLadot", "Cmadot", "CLde", "CDde", "Cmde",
            "CDadot", "CYbetadot", "Clbetadot", "Cnbetadot",
            "CYbeta", "Clbeta", "Cnbeta", "CYp", "Clp", "Cnp", "CYr", "Clr", "Cnr",
            "CYda", "Clda", "Cnda", "CYdr", "Cldr", "Cndr"}
    out_nd = {k: float(v) for k, v in nd.items() if k in keep}
    cb = _coeffs(base, S, b, c)
    out_nd["CL0"] = cb["CL"] - out_nd["CLalpha"] * a0 - out_nd.get("CLde", 0.0) * trim.controls.get("de", 0.0)
    out_nd["CD0"] = cb["CD"] - out_nd["CDalpha"] * a0 - out_nd.get("CDde", 0.0) * trim.controls.get("de", 0.0)
    out_nd["Cm0"] = cb["Cm"] - out_nd["Cmalpha"] * a0 - out_nd.get("Cmde", 0.0) * trim.controls.get("de", 0.0)
    out_nd["CLtrim"], out_nd["CDtrim"], out_nd["Cmtrim"] = cb["CL"], cb["CD"], cb["Cm"]
    out_nd = {k: float(v) for k, v in out_nd.items()}

    dim = _dimensional(dim_raw, G, base, m, Ixx, Iyy, Izz, Ixz_js)
    notes = [
        "alpha-dot and beta-dot terms held at zero in the finite differences (the model's readings of JSBSim's "
        "alphadot/betadot replaced by properties of the truth) and differenced on their own: CLadot, CDadot, "
        "Cmadot, CYbetadot, Clbetadot, Cnbetadot, Zwdot, Mwdot; found in "
        + (_describe_terms(ev.rate_terms) or "no function of the model"),
        "lateral moment derivatives include the inertia coupling with Ixz (primed derivatives)",
        f"central differences with step {h} (rad, non-dimensional rate, relative speed)",
    ]
    return Truth(
        aircraft=trim.aircraft, condition=trim.condition(), axes=AXES, nondimensional=out_nd, dimensional=dim,
        mass_kg=m * SLUG,
        inertia_kgm2={"Ixx": Ixx * SLUG_FT2, "Iyy": Iyy * SLUG_FT2, "Izz": Izz * SLUG_FT2,
                      "Ixz": -Ixz_js * SLUG_FT2},
        geometry={"S_m2": S * FT**2, "b_m": b * FT, "cbar_m": c * FT},
        trim_state=dict(trim.state), trim_controls=dict(trim.controls), step=h, notes=notes,
        gravity_mps2=trim.gravity_mps2, rate_terms=ev.rate_terms,
    )


def _describe_terms(terms: dict[str, dict[str, list[str]]]) -> str:
    return "; ".join(f"{var} {axis}: {', '.join(names)}" for var, by_axis in terms.items()
                     for axis, names in by_axis.items())


def _dimensional(raw: dict[str, np.ndarray], G: np.ndarray, base: dict[str, Any], m: float, Ixx: float,
                 Iyy: float, Izz: float, Ixz_js: float) -> dict[str, float]:
    """SI dimensional derivatives from ∂(X, Y, Z, L, M, N)/∂(V, α, β, p, q, r, δ) in JSBSim units.

    JSBSim's inertia matrix is [[Ixx, 0, ixz], [0, Iyy, 0], [ixz, 0, Izz]] with its ``ixz`` = −∫xz dm, so the
    conventional Ixz = −ixz and ṗ, ṙ = J⁻¹ (L, N) with J = [[Ixx, −Ixz], [−Ixz, Izz]].
    """
    V, u, w = base["V"], base["u"], base["w"]
    uw2 = u * u + w * w
    # chain rule (V, α, β) → (u, v, w) at β = 0: ∂V/∂u = u/V, ∂α/∂u = −w/(u²+w²), ∂V/∂w = w/V, ∂α/∂w = u/(u²+w²),
    # ∂β/∂v = 1/V
    d_du = raw["V"] * (u / V) + raw["alpha"] * (-w / uw2)
    d_dw = raw["V"] * (w / V) + raw["alpha"] * (u / uw2)
    d_dv = raw["beta"] / V
    per = {"u": d_du / FT, "w": d_dw / FT, "v": d_dv / FT}  # per ft/s → per m/s below via FT factors
    per.update({k: raw[k] for k in ("p", "q", "r")})
    for ch in ("de", "da", "dr"):
        if ch in raw:
            per[ch] = raw[ch]
    J = np.array([[Ixx, Ixz_js], [Ixz_js, Izz]])
    Jinv = np.linalg.inv(J)
    out: dict[str, float] = {}
    for k, d in per.items():
        # d: lbf (or lbf ft) per unit of k (ft/s already divided out for u v w: now per m/s after FT above)
        X, Y, Z = d[0] * LBF / (m * SLUG), d[1] * LBF / (m * SLUG), d[2] * LBF / (m * SLUG)
        Lm, Nm = Jinv @ np.array([d[3], d[5]])
        Mm = d[4] / Iyy
        name = k
        # X, Y, Z in m/s^2 per unit; moments in rad/s^2 per unit (slug ft^2 and lbf ft cancel to 1/s^2)
        out[f"X{name}"], out[f"Y{name}"], out[f"Z{name}"] = float(X), float(Y), float(Z)
        out[f"L{name}"], out[f"M{name}"], out[f"N{name}"] = float(Lm), float(Mm), float(Nm)
    # α̇ terms per ẇ (α̇ = u ẇ/(u²+w²) at β = 0), per m/s^2
    lon, lat = ("u", "w", "q", "de"), ("v", "p", "r", "da", "dr")
    out = {k: v for k, v in out.items() if (k[0] in "XZM" and k[1:] in lon) or (k[0] in "YLN" and k[1:] in lat)}
    out["Zwdot"] = float(G[2] / m * u / uw2)  # dimensionless
    out["Mwdot"] = float(G[4] / Iyy * u / uw2 / FT)  # rad/s^2 per m/s^2
    return out
