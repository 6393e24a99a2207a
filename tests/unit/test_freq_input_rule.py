"""fd-oem and fd-eem read a maneuver's inputs between samples by its input rule (toolkit.estimation.input_rule)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.unit.test_freq_estimation import TRUE, _model
from toolkit.estimation import Maneuver, build_problem
from toolkit.estimation.frequency import FDOptions, fourier_regression, frequency_output_error
from toolkit.estimation.simulate import simulate_outputs

DT = 0.02
FINE = 20  # the "continuous" flight: RK4 at DT/20 on the analytic input (its error ≈ 20⁻⁴ of the DT one's)
BAND = (0.05, 2.0)
# the cubic interpolant on a sampled smooth input: measured ≤ 1e-5 relative on every parameter (fd-oem, fd-eem);
# the linear one misses by ≈ (ωΔt)²/12 of the input's spectrum: Zδe +3.5e-3 (fd-oem), Mδe +1.45e-3 (fd-eem)
TOL_CUBIC = 1e-4


def _smooth(t: np.ndarray) -> np.ndarray:
    f = np.arange(2, 31) * 0.05
    ph = -np.pi * np.arange(f.size) ** 2 / f.size
    return (0.001 * np.sum(np.sin(2 * np.pi * f[:, None] * t[None] + ph[:, None]), axis=0))[:, None]


def _flight(rule: str) -> tuple:
    m = _model()
    theta = np.array([TRUE[p] for p in m.parameters])
    n = 1001
    tf = DT / FINE * np.arange((n - 1) * FINE + 1)
    y = simulate_outputs(m, tf, _smooth(tf), np.zeros((1, 2)), theta[None])[0][::FINE]
    t = DT * np.arange(n)
    man = Maneuver("m", t, _smooth(t), y, [0.0, 0.0], rule)
    return build_problem(m, [man], {k: 1.1 * v for k, v in TRUE.items()})


@pytest.mark.parametrize("method", [frequency_output_error, fourier_regression])
def test_cubic_rule_reads_a_sampled_smooth_input_as_the_time_domain_does(method) -> None:
    res = method(_flight("cubic"), FDOptions(band_hz=BAND, start="case"))
    assert res.settings["input_interpolation"] == "cubic"
    for n, v in TRUE.items():
        assert res.value(n) == pytest.approx(v, rel=TOL_CUBIC), n
    # the linear rule (the library's default) keeps the linear interpolant, and an explicit option wins
    lin = method(_flight("linear"), FDOptions(band_hz=BAND, start="case"))
    assert lin.settings["input_interpolation"] == "linear"
    assert max(abs(lin.value(n) / v - 1) for n, v in TRUE.items()) > 10 * TOL_CUBIC
    forced = method(_flight("cubic"), FDOptions(band_hz=BAND, start="case", input_interpolation="linear"))
    assert forced.settings["input_interpolation"] == "linear"
    np.testing.assert_array_equal(forced.values, lin.values)
