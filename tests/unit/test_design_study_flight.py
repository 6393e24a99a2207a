"""Monte Carlo flights of the study plant (toolkit.design.study_flight) and its speed options: the same records as
the study at its own rate, JSBSim integrator choice, option checking, the linearised estimator; the vectorised
anti-alias filter against its reference recursion."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.sensors import lowpass, lowpass_reference

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "maneuvers" / "trainer.toml")
# lfilter (transposed direct form II) vs the direct-form-I loop: the same filter, rounding differs only
LOWPASS_RTOL = 1e-13
# Rotational rates by AB2 instead of Euler at 500 Hz: the α error against a 9600 Hz reference halves (measured
# 0.48); 0.7 leaves room without accepting "no effect".
AB2_ERROR_RATIO = 0.7


def test_lowpass_equals_its_reference_recursion() -> None:
    rng = np.random.default_rng(4)
    x = 17.9 + np.cumsum(rng.normal(size=5000)) * 0.01
    ref = lowpass_reference(x, 30.0, 500.0)
    np.testing.assert_allclose(lowpass(x, 30.0, 500.0), ref, rtol=LOWPASS_RTOL, atol=0.0)
    assert lowpass(np.array([]), 30.0, 500.0).size == 0


def _plant(**extra: object):
    from toolkit.design.study_plant import StudyPlant

    return StudyPlant.from_mapping({"type": "study", "spec": SPEC, "model": "longitudinal", **extra}, 0.01)


def _doublet(n: int = 601) -> np.ndarray:
    u = np.zeros((n, 1))
    u[100:125, 0], u[125:150, 0] = math.radians(3.0), -math.radians(3.0)
    return u


@pytest.mark.jsbsim
def test_fly_at_the_study_rate_is_the_studys_own_record() -> None:
    pytest.importorskip("jsbsim")
    from toolkit.design.runner import run_seed
    from toolkit.design.study_flight import FlightSettings, fly
    from toolkit.study import experiment as ex

    plant = _plant(turbulence="light")
    run_spec, ctx = plant._run_spec(_doublet(), ("fem",))
    a = fly(run_spec, ctx, run_seed(7, 2), FlightSettings())
    b = ex.fly(run_spec, ctx, run_seed(7, 2))["mc"]
    assert a.seeds == b.seeds
    for part in ("true", "measured", "aligned"):
        A, B = getattr(a, part), getattr(b, part)
        assert A.names == B.names and np.array_equal(A.time, B.time)
        assert all(np.array_equal(A[n], B[n]) for n in A.names), part
    assert a.true.meta["rate_hz"] == 4800.0


@pytest.mark.jsbsim
def test_jsbsim_integrator_option() -> None:
    pytest.importorskip("jsbsim")
    from toolkit.simulate import simulate, trim
    from toolkit.timehistory import TimeHistory

    tp = trim("trainer", 17.9, 100.0, parameters={"fcs/servo/enabled": 1.0})
    t = np.arange(401) * 0.01
    u = np.zeros(401)
    u[50:80], u[80:110] = 0.05, -0.05
    inp = TimeHistory(t, {"de": u}, {"de": "rad"}, {})
    ref = simulate(tp, inp, 4.0, rate_hz=9600.0, record_hz=100.0)
    euler = simulate(tp, inp, 4.0, rate_hz=500.0, record_hz=100.0)
    ab2 = simulate(tp, inp, 4.0, rate_hz=500.0, record_hz=100.0, integrators={"rate/rotational": "ab2"})
    err = [float(np.sqrt(np.mean((r["alpha"] - ref["alpha"]) ** 2))) for r in (euler, ab2)]
    assert err[1] < AB2_ERROR_RATIO * err[0], err
    assert ab2.meta["integrators"] == {"rate/rotational": "ab2"} and "integrators" not in euler.meta
    with pytest.raises(InputError, match="integrator kind 'rate/angular'"):
        simulate(tp, inp, 1.0, rate_hz=500.0, integrators={"rate/angular": "ab2"})
    with pytest.raises(InputError, match="integrator 'rk4' for rate/rotational"):
        simulate(tp, inp, 1.0, rate_hz=500.0, integrators={"rate/rotational": "rk4"})


@pytest.mark.jsbsim
def test_plant_options_are_checked() -> None:
    pytest.importorskip("jsbsim")
    with pytest.raises(InputError, match="estimator 'fast'"):
        _plant(estimator="fast")
    with pytest.raises(InputError, match="held 'guess'"):
        _plant(held="guess")
    with pytest.raises(InputError, match="integration_hz 450 must be a multiple of the sensor rate 100"):
        _plant(integration_hz=450)
    with pytest.raises(InputError, match="integrator 'rk4'"):
        _plant(integrators={"rate/rotational": "rk4"})
    with pytest.raises(InputError, match="unknown key"):
        _plant(integration_rate=500)
    with pytest.raises(InputError, match="oem_start 'prediction'"):
        _plant(oem_start="prediction")
    with pytest.raises(InputError, match="oem_iterations must be a positive integer"):
        _plant(oem_iterations=0)
    with pytest.raises(InputError, match="structure 'lon_gusty' is not one of"):
        _plant(structure="lon_gusty")
    with pytest.raises(InputError, match="other_axes 'level' is not one of"):
        _plant(other_axes="level")
    with pytest.raises(InputError, match="fem_formulation 'kalman' is not one of relaxation, exact, ekf"):
        _plant(fem_formulation="kalman")
    with pytest.raises(InputError, match="fem_formulation 'ekf' applies to the nonlinear numpy filter error only"):
        _plant(fem_formulation="ekf", estimator="linearised")
    assert _plant(fem_formulation="ekf").estimation.fem_formulation == "ekf"
    assert _plant().estimation.fem_formulation is None  # the structure's own
    # the overrides are checked by the spec's own rules, on the overridden document
    with pytest.raises(InputError, match=r"(?s)plant overrides \(structure = 'lat_gust'.*maneuver 'elevator_3211' "
                                         r"moves the elevator; a lat_gust model takes maneuvers on: aileron, rudder"):
        _plant(structure="lat_gust")
    with pytest.raises(InputError, match="other_axes = 'wings_level' holds the aileron and the rudder; maneuver "
                                         "'aileron_doublet' moves the aileron"):
        _plant(model="lateral", other_axes="wings_level")


@pytest.mark.jsbsim
def test_structure_and_other_axes_overrides() -> None:
    """The comparison varies the study's structure and the maneuver's other_axes without a copy of the spec: the
    rest of the spec (conditions, sensors, the model and maneuver entries) is the study's own."""
    pytest.importorskip("jsbsim")
    base, over = _plant(), _plant(structure="lon_nonlinear", other_axes="free")
    (spec0, m0, man0, _), (spec1, m1, man1, _) = base._ctx(), over._ctx()
    assert (m0.structure, man0.other_axes) == ("lon_gust", "wings_level")  # the shipped trainer spec
    assert (m1.structure, man1.other_axes) == ("lon_nonlinear", "free")
    assert dataclasses.replace(m1, structure=m0.structure) == m0
    assert dataclasses.replace(man1, other_axes=man0.other_axes) == man0
    assert spec1.sensor_suite == spec0.sensor_suite and spec1.conditions == spec0.conditions
    assert "zq" in base._structure(base._measured_names()).model.states
    assert "zq" not in over._structure(over._measured_names()).model.states


