"""A priori weighting (issue 8, acceptance 3): σ→∞ is the unconstrained estimate, σ→0 the prior, an
unexcited parameter becomes identifiable with a prior; the scalar case against its closed form."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.errors import IdentifiabilityError, SpecError
from toolkit.estimation import (
    FEMOptions,
    Maneuver,
    Model,
    OEMOptions,
    build_problem,
    filter_error,
    filter_error_linear,
    linear_model,
    output_error,
    pack,
    unpack,
)
from toolkit.estimation.problem import with_priors
from toolkit.estimation.simulate import simulate_outputs

TOL_UNCONSTRAINED = 1e-9  # acceptance 3: σ → ∞ equals the unconstrained estimate to 1e-9 relative
SIGMA_HUGE = 1e8  # prior σ [unit of the parameter]: weight 1e-16 against data information of order 1e2-1e6
SIGMA_TINY = 1e-9  # prior σ: weight 1e18, the prior dominates every data term by > 1e10
TOL_AT_PRIOR = 1e-6  # |θ̂ − θp| / |θp| with SIGMA_TINY: the data can pull by at most ~σ·√(M_data/w) ≪ 1e-6
TOL_MAP = 1e-4  # scalar linear case: |θ̂ − θ_MAP| in σ_post units; the R-θ relaxation converges linearly and is
# run to |ΔJ/J| < TIGHT (with the default 1e-4 it stops about 1e-2 σ short of the fixed point)
TIGHT = 1e-13

TRUTH = {"Zw": -1.2, "Mw": -0.05, "Mq": -2.0, "Zde": -5.0, "Zdx": 0.0, "Mde": -8.0, "Mdx": 0.5}


def _model() -> Model:
    """Short period with a second input dx that is never excited in the test data (Mdx unidentifiable)."""
    spec = {"A": {"w": ["Zw", 30.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde", "Zdx"], "q": ["Mde", "Mdx"]},
            "C": {"az": ["Zw", 0], "w": [1, 0], "q": [0, 1]}, "D": {"az": ["Zde", "Zdx"]}}
    return linear_model("sp", ["w", "q"], ["de", "dx"], ["az", "w", "q"], spec)


@pytest.fixture(scope="module")
def data() -> tuple[Model, Maneuver]:
    model = _model()
    dt = 0.02
    t = np.arange(500) * dt
    de = 0.05 * (((t > 1) & (t < 2)).astype(float) - ((t > 2) & (t < 3)).astype(float))
    u = np.column_stack([de, np.zeros_like(t)])  # dx never moves
    th = np.array([TRUTH[n] for n in model.parameters])
    y = simulate_outputs(model, t, u, np.zeros((1, 2)), th[None])[0]
    rng = np.random.default_rng(20261213)
    z = y + rng.normal(size=y.shape) * np.array([0.05, 0.02, 0.002])
    return model, Maneuver("m", t, u, z, [0.0, 0.0])


def _table(mdx_free: bool) -> dict:
    out = {n: {"start": 0.8 * v} for n, v in TRUTH.items()}
    out["Zdx"] = {"start": 0.0, "free": False}
    out["Mdx"] = {"start": 0.01, "free": mdx_free}
    return out


NOISE = {"w": {"start": 0.01, "free": False}, "q": {"start": 0.001, "free": False}}


def _estimate(method: str, problem):
    if method == "oem":
        return output_error(problem)
    if method == "fem-linear":
        return filter_error_linear(problem, FEMOptions())
    return filter_error(problem, FEMOptions())


@pytest.mark.parametrize("method", ["oem", "fem", "fem-linear"])
def test_infinite_sigma_equals_unconstrained(data, method: str) -> None:
    model, man = data
    noise = None if method == "oem" else NOISE
    free = build_problem(model, [man], _table(False), process_noise=noise)
    ref = _estimate(method, free)
    pri = _estimate(method, with_priors(free, {n: (0.5 * v, SIGMA_HUGE) for n, v in TRUTH.items() if n not in
                                               ("Zdx", "Mdx")}))
    assert pri.prior_names  # the prior really was applied (finite σ)
    np.testing.assert_allclose(pri.values, ref.values, rtol=TOL_UNCONSTRAINED, atol=0)
    f = ref.free
    np.testing.assert_allclose(pri.std[f], ref.std[f], rtol=TOL_UNCONSTRAINED, atol=0)
    assert pri.iterations == ref.iterations


@pytest.mark.parametrize("method", ["oem", "fem-linear"])
def test_zero_sigma_equals_the_prior(data, method: str) -> None:
    model, man = data
    noise = None if method == "oem" else NOISE
    prior = -1.5  # Mq away from the data's value (about −2.0) and from the start (−1.6)
    res = _estimate(method, build_problem(model, [man], _table(False), process_noise=noise,
                                          priors={"Mq": (prior, SIGMA_TINY)}))
    assert res.converged, res.stop_reason
    assert res.value("Mq") == pytest.approx(prior, rel=TOL_AT_PRIOR)
    assert res.sigma("Mq") <= SIGMA_TINY
    assert res.value("Mq") != pytest.approx(TRUTH["Mq"], rel=0.1)


@pytest.mark.parametrize("method", ["oem", "fem"])
def test_unexcited_parameter_becomes_identifiable_with_a_prior(data, method: str) -> None:
    model, man = data
    noise = None if method == "oem" else NOISE
    problem = build_problem(model, [man], _table(True), process_noise=noise)
    with pytest.raises(IdentifiabilityError, match="Mdx"):
        _estimate(method, problem)
    prior_std = 0.2
    res = _estimate(method, with_priors(problem, {"Mdx": (0.3, prior_std)}))
    assert np.isfinite(res.sigma("Mdx"))
    assert res.sigma("Mdx") <= prior_std
    (row,) = res.prior_table()
    assert row["name"] == "Mdx" and row["std_ratio"] <= 1.0
    d = res.to_dict()
    assert d["parameters"]["Mdx"]["prior_std"] == prior_std and d["priors"][0]["name"] == "Mdx"


def _gain_model() -> Model:
    def f(t, x, u, th):
        return np.zeros_like(x)

    def g(t, x, u, th):
        (uu,), (k,) = unpack(u), unpack(th)
        return pack(k * uu + 0.0 * x[..., 0])

    return Model("gain", ("x",), ("u",), ("y",), ("k",), f, g)


def test_scalar_posterior_is_the_closed_form() -> None:
    """y = k u + v: with R at its estimate R̂ the a priori weighted estimate is the precision-weighted mean
    θ̂ = (θ_LS·Md + θp·wp)/(Md + wp), Md = Σu²/R̂, wp = 1/σp², and σ_post² = 1/(Md + wp) (analytic)."""
    rng = np.random.default_rng(7)
    t = np.arange(200) * 0.05
    u = np.sin(1.3 * t)[:, None]
    z = 2.0 * u + 0.4 * rng.normal(size=u.shape)
    man = Maneuver("m", t, u, z, [0.0])
    prior, sp = 1.5, 0.05
    res = output_error(build_problem(_gain_model(), [man], {"k": {"start": 1.0, "prior": prior, "prior_std": sp}}),
                       OEMOptions(tolerance=TIGHT, max_iterations=200))
    assert res.converged, res.stop_reason
    md = float(np.sum(u**2)) / res.R[0]
    wp = 1.0 / sp**2
    k_ls = float(np.sum(u * z) / np.sum(u**2))
    k_map = (k_ls * md + prior * wp) / (md + wp)
    s_post = 1.0 / np.sqrt(md + wp)
    assert abs(res.value("k") - k_map) < TOL_MAP * s_post
    assert res.sigma("k") == pytest.approx(s_post, rel=1e-6)  # M assembled from exact sensitivities of y = k u
    assert min(k_ls, prior) < res.value("k") < max(k_ls, prior)


def test_prior_keys_in_a_parameter_table() -> None:
    t = np.arange(10) * 0.1
    man = Maneuver("m", t, t[:, None], t[:, None], [0.0])
    p = build_problem(_gain_model(), [man], {"k": {"prior": 0.08, "prior_std": 0.05}})
    assert p.values[0] == 0.08  # no start value: starts at the prior
    assert p.parameters[0].prior == 0.08 and p.parameters[0].prior_std == 0.05
    with pytest.raises(SpecError, match="prior_std"):
        build_problem(_gain_model(), [man], {"k": {"start": 1.0, "prior": 0.08, "prior_std": -1.0}})
    with pytest.raises(SpecError, match="needs both"):
        build_problem(_gain_model(), [man], {"k": {"start": 1.0, "prior": 0.08}})
    with pytest.raises(SpecError, match="not a parameter"):
        build_problem(_gain_model(), [man], {"k": 1.0}, priors={"Clr": (0.1, 0.1)})


def test_design_bound_with_a_prior(data) -> None:
    """cramer_rao(..., prior_std): M_post = M + diag(1/σp²); an unexcited parameter's bound is its prior σ."""
    from toolkit.estimation import cramer_rao, input_maneuver

    model, man = data
    inp = input_maneuver("m", man.time, man.u, man.x0, model.ny)
    R = [0.05**2, 0.02**2, 0.002**2]
    names = ["Zw", "Mw", "Mq", "Zde", "Mde"]
    M0, s0 = cramer_rao(model, [inp], TRUTH, R, free=names)
    M1, s1 = cramer_rao(model, [inp], TRUTH, R, free=names, prior_std={"Mq": 0.01})
    np.testing.assert_allclose(M1 - M0, np.diag([0, 0, 1e4, 0, 0]), atol=1e-9 * np.abs(M0).max())
    assert s1[2] < min(s0[2], 0.01)
    with pytest.raises(IdentifiabilityError, match="Mdx"):
        cramer_rao(model, [inp], TRUTH, R, free=[*names, "Mdx"])
    _, s2 = cramer_rao(model, [inp], TRUTH, R, free=[*names, "Mdx"], prior_std={"Mdx": 0.2})
    assert s2[-1] == pytest.approx(0.2, rel=1e-9)  # no information from the data: the prior σ


