"""Noise-free structural consistency of the study's model structures with the simulator truth (issue 6, acc. 2).

No turbulence, ideal sensors (every true channel on the record grid), output error: what remains between the
estimate and the simulator truth is model-structure or truth-definition mismatch, integration error of the
simulator and the estimator's own discretisation — no noise. If structure and truth agree the primary
derivatives must come out within a small fraction of a percent (docs/study.md, "Model structures and truth").
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from toolkit.study import experiment
from toolkit.study.spec import load_study_spec

pytestmark = pytest.mark.jsbsim
ROOT = Path(__file__).resolve().parents[2]
# Largest relative error of a primary derivative on noise-free data. Measured: Lp +0.11 %, Lδa +0.10 %, Nδr
# +0.02 %, Nv +0.02 %, CLα +0.20 %, Cmα +0.23 %, Cmq +0.03 %, Cmδe −0.02 %. What is left: the simulator's Euler
# integration of the body rates at 4800 Hz (|λ|Δt/2 = 0.1 % for the roll mode), the estimator's RK4 on the 100 Hz
# grid, CLq/CLα̇ traded against CLα. Before the fixes of docs/study.md the errors were 0.4-1.7 % (Euler at
# 480 Hz, shifted continuous inputs, held surfaces, missing CDα², inertia coupling, V·sin β for V·β).
REL_TOL = 0.005


@pytest.fixture(scope="module")
def fits() -> dict:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    spec = dataclasses.replace(spec, sensor_suite="ideal", turbulence_level="none", windspeed_20ft_mps=None)
    ctx = experiment.prepare(spec)
    res = experiment.run_experiment(spec, spec.seed, context=ctx, methods=("oem",))
    return {"spec": spec, "truth": ctx.truth, "fits": {f.model: f for f in res.fits}}


@pytest.mark.parametrize("model", ["longitudinal", "lateral"])
def test_noise_free_estimate_equals_truth(fits: dict, model: str) -> None:
    spec, truth = fits["spec"], fits["truth"]
    fit = fits["fits"][model]
    assert fit.converged, fit.reason
    primary = next(m for m in spec.models if m.name == model).primary
    values = dict(zip(fit.names, fit.values, strict=True))
    errors = {n: (values[n] - truth[n]) / abs(truth[n]) for n in primary}
    off = {n: f"{100 * e:+.3f} %" for n, e in errors.items() if abs(e) > REL_TOL}
    assert not off, f"{model}: noise-free primary derivatives off the truth by more than {100 * REL_TOL} %: {off}"


def test_inertia_coupling_solves_the_euler_moment_equations() -> None:
    """Analytic: with L = N = 0 the coefficients reproduce ṗ, ṙ of Euler's equations solved by hand."""
    from toolkit.study.blocks import inertia_coupling

    ixx, iyy, izz, ixz = 0.3, 0.5, 0.7, 0.05
    cpq, cqr, dpq, dqr = inertia_coupling({"Ixx": ixx, "Iyy": iyy, "Izz": izz, "Ixz": ixz})
    p, q, r = 0.4, -0.3, 0.2
    pdot, rdot = cpq * p * q + cqr * q * r, dpq * p * q + dqr * q * r
    # Ixx ṗ − Ixz ṙ = (Iyy − Izz) q r + Ixz p q;  Izz ṙ − Ixz ṗ = (Ixx − Iyy) p q − Ixz q r
    assert ixx * pdot - ixz * rdot == pytest.approx((iyy - izz) * q * r + ixz * p * q, rel=1e-12)
    assert izz * rdot - ixz * pdot == pytest.approx((ixx - iyy) * p * q - ixz * q * r, rel=1e-12)


@pytest.mark.parametrize(("aircraft_hz", "sensor_hz"), [(480.0, 100.0), (120.0, 50.0), (480.0, 120.0)])
def test_integration_and_record_rates_contain_the_sensor_grid(aircraft_hz: float, sensor_hz: float) -> None:
    """Designed steps (on the sensor grid) fall on integration steps; the sensor grid falls on record samples."""
    from toolkit.study.stages import MAX_RECORD_HZ, STUDY_MIN_RATE_HZ, integration_rate, record_rate

    rate = integration_rate(aircraft_hz, sensor_hz)
    rec = record_rate(rate, sensor_hz)
    assert rate >= STUDY_MIN_RATE_HZ and rate / sensor_hz == pytest.approx(round(rate / sensor_hz), abs=1e-12)
    assert rate / rec == pytest.approx(round(rate / rec), abs=1e-12)
    assert rec / sensor_hz == pytest.approx(round(rec / sensor_hz), abs=1e-12)
    assert rec <= max(MAX_RECORD_HZ, sensor_hz)