@pytest.mark.jsbsim
def test_sensor_suite_override() -> None:
    """The comparison can fly the study with another sensor suite (e.g. fti_white: the estimator's own measurement
    model); the key is the suite's name, checked by the spec's own rule with the spec file's line."""
    pytest.importorskip("jsbsim")
    assert _plant()._ctx()[0].sensor_suite == "fti"
    over = _plant(sensors="fti_white")
    assert over._ctx()[0].sensor_suite == "fti_white" and over.key != _plant().key
    with pytest.raises(InputError, match=r"trainer.toml:\d+: 'sensors.suite' = 'fti_whyte' is not allowed"):
        _plant(sensors="fti_whyte")
    with pytest.raises(InputError, match=r"plant\.sensors must be the name of a sensor suite"):
        _plant(sensors=3)


@pytest.mark.jsbsim
def test_airspeed_override() -> None:
    """The comparison can fly the study's condition at another airspeed (e.g. faster in moderate turbulence, for the
    stall margin): the trim, truth and prediction are those of the new speed, the rest of the spec is the study's."""
    pytest.importorskip("jsbsim")
    base, over = _plant(), _plant(airspeed_mps=22.0)
    (spec0, _, _, ctx0), (spec1, _, _, ctx1) = base._ctx(), over._ctx()
    assert spec0.conditions[0].airspeed_mps == pytest.approx(17.9) and spec1.conditions[0].airspeed_mps == 22.0
    assert dataclasses.replace(spec1.conditions[0], airspeed_mps=17.9) == spec0.conditions[0]
    assert over.key != base.key and spec1.maneuvers == spec0.maneuvers
    # the trim at the faster speed: less α (CL ∝ 1/V² at the same weight) — 3.1° → 1.2° for the trainer
    a0, a1 = base._trim().state["alpha"], over._trim().state["alpha"]
    assert a1 < a0 and over._trim().state["V"] == pytest.approx(22.0, abs=1e-6)
    assert ctx1.truth["CLalpha"] == pytest.approx(ctx0.truth["CLalpha"], rel=0.01)  # the same linear aerodynamics
    for bad in (-1.0, 0, "fast", True):
        with pytest.raises(InputError, match=r"plant\.airspeed_mps must be a positive number"):
            _plant(airspeed_mps=bad)


