"""Robustness of the nonlinear filter error: an overshooting start gain and a stall while R is frozen."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.estimation import Maneuver, build_problem, linear_model
from toolkit.estimation.fem import filter_error
from toolkit.estimation.simulate import simulate_outputs

TRUTH = {"Zw": -1.2, "Mw": -0.05, "Mq": -2.5, "Zde": -4.0, "Mde": -12.0}
NOISE_SD = (0.03, 0.01, 0.002)  # az, w, q measurement noise; no process noise in the data (true F = 0)
# truth recovery: each derivative within 4 σ(CRB) of the truth (one seeded record; 4σ leaves room for the
# finite-difference sensitivities and for F settling at a small non-zero value instead of 0)
K_SIGMA = 4.0


def _problem(seed: int, f_start: float):
    m = linear_model("sp", ["w", "q"], ["de"], ["az", "w", "q"], {
        "A": {"w": ["Zw", 40.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde"], "q": ["Mde"]},
        "C": {"az": ["Zw", 0], "w": [1, 0], "q": [0, 1]}, "D": {"az": ["Zde"]}})
    t = np.arange(400) * 0.05
    u = (0.04 * (((t > 0.5) & (t < 1.2)) * 1.0 - ((t > 1.2) & (t < 1.9)) * 1.0))[:, None]
    y = simulate_outputs(m, t, u, np.zeros((1, 2)), np.array([[TRUTH[p] for p in m.parameters]]))[0]
    z = y + np.random.default_rng(seed).normal(size=y.shape) * NOISE_SD
    return build_problem(m, [Maneuver("m", t, u, z, [0, 0])], dict(TRUTH),
                         process_noise={"w": f_start, "q": f_start})


@pytest.mark.parametrize("f_start", [0.05, 1.0])
def test_overshooting_start_gain_is_halved_not_fatal(f_start: float) -> None:
    """F start far above the truth (0): the first filter pass with the initial R diverges (diag(KC) > 1).

    Before the fix this raised "the filter diverges at the start values"; now the free F are halved toward 0
    (the finite output-error pass that gave the initial R) and the estimation converges to the truth.
    """
    with np.errstate(all="ignore"):
        res = filter_error(_problem(1, f_start))
    assert res.converged, res.stop_reason
    for name, v in TRUTH.items():
        assert abs(res.value(name) - v) < K_SIGMA * res.sigma(name), name
    assert np.all(np.abs(res.F) < 0.05)  # F went down toward its true value 0 (start 0.05 or 1.0)


@pytest.mark.jsbsim
def test_trainer_lateral_filter_error_without_turbulence_converges() -> None:
    """docs/study.md, Turbulence: the lateral filter error stalled after 2 iterations with R still frozen.

    From the equation-error start (F start 0.05, true F ≈ 0) the R-frozen Gauss-Newton steps stopped
    decreasing det R̂ ("no improvement after 10 step halvings"). With the R update brought forward it converges
    and agrees with the output error on the same record (no process noise in the data).
    """
    import dataclasses
    from pathlib import Path

    from toolkit.study import experiment
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(Path(__file__).resolve().parents[2] / "maneuvers" / "trainer.toml")
    spec = dataclasses.replace(spec, turbulence_level="none", windspeed_20ft_mps=None)
    with np.errstate(all="ignore"):
        res = experiment.run_experiment(spec, spec.seed, methods=("fem", "oem"))
    fem, oem = res.results[("lateral", "fem")], res.results[("lateral", "oem")]
    assert fem.converged, fem.stop_reason
    # same record, F ≈ 0: the two estimates differ by the filter's small gain only; 1 % is about 4 σ(CRB) of Lp
    for name in ("Lp", "Lda", "Nr", "Ndr", "Lv", "Nv"):
        assert fem.value(name) == pytest.approx(oem.value(name), rel=0.01), name
