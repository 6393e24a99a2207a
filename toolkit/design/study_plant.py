"""The JSBSim plant of a study: a design flown by the study's own experiment (``toolkit.study.experiment``).

``[compare.plant] type = "study"`` names a study spec (e.g. ``maneuvers/trainer.toml``) and one of its
``[[models]]``. The study's trim point, simulator truth, predicted modes, turbulence and sensor suite are used
unchanged — but for the plant's overrides ``turbulence`` (level), ``structure`` (another structure of the same axis,
e.g. ``lon_nonlinear`` for ``lon_gust``), ``other_axes`` (of the maneuver flown), ``sensors`` (the suite's
name) and ``airspeed_mps`` (of the condition the model's maneuvers fly: the trim, truth and prediction follow), so
that a comparison can vary them without a copy of the spec; each compared design replaces the study's
maneuvers by one estimation maneuver on the model's surface, so a Monte Carlo run is exactly a study run with
another seed and another input (``experiment.fly`` then ``experiment.identify``: equation-error start values,
then filter error and output error).

CRB: the Fisher information of the model structure along the noise-free response (JSBSim without turbulence,
the ideal sensor suite, the study's own pre-processing), with R the per-output variance of the study suite's
sensor error on one fixed draw (seed 0) on the same record.

Speed options (docs/inputs.md "Monte Carlo speed"): ``integration_hz`` flies JSBSim at a lower rate than the
study's 4800 Hz (``toolkit.design.study_flight``), ``estimator = "linearised"`` estimates the structure linearised
about the trim with the linear filter error (analytic sensitivities; ``toolkit.design.linearised``) instead of the
study's nonlinear filter error (the default). A run records which estimator produced it. ``priors``: where a run's a
priori values sit (``study_flight.comparison_priors``; with ``start = "truth"`` about the truth, drawn per run).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import InputError, SpecError
from toolkit.estimation import cramer_rao
from toolkit.estimation.fem import FORMULATIONS
from toolkit.inputs import InputDesign
from toolkit.study import catalog, stages
from toolkit.study.records import FlightRecord
from toolkit.study.schema import OTHER_AXES
from toolkit.study.spec import load_study_spec
from toolkit.timehistory import TimeHistory

CRB_STEP = 1e-6  # relative forward-difference step of the OE sensitivities (book Sec. 4.10 default)
# A truth below this is zero: the central differences of the aerodynamic model leave 1e-16-size rounding where the
# simulator has no such derivative, while real derivatives of the shipped aircraft are ≥ 1e-3 (dimensional ≥ 1e-2)
TRUTH_ZERO = 1e-12
SURFACE_CHANNEL = {"elevator": "de", "aileron": "da", "rudder": "dr"}
TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
MODEL_MODE = {"elevator": "short_period", "aileron": "roll", "rudder": "dutch_roll"}
ESTIMATORS = ("nonlinear", "linearised")
OEM_STARTS = ("eem", "truth")
STARTS = ("eem", "truth")  # where FE and OE start: the study's equation error, or the simulator truth
KERNELS = ("numpy", "numba")
HELD_SOURCES = ("prediction", "truth")
# Parameters that enter the linearised lon_nonlinear structure non-affinely (they multiply other parameters through
# α̇): held at the prediction (the structure's a priori value) or the truth in the linearised estimator.
LINEARISED_HELD = {"lon_nonlinear": ("CLadot", "Cmadot")}


@dataclass(frozen=True)
class StudyKey:
    """What a study plant's cached set-up depends on: the spec file, its model and the plant's overrides."""

    spec_path: str
    model: str
    rate_hz: float | None = None
    turbulence: str | None = None
    structure: str | None = None
    other_axes: str | None = None
    sensors: str | None = None
    airspeed_mps: float | None = None


def _load(key: StudyKey) -> Any:
    """The study spec with the plant's structure, other_axes, sensor-suite and airspeed overrides
    (``StudySpec.with_overrides``: checked by the spec's own rules — surfaces of the model's maneuvers, its priors
    and primary parameters, other_axes, the suite's name, the airspeed's range)."""
    spec = load_study_spec(key.spec_path)  # the file as it stands first: its own errors name its own lines
    if not (key.structure or key.other_axes or key.sensors or key.airspeed_mps):
        return spec
    try:
        return spec.with_overrides(key.model, structure=key.structure, other_axes=key.other_axes,
                                   sensors=key.sensors, airspeed_mps=key.airspeed_mps or None)
    except SpecError as exc:
        raise InputError(f"plant overrides (structure = {key.structure!r}, other_axes = {key.other_axes!r}, "
                         f"sensors = {key.sensors!r}, airspeed_mps = {key.airspeed_mps!r}) do not fit the study: "
                         f"{exc}") from None


@functools.lru_cache(maxsize=4)
def _study(key: StudyKey) -> tuple[Any, Any, Any, Any]:
    """(spec with one placeholder maneuver, model spec, its first estimation maneuver, StudyContext), per process."""
    from toolkit.study import experiment as ex

    spec_path, model = key.spec_path, key.model
    spec = _load(key)
    if key.rate_hz:
        spec = dataclasses.replace(spec, sensor_rate_hz=float(key.rate_hz))
    if key.turbulence:
        spec = dataclasses.replace(spec, turbulence_level=key.turbulence, windspeed_20ft_mps=None)
    models = {m.name: m for m in spec.models}
    if model not in models:
        raise InputError(f"{spec_path}: no [[models]] named '{model}' (models: {', '.join(models)})")
    mspec = models[model]
    first = next((spec.maneuver(n) for n in mspec.maneuvers if spec.maneuver(n).use == "estimation"), None)
    if first is None:
        raise InputError(f"{spec_path}: model '{model}' has no estimation maneuver to take the surface from")
    base = dataclasses.replace(first, name="mc", repeats=1, alternate_polarity=False, use="estimation")
    one = dataclasses.replace(spec, maneuvers=(base,), models=(dataclasses.replace(mspec, maneuvers=("mc",)),))
    return one, mspec, base, ex.prepare(one)


@dataclass(frozen=True)
class StudyPlant:
    """A study's aircraft, trim, turbulence, sensors and model structure (JSBSim through the study's experiment)."""

    spec_path: str
    model: str
    dt: float
    rate_hz: float | None = None
    turbulence: str | None = None  # override of the study's turbulence level (none, light, moderate, severe)
    structure: str | None = None  # override of the model's structure (same axis: lon_nonlinear | lon_gust, ...)
    other_axes: str | None = None  # override of the maneuver's other_axes (free | wings_level)
    sensors: str | None = None  # override of the study's sensor suite (a name in toolkit/sensors/suites)
    linear: bool = False
    integration_hz: float | None = None  # JSBSim rate of the Monte Carlo flights (None: the study's)
    integrators: tuple[tuple[str, str], ...] = ()  # JSBSim integrators ((kind, method), ...)
    estimator: str = "nonlinear"  # "nonlinear": the study's filter error; "linearised": linear FE about trim
    held: str = "prediction"  # linearised: where the non-affine parameters are held (prediction | truth)
    oem_start: str = "eem"  # output error from the study's equation-error start, or from "truth" × oem_start_factor
    oem_start_factor: float = 0.9
    oem_iterations: int | None = None  # None: the study's max(max_iterations, 30)
    kernel: str = "numpy"  # "numba": compiled filter passes for the nonlinear FE (toolkit.design.kernels)
    fem_formulation: str | None = None  # None: the structure's; "relaxation" | "exact" | "ekf" (FEMOptions)
    airspeed_mps: float | None = None  # override of the airspeed of the condition the model's maneuvers fly
    start: str = "eem"  # "truth": FE and OE start from the simulator truth (study_flight.EstimationSettings)
    priors: str | None = None  # prediction | truth | none (study_flight.comparison_priors); None: follows start

    @property
    def prior_source(self) -> str:
        """Where a run's a priori values sit: ``priors`` as given, else "truth" (drawn about it per run) when the
        estimation starts from the truth (the comparison scores the input: neither the start values nor the
        prediction's error are the input's) and the study's "prediction" otherwise."""
        if self.priors is not None:
            return self.priors
        return "truth" if self.start == "truth" else "prediction"

    @classmethod
    def from_mapping(cls, spec: Mapping[str, Any], dt: float) -> StudyPlant:
        s = dict(spec)
        s.pop("type", None)
        path = s.pop("spec", None)
        if not path:
            raise InputError("plant: type 'study' needs spec = \"maneuvers/<aircraft>.toml\"")
        p = Path(path)
        if not p.is_absolute():
            from toolkit.paths import project_root

            p = project_root() / p
        model = str(s.pop("model", "longitudinal"))
        rate = s.pop("rate_hz", None)
        turb = s.pop("turbulence", None)
        if turb is not None and turb not in TURBULENCE_LEVELS:
            raise InputError(f"plant.turbulence '{turb}' is not one of {', '.join(TURBULENCE_LEVELS)}")
        structure = s.pop("structure", None)
        if structure is not None and structure not in catalog.names():
            raise InputError(f"plant.structure '{structure}' is not one of {', '.join(catalog.names())}")
        other_axes = s.pop("other_axes", None)
        if other_axes is not None and other_axes not in OTHER_AXES:
            raise InputError(f"plant.other_axes '{other_axes}' is not one of {', '.join(OTHER_AXES)}")
        sensors = s.pop("sensors", None)
        if sensors is not None and not isinstance(sensors, str):
            raise InputError(f"plant.sensors must be the name of a sensor suite, got {sensors!r}")
        integ = s.pop("integration_hz", None)
        if integ is not None and not (isinstance(integ, int | float) and integ > 0):
            raise InputError(f"plant.integration_hz must be a positive number, got {integ!r}")
        integrators = s.pop("integrators", {})
        if not isinstance(integrators, Mapping):
            raise InputError("plant.integrators must be a table {kind = method} (docs/inputs.md)")
        estimator = str(s.pop("estimator", "nonlinear"))
        if estimator not in ESTIMATORS:
            raise InputError(f"plant.estimator '{estimator}' is not one of {', '.join(ESTIMATORS)}")
        held = str(s.pop("held", "prediction"))
        if held not in HELD_SOURCES:
            raise InputError(f"plant.held '{held}' is not one of {', '.join(HELD_SOURCES)}")
        oem_start = str(s.pop("oem_start", "eem"))
        if oem_start not in OEM_STARTS:
            raise InputError(f"plant.oem_start '{oem_start}' is not one of {', '.join(OEM_STARTS)}")
        factor = s.pop("oem_start_factor", 0.9)
        its = s.pop("oem_iterations", None)
        if not isinstance(factor, int | float) or not factor > 0:
            raise InputError(f"plant.oem_start_factor must be a positive number, got {factor!r}")
        if its is not None and (not isinstance(its, int) or its < 1):
            raise InputError(f"plant.oem_iterations must be a positive integer, got {its!r}")
        kernel = str(s.pop("kernel", "numpy"))
        if kernel not in KERNELS:
            raise InputError(f"plant.kernel '{kernel}' is not one of {', '.join(KERNELS)}")
        form = s.pop("fem_formulation", None)
        if form is not None and form not in FORMULATIONS:
            raise InputError(f"plant.fem_formulation {form!r} is not one of {', '.join(FORMULATIONS)}")
        if form is not None and (kernel == "numba" or estimator == "linearised"):
            raise InputError(f"plant.fem_formulation {form!r} applies to the nonlinear numpy filter error only "
                             f"(kernel = {kernel!r}, estimator = {estimator!r} run their own)")
        airspeed = s.pop("airspeed_mps", None)
        if airspeed is not None and not (isinstance(airspeed, int | float) and not isinstance(airspeed, bool)
                                         and math.isfinite(airspeed) and airspeed > 0):
            raise InputError(f"plant.airspeed_mps must be a positive number [m/s], got {airspeed!r}")
        start = str(s.pop("start", "eem"))
        if start not in STARTS:
            raise InputError(f"plant.start '{start}' is not one of {', '.join(STARTS)}")
        from toolkit.design.study_flight import PRIOR_SOURCES

        priors = s.pop("priors", None)
        if priors is not None and priors not in PRIOR_SOURCES:
            raise InputError(f"plant.priors {priors!r} is not one of {', '.join(PRIOR_SOURCES)}")
        if s:
            raise InputError(f"plant: unknown key(s) {', '.join(sorted(s))} for type 'study' "
                             f"(spec, model, rate_hz, turbulence, structure, other_axes, sensors, integration_hz, "
                             f"integrators, estimator, held, oem_start, oem_start_factor, oem_iterations, kernel, "
                             f"fem_formulation, airspeed_mps, start, priors)")
        plant = cls(str(p), model, float(dt), None if rate is None else float(rate), turb, structure, other_axes,
                    sensors, integration_hz=None if integ is None else float(integ),
                    integrators=tuple(sorted((str(k), str(v)) for k, v in integrators.items())),
                    estimator=estimator, held=held, oem_start=oem_start, oem_start_factor=float(factor),
                    oem_iterations=its, kernel=kernel, fem_formulation=form,
                    airspeed_mps=None if airspeed is None else float(airspeed), start=start, priors=priors)
        want = 1.0 / plant._ctx()[0].sensor_rate_hz
        if abs(want - dt) > 1e-12:
            raise InputError(f"compare.dt_s = {dt:g} s must equal the study's sensor interval {want:g} s "
                             f"(1/{1 / want:g} Hz)")
        from toolkit.simulate.run import _integrator_codes

        _integrator_codes(dict(plant.integrators))  # names checked here, not in the first run
        if kernel == "numba":
            from toolkit.design.kernels import check_model

            check_model(plant._structure(plant._measured_names()).model)
        plant.settings.rate(plant._ctx()[0], plant._trim())
        return plant

    @property
    def settings(self) -> Any:
        from toolkit.design.study_flight import FlightSettings

        return FlightSettings(self.integration_hz, self.integrators)

    @property
    def estimation(self) -> Any:
        from toolkit.design.study_flight import EstimationSettings

        return EstimationSettings(self.oem_start, self.oem_start_factor, self.oem_iterations, self.kernel,
                                  self.fem_formulation, self.start)

    @property
    def key(self) -> StudyKey:
        return StudyKey(self.spec_path, self.model, self.rate_hz, self.turbulence, self.structure, self.other_axes,
                        self.sensors, self.airspeed_mps)

    def _ctx(self) -> tuple[Any, Any, Any, Any]:
        return _study(self.key)

    def content_digest(self) -> str:
        """SHA-256 of what the runs read besides the comparison config: the study spec's bytes, its sensor suite's
        file and every file of the aircraft's own folder (aircraft_models/<name>/: the JSBSim XML, engines,
        settings). A finished run is reused only under the same digest, so editing the spec, the suite or the
        aircraft recomputes (stock JSBSim models are the installed package's, whose version the manifest records)."""
        from toolkit.aircraft import find_aircraft
        from toolkit.sensors import SUITES_DIR

        h = hashlib.sha256(Path(self.spec_path).read_bytes())
        suite = SUITES_DIR / f"{self._ctx()[0].sensor_suite}.toml"
        if suite.is_file():
            h.update(suite.read_bytes())
        folder = find_aircraft(self._ctx()[0].aircraft).folder
        if folder is not None:
            for f in sorted(x for x in folder.rglob("*") if x.is_file() and "__pycache__" not in x.parts):
                h.update(str(f.relative_to(folder)).encode())
                h.update(f.read_bytes())
        return h.hexdigest()

    def _trim(self) -> Any:
        spec, _, _, ctx = self._ctx()
        return ctx.trims[spec.maneuvers[0].condition]

    @property
    def input_names(self) -> tuple[str, ...]:
        """The surfaces of the model's estimation maneuvers (the lateral model: aileron and rudder)."""
        return tuple(SURFACE_CHANNEL[m.surface] for m in _axis_maneuvers(self.key)[0])

    def mode_omega(self, channel: str) -> float:
        """ω_n [rad/s] of the predicted mode a surface's multisteps are timed on (MODEL_MODE)."""
        surface = next(k for k, v in SURFACE_CHANNEL.items() if v == channel)
        want = MODEL_MODE[surface]
        for m in self._ctx()[3].modes:
            if m.name == want:
                return float(m.omega_n)
        raise InputError(f"study {self.spec_path}: no predicted {want} mode to time the {surface} input from")

    def study_design(self) -> InputDesign:
        """The model's own estimation maneuvers as the study flies them (``stages.design``, each repeated with its
        polarity rule), one after the other in one record: the spec's own maneuver as a compared design."""
        spec, _, _, ctx = self._ctx()
        parts = []
        for m in _axis_maneuvers(self.key)[1]:
            d, _ = stages.design(m, ctx.modes, spec.sensor_rate_hz)
            one = d.signals[SURFACE_CHANNEL[m.surface]]
            parts.append((SURFACE_CHANNEL[m.surface], np.concatenate(
                [one * (-1.0 if (m.alternate_polarity and k % 2) else 1.0) for k in range(m.repeats)])))
        n = sum(x.size for _, x in parts)
        signals = {ch: np.zeros(n) for ch in self.input_names}
        at = 0
        for ch, x in parts:
            signals[ch][at:at + x.size] = x
            at += x.size
        names = [m.name for m in _axis_maneuvers(self.key)[1]]
        return InputDesign("spec", "study", self.dt, signals, {"maneuvers": names})

    def describe(self) -> dict[str, Any]:
        """The plant label of every output: JSBSim, the aircraft and what was flown and estimated."""
        spec, mspec, base, _ = self._ctx()
        rate = self.settings.rate(spec, self._trim())
        return {"kind": "jsbsim", "screening": False, "aircraft": spec.aircraft, "spec": self.spec_path,
                "model": self.model, "structure": mspec.structure, "surfaces": list(self.input_names),
                "turbulence": spec.turbulence_level, "sensors": spec.sensor_suite,
                "other_axes": getattr(base, "other_axes", "free"), "integration_hz": rate,
                "integrators": dict(self.integrators), "start": self.start, "fem_formulation": self.fem_formulation,
                "input_rule": spec.estimation.input_rule, "priors": self.priors_text(),
                "label": f"JSBSim {spec.aircraft}, {mspec.structure}, {spec.turbulence_level} turbulence, "
                         f"{spec.sensor_suite} sensors"}

    def priors_text(self) -> str:
        """What the runs did with the model's a priori information, in words (every output carries it)."""
        structure = self._structure(self._measured_names())
        values = structure.prior_values(self._ctx()[3].prediction)
        if not values:
            return "none (the model has no a priori information)"
        each = ", ".join(f"{n} σ {sd:.3g}" for n, (_, sd) in values.items())
        if self.prior_source == "none":
            return f"none: the model's priors ({each}) not applied, the data alone"
        if self.prior_source == "prediction":
            at = ", ".join(f"{n} {v:.4g}" for n, (v, _) in values.items())
            return f"the study's: {each} about the prediction ({at})"
        return (f"the study's σ ({each}), each value drawn per run about the simulator truth (truth + σ·N(0, 1)): "
                f"the prediction's error is not the input's")

    @property
    def output_names(self) -> tuple[str, ...]:
        return ("alpha", "q", "theta", "V", "az", "beta", "p", "r", "phi", "ay")

    def _structure(self, measured: Sequence[str]) -> Any:
        return _structure(self.key, tuple(measured))

    def _linearised(self, measured: Sequence[str] | None = None) -> Any:
        names = self._measured_names() if measured is None else tuple(measured)
        return _linearised(self.key, names, self.held)

    def parameter_names(self) -> tuple[str, ...]:
        """The structure's free parameters that the simulator truth knows (those it holds fixed are not estimated;
        with the linearised estimator also those it holds or drops)."""
        structure = self._structure(self._measured_names())
        fixed = set(getattr(structure, "fixed", ()))
        names = structure.model.parameters
        if self.estimator == "linearised":
            names = self._linearised().model.parameters
        return tuple(n for n in names if n in self._ctx()[3].truth and n not in fixed)

    def truth(self) -> dict[str, float]:
        """The simulator truth of the free parameters; one below TRUTH_ZERO is the derivative the simulator does not
        have (the c172p's Yδa: 5.8e-16, rounding of the central differences), exactly 0: the estimators' relative
        perturbation step (book Sec. 4.10) is then the absolute one instead of 1e-6 × 5.8e-16."""
        ctx = self._ctx()[3]
        values = {n: float(ctx.truth[n]) for n in self.parameter_names()}
        return {n: 0.0 if abs(v) < TRUTH_ZERO else v for n, v in values.items()}

    def omega_n(self) -> float:
        want = MODEL_MODE[self._ctx()[2].surface]
        for m in self._ctx()[3].modes:
            if m.name == want:
                return float(m.omega_n)
        raise InputError(f"study {self.spec_path}: no predicted {want} mode to time the designs from")

    # ------------------------------------------------------------------ flying
    def _run_spec(self, u: np.ndarray, methods: Sequence[str], ideal: bool = False) -> tuple[Any, Any]:
        spec, mspec, _, ctx = self._ctx()
        u = np.asarray(u, float).reshape(len(u), -1)
        d = InputDesign("mc", "compare", self.dt, {ch: u[:, j] for j, ch in enumerate(self.input_names)})
        run_spec = dataclasses.replace(spec, models=(dataclasses.replace(mspec, maneuvers=("mc",),
                                                                         methods=tuple(methods)),))
        if ideal:
            run_spec = dataclasses.replace(run_spec, sensor_suite="ideal", turbulence_level="none",
                                           windspeed_20ft_mps=None)
        return run_spec, dataclasses.replace(ctx, designs={"mc": d}, timing={"mc": ctx.timing["mc"]})

    def _fly(self, u: np.ndarray, seed: Any, ideal: bool = False) -> Any:
        from toolkit.design.study_flight import fly

        run_spec, ctx = self._run_spec(u, ("oem",), ideal)
        return fly(run_spec, ctx, seed, self.settings)

    def _measured_names(self) -> tuple[str, ...]:
        return _measured_names(self.key)

    def response(self, u: np.ndarray) -> np.ndarray:
        """Noise-free output perturbations from trim (JSBSim, no turbulence), columns ``output_names``."""
        rec = self._fly(u, 0, ideal=True).true
        return np.column_stack([rec[n] - rec[n][0] for n in self.output_names])

    def crb(self, u: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        spec, _, _, ctx = self._ctx()
        trim = ctx.trims[spec.maneuvers[0].condition]
        true = self._fly(u, 0, ideal=True).true
        noisy_spec, _ = self._run_spec(u, ("oem",))
        noisy = stages.measure(noisy_spec, true, np.random.default_rng(0))
        # the noise-free measurement on the suite's own grid: the true channels, no delay, no noise
        clean_th = TimeHistory(noisy.time, {n: np.interp(noisy.time, true.time, true[n]) for n in noisy.names},
                               {n: noisy.units[n] for n in noisy.names}, noisy.meta)
        clean = FlightRecord("mc", true, clean_th, {}, clean_th)
        aligned = stages.align(noisy, stages.channel_delays(noisy_spec.sensor_suite))
        rec = FlightRecord("mc", true, noisy, {}, aligned)
        structure = self._structure(self._measured_names())
        rule = noisy_spec.estimation.input_rule
        ideal = structure.segment(clean, trim, rule)
        meas = structure.segment(rec, trim, rule)
        err = meas.z - ideal.z
        R = np.var(err, axis=0)
        if np.any(R <= 0):
            bad = [structure.model.outputs[i] for i in np.flatnonzero(R <= 0)]
            raise InputError(f"study suite '{noisy_spec.sensor_suite}' gives no noise on output(s) {', '.join(bad)}; "
                             f"their CRB is undefined")
        names = self.parameter_names()
        # free parameters at the truth, the structure's fixed ones where the estimators hold them (the prediction)
        held = {n: float(ctx.prediction.get(n, structure.defaults.get(n, 0.0))) for n in structure.model.parameters}
        if self.estimator == "linearised":
            held.update(self._linearised().held)
        theta = {**held, **self.truth()}
        M, sigma = cramer_rao(structure.model, [ideal], theta, R, free=names, step=CRB_STEP)
        return M, dict(zip(names, sigma.tolist(), strict=True))

    def warm(self, n_samples: int) -> None:
        """A process's one-time set-up of ``run`` done now: the structure (its measured channels: a 1 s flight) and
        numba's kernels for records of ``n_samples`` (``accel.jit.preload``). The Monte Carlo's workers call it when
        they start (``runner.prestart``); a run after it computes the same numbers."""
        from toolkit.estimation.accel import jit

        jit.preload(self._structure(self._measured_names()).model, n_samples)

    def run(self, u: np.ndarray, seed: np.random.SeedSequence, methods: Sequence[str]) -> dict[str, Any]:
        from toolkit.design.study_flight import comparison_priors, fly, identify
        from toolkit.errors import ToolkitError

        run_spec, ctx = self._run_spec(u, methods)
        try:
            rec = fly(run_spec, ctx, seed, self.settings)
        except ToolkitError as exc:
            return {m: {"error": f"{type(exc).__name__}: {exc}"} for m in methods}
        structure = comparison_priors(self._structure(rec.measured.names), ctx.prediction, self.truth(),
                                      self.prior_source, seed)
        lin = self._linearised(rec.measured.names) if self.estimator == "linearised" else None
        res = identify(run_spec, ctx, rec, methods, structure, None if lin is None else lin.model, self.estimation,
                       self.truth())
        out: dict[str, Any] = {}
        for m in methods:
            r = res[m]
            if isinstance(r, str):
                out[m] = {"error": f"{self.model} {m}: {r}"}
                continue
            out[m] = {"values": {n: float(v) for n, v, k in zip(r.names, r.values, r.kinds, strict=True) if k != "x0"},
                      "std": {n: float(v) for n, v, k in zip(r.names, r.std, r.kinds, strict=True) if k != "x0"},
                      "converged": bool(r.converged), "iterations": int(r.iterations), "warnings": 0,
                      "estimator": r.method + (" (numba passes)" if m == "fem" and self.kernel == "numba"
                                               and self.estimator == "nonlinear" else "")
                      + (f" ({self.fem_formulation})" if m == "fem" and self.fem_formulation else "")}
        return out


@functools.lru_cache(maxsize=8)
def _axis_maneuvers(key: StudyKey) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """(one estimation maneuver per surface, every estimation maneuver) of the model, in the spec's order."""
    spec = _load(key)
    mspec = next((m for m in spec.models if m.name == key.model), None)
    if mspec is None:
        raise InputError(f"{key.spec_path}: no [[models]] named '{key.model}' "
                         f"(models: {', '.join(m.name for m in spec.models)})")
    est = tuple(spec.maneuver(n) for n in mspec.maneuvers if spec.maneuver(n).use == "estimation")
    per_surface = {m.surface: m for m in reversed(est)}
    return tuple(per_surface[s] for s in dict.fromkeys(m.surface for m in est)), est


@functools.lru_cache(maxsize=8)
def _measured_names(key: StudyKey) -> tuple[str, ...]:
    """The channels the study's suite delivers (a 1 s flight with zero input, once per process)."""
    from toolkit.study import experiment as ex

    spec, _, base, ctx = _study(key)
    n = round(spec.sensor_rate_hz) + 1
    d = InputDesign("mc", "compare", 1.0 / spec.sensor_rate_hz, {SURFACE_CHANNEL[base.surface]: np.zeros(n)})
    one = dataclasses.replace(ctx, designs={"mc": d}, timing={"mc": ctx.timing["mc"]})
    return tuple(ex.fly(spec, one, 0)["mc"].measured.names)


@functools.lru_cache(maxsize=8)
def _structure(key: StudyKey, measured: tuple[str, ...]) -> Any:
    spec, mspec, _, ctx = _study(key)
    cond = spec.maneuvers[0].condition
    # the model's [models.priors] as the study applies them (experiment.identify); None keeps the structure's
    return catalog.build(mspec.structure, ctx.trims[cond], spec.scenario(cond), measured).with_priors(mspec.priors)


@functools.lru_cache(maxsize=8)
def _linearised(key: StudyKey, measured: tuple[str, ...], held_source: str) -> Any:
    """The structure linearised about the trim, its non-affine parameters held (``LINEARISED_HELD``)."""
    from toolkit.design.linearised import linearise

    spec, mspec, _, ctx = _study(key)
    trim = ctx.trims[spec.maneuvers[0].condition]
    structure = _structure(key, measured)
    m = structure.model
    if mspec.structure not in LINEARISED_HELD:
        raise InputError(f"plant.estimator 'linearised' does not know structure '{mspec.structure}'")
    source = ctx.truth if held_source == "truth" else ctx.prediction
    base = structure.start_values(ctx.prediction)
    theta = {n: float(source.get(n, base[n])) for n in m.parameters}
    if not all(s in trim.state for s in m.states if s not in ("pg", "rg")):
        raise InputError(f"plant.estimator 'linearised': the trim has no reference for state(s) of {m.name}")
    x_ref = [float(trim.state.get(s, 0.0)) for s in m.states]
    u_ref = [_input_reference(trim, n) for n in m.inputs]
    return linearise(m, x_ref, u_ref, theta, held=LINEARISED_HELD[mspec.structure])


def _input_reference(trim: Any, name: str) -> float:
    """The trim value of a model input as the structure sees it (absolute surface position, thrust, V, ...)."""
    if name in trim.controls:
        return float(trim.controls[name])
    if name in ("thrust", "thrust_trim"):  # thrust_trim: the engine model's T_ref (toolkit.study.engine)
        return float(trim.thrust_N)
    return float(trim.state.get(name, 0.0))