@pytest.mark.jsbsim
def test_linearised_estimator_runs_and_says_so() -> None:
    """The fast option: JSBSim at 500 Hz (AB2), the structure linearised about the trim, linear filter error; the
    run reports the estimator, the held α̇ derivatives are not estimated."""
    pytest.importorskip("jsbsim")
    from toolkit.design.runner import run_seed

    plant = _plant(turbulence="light", estimator="linearised", integration_hz=500,
                   integrators={"rate/rotational": "ab2"}, structure="lon_nonlinear", other_axes="free")
    names = plant.parameter_names()
    assert {"CLalpha", "Cmalpha", "Cmq", "Cmde"} <= set(names)
    assert not {"CLadot", "Cmadot", "CDalpha2"} & set(names)
    out = plant.run(_doublet(1001), run_seed(3, 0), ("fem", "oem"))
    assert out["fem"]["estimator"] == "fem-linear" and out["oem"]["estimator"] == "oem"
    # output error from the truth × 0.9 with at most 3 iterations: the contrast run stays short
    quick = dataclasses.replace(plant, oem_start="truth", oem_iterations=3).run(_doublet(1001), run_seed(3, 0),
                                                                                ("oem",))
    assert quick["oem"]["iterations"] <= 3
    for m in ("fem", "oem"):
        assert set(names) <= set(out[m]["values"]) and all(np.isfinite(v) for v in out[m]["values"].values())
    # the flight ran at the requested rate (no trace of the study's 4800 Hz)
    run_spec, ctx = plant._run_spec(_doublet(1001), ("fem",))
    from toolkit.design.study_flight import fly

    rec = fly(run_spec, ctx, run_seed(3, 0), plant.settings)
    assert rec.true.meta["rate_hz"] == 500.0 and rec.true.meta["integrators"] == {"rate/rotational": "ab2"}


@pytest.mark.jsbsim
def test_content_digest_follows_the_spec_file(tmp_path: Path) -> None:
    """A finished Monte Carlo run is reused only under the same spec and aircraft files (the run parameters carry
    the study plant's content digest): an edited spec gives another digest, an untouched one the same."""
    pytest.importorskip("jsbsim")
    from toolkit.design.study_plant import StudyPlant

    copy = tmp_path / "trainer.toml"
    copy.write_text(Path(SPEC).read_text())
    plant = StudyPlant.from_mapping({"type": "study", "spec": str(copy), "model": "longitudinal"}, 0.01)
    first = plant.content_digest()
    assert plant.content_digest() == first and len(first) == 64
    copy.write_text(Path(SPEC).read_text() + "\n# edited\n")
    assert plant.content_digest() != first
    # the sensor suite's file is read too: the same spec with another suite is another digest
    other = StudyPlant.from_mapping({"type": "study", "spec": str(copy), "model": "longitudinal",
                                     "sensors": "fti_white"}, 0.01)
    assert other.content_digest() != plant.content_digest()


