"""Linear models from named matrix entries: ẋ = A x + B u + bx,  y = C x + D u + by.

Each entry of A, B, C, D, bx, by is a number, a parameter name (``"Lp"``, ``"-Lp"``) or a list of such
terms that are summed (``["Zq", 44.5695]`` for u0 + Zq). Every matrix is affine in the parameters:
M(θ) = M0 + Σ_j θ_j T_j, so ∂M/∂θ_j = T_j exactly (used by the linear filter error's analytic sensitivities).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolkit.errors import SpecError
from toolkit.estimation.model import Model

MATRICES = ("A", "B", "C", "D", "bx", "by")


@dataclass(frozen=True)
class AffineMatrix:
    """M(θ) = const + θ @ basis, basis shape (np, rows, cols)."""

    const: np.ndarray
    basis: np.ndarray

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        """Matrix for parameter rows ``theta`` (..., np) -> (..., rows, cols)."""
        npar, r, c = self.basis.shape
        flat = np.asarray(theta) @ self.basis.reshape(npar, r * c)
        return self.const + flat.reshape(*flat.shape[:-1], r, c)


@dataclass(frozen=True)
class LinearSystem:
    """The matrix form of a linear model; every matrix affine in the parameters."""

    A: AffineMatrix
    B: AffineMatrix
    C: AffineMatrix
    D: AffineMatrix
    bx: AffineMatrix  # (nx, 1)
    by: AffineMatrix  # (ny, 1)

    def matrices(self, theta: np.ndarray) -> tuple[np.ndarray, ...]:
        return tuple(getattr(self, m)(theta) for m in MATRICES)


def _terms(entry: Any, where: str, params: list[str]) -> list[tuple[float, str | None]]:
    items = entry if isinstance(entry, list) else [entry]
    out: list[tuple[float, str | None]] = []
    for it in items:
        if isinstance(it, bool):
            raise SpecError(f"{where}: entry {it!r} must be a number or a parameter name")
        if isinstance(it, int | float):
            out.append((float(it), None))
        elif isinstance(it, str) and it.strip():
            name = it.strip()
            sign = 1.0
            if name[0] in "+-":
                sign = -1.0 if name[0] == "-" else 1.0
                name = name[1:].strip()
            if not name.isidentifier():
                raise SpecError(f"{where}: '{it}' is not a parameter name")
            if name not in params:
                params.append(name)
            out.append((sign, name))
        else:
            raise SpecError(f"{where}: entry {it!r} must be a number, a parameter name or a list of them")
    return out


def _rows(spec: Mapping[str, Any], key: str, rows: Sequence[str], ncols: int, where: str) -> dict[str, list]:
    table = spec.get(key, {})
    if not isinstance(table, Mapping):
        raise SpecError(f"{where}.{key} must be a table of rows")
    unknown = [r for r in table if r not in rows]
    if unknown:
        raise SpecError(f"{where}.{key}: row '{unknown[0]}' is not one of {', '.join(rows)}")
    out = {}
    for r, vals in table.items():
        if key in ("bx", "by"):
            vals = [vals]  # bias vectors: one entry per row
        if not isinstance(vals, list) or len(vals) != ncols:
            raise SpecError(f"{where}.{key}.{r}: expected {ncols} entries, got {vals!r}")
        out[r] = vals
    return out


def linear_model(
    name: str,
    states: Sequence[str],
    inputs: Sequence[str],
    outputs: Sequence[str],
    spec: Mapping[str, Any],
    *,
    units: Mapping[str, str] | None = None,
    where: str = "model",
) -> Model:
    """Build a Model from named entries ``spec = {"A": {row: [..]}, "B": ..., "bx": {row: entry}, ...}``."""
    states, inputs, outputs = list(states), list(inputs), list(outputs)
    nx, nu = len(states), len(inputs)
    shapes = {"A": (states, nx), "B": (states, nu), "C": (outputs, nx), "D": (outputs, nu),
              "bx": (states, 1), "by": (outputs, 1)}
    unknown = [k for k in spec if k not in MATRICES]
    if unknown:
        raise SpecError(f"{where}: unknown matrix '{unknown[0]}' (use {', '.join(MATRICES)})")
    params: list[str] = []
    raw: dict[str, dict[tuple[int, int], list[tuple[float, str | None]]]] = {}
    for key, (rows, ncols) in shapes.items():
        entries = {}
        for r, vals in _rows(spec, key, rows, ncols, where).items():
            for c, v in enumerate(vals):
                entries[(rows.index(r), c)] = _terms(v, f"{where}.{key}.{r}[{c + 1}]", params)
        raw[key] = entries
    npar = len(params)
    affine: dict[str, AffineMatrix] = {}
    for key, (rows, ncols) in shapes.items():
        const = np.zeros((len(rows), ncols))
        basis = np.zeros((npar, len(rows), ncols))
        for (i, j), terms in raw[key].items():
            for coef, pname in terms:
                if pname is None:
                    const[i, j] += coef
                else:
                    basis[params.index(pname), i, j] += coef
        affine[key] = AffineMatrix(const, basis)
    system = LinearSystem(**affine)

    cache: dict[str, Any] = {}

    def mats(theta: np.ndarray) -> tuple[np.ndarray, ...]:
        """System matrices for θ, reused while the time loops pass the same θ (checked by value).

        The (θ, matrices) pair is replaced as one tuple, so threads sharing the model never mix them.
        """
        entry = cache.get("entry")
        if entry is None or entry[0].shape != np.shape(theta) or not np.array_equal(entry[0], theta):
            entry = (np.array(theta, copy=True), system.matrices(theta))
            cache["entry"] = entry
        return entry[1]

    def f(t: Any, x: np.ndarray, u: np.ndarray, theta: np.ndarray) -> np.ndarray:
        A, B, _, _, bx, _ = mats(theta)
        return (A @ x[..., None] + B @ u[..., None] + bx)[..., 0]

    def g(t: Any, x: np.ndarray, u: np.ndarray, theta: np.ndarray) -> np.ndarray:
        _, _, C, D, _, by = mats(theta)
        return (C @ x[..., None] + D @ u[..., None] + by)[..., 0]

    return Model(name=name, states=tuple(states), inputs=tuple(inputs), outputs=tuple(outputs),
                 parameters=tuple(params), f=f, g=g, units=dict(units or {}), linear=system,
                 description="linear model from named matrix entries")
