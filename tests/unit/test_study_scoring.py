"""Scoring and the study's data preparation: analytic checks on constructed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.study.experiment import maneuver_seeds
from toolkit.study.records import zoh_inputs
from toolkit.study.scoring import Fit, score, theil_inequality
from toolkit.study.stages import align, full_input, record_rate
from toolkit.timehistory import TimeHistory


def _fit(values: list[float], std: list[float], corr: np.ndarray | None = None) -> Fit:
    n = len(values)
    names = ("Cmalpha", "Cmq", "Cmde", "F_q")[:n]
    z = np.zeros((3, 1))
    return Fit("lon", "lon_nonlinear", "fem", True, "ok", 3, 1.0, names, np.array(values), np.array(std),
               np.eye(n) if corr is None else corr, np.zeros((4, n)), np.ones(4), np.arange(3.0), ("q",),
               ("rad/s",), z, z, ("de",), ("rad",), z, (("m", 0, 3),))


def test_error_in_sigma_and_percent() -> None:
    card = score(_fit([-0.749, -10.0, -1.3, 0.1], [0.01, 2.0, 0.02, 0.01]),
                 {"Cmalpha": -0.72, "Cmq": -11.0, "Cmde": -1.32}, {"Cmq": -12.1}, primary=("Cmalpha", "Cmq"))
    a, q, d = card.row("Cmalpha"), card.row("Cmq"), card.row("Cmde")
    assert [r.name for r in card.rows] == ["Cmalpha", "Cmq", "Cmde"]  # F_q is not a derivative
    assert a.error_sigma == pytest.approx(-2.9) and a.error_pct == pytest.approx(100 * -0.029 / 0.72)
    assert q.error_sigma == pytest.approx(0.5) and q.prediction_error_pct == pytest.approx(-10.0)
    assert q.rel_std_pct == pytest.approx(20.0)
    assert a.verdict == "fair" and q.verdict == "fair" and d.verdict == "good"
    assert card.primary_within(3.0) and not card.primary_within(2.8)


def test_poor_verdicts_name_their_reason() -> None:
    corr = np.array([[1.0, 0.97, 0.0], [0.97, 1.0, 0.0], [0.0, 0.0, 1.0]])
    card = score(_fit([-0.7, -11.0, -1.0], [0.01, 4.0, 0.01], corr), {"Cmalpha": -0.72, "Cmq": -11.0,
                                                                      "Cmde": -1.32}, {}, primary=("Cmde",))
    assert card.row("Cmalpha").reason.startswith("correlated with Cmq (ρ = +0.97)")
    assert "low excitation" in card.row("Cmq").reason
    assert "off truth by +32.0σ" in card.row("Cmde").reason
    assert all(r.verdict == "poor" for r in card.rows)
    assert card.verdict_line().startswith("REVIEW")


def test_theil_coefficient_limits() -> None:
    z = np.sin(np.linspace(0, 10, 200))
    assert theil_inequality(z, z) == 0.0
    assert theil_inequality(z, -z) == pytest.approx(1.0)
    assert theil_inequality(z, np.zeros_like(z)) == pytest.approx(1.0)


def test_record_rate_divides_the_integration_rate_and_holds_the_grid() -> None:
    for integ, want in ((480.0, 100.0), (480.0, 50.0), (120.0, 50.0), (480.0, 120.0), (120.0, 100.0)):
        r = record_rate(integ, want)
        assert integ / r == round(integ / r) and r >= want
        assert r == integ or r / want == round(r / want)


def test_zoh_shift_keeps_the_first_moment_of_a_step() -> None:
    u = np.zeros((10, 1))
    u[4:] = 1.0
    s = zoh_inputs(u)
    assert s[3, 0] == 0.0 and s[4, 0] == 0.5 and s[5, 0] == 1.0
    # linear interpolation of s integrates to the step's area from t = 4 (in samples): ∫ = 10 − 4 − 0.5 + 0.5
    assert np.trapezoid(s[:, 0]) == pytest.approx(np.sum(u[4:-1, 0]))


def test_align_advances_each_channel_by_its_delay() -> None:
    t = np.arange(0.0, 1.0, 0.01)
    th = TimeHistory(t, {"q": 2.0 * t, "de": t}, {"q": "rad/s", "de": "rad"})
    out = align(th, {"q": 0.03})
    assert np.allclose(out["q"][:-3], 2.0 * (t[:-3] + 0.03)) and np.array_equal(out["de"], th["de"])


def test_full_input_repeats_with_alternating_polarity() -> None:
    from toolkit.inputs import design_input
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec("maneuvers/trainer.toml")
    m = spec.maneuver("elevator_3211")
    d = design_input("3211", amplitude=m.amplitude_rad, dt=0.01, omega_n=9.6)
    th = full_input(d, m)
    one = d.signals["de"]
    assert th.n == m.repeats * one.size
    assert np.array_equal(th["de"][: one.size], one) and np.array_equal(th["de"][one.size: 2 * one.size], -one)
    assert not th["da"].any() and not th["dr"].any()


def test_maneuver_seeds_are_independent_of_the_count() -> None:
    a = [s.generate_state(2) for s in maneuver_seeds(5, 3)]
    b = [s.generate_state(2) for s in maneuver_seeds(5, 6)][:3]
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not math.isclose(a[0][0], a[1][0])