@pytest.mark.jsbsim
def test_the_plants_structure_carries_the_specs_priors(tmp_path: Path) -> None:
    """A Monte Carlo run is a study run: the structure carries the model's [models.priors] as experiment.identify
    applies them, and a structure override must know every prior's parameter."""
    pytest.importorskip("jsbsim")
    from toolkit.design.study_plant import StudyPlant

    text = Path(SPEC).read_text()
    line = 'Cmadot = { source = "prediction", rel_std = 0.3 }'
    text = text.replace(line, line + '\nCmq = { source = "prediction", rel_std = 0.2 }')
    copy = tmp_path / "trainer.toml"
    copy.write_text(text)
    plant = StudyPlant.from_mapping({"type": "study", "spec": str(copy), "model": "longitudinal"}, 0.01)
    structure = plant._structure(plant._measured_names())
    assert {"CLq", "CLadot", "Cmadot", "Cmq"} <= set(structure.prior_values(plant._ctx()[3].prediction))
    lat = text.replace('structure = "lat_gust"', 'structure = "lat_linear"').replace(
        "priors = {}", 'priors = { by_pdot = { source = "value", value = 0.0, std = 0.01 } }')
    copy.write_text(lat)
    with pytest.raises(InputError, match=r"prior on 'by_pdot': not a parameter of a lat_gust model"):
        StudyPlant.from_mapping({"type": "study", "spec": str(copy), "model": "lateral", "structure": "lat_gust"},
                                0.01)


@pytest.mark.jsbsim
def test_comparison_priors_prediction_none_and_truth_draws() -> None:
    """A comparison run's a priori information: the study's (prediction), none, or the study's σ about the truth
    with one draw per run from a stream of its own (docs/inputs.md, "The trainer's longitudinal biases")."""
    pytest.importorskip("jsbsim")
    from toolkit.design.runner import run_seed
    from toolkit.design.study_flight import comparison_priors

    plant = _plant()
    structure = plant._structure(plant._measured_names())
    prediction, truth = plant._ctx()[3].prediction, plant.truth()
    study = structure.prior_values(prediction)
    assert set(study) == {"CLq", "CLadot", "Cmadot"}
    assert comparison_priors(structure, prediction, truth, "prediction", run_seed(1, 0)) is structure
    assert comparison_priors(structure, prediction, truth, "none", run_seed(1, 0)).prior_values(prediction) == {}
    with pytest.raises(InputError, match="priors 'datcom' is not one of prediction, truth, none"):
        comparison_priors(structure, prediction, truth, "datcom", run_seed(1, 0))
    seed = run_seed(1, 0)
    first = comparison_priors(structure, prediction, truth, "truth", seed).prior_values(prediction)
    seed.spawn(3)  # the flight's children do not move the draw
    assert comparison_priors(structure, prediction, truth, "truth", seed).prior_values(prediction) == first
    assert comparison_priors(structure, prediction, truth, "truth", run_seed(1, 1)).prior_values(prediction) != first
    draws = {n: [] for n in study}
    for k in range(400):
        got = comparison_priors(structure, prediction, truth, "truth", run_seed(1, k)).prior_values(prediction)
        for n, (v, sd) in got.items():
            assert sd == study[n][1]  # the study's σ, resolved at the prediction
            draws[n].append((v - truth[n]) / sd)
    for n, z in draws.items():  # N(0, 1) about the truth: mean within 4 standard errors, sd within 15 %
        assert abs(np.mean(z)) < 4.0 / math.sqrt(len(z)) and abs(np.std(z) - 1.0) < 0.15, n


@pytest.mark.jsbsim
def test_plant_priors_follow_the_start_and_are_stated() -> None:
    pytest.importorskip("jsbsim")
    assert _plant().prior_source == "prediction"  # the study's procedure, start values and priors alike
    truth = _plant(start="truth")
    assert truth.prior_source == "truth"
    assert "drawn per run about the simulator truth" in truth.describe()["priors"]
    assert _plant(start="truth", priors="prediction").describe()["priors"].startswith("the study's: CLq σ 1.63")
    assert _plant(priors="none").describe()["priors"].startswith("none: the model's priors")
    assert _plant().describe()["input_rule"] == "cubic"  # the study's inputs between samples, on every output
    with pytest.raises(InputError, match=r"plant\.priors 'datcom' is not one of prediction, truth, none"):
        _plant(priors="datcom")
