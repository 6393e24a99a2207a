"""The filter error with the measurement noise estimated (``FEMOptions.formulation = "exact"``, ``fem_exact``).

Analytic solutions: the gain and innovation covariance of the scalar random walk (Anderson & Moore 1979, Optimal
Filtering, Sect. 4.4) and of a random stable system against the Riccati recursion run to its fixed point; the
scoring gradient against central differences of the likelihood. Truth recovery within 3σ of the CRB and a Monte
Carlo whose scatter matches the CRB, on data made by the model with a process noise that dominates the outputs.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import scipy.linalg

from toolkit.errors import InputError, ToolkitWarning
from toolkit.estimation import FEMOptions, Maneuver, build_problem, filter_error, linear_model
from toolkit.estimation.fem_exact import ExactFilterError, exact_gains, exact_pass
from toolkit.estimation.simulate import filter_pass

TOL_ANALYTIC = 1e-9  # closed form against scipy's DARE (rounding of a 1×1 solve)
TOL_RECURSION = 1e-8  # the recursion is run until it changes by less than 1e-13; DARE to rounding
# forward-difference sensitivities (relative step 1e-4) against central differences of the likelihood: agreement to
# O(step) (measured 4e-3 of the smallest entry alone, 4e-5 of the others)
TOL_GRADIENT = 2e-3

SP_TRUE = {"Zw": -1.2, "Mw": -0.05, "Mq": -2.5, "Zde": -4.0, "Mde": -12.0}
F_W = 0.5  # vertical-gust-like process noise on w [m/s/√s]
SP_NOISE = np.array([0.03, 0.01, 0.002])  # measurement noise σ of az [m/s²], w [m/s], q [rad/s]


@pytest.mark.parametrize(("q", "rm"), [(0.04, 0.01), (1e-4, 1.0), (4.0, 0.01)])
def test_scalar_random_walk_gain_and_innovation_covariance(q: float, rm: float) -> None:
    dt = 0.01
    P = 0.5 * (q + math.sqrt(q * q + 4.0 * q * rm))
    K, B = exact_gains(np.zeros((1, 1, 1)), np.ones((1, 1, 1)), np.array([[math.sqrt(q / dt)]]),
                       np.array([[math.sqrt(rm)]]), dt)
    assert abs(K[0, 0, 0] - P / (P + rm)) < TOL_ANALYTIC
    assert abs(B[0, 0, 0] / (P + rm) - 1.0) < TOL_ANALYTIC


def test_gain_is_the_fixed_point_of_the_riccati_recursion() -> None:
    rng = np.random.default_rng(3)
    n, ny, dt = 4, 3, 0.02
    A = rng.normal(size=(n, n)) - 2.0 * np.eye(n)
    C = rng.normal(size=(ny, n))
    F = np.array([0.8, 0.0, 2.0, 0.1])
    sigma = np.array([0.05, 0.2, 0.01])
    K, B = exact_gains(A[None], C[None], F[None], sigma[None], dt)
    phi = scipy.linalg.expm(A * dt)
    taus = (np.arange(4000) + 0.5) * dt / 4000  # Qd by a midpoint sum, independent of the Van Loan exponential
    qd = sum(scipy.linalg.expm(A * t) @ np.diag(F * F) @ scipy.linalg.expm(A * t).T for t in taus) * dt / 4000
    P = np.eye(n)
    for _ in range(20000):
        Bk = C @ P @ C.T + np.diag(sigma**2)
        Pn = phi @ (P - P @ C.T @ np.linalg.solve(Bk, C @ P)) @ phi.T + qd
        if np.max(np.abs(Pn - P)) < 1e-13:
            break
        P = Pn
    Bk = C @ P @ C.T + np.diag(sigma**2)
    assert np.max(np.abs(B[0] - Bk)) / np.max(np.abs(Bk)) < TOL_RECURSION * 1e2  # Qd sum: about 1e-7 relative
    assert np.max(np.abs(K[0] - P @ C.T @ np.linalg.inv(Bk))) < 1e-6


def _sp_model():
    return linear_model("sp", ["w", "q"], ["de"], ["az", "w", "q"], {
        "A": {"w": ["Zw", 40.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde"], "q": ["Mde"]},
        "C": {"az": ["Zw", 0], "w": [1, 0], "q": [0, 1]}, "D": {"az": ["Zde"]}})


def _sp_data(seed: int, noise: np.ndarray = SP_NOISE, n: int = 600, dt: float = 0.05, sub: int = 10) -> Maneuver:
    """Short-period data with a strong process noise on w, made by the filter's own model: RK4 substeps with the
    filter's input rule (linear between samples) and the Wiener increments √h·F·n (additive noise: the scheme is
    exact in the noise to the order of the drift)."""
    m = _sp_model()
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    u = np.zeros(n)
    for t0 in (0.5, 15.0):  # two 3-2-1-1 of 0.35 s per unit
        for a, b, s in ((0.0, 1.05, 1), (1.05, 1.75, -1), (1.75, 2.1, 1), (2.1, 2.45, -1)):
            u[(t >= t0 + a) & (t < t0 + b)] = 0.02 * s
    th = np.array([SP_TRUE[p] for p in m.parameters])[None]
    x = np.zeros((1, 2))
    h = dt / sub
    fv = np.array([F_W, 0.0])
    z = np.empty((n, 3))
    for k in range(n):
        z[k] = m.g(t[k], x, u[None, k:k + 1], th)[0]
        un = u[min(k + 1, n - 1)]
        for j in range(sub):
            ua, ub, uc = (np.array([[u[k] + (un - u[k]) * f]]) for f in (j / sub, (j + 0.5) / sub, (j + 1.0) / sub))
            k1 = m.f(0, x, ua, th)
            k2 = m.f(0, x + 0.5 * h * k1, ub, th)
            k3 = m.f(0, x + 0.5 * h * k2, ub, th)
            k4 = m.f(0, x + h * k3, uc, th)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4) + math.sqrt(h) * fv * rng.standard_normal(2)
    z += noise * rng.standard_normal((n, 3))
    return Maneuver("m", t, u[:, None], z, [0.0, 0.0])


def _sp_problem(man: Maneuver):
    start = {k: 1.1 * v for k, v in SP_TRUE.items()}
    return build_problem(_sp_model(), [man], start,
                         process_noise={"w": {"start": 0.3, "lower": 0.0}, "q": {"start": 0.0, "free": False}})


def _estimate(man: Maneuver):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return filter_error(_sp_problem(man), FEMOptions(riccati="discrete", formulation="exact"))


def test_scoring_gradient_is_the_likelihood_gradient() -> None:
    prob = _sp_problem(_sp_data(0))
    fe = ExactFilterError(prob, 1e-4, 1e-4)
    base = prob.values
    v = np.concatenate([base[fe.idx], SP_NOISE**2 * 1.3])
    ev = fe.evaluate(v, base, with_gradient=True)
    grad, M = fe.scoring(v, ev)
    num = np.empty_like(grad)
    for j in range(v.size):
        h = 1e-5 * max(abs(v[j]), 1e-3)
        up, dn = v.copy(), v.copy()
        up[j] += h
        dn[j] -= h
        num[j] = (fe.evaluate(up, base, False).cost - fe.evaluate(dn, base, False).cost) / (2 * h)
    # per entry against its own size plus √M_jj, the gradient a 1σ change of θ_j makes at the minimum
    assert np.max(np.abs(grad - num) / (np.abs(num) + np.sqrt(np.diag(M)))) < TOL_GRADIENT
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_single_record_recovers_derivatives_noise_and_measurement_noise() -> None:
    res = _estimate(_sp_data(11))
    assert res.converged, res.stop_reason
    for name, true in {**SP_TRUE, "F_w": F_W}.items():
        assert abs(res.value(name) - true) < 3.0 * res.sigma(name), name  # 3σ of the CRB
    sd = res.settings["measurement_noise_std"]
    for out, true in zip(("az", "w", "q"), SP_NOISE, strict=True):
        assert abs(sd[out] / true - 1.0) < 0.25, out  # 600 samples, the noise shares B with C P Cᵀ


# Monte Carlo: 60 records. The sampling error of an empirical σ is 1/√(2·60) = 9 %: 0.7-1.35 is more than 3 of them;
# the mean's standard error is σ/√60 = 0.13 σ, so |bias| < 0.4 σ is 3 of them.
MC_RUNS = 60
RATIO_BAND = (0.7, 1.35)
BIAS_SIGMA = 0.4


def test_monte_carlo_scatter_matches_the_cramer_rao_bounds() -> None:
    """Truth recovery and CRB consistency with a process noise that dominates the outputs (measured at 100 runs:
    σ/CRB 1.01-1.09, |bias| ≤ 0.18 σ; the textbook relaxation on the same runs: F_w −12 %, σ/CRB of F_w 9.8, of
    Zw 0.21)."""
    names = [*SP_TRUE, "F_w"]
    vals, sds = [], []
    for seed in range(MC_RUNS):
        res = _estimate(_sp_data(100 + seed))
        assert res.converged, (seed, res.stop_reason)
        vals.append([res.value(n) for n in names])
        sds.append([res.sigma(n) for n in names])
    v, s = np.array(vals), np.array(sds)
    for j, name in enumerate(names):
        true = SP_TRUE.get(name, F_W)
        emp = float(np.std(v[:, j], ddof=1))
        ratio = emp / float(np.mean(s[:, j]))
        assert RATIO_BAND[0] < ratio < RATIO_BAND[1], (name, ratio)
        assert abs(float(np.mean(v[:, j])) - true) < BIAS_SIGMA * emp, name


def test_output_without_measurement_noise_stays_regular() -> None:
    """w measured without noise: nearly all of its innovation is process noise. Its G comes out small (what is left
    is the filter's own discretisation error) and the information matrix stays regular (with G as ln σ it did not:
    "the outputs do not depend on G_az" on a JSBSim record)."""
    res = _estimate(_sp_data(5, noise=np.array([0.03, 0.0, 0.002])))
    assert res.converged, res.stop_reason
    assert np.all(np.isfinite(res.std[res.free]))
    assert res.settings["measurement_noise_std"]["w"] < 0.1 * math.sqrt(res.R[1])
    assert abs(res.value("F_w") - F_W) < 3.0 * res.sigma("F_w")


def test_result_bookkeeping() -> None:
    """The reported outputs are the constant-gain filter's at the reported gain; R is the innovations' mean square;
    the iterations and the history carry the textbook pass that started it; the measurement noise is reported."""
    man = _sp_data(2)
    res = _estimate(man)
    prob = _sp_problem(man)
    theta, _, x0 = prob.split(res.values[None], 0)
    y = filter_pass(prob.model, man.time, man.u, man.z, x0[0], theta, res.K[0][None])[0]
    np.testing.assert_allclose(y, res.outputs[0], rtol=1e-9, atol=1e-12 * np.abs(y).max())
    np.testing.assert_allclose(res.R, np.mean((man.z - y) ** 2, axis=0), rtol=1e-9)
    assert len(res.history_cost) == len(res.history_values) > 1
    assert set(res.settings["measurement_noise_std"]) == {"az", "w", "q"}
    assert res.settings["formulation"] == "exact" and "exact likelihood" in res.stop_reason


def test_unknown_formulation_is_an_input_error() -> None:
    with pytest.raises(InputError, match="formulation 'full'"):
        filter_error(_sp_problem(_sp_data(0, n=50)), FEMOptions(formulation="full"))


def test_exact_pass_reports_a_diverging_start_as_not_converged() -> None:
    first = _estimate(_sp_data(1, n=100))
    prob = _sp_problem(_sp_data(1, n=100))
    bad = first.values.copy()
    bad[list(prob.names).index("Zw")] = 5e3  # w diverges within the record
    with pytest.warns(ToolkitWarning, match="did not converge"):
        res = exact_pass(prob, FEMOptions(), dataclasses.replace(first, values=bad))
    assert not res.converged
    assert "diverges" in res.stop_reason
