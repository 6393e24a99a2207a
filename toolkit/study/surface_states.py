"""A noisy surface reading as a measurement: the surface a state, its potentiometer an output (errors in variables).

Why (issue 20, acceptance 3; docs/inputs.md, "The aileron reading as a measurement"): a model input read by a
noisy sensor (the fti suite's aileron potentiometer, σ 0.5 mrad) is an errors-in-variables problem. With the reading
u_m = u + n fed in as the input, the state equation carries −B·n, a disturbance correlated with the regressor u_m,
and the filter error, which takes its inputs as exact, attenuates the control derivative: Lδa −2.8 % on the
trainer's aileron doublets, where the filter error's weight lies at frequencies at which the doublet's aileron has
little power and the white reading noise a lot. Any fixed smoother that removes the noise distorts some other input
(the [1, 2, 1]/4 one: cos²(πfΔt), Lδa +1.35 % on the multisine).

The treatment (Söderström 2007, "Errors-in-variables methods in system identification", Automatica 43(6), Sect. 4:
the joint-output approach, the noise-free input modelled as a stochastic process and the reading treated as one more
output; Jategaonkar 2015, Sect. 5.4: filter error with augmented states and outputs): each sensed input ``n``
becomes ``ORDER`` states, by default ``n_pos`` (the surface, about the trim) and ``n_rate``, an integrated random
walk

    ṅ_pos = n_rate,  ṅ_rate = w  (process noise F_n_rate, estimated),

the model's equations read ``n_pos`` where they read the input ``n``, and the reading is the output ``n`` with its
own measurement noise (the exact likelihood's G: ``structures.LAT_GUST_FEM_OPTIONS``). Order 2, not 1: a plain
random walk holds the surface over a sample interval (a half-sample lag, 5 ms at 100 Hz, where 1 ms moves Lp by
2 %); within an interval the integrated one moves it linearly from the filtered state. That extrapolation has the
gain 1 + (ωΔt)²/6 on a smooth input (the RK4 input rule's trapezoid of the reading: 1 − (ωΔt)²/12): Lδa −0.4 % on
the trainer's multisine (rms frequency 2.7 Hz). Order 3 with the noise on the acceleration alone (a
constant-acceleration chain) halves that but rounds the doublets' servo kinks (Lp −1.9 %, Lδa +0.8 % on the spec's
doublets); with the noise on the rate and the acceleration (``process_noise``) the filter error puts F_<n>_acc at 0
on every run, which is order 2 again. The reading taken one sample ahead (the
surface interpolated, not extrapolated) raised Lδa by 2-4 % on both (docs/inputs.md, "The aileron reading as a
measurement"). The plain model (the surface an input) stays the structure's model: equation error, output error
and the frequency-domain methods (no process noise: the chain would be held) take it; ``estimate`` gives the
filter error the augmented one (``augment_model``, ``like``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from toolkit.estimation import EstimationResult, Maneuver, Model, Problem, build_problem, pack, unpack

SUFFIXES = ("_pos", "_rate", "_acc")  # state names of a sensed input n: n_pos, n_rate, n_acc
ORDER = 2  # states per sensed input (module docstring)
ORDER_KEY = "sensed_order"  # the augmented model's constant: its states per sensed input
# Start values of the chain's F by state (pos: held; rate; acc), the white noise driving each: a 0.035 rad rms
# multisine at 2.7 Hz (rms frequency) band-limited to ~5 Hz has an acceleration PSD of ≈ 10 (rad/s²)²/Hz (F_rate ≈
# 3) and a jerk one of ≈ 3000 (F_acc ≈ 50); a doublet's sit in its kinks. The filter error estimates them (≥ 0).
F_START = (0.1, 1.0, 30.0)


def surface_state_names(name: str, order: int | None = None) -> tuple[str, ...]:
    """The states of the sensed input ``name``: its position and ``order`` − 1 time derivatives."""
    return tuple(f"{name}{sfx}" for sfx in SUFFIXES[:ORDER if order is None else order])


def sensed_inputs(model: Model) -> tuple[str, ...]:
    """The inputs of an augmented model that are read from its states (``n`` with an ``n_pos`` state and an output
    ``n``); () for a plain model."""
    return tuple(n for n in model.inputs if f"{n}{SUFFIXES[0]}" in model.states and n in model.outputs)


def augment_model(model: Model, names: Sequence[str], order: int | None = None) -> Model:
    """``model`` with each input of ``names`` a chain of ``order`` states (module docstring) and its reading an
    output; the input column stays (unread) so that the plain model's segments feed the augmented one
    (``augment_segment``). ``names`` empty: ``model``."""
    names = tuple(names)
    k = ORDER if order is None else order
    if not names:
        return model
    missing = [n for n in names if n not in model.inputs]
    if missing:
        raise ValueError(f"model '{model.name}' has no input(s) {', '.join(missing)}")
    if not 1 <= k <= len(SUFFIXES):
        raise ValueError(f"surface-state order {k} is not 1 to {len(SUFFIXES)}")
    nx, f0, g0 = model.nx, model.f, model.g
    cols = tuple(model.inputs.index(n) for n in names)

    def split(x: Any, u: Any) -> tuple[Any, Any, tuple]:
        xs = unpack(x)
        us = list(unpack(u))
        for c, p in zip(cols, xs[nx::k], strict=True):
            us[c] = p  # the state where the model reads the input
        return pack(*xs[:nx]), pack(*us), xs

    def f(t: Any, x: Any, u: Any, th: Any) -> Any:
        xa, ua, xs = split(x, u)
        chains = (xs[nx + j * k:nx + (j + 1) * k] for j in range(len(names)))
        return pack(*unpack(f0(t, xa, ua, th)), *(v for c in chains for v in (*c[1:], 0.0 * c[0])))

    def g(t: Any, x: Any, u: Any, th: Any) -> Any:
        xa, ua, xs = split(x, u)
        return pack(*unpack(g0(t, xa, ua, th)), *xs[nx::k])

    states = tuple(s for n in names for s in surface_state_names(n, k))
    units = {**model.units, **{s: model.units.get(n, "-") + "/s" * i for n in names
                               for i, s in enumerate(surface_state_names(n, k))}}
    return replace(model, name=f"{model.name}_sensed", states=(*model.states, *states),
                   outputs=(*model.outputs, *names), f=f, g=g, units=units, linear=None,
                   constants={**model.constants, ORDER_KEY: float(k)},
                   description=f"{model.description}; {', '.join(names)} read as a measurement (surface states)")


def augment_segment(segment: Maneuver, plain: Model, names: Sequence[str], order: int | None = None) -> Maneuver:
    """A plain model's segment for the augmented one: the readings of ``names`` (its input columns) appended as
    outputs, the initial surface the first reading, its derivatives 0."""
    cols = [plain.inputs.index(n) for n in names]
    if not cols:
        return segment
    k = ORDER if order is None else order
    readings = segment.u[:, cols]
    x0 = np.concatenate([np.asarray(segment.x0, float), np.ravel([(r, *[0.0] * (k - 1)) for r in readings[0]])])
    return replace(segment, z=np.column_stack([segment.z, readings]), x0=x0)


def like(model: Model, segments: Sequence[Maneuver]) -> list[Maneuver]:
    """Segments of ``model``'s plain model (the same inputs) as ``model`` takes them: augmented when ``model`` is,
    else unchanged."""
    names = sensed_inputs(model)
    if not names:
        return list(segments)
    k = int(model.constants[ORDER_KEY])
    return [augment_segment(s, model, names, k) for s in segments]


def process_noise(base: Mapping[str, Any], names: Sequence[str], order: int | None = None) -> dict[str, Any]:
    """The plain process-noise table with the surface states' entries: F_<n>_pos held at 0 (the surface moves
    through its rate; free with order 1, a random walk), every derivative's free from ``F_START`` (with order 3 a rate
    noise takes a servo's kink, an acceleration noise a smooth input's curvature) unless ``base`` already states it
    (a warm start)."""
    out = dict(base)

    def put(state: str, entry: dict[str, Any]) -> None:
        if state not in out and f"F_{state}" not in out:  # either key names the state (build_problem)
            out[state] = entry

    for n in names:
        pos, *derivatives = surface_state_names(n, order)
        put(pos, {"start": 0.0, "free": False} if derivatives else {"start": F_START[0], "lower": 0.0})
        for j, s in enumerate(derivatives, start=1):
            put(s, {"start": F_START[j], "lower": 0.0})
    return out


def warm_noise(names: Sequence[str], warm: Mapping[str, float], order: int | None = None) -> dict[str, Any]:
    """The chains' process-noise entries of a warm start (``experiment.warm_starts``): each F_<chain state> that the
    converged estimate ``warm`` holds (its free entries) as the start value, free and ≥ 0 as ``process_noise``'s;
    ``process_noise`` keeps them, so the Monte Carlo run's chain starts where the study flight's converged too."""
    return {s: {"start": float(warm[f"F_{s}"]), "lower": 0.0}
            for n in names for s in surface_state_names(n, order) if f"F_{s}" in warm}


def for_filter_error(structure: Any, segments: Sequence[Maneuver], noise: Mapping[str, Any],
                     ) -> tuple[Model, list[Maneuver], dict[str, Any]]:
    """The model, segments and process-noise table the filter error estimates for a study ``Structure`` on its
    ``segments`` with the process noise ``noise``: augmented by the structure's ``sensed`` inputs (``study.estimate``
    and whoever rebuilds a filter-error problem from its result)."""
    if not structure.sensed:
        return structure.model, list(segments), dict(noise)
    m = augment_model(structure.model, structure.sensed)
    return m, like(m, segments), process_noise(noise, structure.sensed)


def plain_result(result: EstimationResult, plain: Model) -> EstimationResult:
    """A filter-error ``result`` of the augmented model in the layout of the ``plain`` one: the chains' F and x0
    entries, their states and the readings' outputs dropped (R, F and K the plain rows). The validation report
    takes the estimate in that form (``experiment._check``): its open-loop proof of match simulates the plain model
    on the validation maneuvers, with the reading as the input, where the augmented model would hold the surface."""
    chain = [s for s in result.state_names if s not in plain.states]
    if not chain:
        return result
    drop = {f"F_{s}" for s in chain}
    x0 = tuple(f"x0_{s}@" for s in chain)
    keep = np.array([n not in drop and not n.startswith(x0) for n in result.names])
    kept = {n for n, k in zip(result.names, keep, strict=True) if k}
    free_keep = [i for i, n in enumerate(result.free_names) if n in kept]
    oi = [i for i, n in enumerate(result.output_names) if n in plain.outputs]
    si = [i for i, n in enumerate(result.state_names) if n in plain.states]
    R = np.asarray(result.R, float)
    F = None if result.F is None else np.asarray(result.F, float)
    return replace(
        result, names=tuple(n for n in result.names if n in kept), values=result.values[keep],
        free=result.free[keep], std=result.std[keep],
        kinds=tuple(k for k, m in zip(result.kinds, keep, strict=True) if m),
        free_names=tuple(result.free_names[i] for i in free_keep),
        correlation=result.correlation[np.ix_(free_keep, free_keep)],
        information=_marginal_information(result.information, free_keep), history_values=result.history_values[:, keep],
        output_names=tuple(result.output_names[i] for i in oi), state_names=tuple(result.state_names[i] for i in si),
        outputs=tuple(y[:, oi] for y in result.outputs), measured=tuple(z[:, oi] for z in result.measured),
        R=R[oi] if R.ndim == 1 else R[np.ix_(oi, oi)],
        F=None if F is None else (F[si] if F.ndim == 1 else F[np.ix_(si, si)]),
        K=None if result.K is None else tuple(np.asarray(k)[np.ix_(si, oi)] for k in result.K),
        correlated=tuple(c for c in result.correlated if c[0] in kept and c[1] in kept),
        prior=None if result.prior is None else result.prior[keep],
        prior_std=None if result.prior_std is None else result.prior_std[keep])


def plain_problem(result: EstimationResult, problem: Problem, structure: Any) -> Problem:
    """The plain model's filter-error problem of ``structure`` in the layout of ``plain_result(result, ...)``: its
    segments without the readings' outputs and the chains' initial states, the estimates as start values with the
    result's free flags."""
    plain = structure.model
    n_out, nx = plain.ny, plain.nx
    segments = [replace(m, z=m.z[:, :n_out], x0=np.asarray(m.x0)[:nx]) for m in problem.maneuvers]
    free = dict(zip(result.names, map(bool, result.free), strict=True))
    value = dict(zip(result.names, map(float, result.values), strict=True))
    table = {n: {"start": value[n], "free": free[n]} for n in plain.parameters}
    noise = {s: {"start": value[f"F_{s}"], "free": free[f"F_{s}"]} for s in plain.states}
    return build_problem(plain, segments, table, process_noise=noise)


def _marginal_information(info: np.ndarray, keep: Sequence[int]) -> np.ndarray:
    """The information of the entries ``keep`` with the others estimated beside them (the Schur complement
    I_kk − I_kd I_dd⁺ I_dk, the inverse of the covariance's kk block): the kk block alone would be their information
    with the chain's entries known, its inverse smaller than the σ the result reports."""
    info = np.asarray(info, float)
    drop = [i for i in range(info.shape[0]) if i not in set(keep)]
    kk = info[np.ix_(keep, keep)]
    if not drop:
        return kk
    kd = info[np.ix_(keep, drop)]
    return kk - kd @ np.linalg.pinv(info[np.ix_(drop, drop)]) @ kd.T