def test_priors_from_a_prediction_table() -> None:
    from toolkit.estimation import priors_from

    pred = {"Cmq": -12.0, "Cmadot": -4.0, "CLq": 0.0, "Cnr": float("nan")}
    got = priors_from(pred, ["Cmq", "Cmadot", "CLq", "Cnr", "Clp"], {"Cmq": 0.3, "Cmadot": 1.0, "CLq": 0.3})
    assert got == {"Cmq": (-12.0, pytest.approx(3.6)), "Cmadot": (-4.0, 4.0)}  # CLq: σ 0 -> no prior
    assert priors_from(pred, ["CLq"], 0.3, floor=0.5) == {"CLq": (0.0, 0.5)}


# ---------------------------------------------------------------------------------------------- equation error
def test_equation_error_infinite_sigma_equals_unconstrained(data) -> None:
    """Augmented least squares: a prior of σ → ∞ adds rows of weight 1e-16, the estimate is the plain one."""
    from toolkit.estimation import equation_error

    model, man = data
    free = build_problem(model, [man], _table(False))
    ref = equation_error(free)
    pri = equation_error(with_priors(free, {n: (0.5 * v, SIGMA_HUGE) for n, v in TRUTH.items() if n not in
                                            ("Zdx", "Mdx")}))
    assert pri.prior_names and not ref.prior_names
    np.testing.assert_allclose(pri.values, ref.values, rtol=TOL_UNCONSTRAINED, atol=0)
    f = ref.free
    np.testing.assert_allclose(pri.std[f], ref.std[f], rtol=TOL_UNCONSTRAINED, atol=0)
    assert pri.iterations == ref.iterations


