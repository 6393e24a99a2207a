"""Model definition shared by equation error, output error and filter error.

A model is states, inputs, outputs and parameters by name (with units) plus two plain Python functions

    f(t, x, u, theta) -> xdot        state equations
    g(t, x, u, theta) -> y           observation equations

Array convention (vectorised): ``x``, ``u`` and ``theta`` have the same number of dimensions, the last axis
holds the variables in the declared order and the leading axes broadcast. The estimators call the functions
with a leading batch axis of parameter perturbations, shape ``(B, nx)``, ``(1, nu)``, ``(B, np)``, and the
output simulation with ``(B, N, nx)``, ``(1, N, nu)``, ``(B, 1, np)``. ``unpack`` and ``pack`` below make such
functions short: ``V, alpha, theta, q = unpack(x)`` and ``return pack(Vdot, alphadot, q, qdot)``.

Process noise (filter error) is a diagonal matrix F, one entry per state, named ``F_<state>``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.channels import CHANNELS
from toolkit.errors import SpecError
from toolkit.estimation.accel.trace import Sym, SymVec

ModelFunction = Callable[[Any, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


_FROZEN: dict[int, tuple[np.ndarray, tuple]] = {}


def freeze(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` whose ``unpack`` is computed once (the parameters inside a time loop)."""
    b = np.array(a, dtype=float)
    b.setflags(write=False)
    if len(_FROZEN) > 64:
        _FROZEN.clear()
    _FROZEN[id(b)] = (b, _split(b))
    return b


def unpack(a: np.ndarray) -> tuple[np.ndarray, ...]:
    """Split the last axis into its components (views): ``a[..., 0], a[..., 1], ...``."""
    hit = _FROZEN.get(id(a))
    if hit is not None and hit[0] is a:
        return hit[1]
    return _split(a)


def _split(a: np.ndarray) -> tuple:
    if a.ndim == 1:
        return tuple(a.tolist())  # one sample: Python floats (fast scalar arithmetic)
    if a.ndim == 2:
        return tuple(a.T)  # fastest view split for the (batch, n) layout of the time loops
    return tuple(np.moveaxis(a, -1, 0))


def pack(*components: Any) -> np.ndarray:
    """Stack components (arrays or scalars, broadcast together) along a new last axis."""
    try:
        out = np.array(components, dtype=float)  # fast path: components of one shape -> (n, *shape)
    except (ValueError, TypeError):
        out = None
    if out is not None and out.ndim >= 1 and out.shape[0] == len(components):
        return out.T if out.ndim <= 2 else np.moveaxis(out, 0, -1)
    if any(isinstance(c, Sym) for c in components):  # tracing (toolkit.estimation.accel.trace): a symbolic vector
        return SymVec(components)  # type: ignore[return-value]
    shape = np.broadcast_shapes(*(np.shape(c) for c in components))
    out = np.empty((*shape, len(components)))
    for i, c in enumerate(components):
        out[..., i] = c
    return out


def _units(names: Sequence[str], given: Mapping[str, str] | None) -> dict[str, str]:
    out = {}
    for n in names:
        if given and n in given:
            out[n] = given[n]
        elif n in CHANNELS:
            out[n] = CHANNELS[n][0]
        else:
            out[n] = "-"
    return out


@dataclass(frozen=True)
class Model:
    """States, inputs, outputs and system parameters by name, with the functions f and g.

    ``parameters`` are the system parameters the functions read from ``theta`` (in this order): derivatives
    and biases. Process-noise entries ``F_<state>`` are not part of ``theta``; the filter-error method adds
    them. ``linear`` holds the matrix form when the model was built from named A, B, C, D entries (the linear
    filter error needs it); ``None`` for general nonlinear models.
    """

    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: tuple[str, ...]
    f: ModelFunction
    g: ModelFunction
    units: Mapping[str, str] = field(default_factory=dict)
    parameter_units: Mapping[str, str] = field(default_factory=dict)
    constants: Mapping[str, float] = field(default_factory=dict)
    linear: Any = None
    description: str = ""

    def __post_init__(self) -> None:
        for label, names in (("state", self.states), ("input", self.inputs), ("output", self.outputs),
                             ("parameter", self.parameters)):
            seen: set[str] = set()
            for n in names:
                if n in seen:
                    raise SpecError(f"model '{self.name}': {label} '{n}' is declared twice")
                seen.add(n)
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(self, "units", _units(self.states + self.inputs + self.outputs, self.units))

    @property
    def nx(self) -> int:
        return len(self.states)

    @property
    def nu(self) -> int:
        return len(self.inputs)

    @property
    def ny(self) -> int:
        return len(self.outputs)

    @property
    def noise_names(self) -> tuple[str, ...]:
        """Names of the process-noise entries, one per state: ``F_<state>``."""
        return tuple(f"F_{s}" for s in self.states)

    def index(self, name: str) -> int:
        try:
            return self.parameters.index(name)
        except ValueError:
            raise SpecError(
                f"model '{self.name}' has no parameter '{name}' (parameters: {', '.join(self.parameters)})"
            ) from None
