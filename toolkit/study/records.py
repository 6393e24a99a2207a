"""A study's flight record and how a record's inputs are read: the bottom of the study layer.

``FlightRecord`` is one flown maneuver (true, measured, aligned). The simulator holds each surface command over a
sample (zero-order hold) unless a servo model (the aircraft's, or the rehearsal's actuator for an FCS without one)
moves the surface; ``zoh_inputs`` shifts held inputs by half a
sample for the estimators' linear interpolation (Jategaonkar 2015, Sect. 3.6).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from toolkit.timehistory import TimeHistory

# The trainer's servo model (first-order lag 25 /s, rate limit; trainer.xml). A real surface moves continuously;
# a surface that jumps at a sample instant cannot be described by one sampled input in both the state equation
# (which needs the hold) and the feed-through outputs ṗ, ṙ, ay, q̇ (which need the sample): see docs/study.md.
SERVO_PROPERTY = "fcs/servo/enabled"
# Inputs the simulator holds between command updates (zero-order hold): the throttle command, and the surface
# positions when no servo model is flown (with one they move continuously). Every other model input (thrust, side
# velocity v, airspeed V) is a continuous measured signal.
HELD_INPUTS = frozenset({"de", "da", "dr", "throttle"})


@dataclass(frozen=True)
class FlightRecord:
    maneuver: str
    true: TimeHistory
    measured: TimeHistory  # as the sensors deliver it
    seeds: Mapping[str, int]
    aligned: TimeHistory | None = None  # measured, known sensor delays removed (what the estimators see)


def surfaces_held(record: TimeHistory) -> bool:
    """Whether any of the record's surface positions is held between command updates (no servo model flown)."""
    return bool(held_inputs(record) - {"throttle"})


def held_inputs(record: TimeHistory) -> frozenset[str]:
    """The record's inputs held between command updates: the throttle, and the surfaces that neither the aircraft's
    servo model (``SERVO_PROPERTY``) nor the rehearsal's actuator (``simulate.actuator``; meta ``actuator``) moves
    continuously."""
    if (record.meta.get("parameters") or {}).get(SERVO_PROPERTY):
        return frozenset({"throttle"})
    return HELD_INPUTS - set((record.meta.get("actuator") or {}).get("surfaces", ()))


def zoh_inputs(u: np.ndarray, held: np.ndarray | None = None) -> np.ndarray:
    """Shift sampled held inputs by half a sample: u'_k = (u_{k-1} + u_k)/2 (columns ``held``; default all).

    The simulator holds each input over [t_k, t_k+1) (zero-order hold); the estimators' RK4 rule interpolates
    linearly between samples (Jategaonkar 2015, Sect. 3.6), which makes every step arrive half a sample early.
    The half-sample shift puts the first moment of each step back at t_k. The study's cubic rule between samples
    (``toolkit.estimation.input_rule``, limited at steps) bends the two half-steps' ramps (mid values 0.22, 0.78 of
    the step instead of 0.25, 0.75) with the same integral over the two (RK4's Simpson weights: 0.229 + 0.771 against
    0.25 + 0.75), so the step keeps its time. Where a held input reverses (a pulse of any length, up then down: the
shifted samples turn, and the limiter lets the cubic through) the interval at the turn gains 1/24 of the step's
height·Δt in area (a one-sample pulse 1.0417 for 1, two samples 2.0417 for 2); monotone steps keep theirs exactly.
A continuous signal used as an input
    (v = V·sin β, V, thrust) is already right at its sample times: shifting it would delay it by half a sample
    (5 ms at 100 Hz: a 1.3° phase lag of β in the Dutch roll, which biased Nr, Nδa, Yr by 6-13 %).
    """
    out = u.copy()
    cols = slice(None) if held is None else held
    out[1:, cols] = 0.5 * (u[1:, cols] + u[:-1, cols])
    return out
