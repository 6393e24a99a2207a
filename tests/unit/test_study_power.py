"""Power-effect structures (issue 19): the propeller facts read from the JSBSim model, the actuator-disk slipstream,
the trim footing of lon_slipstream/lon_power, the model-structure check's statistics and the spec's candidates."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from toolkit.errors import InputError, SpecError
from toolkit.estimation import unpack
from toolkit.study import catalog, stages
from toolkit.study.lon_gust import LON_GUST_BIASES
from toolkit.study.propulsion import model_mass_kg, propellers, slipstream_dynamic_pressure
from toolkit.study.spec import load_study_spec, validate_text
from toolkit.study.structure_check import WHITE_BAND_Z, neg2_log_likelihood, whiteness_outside

ROOT = Path(__file__).resolve().parents[2]
C172P = ROOT / "maneuvers" / "c172p.toml"
# central-difference step in δe [rad] for the trim derivative of the model's q̇ (the model is smooth in δe)
DE_STEP = 1e-5
# relative agreement of a central difference with the analytic slope (truncation ~ step², rounding ~ 1e-16/step)
SLOPE_REL_TOL = 1e-6


def test_slipstream_is_the_actuator_disk_momentum_result() -> None:
    rho, u, area = 1.1, 50.0, 2.85
    for thrust in (0.0, 300.0, 950.0, 3000.0):
        # momentum theory: T = 2ρA·w·(u + w), far wake speed u + 2w
        w = 0.5 * (-u + math.sqrt(u * u + 2.0 * thrust / (rho * area)))
        assert math.isclose(2.0 * rho * area * w * (u + w), thrust, rel_tol=1e-12, abs_tol=1e-9)
        assert math.isclose(slipstream_dynamic_pressure(0.5 * rho * u * u, thrust, area), 0.5 * rho * (u + 2 * w) ** 2,
                            rel_tol=1e-12)


def test_propellers_of_the_models() -> None:
    (prop,) = propellers("c172p")
    assert prop.file == "prop_75in2f" and math.isclose(prop.diameter_m, 75 * 0.0254)
    assert 0.0 < prop.below_cg_m < 0.5  # the c172p's engine sits below its c.g.
    assert propellers("trainer") == ()  # a direct thruster has no disk


@pytest.mark.jsbsim
def test_loaded_mass_is_the_trims_and_the_elevator_slope_at_trim_is_cmde() -> None:
    spec = load_study_spec(C172P)
    trim = stages.trim(spec.aircraft, spec.conditions[0])
    assert math.isclose(model_mass_kg("c172p"), trim.mass_kg, rel_tol=1e-6)
    for name in ("lon_slipstream", "lon_power"):
        st = catalog.build(name, trim, spec.scenario())
        assert "zT" in st.fixed  # the model's c.g. is the flown one: zT known
        m = st.model
        th = np.array([st.start_values({"Cmde": -1.3, "CLde": 0.0, "Cmalpha2": 0.0})[n] for n in m.parameters])
        x = np.array([trim.state["V"], trim.state["alpha"], trim.state["theta"], 0.0])

        def qdot(de: float, th: np.ndarray = th, m: object = m, x: np.ndarray = x) -> float:
            u = np.array([de, trim.thrust_N])
            return float(unpack(m.f(0.0, x, u, th))[3])  # type: ignore[attr-defined]

        de0 = trim.controls["de"]
        slope = (qdot(de0 + DE_STEP) - qdot(de0 - DE_STEP)) / (2 * DE_STEP)
        g = trim.geometry
        qsc = 0.5 * trim.rho_kgm3 * trim.state["V"] ** 2 * g["S_m2"] * g["cbar_m"]
        expected = qsc / trim.inertia_kgm2["Iyy"] * -1.3
        # ∂q̇/∂δe at trim is q̄Sc̄·Cmδe/Iyy: σ/σ0 = 1 there, the truth's footing (CLδe = 0: no α̇ through δe)
        assert math.isclose(slope, expected, rel_tol=SLOPE_REL_TOL)


@pytest.mark.jsbsim
def test_slipstream_structure_needs_a_propeller() -> None:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    trim = stages.trim(spec.aircraft, spec.conditions[0])
    with pytest.raises(InputError, match="needs a propeller in the model of 'trainer'"):
        catalog.build("lon_slipstream", trim, spec.scenario())


def test_likelihood_and_whiteness_statistics() -> None:
    rng = np.random.default_rng(19)
    n = 20000
    R = np.array([[0.04, 0.01], [0.01, 0.09]])
    e = rng.multivariate_normal([0.0, 0.0], R, size=n)
    # −2 Σ ln N(e_k; 0, R̂) summed sample by sample, R̂ the residuals' own covariance: the formula's value
    r_hat = e.T @ e / n
    direct = -2.0 * float(np.sum(multivariate_normal(mean=[0.0, 0.0], cov=r_hat).logpdf(e)))
    assert math.isclose(neg2_log_likelihood(e), direct, rel_tol=1e-9)
    assert whiteness_outside(e) <= 0.2  # white: about 5 % of lags outside ±1.96/√N
    ar = np.zeros((n, 1))
    for k in range(1, n):
        ar[k] = 0.9 * ar[k - 1] + rng.normal()
    assert whiteness_outside(ar) == 1.0
    assert WHITE_BAND_Z == 1.96


def test_spec_candidates_are_checked_and_keep_the_hash_when_empty() -> None:
    text = C172P.read_text(encoding="utf-8")
    base = validate_text(text, C172P)
    assert base.models[0].candidates == ("lon_slipstream", "lon_power", "lon_gust", "lon_gust_power",
                                         "lon_gust6_power")
    line = 'candidates = ["lon_slipstream", "lon_power", "lon_gust", "lon_gust_power", "lon_gust6_power"]'
    lat = text.replace(line, 'candidates = ["lat_gust"]')
    with pytest.raises(SpecError, match=r"c172p.toml:\d+: candidate 'lat_gust' models the lateral axis"):
        validate_text(lat, C172P)
    none = text.replace(line, "")
    empty = text.replace(line, "candidates = []")
    assert validate_text(none, C172P).sha256 == validate_text(empty, C172P).sha256 != base.sha256


@pytest.mark.jsbsim
def test_lon_drag_is_lon_nonlinear_with_the_elevators_drag_only() -> None:
    """lon_drag adds CDδe·δe to CD and nothing else: the same pitch and lift as lon_nonlinear, V̇ lower by
    (S/m)·q̄·CDδe·δe (δe the surface position, trim included)."""
    spec = load_study_spec(C172P)
    trim = stages.trim(spec.aircraft, spec.conditions[0])
    plain = catalog.build("lon_nonlinear", trim, spec.scenario()).model
    drag = catalog.build("lon_drag", trim, spec.scenario()).model
    assert drag.parameters == (*plain.parameters, "CDde")
    th = np.array([0.03, 0.2, 1.0, 0.3, 5.0, 4.0, 1.7, 0.4, 0.02, -1.9, -12.0, -7.0, -1.3])
    cdde = 0.06
    x = np.array([trim.state["V"], trim.state["alpha"], trim.state["theta"], 0.01])
    u = np.array([trim.controls["de"] + 0.01, trim.thrust_N])
    f0, f1 = unpack(plain.f(0.0, x, u, th)), unpack(drag.f(0.0, x, u, np.append(th, cdde)))
    qbar = 0.5 * trim.rho_kgm3 * x[0] ** 2
    dv = -trim.geometry["S_m2"] / trim.mass_kg * qbar * cdde * u[0]
    assert math.isclose(float(f1[0] - f0[0]), dv, rel_tol=1e-9)
    for i in (1, 2, 3):  # α̇, θ̇, q̇: the drag does not enter them
        assert float(f1[i]) == pytest.approx(float(f0[i]), rel=1e-12, abs=1e-15)



@pytest.mark.jsbsim
def test_sideslip_drag_adds_to_cd_only() -> None:
    """lon_gust6_power_beta is lon_gust6_power with CDβ2·β² in CD: the x-force lower by (S/m)·q̄·CDβ2·β²·cosα in
    body axes (the drag along the air velocity, no gusts), z by ·sinα, and the other rates through α̇ only."""
    spec = load_study_spec(C172P)  # light turbulence: the gust states are carried
    trim = stages.trim(spec.aircraft, spec.conditions[0])
    base = catalog.build("lon_gust6_power", trim, spec.scenario())
    side = catalog.build("lon_gust6_power_beta", trim, spec.scenario())
    n_der = len(base.model.parameters) - len(LON_GUST_BIASES)  # the output biases follow the derivatives
    assert side.model.parameters == (*base.model.parameters[:n_der], "CDbeta2", *LON_GUST_BIASES)
    assert side.model.states == base.model.states
    th = np.array([base.start_values({"Cmde": -1.3, "CLde": 0.0, "CLadot": 0.0})[n] for n in base.model.parameters])
    cdb2 = 0.8
    v0, a0 = trim.state["V"], trim.state["alpha"]
    x = np.zeros(len(base.model.states))
    x[:4] = (v0 * math.cos(a0), v0 * math.sin(a0), trim.state["theta"], 0.0)
    g = trim.geometry
    for beta in (0.0, 0.02, -0.03):
        u = np.array([trim.controls["de"], trim.thrust_N, 0.0, 0.0, 0.0, 0.0, beta])
        f0 = unpack(base.model.f(0.0, x, u, th))
        f1 = unpack(side.model.f(0.0, x, u, np.insert(th, n_der, cdb2)))
        V = v0 * math.sqrt(1.0 + math.tan(beta) ** 2)
        dcd = g["S_m2"] / trim.mass_kg * 0.5 * trim.rho_kgm3 * V * V * cdb2 * beta * beta
        assert float(f1[0] - f0[0]) == pytest.approx(-dcd * math.cos(a0), rel=1e-9, abs=1e-14)
        assert float(f1[1] - f0[1]) == pytest.approx(-dcd * math.sin(a0), rel=1e-9, abs=1e-14)
        for i in (2, *range(4, len(f0))):
            assert float(f1[i]) == pytest.approx(float(f0[i]), rel=1e-12, abs=1e-15)
