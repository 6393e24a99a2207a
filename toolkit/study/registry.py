"""Model structures of a study: the ``Structure`` a study estimates, the ``ModelStructure`` class every structure
is, and the registry the spec validator, the experiment and the Monte Carlo plant ask.

A structure type is one class (as statsmodels' ``MLEModel``): what is fixed for an aircraft and a scenario is set in
the constructor (trim, ``Scenario``, the measured channels), the parameter-dependent model equations are built in
one method (``build``), and the names (``parameters``, ``derivatives``, ``default_priors``) are class attributes
the spec is validated against without building anything. ``register`` adds a class under its ``name``;
docs/study.md, "Adding a model structure", has a worked example.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import Maneuver, Model
from toolkit.estimation.input_rule import CUBIC
from toolkit.study.priors import NO_PREDICTION_PREFIXES, PriorSpec
from toolkit.study.records import FlightRecord, held_inputs, zoh_inputs
from toolkit.study.scenario import Scenario

# Default σ of a default prior: 30 % of the predicted value — the band the DATCOM-style prediction meets for the
# dynamic derivatives (../shared/notes/prediction.md, acceptance bands of issue 5).
PRIOR_REL_STD = 0.3
# Equation-error start values are accepted when they have the sign of the prediction and lie within this factor of
# it: equation error on noisy, turbulent data can be far off; the ML methods only need a start in the right basin.
PLAUSIBLE_FACTOR = 5.0
AXES = ("longitudinal", "lateral")
# The study's inputs between samples (spec [estimation] input_rule, default): its surfaces are sampled smooth signals
# (actuator outputs), which the textbook's linear rule integrates with the gain 1 − (ωΔt)²/12 (docs/estimation.md,
# Inputs between samples); a user's case file keeps "linear" unless it asks.
STUDY_INPUT_RULE = CUBIC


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
    # inputs read by a noisy sensor that the filter error takes as states with the reading an output
    # (toolkit.study.surface_states: errors in variables); the other methods read them as inputs
    sensed: tuple[str, ...] = ()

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

    def segment(self, record: FlightRecord, trim: Any, input_rule: str = STUDY_INPUT_RULE) -> Maneuver:
        """The record bound to the model: outputs, inputs (held ones shifted half a sample) and initial state; the
        inputs between samples by ``input_rule`` (the spec's ``[estimation] input_rule``)."""
        z = np.column_stack([self.measure(record, name, trim) for name in self.model.outputs])
        held_now = held_inputs(record.true)
        held = np.array([name in held_now for name in self.model.inputs])
        u = zoh_inputs(np.column_stack([self.measure(record, name, trim) for name in self.model.inputs]), held)
        x0 = self.initial_state(record, trim)
        return Maneuver(record.maneuver, record.measured.time - record.measured.time[0], u, z, x0, input_rule)

    def start_values(self, prediction: Mapping[str, float]) -> dict[str, float]:
        out = {}
        for name in self.model.parameters:
            v = prediction.get(name)
            out[name] = float(v) if v is not None and math.isfinite(v) else float(self.defaults.get(name, 0.0))
        return out

    def plausible(self, name: str, value: float, base: float | None) -> bool:
        if name.startswith(NO_PREDICTION_PREFIXES) or not base:
            return True
        return value * base > 0 and abs(value) <= PLAUSIBLE_FACTOR * abs(base) and abs(base) <= PLAUSIBLE_FACTOR * abs(
            value)


class ModelStructure(abc.ABC):
    """One model structure type. Subclasses set the class attributes and implement ``build``.

    ``derivatives``: the parameters the simulator truth knows (what ``primary`` may name and scoring compares);
    ``biases``: the others; ``default_priors``: the parameters a [[models]] block without [models.priors] gives
    the prediction as a priori value (σ = ``PRIOR_REL_STD``).
    """

    name: ClassVar[str]
    axis: ClassVar[str]  # one of AXES
    surfaces: ClassVar[tuple[str, ...]]  # the surfaces of the maneuvers it takes
    derivatives: ClassVar[tuple[str, ...]]
    biases: ClassVar[tuple[str, ...]] = ()
    default_priors: ClassVar[tuple[str, ...]] = ()
    # what the structure carries beyond the plainer one of its axis, for the model-structure check's sentences
    terms: ClassVar[str] = ""

    def __init__(self, trim: Any, scenario: Scenario, measured: tuple[str, ...] = ()) -> None:
        self.trim, self.scenario, self.measured = trim, scenario, tuple(measured)

    @classmethod
    def parameters(cls) -> tuple[str, ...]:
        """Every parameter (what may carry a prior)."""
        return cls.derivatives + cls.biases

    @abc.abstractmethod
    def build(self) -> Structure:
        """The model for this aircraft and scenario, with how a record feeds it."""

    def need(self, channels: tuple[str, ...]) -> None:
        """InputError when the suite measures some of ``channels`` not (no check without a list of channels)."""
        missing = [n for n in channels if self.measured and n not in self.measured]
        if missing:
            raise InputError(f"structure '{self.name}' needs the measured channel(s) {', '.join(missing)}")


_REGISTRY: dict[str, type[ModelStructure]] = {}


def register(cls: type[ModelStructure]) -> type[ModelStructure]:
    """Register a structure class under ``cls.name`` (usable as a class decorator); the spec's ``structure`` key
    accepts it from then on. A name taken by another class is an error."""
    if not (isinstance(cls, type) and issubclass(cls, ModelStructure)):
        raise TypeError(f"{cls!r} is not a ModelStructure subclass")
    for attr in ("name", "axis", "surfaces", "derivatives"):
        if not hasattr(cls, attr):
            raise TypeError(f"structure class {cls.__name__} has no '{attr}'")
    if cls.axis not in AXES:
        raise ValueError(f"structure '{cls.name}': axis '{cls.axis}' is not one of {', '.join(AXES)}")
    known = _REGISTRY.get(cls.name)
    if known is not None and known is not cls:
        raise ValueError(f"structure '{cls.name}' is registered already ({known.__module__}.{known.__qualname__})")
    _REGISTRY[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove a registered structure (tests that register their own)."""
    _REGISTRY.pop(name, None)


def structure_class(name: str) -> type[ModelStructure]:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise InputError(f"unknown model structure '{name}'; registered: {', '.join(_REGISTRY)}") from None


def names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def build(name: str, trim: Any, scenario: Scenario, measured: tuple[str, ...] = ()) -> Structure:
    """The registered structure ``name`` built for a trim point and a scenario."""
    return structure_class(name)(trim, scenario, measured).build()
