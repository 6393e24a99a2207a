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
from collections.abc import Callable

import numpy as np
import pytest
import scipy.linalg

from toolkit.errors import InputError, ToolkitWarning
from toolkit.estimation import FEMOptions, Maneuver, build_problem, filter_error, linear_model
from toolkit.estimation.fem_exact import ExactFilterError, exact_gains, exact_pass
from toolkit.estimation.simulate import filter_pass

TOL_ANALYTIC = 1e-9  # closed form against scipy's DARE (rounding of a 1×1 solve)
# the recursion is run until it changes by less than 1e-13, and its Qd is a 4000-point midpoint sum: measured
# 3e-11 (B) and 1.3e-10 (K), relative
TOL_RECURSION = 1e-8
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
    Kk = P @ C.T @ np.linalg.inv(Bk)
    assert np.max(np.abs(B[0] - Bk)) / np.max(np.abs(Bk)) < TOL_RECURSION
    assert np.max(np.abs(K[0] - Kk)) / np.max(np.abs(Kk)) < TOL_RECURSION


def _sp_model():
    return linear_model("sp", ["w", "q"], ["de"], ["az", "w", "q"], {
        "A": {"w": ["Zw", 40.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde"], "q": ["Mde"]},
        "C": {"az": ["Zw", 0], "w": [1, 0], "q": [0, 1]}, "D": {"az": ["Zde"]}})


def _sp_data(sde: Callable[..., np.ndarray], seed: int, noise: np.ndarray = SP_NOISE, n: int = 600,
             dt: float = 0.05) -> Maneuver:
    """Short-period data with a strong process noise on w, made by the filter's own model (conftest ``model_sde``)."""
    m = _sp_model()
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    u = np.zeros(n)
    for t0 in (0.5, 15.0):  # two 3-2-1-1 of 0.35 s per unit
        for a, b, s in ((0.0, 1.05, 1), (1.05, 1.75, -1), (1.75, 2.1, 1), (2.1, 2.45, -1)):
            u[(t >= t0 + a) & (t < t0 + b)] = 0.02 * s
    th = np.array([SP_TRUE[p] for p in m.parameters])
    z = sde(m, t, u[:, None], np.zeros(2), th, np.array([F_W, 0.0]), rng)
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


def test_scoring_gradient_is_the_likelihood_gradient(model_sde: Callable[..., np.ndarray]) -> None:
    check_scoring_gradient(ExactFilterError, model_sde)


def check_scoring_gradient(evaluator: type[ExactFilterError], model_sde: Callable[..., np.ndarray]) -> None:
    """The evaluator's scoring gradient against central differences of its own likelihood (also fem_ekf's)."""
    prob = _sp_problem(_sp_data(model_sde, 0))
    fe = evaluator(prob, 1e-4, 1e-4)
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


def test_single_record_recovers_derivatives_and_process_noise(model_sde: Callable[..., np.ndarray]) -> None:
    res = _estimate(_sp_data(model_sde, 11))
    assert res.converged, res.stop_reason
    for name, true in {**SP_TRUE, "F_w": F_W}.items():
        assert abs(res.value(name) - true) < 3.0 * res.sigma(name), name  # 3σ of the CRB


# Monte Carlo: 60 records. The sampling error of an empirical σ is 1/√(2·60) = 9 %: 0.7-1.35 is more than 3 of them;
# the mean's standard error is σ/√60 = 0.13 σ, so |bias| < 0.4 σ is 3 of them.
MC_RUNS = 60
RATIO_BAND = (0.7, 1.35)
BIAS_SIGMA = 0.4


def test_monte_carlo_scatter_matches_the_cramer_rao_bounds(model_sde: Callable[..., np.ndarray]) -> None:
    """Truth recovery and CRB consistency with a process noise that dominates the outputs (measured at 100 runs:
    σ/CRB 1.01-1.09, |bias| ≤ 0.18 σ; the textbook relaxation on the same runs: F_w −12 %, σ/CRB of F_w 9.8, of
    Zw 0.21)."""
    names = [*SP_TRUE, "F_w"]
    vals, sds, g = [], [], []
    for seed in range(MC_RUNS):
        res = _estimate(_sp_data(model_sde, 100 + seed))
        assert res.converged, (seed, res.stop_reason)
        vals.append([res.value(n) for n in names])
        sds.append([res.sigma(n) for n in names])
        g.append([res.settings["measurement_noise_std"][o] for o in ("az", "w", "q")])
    v, s = np.array(vals), np.array(sds)
    # the measurement noise (no CRB reported for it: marginalised) against the truth within 3 standard errors of
    # the 60-run mean
    gm, gse = np.mean(g, axis=0), np.std(g, axis=0, ddof=1) / math.sqrt(MC_RUNS)
    assert np.all(np.abs(gm - SP_NOISE) < 3.0 * gse), (gm, gse)
    for j, name in enumerate(names):
        true = SP_TRUE.get(name, F_W)
        emp = float(np.std(v[:, j], ddof=1))
        ratio = emp / float(np.mean(s[:, j]))
        assert RATIO_BAND[0] < ratio < RATIO_BAND[1], (name, ratio)
        assert abs(float(np.mean(v[:, j])) - true) < BIAS_SIGMA * emp, name


def test_output_without_measurement_noise_stays_regular(model_sde: Callable[..., np.ndarray]) -> None:
    """w measured without noise: nearly all of its innovation is process noise. Its G comes out small (what is left
    is the filter's own discretisation error) and the information matrix stays regular (with G as ln σ it did not:
    "the outputs do not depend on G_az" on a JSBSim record)."""
    res = _estimate(_sp_data(model_sde, 5, noise=np.array([0.03, 0.0, 0.002])))
    assert res.converged, res.stop_reason
    assert np.all(np.isfinite(res.std[res.free]))
    assert res.settings["measurement_noise_std"]["w"] < 0.1 * math.sqrt(res.R[1])
    assert abs(res.value("F_w") - F_W) < 3.0 * res.sigma("F_w")


def test_result_bookkeeping(model_sde: Callable[..., np.ndarray]) -> None:
    """The reported outputs are the constant-gain filter's at the reported gain; R is the innovations' mean square;
    the iterations and the history carry the textbook pass that started it; the measurement noise is reported."""
    man = _sp_data(model_sde, 2)
    res = _estimate(man)
    prob = _sp_problem(man)
    theta, _, x0 = prob.split(res.values[None], 0)
    y = filter_pass(prob.model, man.time, man.u, man.z, x0[0], theta, res.K[0][None])[0]
    np.testing.assert_allclose(y, res.outputs[0], rtol=1e-9, atol=1e-12 * np.abs(y).max())
    np.testing.assert_allclose(res.R, np.mean((man.z - y) ** 2, axis=0), rtol=1e-9)
    assert len(res.history_cost) == len(res.history_values) > 1
    assert set(res.settings["measurement_noise_std"]) == {"az", "w", "q"}
    assert res.settings["formulation"] == "exact" and "exact likelihood" in res.stop_reason


def test_unknown_formulation_is_an_input_error(model_sde: Callable[..., np.ndarray]) -> None:
    with pytest.raises(InputError, match="formulation 'full'"):
        filter_error(_sp_problem(_sp_data(model_sde, 0, n=50)), FEMOptions(formulation="full"))


def test_exact_pass_reports_a_diverging_start_as_not_converged(model_sde: Callable[..., np.ndarray]) -> None:
    first = _estimate(_sp_data(model_sde, 1, n=100))
    prob = _sp_problem(_sp_data(model_sde, 1, n=100))
    bad = first.values.copy()
    bad[list(prob.names).index("Zw")] = 5e3  # w diverges within the record
    with pytest.warns(ToolkitWarning, match="did not converge"):
        res = exact_pass(prob, FEMOptions(), dataclasses.replace(first, values=bad))
    assert not res.converged
    assert "diverges" in res.stop_reason


def test_exact_pass_limit_follows_a_larger_max_iterations(model_sde: Callable[..., np.ndarray],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The exact pass stops at EXACT_MAX_ITERATIONS or the caller's max_iterations, whichever is larger (issue 19:
    the c172p gust structures need up to 32 exact iterations and a spec's limit did not reach this pass). With the
    pass's own limit patched to 1, a limit of 3 from the options must allow more than one exact iteration."""
    import toolkit.estimation.fem_exact as fx

    man = _sp_data(model_sde, 1, n=100)
    prob = _sp_problem(man)
    first = _estimate(man)
    far = first.values.copy()
    far[list(prob.names).index("Zw")] *= 1.3  # a start a few steps from the optimum
    monkeypatch.setattr(fx, "EXACT_MAX_ITERATIONS", 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ToolkitWarning)
        one = exact_pass(prob, FEMOptions(max_iterations=1), dataclasses.replace(first, values=far, iterations=0))
        three = exact_pass(prob, FEMOptions(max_iterations=3), dataclasses.replace(first, values=far, iterations=0))
    assert one.iterations == 1 and "maximum number of iterations (1)" in one.stop_reason
    assert three.iterations > 1


class _Quadratic:
    """A cost L(v) = ½ c vᵀv with the evaluator's interface (``evaluate``, ``add_gradient``) for ``_halved_step``."""

    def __init__(self, curvature: float) -> None:
        self.c = curvature
        self.evaluations = 0

    def evaluate(self, v: np.ndarray, base: np.ndarray, with_gradient: bool) -> object:
        self.evaluations += 1
        return dataclasses.make_dataclass("Ev", ["cost"])(0.5 * self.c * float(v @ v))

    def add_gradient(self, v: np.ndarray, base: np.ndarray, ev: object) -> None:
        pass


@pytest.mark.parametrize(("curvature", "want", "evaluations"), [(1.0, 1.0, 1), (1.87, 1 / 1.87, 2), (3.0, 0.5, 2)])
def test_halved_step_takes_the_parabola_minimum_of_an_overshooting_step(curvature: float, want: float,
                                                                        evaluations: int) -> None:
    """Fisher scoring's step Δ = −M⁻¹∇L with M below the cost's curvature overshoots (the trainer's lateral multisine:
    F_eta, F_rg alternating in sign, 30 iterations to the limit). Cost ½ c vᵀv, model curvature 1: Δ = −c v, the
    minimum along it at λ = 1/c, which the parabola through L(0), ∂L/∂λ(0) and L(1) finds exactly for a quadratic
    (c = 1.87: the measured overshoot). A step the model gets right (c = 1) stays the full step with no extra
    evaluation; one that raises the cost (c = 3) is halved as before."""
    from toolkit.estimation.fem_exact import _halved_step

    fe = _Quadratic(curvature)
    v = np.array([2.0, -1.0])
    grad = curvature * v  # ∇L of the true cost
    delta = -grad  # the scoring step with the model curvature 1
    inf = np.full(2, np.inf)
    lam, trial = _halved_step(fe, v, v, delta, 0.5 * curvature * float(v @ v), -inf, inf, 10,  # type: ignore[arg-type]
                              float(grad @ delta))
    assert trial is not None
    assert lam == pytest.approx(want, rel=1e-12)
    assert fe.evaluations == evaluations