def test_equation_error_zero_sigma_equals_the_prior(data) -> None:
    from toolkit.estimation import equation_error

    model, man = data
    prior = -1.5
    ref = equation_error(build_problem(model, [man], _table(False)))
    res = equation_error(build_problem(model, [man], _table(False), priors={"Mq": (prior, SIGMA_TINY)}))
    assert res.converged, res.stop_reason
    assert res.value("Mq") == pytest.approx(prior, rel=TOL_AT_PRIOR)
    assert res.sigma("Mq") <= SIGMA_TINY
    assert ref.value("Mq") != pytest.approx(prior, rel=0.1)  # the data alone say otherwise
    # the other parameters re-fit around the pinned Mq: Mw, Mde move, Zw (w equation only) does not
    assert res.value("Zw") == pytest.approx(ref.value("Zw"), rel=1e-9)
    assert res.value("Mde") != pytest.approx(ref.value("Mde"), rel=1e-3)


def test_equation_error_prior_on_an_unexcited_parameter(data) -> None:
    """Mdx enters no equation (dx never moves): dropped without a prior, estimated at it with σ = σp with one."""
    from toolkit.estimation import equation_error

    model, man = data
    problem = build_problem(model, [man], _table(True))
    plain = equation_error(problem)
    assert "not estimated (enter no equation): Mdx" in plain.stop_reason and not plain.free[plain.names.index("Mdx")]
    prior_std = 0.2
    res = equation_error(with_priors(problem, {"Mdx": (0.3, prior_std)}))
    assert "Mdx" not in res.stop_reason
    assert res.value("Mdx") == pytest.approx(0.3, rel=1e-12)
    assert res.sigma("Mdx") == pytest.approx(prior_std, rel=1e-9)  # the data add nothing: posterior σ = prior σ
    (row,) = res.prior_table()
    assert row["std_ratio"] == pytest.approx(1.0, rel=1e-9)
    for n in ("Zw", "Mw", "Mq", "Zde", "Mde"):  # the rest is the plain estimate
        assert res.value(n) == pytest.approx(plain.value(n), rel=1e-9), n
