"""A study model structure linearised about its trim point, affine in its parameters (for the linear filter error).

For a structure ẋ = f(x, u, θ), y = g(x, u, θ) and a reference point (x_r, u_r) (the trim):

    ẋ = A(θ) x + B(θ) u + bx(θ),   y = C(θ) x + D(θ) u + by(θ),
    A = ∂f/∂x, B = ∂f/∂u, C = ∂g/∂x, D = ∂g/∂u at (x_r, u_r, θ),  bx = f(x_r, u_r, θ) − A x_r − B u_r,  by alike,

the first-order Taylor expansion in the state and input about the reference (Jategaonkar 2015, Sect. 3.2; Etkin &
Reid 1996, Sect. 4.9: small-disturbance equations), written in the absolute variables so that the measured
records and the structure's initial state are used as they are. When f and g are affine in the free parameters
(true of ``lon_nonlinear`` once the α̇ derivatives CLα̇, Cmα̇ are held: they multiply other parameters), so are
all six matrices, M(θ) = M0 + Σ θ_j T_j, which is the form the linear filter error's analytic sensitivities need
(``toolkit.estimation.linear.LinearSystem``). The Jacobians are central differences of the structure's own
functions; the affine property is checked at a random parameter vector (``AFFINE_RTOL``) and a parameter that
breaks it is named in the error.

What the linearisation leaves out (measured, docs/inputs.md "Monte Carlo speed"): the dependence of the
aerodynamic terms on the airspeed (q̄ ∝ V²) beyond first order, and the drag curvature CDα² (zero slope at the trim
α: the parameter drops out and is reported in ``dropped``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import Model
from toolkit.estimation.linear import AffineMatrix, LinearSystem

# Central-difference step of the Jacobians, relative to max(|x_r|, 1): truncation error ~ h², rounding ~ ε/h.
JACOBIAN_STEP = 1e-5
# Affine check: the matrices at a random parameter vector agree with M0 + Σ θ_j T_j to this relative error (central
# differences of an affine function are exact up to rounding; 1e-6 leaves room for the ε/h rounding of the steps).
AFFINE_RTOL = 1e-6
# A parameter whose basis matrices are all below this (relative to the matrices' scale) has no effect: dropped. The
# rounding of the central differences is ε·|g|/h ≈ 1e-11 of the scale (measured 2e-11 for CDα² at the trim α).
DROP_RTOL = 1e-8


@dataclass(frozen=True)
class Linearised:
    """The linear model and what was left out of it."""

    model: Model  # linear (``model.linear`` set), parameters = the structure's minus held and dropped
    held: Mapping[str, float]  # folded in as constants at these values (they enter non-affinely)
    dropped: tuple[str, ...]  # no first-order effect at the reference point


def _jacobians(model: Model, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> list[np.ndarray]:
    """[f_r (nx,1), g_r (ny,1), A, B, C, D] at (x, u, th) by central differences."""
    nx, nu = x.size, u.size

    def fg(xx: np.ndarray, uu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (np.asarray(model.f(0.0, xx, uu, th), float), np.asarray(model.g(0.0, xx, uu, th), float))

    f0, g0 = fg(x, u)
    A, C = np.empty((f0.size, nx)), np.empty((g0.size, nx))
    B, D = np.empty((f0.size, nu)), np.empty((g0.size, nu))
    for i in range(nx + nu):
        on_x = i < nx
        base = x if on_x else u
        j = i if on_x else i - nx
        h = JACOBIAN_STEP * max(abs(float(base[j])), 1.0)
        plus, minus = base.copy(), base.copy()
        plus[j] += h
        minus[j] -= h
        fp, gp = fg(plus, u) if on_x else fg(x, plus)
        fm, gm = fg(minus, u) if on_x else fg(x, minus)
        (A if on_x else B)[:, j] = (fp - fm) / (2 * h)
        (C if on_x else D)[:, j] = (gp - gm) / (2 * h)
    return [f0[:, None], g0[:, None], A, B, C, D]


def linearise(model: Model, x_ref: Sequence[float], u_ref: Sequence[float], theta_ref: Mapping[str, float],
              held: Sequence[str] = (), name: str | None = None) -> Linearised:
    """Linearise ``model`` about (x_ref, u_ref) with the parameters ``held`` fixed at ``theta_ref``.

    Raises InputError naming the parameters in which the linearised matrices are not affine (hold them).
    """
    x = np.asarray(x_ref, float)
    u = np.asarray(u_ref, float)
    missing = [n for n in model.parameters if n not in theta_ref]
    if missing:
        raise InputError(f"linearise {model.name}: no reference value for {', '.join(missing)}")
    unknown = [n for n in held if n not in model.parameters]
    if unknown:
        raise InputError(f"linearise {model.name}: held parameter(s) {', '.join(unknown)} are not in the model")
    th0 = np.array([float(theta_ref[n]) for n in model.parameters])
    free = [j for j, n in enumerate(model.parameters) if n not in held]
    step = np.maximum(np.abs(th0), 0.1)
    ref = _jacobians(model, x, u, th0)
    basis: list[list[np.ndarray]] = []
    for j in free:
        th = th0.copy()
        th[j] += step[j]
        basis.append([(a - b) / step[j] for a, b in zip(_jacobians(model, x, u, th), ref, strict=True)])
    scale = [max(float(np.max(np.abs(r))), 1e-300) for r in ref]
    # affine check at a reproducible random parameter vector (±30 % of the reference values)
    r = np.random.default_rng(0).uniform(-0.3, 0.3, len(free))
    th_t = th0.copy()
    th_t[free] += r * step[free]
    direct = _jacobians(model, x, u, th_t)
    for k, d in enumerate(direct):
        pred = ref[k] + sum(rj * step[j] * b[k] for rj, j, b in zip(r, free, basis, strict=True))
        if np.max(np.abs(d - pred)) > AFFINE_RTOL * scale[k]:
            bad = _non_affine(model, x, u, th0, free, step, ref, basis, scale)
            raise InputError(f"linearise {model.name}: the linearised model is not affine in "
                             f"{', '.join(bad) or 'a combination of the parameters'}; hold them (plant.held)")
    keep = [i for i, b in enumerate(basis) if any(np.max(np.abs(m)) > DROP_RTOL * s for m, s in zip(b, scale,
                                                                                                      strict=True))]
    names = tuple(model.parameters[free[i]] for i in keep)
    dropped = tuple(model.parameters[free[i]] for i in range(len(free)) if i not in keep)
    thk = np.array([th0[free[i]] for i in keep])
    T = [np.array([basis[i][k] for i in keep]).reshape(len(keep), *ref[k].shape) for k in range(6)]
    const = [ref[k] - np.tensordot(thk, T[k], axes=1) for k in range(6)]
    fr, gr, A, B, C, D = (AffineMatrix(c, t) for c, t in zip(const, T, strict=True))
    # bx = f_r − A x_r − B u_r, by = g_r − C x_r − D u_r (affine: the basis of each term alike)
    bx = AffineMatrix(fr.const - A.const @ x[:, None] - B.const @ u[:, None],
                      fr.basis - A.basis @ x[:, None] - B.basis @ u[:, None])
    by = AffineMatrix(gr.const - C.const @ x[:, None] - D.const @ u[:, None],
                      gr.basis - C.basis @ x[:, None] - D.basis @ u[:, None])
    system = LinearSystem(A, B, C, D, bx, by)
    lin = Model(name=name or f"{model.name}_linearised", states=model.states, inputs=model.inputs,
                outputs=model.outputs, parameters=names, f=_f(system), g=_g(system), units=dict(model.units),
                parameter_units={n: model.parameter_units.get(n, "-") for n in names},
                constants={**model.constants, **{f"held_{n}": float(theta_ref[n]) for n in held}},
                linear=system, description=f"{model.name} linearised about the trim point (affine in its parameters)")
    return Linearised(lin, {n: float(theta_ref[n]) for n in held}, dropped)


def _non_affine(model: Model, x: np.ndarray, u: np.ndarray, th0: np.ndarray, free: list[int], step: np.ndarray,
                ref: list[np.ndarray], basis: list[list[np.ndarray]], scale: list[float]) -> list[str]:
    """The parameters along which the matrices are not linear (a second step of twice the size disagrees)."""
    bad = []
    for i, j in enumerate(free):
        th = th0.copy()
        th[j] += 2.0 * step[j]
        d = _jacobians(model, x, u, th)
        if any(np.max(np.abs(d[k] - ref[k] - 2.0 * step[j] * basis[i][k])) > AFFINE_RTOL * scale[k] for k in range(6)):
            bad.append(model.parameters[j])
    return bad


def _f(system: LinearSystem) -> Any:
    cache: dict[str, Any] = {}

    def f(t: Any, x: np.ndarray, u: np.ndarray, theta: np.ndarray) -> np.ndarray:
        A, B, _, _, bx, _ = _mats(system, cache, theta)
        return (A @ np.asarray(x)[..., None] + B @ np.asarray(u)[..., None] + bx)[..., 0]

    return f


def _g(system: LinearSystem) -> Any:
    cache: dict[str, Any] = {}

    def g(t: Any, x: np.ndarray, u: np.ndarray, theta: np.ndarray) -> np.ndarray:
        _, _, C, D, _, by = _mats(system, cache, theta)
        return (C @ np.asarray(x)[..., None] + D @ np.asarray(u)[..., None] + by)[..., 0]

    return g


def _mats(system: LinearSystem, cache: dict[str, Any], theta: np.ndarray) -> tuple[np.ndarray, ...]:
    """The matrices for θ, reused while the time loops pass the same θ (checked by value)."""
    entry = cache.get("entry")
    if entry is None or entry[0].shape != np.shape(theta) or not np.array_equal(entry[0], theta):
        entry = (np.array(theta, copy=True), system.matrices(np.asarray(theta)))
        cache["entry"] = entry
    return entry[1]
