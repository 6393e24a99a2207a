"""Bounded-variable Gauss-Newton step (toolkit.estimation.stats.bounded_step) against an independent solver.

The step minimises the Gauss-Newton quadratic q(Δ) = GᵀΔ + ½ΔᵀMΔ subject to lower ≤ x + Δ ≤ upper; scipy's
L-BFGS-B solves the same bound-constrained problem independently. Clipping the unconstrained step, what the
estimators did before, is shown to be worse (higher q) in the case that stalled the filter error: a process-noise
entry on its bound 0 whose Newton step points outward.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from toolkit.errors import IdentifiabilityError
from toolkit.estimation import stats

# L-BFGS-B stops at a projected-gradient tolerance: the active-set solution is exact, so 1e-6 is L-BFGS-B's accuracy.
TOL = 1e-6


def _q(M: np.ndarray, G: np.ndarray, d: np.ndarray) -> float:
    return float(G @ d + 0.5 * d @ M @ d)


def _reference(M: np.ndarray, G: np.ndarray, x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    bounds = [(a - xi if np.isfinite(a) else None, b - xi if np.isfinite(b) else None)
              for xi, a, b in zip(x, lo, hi, strict=True)]
    r = scipy.optimize.minimize(lambda d: _q(M, G, d), np.zeros_like(x), jac=lambda d: G + M @ d,
                                method="L-BFGS-B", bounds=bounds, options={"ftol": 1e-15, "gtol": 1e-12})
    return r.x


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.normal(size=(n, n))
    return A @ A.T + 0.1 * np.eye(n)


def test_without_active_bounds_equals_the_newton_step() -> None:
    rng = np.random.default_rng(1)
    M, G = _spd(rng, 5), rng.normal(size=5)
    x = np.zeros(5)
    d, held = stats.bounded_step(M, G, list("abcde"), x, np.full(5, -np.inf), np.full(5, np.inf))
    assert np.allclose(d, stats.solve_step(M, G, list("abcde")), rtol=0, atol=1e-12) and not held.any()


@pytest.mark.parametrize("seed", range(20))
def test_random_bound_problems_match_l_bfgs_b(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 6
    M, G = _spd(rng, n), 3.0 * rng.normal(size=n)
    x = rng.normal(size=n)
    lo = np.where(rng.random(n) < 0.5, x - rng.random(n), -np.inf)
    hi = np.where(rng.random(n) < 0.3, x + rng.random(n), np.inf)
    lo[0] = x[0]  # one parameter starts on its bound, like F = 0
    d, _ = stats.bounded_step(M, G, [f"p{i}" for i in range(n)], x, lo, hi)
    ref = _reference(M, G, x, lo, hi)
    assert np.all(x + d >= lo - 1e-12) and np.all(x + d <= hi + 1e-12)
    assert _q(M, G, d) <= _q(M, G, ref) + TOL * max(1.0, abs(_q(M, G, ref)))
    assert np.allclose(d, ref, atol=1e-4)


def test_outward_step_on_the_bound_is_held_and_beats_clipping() -> None:
    # F (second entry) on its lower bound 0, correlated with the derivative (first entry); the Newton step drives F
    # negative: clipping keeps the derivative's step that assumed F moved, holding F re-solves the derivative.
    M = np.array([[4.0, 3.0], [3.0, 4.0]])
    G = np.array([-1.0, 6.0])
    x, lo, hi = np.array([1.0, 0.0]), np.array([-np.inf, 0.0]), np.array([np.inf, np.inf])
    d, held = stats.bounded_step(M, G, ["Lp", "F_p"], x, lo, hi)
    assert held.tolist() == [False, True] and d[1] == 0.0
    assert d[0] == pytest.approx(-G[0] / M[0, 0])  # the reduced Newton step of the derivative alone
    newton = stats.solve_step(M, G, ["Lp", "F_p"])
    clipped = np.clip(x + newton, lo, hi) - x
    assert _q(M, G, d) < _q(M, G, clipped)


def test_a_parameter_without_information_on_its_bound_does_not_make_the_step_singular() -> None:
    # an F held at 0 has (almost) no sensitivity there: its row of M is zero; the other parameters still get a step
    M = np.array([[2.0, 0.0], [0.0, 0.0]])
    G = np.array([-2.0, 0.0])
    d, held = stats.bounded_step(M, G, ["Lp", "F_p"], np.array([0.0, 0.0]), np.array([-np.inf, 0.0]),
                                 np.array([np.inf, np.inf]))
    assert d == pytest.approx([1.0, 0.0], abs=1e-12) and held[1]
    with pytest.raises(IdentifiabilityError):
        stats.solve_step(M, G, ["Lp", "F_p"])
