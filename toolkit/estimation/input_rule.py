"""The input between samples: the mid-step inputs of every RK4 propagation (issue 20, acceptance 3).

Every propagation of the estimators (``simulate``'s numpy loops and linear recursion, the generated-Python and
numba kernels, ``fem_ekf``) integrates one sample interval by RK4 with the inputs u_k, u_k+½, u_k+½, u_k+1 at its
four stages. This module owns u_k+½, computed once per maneuver (``Maneuver.u_mid``) or per delay shift
(``delays.per_input``) and handed to all of them, so that the numpy and the compiled paths read the same numbers.

Rules (``RULES``):

- ``"linear"``: ½(u_k + u_k+1), the linear interpolant between samples, the textbook's rule (Jategaonkar, *Flight
  Vehicle System Identification*, 2nd ed., AIAA 2015, Sec. 3.3, and its ``ml_oem2``/``ml_fem2`` code). On a smooth
  input of frequency ω its mid-step value has the gain cos(ωΔt/2); through RK4's weights (2/3 of the step on the
  middle stages) the step sees 1 − (ωΔt)²/12: −0.21 % at 2.5 Hz at 100 Hz, which the estimates absorb (docs/inputs.md).
  The default: the published cases reproduce with it, and a user's case file gets it unless it asks.
- ``"cubic"``: the 4-point cubic (Lagrange) mid-point (−u_k−1 + 9u_k + 9u_k+1 − u_k+2)/16, gain on a sine
  (9 cos(ωΔt/2) − cos(3ωΔt/2))/8 = 1 − (3/128)(ωΔt)⁴ + O((ωΔt)⁶) (−1.4e-5 at 2.5 Hz at 100 Hz), the 3-point
  quadratic one (3u_0 + 6u_1 − u_2)/8 on the first and last interval. Limited so that a step does not ring: unless
  the samples on either side slope in strictly opposite directions ((u_k − u_k−1)(u_k+2 − u_k+1) < 0, the only case
  in which a smooth signal can have its extremum inside the interval), the value is clipped to [u_k, u_k+1]. Where
  the signal is monotone over the interval its mid value lies in that range, so the clip never moves the mid-point
  away from the truth: the rule keeps the cubic's O((ωΔt)⁴) on smooth inputs, and on a sampled step or doublet
  (0, 0, 1, 1: 0.5; 0, 0, 0, 1: 0; the unlimited cubic gives −1/16 there, 6 % ringing) stays inside the samples.
  The shape-preserving Hermite interpolant (PCHIP, as ``delays.shift``) was measured too and not taken: its
  harmonic-mean slopes are wrong where a sine turns, a mid-point error of O((ωΔt)²) there (1.1e-3 of the amplitude
  at 2.5 Hz at 100 Hz, the linear rule's 3.1e-3, the limited cubic's 1.4e-5).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from toolkit.errors import InputError

LINEAR = "linear"
CUBIC = "cubic"
RULES = (LINEAR, CUBIC)


def check(rule: Any, where: str = "input_rule") -> str:
    """``rule`` if it is one of RULES, else an InputError naming ``where``."""
    if not isinstance(rule, str) or rule not in RULES:
        raise InputError(f"{where} = {rule!r}: must be one of {', '.join(map(repr, RULES))}")
    return rule


def midpoints(u: np.ndarray, rule: str = LINEAR) -> np.ndarray:
    """The inputs at the middle of every sample interval, (N − 1, ...) for samples u (N, ...) along axis 0."""
    u = np.asarray(u, float)
    mid = 0.5 * (u[:-1] + u[1:])
    if check(rule) == LINEAR or u.shape[0] < 3:
        return mid
    cubic = np.empty_like(mid)
    cubic[1:-1] = (9.0 * (u[1:-2] + u[2:-1]) - (u[:-3] + u[3:])) / 16.0
    cubic[0] = (3.0 * u[0] + 6.0 * u[1] - u[2]) / 8.0
    cubic[-1] = (3.0 * u[-1] + 6.0 * u[-2] - u[-3]) / 8.0
    d = np.diff(u, axis=0)
    turns = np.zeros(mid.shape, bool)  # the slopes either side point in strictly opposite directions
    turns[1:-1] = d[:-2] * d[2:] < 0.0
    lo, hi = np.minimum(u[:-1], u[1:]), np.maximum(u[:-1], u[1:])
    return np.where(turns, cubic, np.clip(cubic, lo, hi))
