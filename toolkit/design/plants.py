"""Plants for input-design comparisons: who flies a design and what a run measures.

``LinearShortPeriod`` is a numpy stand-in for a simulator: the short-period approximation

    α̇ = Zα α + q + Zδe δe + w_α,     q̇ = Mα α + Mq q + Mδe δe + w_q,      z = [α, q] + v

(Jategaonkar 2015, Ch. 2 example values: Zα −0.867, Mα −3.49, Mq −2.04, Zδe −0.11, Mδe −5.09 [1/s, 1/s²]),
integrated with the estimator's own RK4 input rule (so the model structure is exact). Turbulence is white
process noise on the state equations (standard deviations per √s), exactly the filter-error assumption;
sensor noise is white with the given standard deviations. Each run draws turbulence and sensor noise
from two independent child streams of its SeedSequence.

Every plant offers: ``truth()``, ``state_matrix()`` (to time inputs), ``output_names``,
``response(u)`` (noise free), ``measure(u, seed)`` (one noisy run), ``problem(...)`` (the estimation problem
for the model structure) and ``noise_std`` (the sensor standard deviations, for the CRB).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from toolkit.errors import InputError, ToolkitError, ToolkitWarning
from toolkit.estimation import (
    Model,
    Problem,
    cramer_rao,
    filter_error,
    filter_error_linear,
    input_maneuver,
    linear_model,
    output_error,
)
from toolkit.estimation.frequency import FDOptions, fourier_regression, frequency_output_error
from toolkit.estimation.input_rule import midpoints
from toolkit.estimation.problem import Maneuver, build_problem
from toolkit.estimation.simulate import rk4_step
from toolkit.inputs import dominant_oscillatory
from toolkit.units import DEG

CRB_STEP = 1e-6  # relative forward-difference step of the OE sensitivities (book Sec. 4.10 default)


class Plant(Protocol):
    """What a comparison needs from a plant. Inputs ``u`` (N, len(input_names)) are surface deflections from
    trim [rad] sampled at ``dt`` from t = 0."""

    # read-only: the implementations are frozen dataclasses
    @property
    def dt(self) -> float: ...
    @property
    def input_names(self) -> tuple[str, ...]: ...
    @property
    def output_names(self) -> tuple[str, ...]: ...
    @property
    def linear(self) -> bool: ...  # outputs scale with the input (equal_peak_output needs no iteration)

    def parameter_names(self) -> tuple[str, ...]: ...
    def truth(self) -> dict[str, float]: ...
    def omega_n(self) -> float: ...  # the target mode [rad/s] that times multisteps without explicit timing
    def response(self, u: np.ndarray) -> np.ndarray: ...  # noise-free output perturbations (N, ny)
    def crb(self, u: np.ndarray) -> tuple[np.ndarray, dict[str, float]]: ...  # information matrix, σ by name
    def run(self, u: np.ndarray, seed: np.random.SeedSequence, methods: Sequence[str]) -> dict[str, Any]: ...


FD_METHODS = ("fd-oem", "fd-eem")
NOT_PARAMETERS = ("x0", "delay", "end")  # initial states; fd-oem's tau_<input>, dx_<state>@<maneuver>


def estimate(method: str, problem: Problem) -> dict[str, Any]:
    """FE (linear variant for linear structures), OE, fd-oem or fd-eem on a problem; a JSON summary, warnings
    counted, errors kept (initial states and the frequency domain's delays and end constants left out)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToolkitWarning)
        try:
            if method in FD_METHODS:  # frequency domain on the default band (docs/frequency.md)
                run = frequency_output_error if method == "fd-oem" else fourier_regression
                res = run(problem.without_noise(), FDOptions())
            elif method == "oem":
                res = output_error(problem.without_noise())
            elif problem.model.linear is not None:
                res = filter_error_linear(problem)  # analytic sensitivities, same iteration as filter_error
            else:
                res = filter_error(problem)
        except ToolkitError as exc:
            return {"error": f"{type(exc).__name__}: {exc}"}
    keep = [k not in NOT_PARAMETERS for k in res.kinds]
    return {"values": {n: float(v) for n, v, ok in zip(res.names, res.values, keep, strict=True) if ok},
            "std": {n: float(v) for n, v, ok in zip(res.names, res.std, keep, strict=True) if ok},
            "converged": bool(res.converged), "iterations": int(res.iterations),
            "warnings": len([w for w in caught if issubclass(w.category, ToolkitWarning)]), "estimator": res.method}

BOOK_SHORT_PERIOD = {"Zalpha": -0.867, "Malpha": -3.49, "Mq": -2.04, "Zde": -0.11, "Mde": -5.09}


@dataclass(frozen=True)
class LinearShortPeriod:
    """The numpy short-period plant (see module docstring). Angles in rad, rates in rad/s."""

    dt: float = 0.02
    parameters: Mapping[str, float] = field(default_factory=lambda: dict(BOOK_SHORT_PERIOD))
    sensor_std: tuple[float, float] = (0.1 * DEG, 0.2 * DEG)  # α, q (input_design.md §4 example)
    turbulence_std: tuple[float, float] = (0.0, 0.0)  # process noise on α̇, q̇ [rad/s/√s, rad/s²/√s]
    start_factor: float = 0.8  # estimation starts from truth × this factor

    output_names: tuple[str, ...] = ("alpha", "q")
    input_names: tuple[str, ...] = ("de",)
    linear: bool = True

    def __post_init__(self) -> None:
        missing = [k for k in BOOK_SHORT_PERIOD if k not in self.parameters]
        extra = [k for k in self.parameters if k not in BOOK_SHORT_PERIOD]
        if missing or extra:
            raise InputError(f"linear_short_period plant: parameters must be {', '.join(BOOK_SHORT_PERIOD)}"
                             f" (missing {missing}, unknown {extra})")
        object.__setattr__(self, "parameters", {k: float(v) for k, v in self.parameters.items()})

    @classmethod
    def from_mapping(cls, spec: Mapping[str, Any], dt: float) -> LinearShortPeriod:
        s = dict(spec)
        kw: dict[str, Any] = {"dt": dt}
        if "parameters" in s:
            kw["parameters"] = {**BOOK_SHORT_PERIOD, **s.pop("parameters")}
        if "sensor_std_deg" in s:
            kw["sensor_std"] = tuple(float(x) * DEG for x in s.pop("sensor_std_deg"))
        if "turbulence_std_deg" in s:
            kw["turbulence_std"] = tuple(float(x) * DEG for x in s.pop("turbulence_std_deg"))
        if "start_factor" in s:
            kw["start_factor"] = float(s.pop("start_factor"))
        s.pop("type", None)
        if s:
            raise InputError(f"plant: unknown key(s) {', '.join(sorted(s))} for linear_short_period")
        return cls(**kw)

    # ------------------------------------------------------------------ model structure
    def model(self) -> Model:
        return linear_model(
            "short_period", ("alpha", "q"), ("de",), ("alpha", "q"),
            {"A": {"alpha": ["Zalpha", 1.0], "q": ["Malpha", "Mq"]}, "B": {"alpha": ["Zde"], "q": ["Mde"]},
             "C": {"alpha": [1.0, 0.0], "q": [0.0, 1.0]}},
        )

    def truth(self) -> dict[str, float]:
        return dict(self.parameters)

    def describe(self) -> dict[str, Any]:
        """The plant label of every output: a numpy stand-in, for screening only."""
        return {"kind": "numpy_stand_in", "screening": True, "model": "linear_short_period",
                "label": "numpy linear short-period stand-in: SCREENING ONLY (not the aircraft; JSBSim: "
                         "[compare.plant] type = \"study\" or no [compare.plant] in a study spec)"}

    def parameter_names(self) -> tuple[str, ...]:
        return self.model().parameters

    def omega_n(self) -> float:
        return dominant_oscillatory(self.state_matrix()).omega_n

    def crb(self, u: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        model = self.model()
        t = self.dt * np.arange(u.shape[0])
        man = input_maneuver("crb", t, u, np.zeros(model.nx), model.ny)
        M, sigma = cramer_rao(model, [man], self.truth(), self.noise_std**2, step=CRB_STEP)
        return M, dict(zip(model.parameters, sigma.tolist(), strict=True))

    def run(self, u: np.ndarray, seed: np.random.SeedSequence, methods: Sequence[str]) -> dict[str, Any]:
        z = self.measure(u, seed)
        return {m: estimate(m, self.problem(u, z, process_noise=(m == "fem"))) for m in methods}

    def state_matrix(self) -> np.ndarray:
        p = self.parameters
        return np.array([[p["Zalpha"], 1.0], [p["Malpha"], p["Mq"]]])

    @property
    def noise_std(self) -> np.ndarray:
        return np.asarray(self.sensor_std, float)

    def _theta(self, model: Model) -> np.ndarray:
        return np.array([[self.parameters[n] for n in model.parameters]])

    # ------------------------------------------------------------------ flying
    def _states(self, u: np.ndarray, w: np.ndarray | None) -> np.ndarray:
        model = self.model()
        theta = self._theta(model)
        n = u.shape[0]
        u3 = u[:, None, :]
        um = midpoints(u3)  # the input between samples: linear, as the estimation problem below (its default rule)
        x = np.zeros((1, 2))
        X = np.empty((n, 2))
        X[0] = x[0]
        for k in range(n - 1):
            x = rk4_step(model, k * self.dt, x, self.dt, u3[k], um[k], u3[k + 1], theta)
            if w is not None:
                x = x + w[k]
            X[k + 1] = x[0]
        return X

    def response(self, u: np.ndarray) -> np.ndarray:
        """Noise-free outputs (N, 2) for inputs u (N, 1) [rad]."""
        return self._states(np.atleast_2d(np.asarray(u, float).reshape(len(u), -1)), None)

    def measure(self, u: np.ndarray, seed: np.random.SeedSequence, turbulence: bool = True) -> np.ndarray:
        """One run: measured outputs (N, 2) with turbulence (process noise) and sensor noise from ``seed``."""
        u = np.asarray(u, float).reshape(len(u), -1)
        turb_ss, sens_ss = seed.spawn(2)
        w = None
        if turbulence and any(self.turbulence_std):
            w = np.random.default_rng(turb_ss).standard_normal((u.shape[0], 2)) * \
                (np.asarray(self.turbulence_std) * np.sqrt(self.dt))
        y = self._states(u, w)
        v = np.random.default_rng(sens_ss).standard_normal(y.shape) * self.noise_std
        return y + v

    def problem(self, u: np.ndarray, z: np.ndarray, *, process_noise: bool, start: str = "perturbed") -> Problem:
        """The estimation problem for this model structure (x0 = trim, fixed)."""
        model = self.model()
        t = self.dt * np.arange(z.shape[0])
        man = Maneuver("run", t, np.asarray(u, float).reshape(len(u), -1), z, np.zeros(2))
        factor = self.start_factor if start == "perturbed" else 1.0
        params = {n: self.parameters[n] * factor for n in model.parameters}
        noise = None
        if process_noise:
            f0 = [max(s, 1e-3 * DEG) for s in self.turbulence_std]
            noise = {"alpha": {"start": f0[0], "lower": 0.0}, "q": {"start": f0[1], "lower": 0.0}}
        return build_problem(model, [man], params, process_noise=noise)


PLANT_TYPES = ("linear_short_period", "study")


def plant_from_mapping(spec: Mapping[str, Any], dt: float) -> Plant:
    """``type = "linear_short_period"`` (numpy, above) or ``"study"`` (JSBSim via a study spec, ``study_plant``)."""
    kind = spec.get("type", "linear_short_period")
    if kind == "linear_short_period":
        return LinearShortPeriod.from_mapping(spec, dt)
    if kind == "study":
        from toolkit.design.study_plant import StudyPlant

        return StudyPlant.from_mapping(spec, dt)
    raise InputError(f"plant.type '{kind}' is not known (known: {', '.join(PLANT_TYPES)})")
