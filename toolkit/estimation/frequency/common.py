"""What both frequency-domain estimators share: options, the band, the transformed data, the parameter vector.

The parameter vector is the problem's (without process noise) plus, per input, a time delay ``tau_<input>`` [s]
(fixed at 0 unless named in ``FDOptions.delays``) and, per maneuver and state, the real constant
``dx_<state>@<maneuver>`` = x(0) − x(T): on the harmonic frequencies k/T of the record the finite Fourier
transform of ẋ is jω x̃ + x(T) − x(0) (integration by parts, Morelli & Klein 2016, Ch. 7), so the
initial and final states enter every frequency as one real number per state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation.frequency.fourier import INTERPOLATIONS, Spectra, harmonic_band, spectra
from toolkit.estimation.frequency.system import SystemForm
from toolkit.estimation.input_rule import CUBIC
from toolkit.estimation.problem import Maneuver, Parameter, Problem
from toolkit.estimation.result import EstimationResult

DEFAULT_BAND_HZ = (0.1, 1.5)  # rigid-body band of M&K 2016's flight-test examples (Ch. 7): 0.1-1.5 Hz
NOT_IDENTIFIED = 1e-9  # a sensitivity column below this fraction of the largest (scaled): the parameter does not enter
RESIDUALS = ("white", "process")  # fd-oem: measurement noise only, or process noise through the dynamics too
SMOOTH_BINS = 5  # residual spectrum: moving average over 5 neighbouring frequencies (2 on either side)


@dataclass(frozen=True)
class FDOptions:
    """Settings of ``fd-oem`` and ``fd-eem`` (docs/frequency.md)."""

    band_hz: tuple[float, float] = DEFAULT_BAND_HZ
    harmonic_step: int = 1  # every n-th harmonic of 1/T inside the band
    delays: tuple[str, ...] = ()  # inputs with an estimated time delay (fd-oem)
    fixed: tuple[str, ...] = ()  # parameters held at their start values (e.g. trim-level CL0, Cm0: zero frequency)
    max_iterations: int = 50
    tolerance: float = 1e-6  # relative change of the cost (fd-oem) or of the parameters (fd-eem)
    max_halvings: int = 10
    start: str = "eem"  # fd-oem start values: "eem" (Fourier-transform regression when states are measured) or "case"
    smooth_bins: int = SMOOTH_BINS
    residual: str = "white"  # fd-oem residual spectrum: "white" (one S_vv) or "process" (process noise, fdnoise.py)
    input_interpolation: str | None = None  # inputs between samples: "linear" (the textbook's RK4 input rule,
    # Jategaonkar 2015 Sect. 3.3) or "cubic" (smooth inputs); None: each maneuver's input_rule, as the time-domain
    # methods take it (``input_interpolation``); outputs and states are always cubic

    def __post_init__(self) -> None:
        band = tuple(float(b) for b in self.band_hz)
        if len(band) != 2 or not 0.0 < band[0] < band[1]:
            raise InputError(f"band_hz must be (F0, F1) with 0 < F0 < F1, got {self.band_hz!r}")
        object.__setattr__(self, "band_hz", band)
        object.__setattr__(self, "delays", tuple(self.delays))
        object.__setattr__(self, "fixed", tuple(self.fixed))
        if self.start not in ("eem", "case"):
            raise InputError(f"start must be 'eem' or 'case', got {self.start!r}")
        if self.residual not in RESIDUALS:
            raise InputError(f"residual must be one of {', '.join(RESIDUALS)}, got {self.residual!r}")
        if self.input_interpolation is not None and self.input_interpolation not in INTERPOLATIONS:
            raise InputError(f"input_interpolation must be one of {', '.join(INTERPOLATIONS)}, got "
                             f"{self.input_interpolation!r}")
        if self.smooth_bins < 1 or self.smooth_bins % 2 == 0:
            raise InputError(f"smooth_bins must be a positive odd number, got {self.smooth_bins}")


def input_interpolation(options: FDOptions, m: Maneuver) -> str:
    """How maneuver ``m``'s inputs are transformed: ``options.input_interpolation`` when set, else the maneuver's
    input rule (``toolkit.estimation.input_rule``: its "cubic" mid-step inputs are the cubic interpolant's, its
    "linear" the linear one's), so that fd-oem and fd-eem read the samples as the time-domain methods do. On a
    sampled smooth input the linear interpolant's transform has the gain ≈ 1 − (ωΔt)²/12, the time-domain linear
    rule's (docs/frequency.md: Zδe +0.35 % at Δt 0.02 s, +2.3 % at 0.05 s; cubic ≤ 0.004 %)."""
    if options.input_interpolation is not None:
        return options.input_interpolation
    return "cubic" if m.input_rule == CUBIC else "linear"


def interpolation_setting(options: FDOptions, maneuvers: Sequence[Maneuver]) -> dict[str, Any]:
    """The result's record of the interpolations taken: one, or per maneuver where they differ."""
    taken = {m.name: input_interpolation(options, m) for m in maneuvers}
    one = set(taken.values())
    return {"input_interpolation": one.pop() if len(one) == 1 else taken}


@dataclass(frozen=True)
class FDProblem:
    """The extended problem and the transformed data of every maneuver."""

    problem: Problem  # with the delay and dx entries appended
    data: tuple[Spectra, ...]
    system: SystemForm
    n_model: int  # number of leading entries that are the original problem's
    delay_index: np.ndarray  # (nu,) columns of tau_<input>
    dx_index: np.ndarray  # (n_maneuvers, nx) columns of dx_<state>@<maneuver>

    def theta(self, values: np.ndarray, k: int) -> np.ndarray:
        return values[self.problem.sys_index[k]]


def reference_point(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """x_ref, u_ref of a linearised model: the time mean of the measured states (x0 where a state is not
    measured) and of the inputs, over all maneuvers."""
    model = problem.model
    z = np.concatenate([m.z for m in problem.maneuvers])
    u = np.concatenate([m.u for m in problem.maneuvers])
    x0 = problem.maneuvers[0].x0
    x = np.array([z[:, model.outputs.index(s)].mean() if s in model.outputs else x0[i]
                  for i, s in enumerate(model.states)])
    return x, u.mean(axis=0)


def held(problem: Problem, options: FDOptions) -> Problem:
    """The problem without process noise and with ``options.fixed`` held at their values."""
    base = problem.without_noise()
    bad = [n for n in options.fixed if n not in base.names]
    if bad:
        raise InputError(f"fixed: '{bad[0]}' is not a parameter of the problem (parameters: {', '.join(base.names)})")
    return fix(base, set(options.fixed))


def fd_problem(problem: Problem, options: FDOptions) -> FDProblem:
    """Transforms on the harmonic band and the extended parameter vector."""
    base = held(problem, options)
    model = base.model
    bad = [d for d in options.delays if d not in model.inputs]
    if bad:
        raise InputError(f"delays: '{bad[0]}' is not an input of model '{model.name}' (inputs: "
                         f"{', '.join(model.inputs)})")
    data = []
    for m in base.maneuvers:
        T = m.dt * (m.n - 1)
        omega = harmonic_band(*options.band_hz, T, m.dt, options.harmonic_step)
        data.append(spectra(m.u, m.z, m.dt, omega, input_interpolation(options, m)))
    params = list(base.parameters)
    n_model = len(params)
    delay_index = np.arange(n_model, n_model + model.nu)
    for name in model.inputs:
        params.append(Parameter(f"tau_{name}", 0.0, name in options.delays, kind="delay", unit="s"))
    x_ref, u_ref = reference_point(base) if model.linear is None else (None, None)
    system = SystemForm(model, x_ref, u_ref)
    quiet = undriven(system, base)
    dx_index = np.zeros((len(base.maneuvers), model.nx), int)
    for k, m in enumerate(base.maneuvers):
        for i, s in enumerate(model.states):
            dx_index[k, i] = len(params)
            params.append(Parameter(f"dx_{s}@{m.name}", 0.0, not quiet[i], kind="end", unit=model.units.get(s, "-")))
    ext = Problem(model, base.maneuvers, tuple(params), base.sys_index, None, base.x0_index, base.output_names)
    return FDProblem(ext, tuple(data), system, n_model, delay_index, dx_index)


def undriven(system: SystemForm, problem: Problem) -> np.ndarray:
    """States that neither an input nor another state drives (a zero row of B and off-diagonal zeros in A, e.g. a
    gust state fed only by process noise): without process noise they stay at zero, so their end constant
    dx_<state> is held at 0 (estimated, it would only be collinear with the driven states' constants)."""
    m = system.matrices(problem.values[problem.sys_index[0]])
    off = m.A - np.diag(np.diag(m.A))
    return ~(m.B.any(axis=1) | off.any(axis=1))


def fix(problem: Problem, names: set[str]) -> Problem:
    """The problem with the named entries fixed."""
    return replace(problem, parameters=tuple(replace(p, free=False) if p.name in names else p
                                             for p in problem.parameters))


def smoothed_power(r: np.ndarray, bins: int) -> np.ndarray:
    """|r|² averaged over ``bins`` neighbouring frequencies (axis 0), truncated at the band edges: the residual
    power spectrum of a coloured residual (M&K 2016, Ch. 7, error bounds for coloured residuals)."""
    return smoothed(np.abs(r) ** 2, bins)


def smoothed(p: np.ndarray, bins: int) -> np.ndarray:
    """``p`` (real or complex) averaged over ``bins`` neighbouring frequencies (axis 0), truncated at the band
    edges."""
    if bins == 1:
        return p
    kernel = np.ones(bins)
    num = np.apply_along_axis(lambda c: np.convolve(c, kernel, mode="same"), 0, p)
    den = np.convolve(np.ones(p.shape[0]), kernel, mode="same")
    return num / den.reshape((-1,) + (1,) * (p.ndim - 1))


def informative(S: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Columns of sensitivities S (..., p) that are not (numerically) zero, after scaling by |θ| (or 1)."""
    scale = np.maximum(np.abs(values), 1.0)
    norm = np.sqrt(np.sum(np.abs(S.reshape(-1, S.shape[-1])) ** 2, axis=0)) * scale
    return norm > NOT_IDENTIFIED * max(float(norm.max()), 1e-300)


def model_part(result: EstimationResult, names: Sequence[str]) -> EstimationResult:
    """``result`` restricted to its leading entries ``names`` (the problem's own parameters): without the delays
    and end-state constants the frequency domain appends, so that it lines up with the problem it came from (the
    study's validation and report). Correlation and information keep the rows of the remaining free entries."""
    n = len(names)
    if tuple(result.names[:n]) != tuple(names):
        raise InputError(f"{result.method}: the result's parameters do not start with the problem's "
                         f"({', '.join(result.names[:n])} against {', '.join(names)})")
    keep = [i for i, nm in enumerate(result.free_names) if result.names.index(nm) < n]
    pick = np.ix_(keep, keep)
    return replace(result, names=tuple(result.names[:n]), values=result.values[:n], free=result.free[:n],
                   std=result.std[:n], kinds=tuple(result.kinds[:n]),
                   free_names=tuple(result.free_names[i] for i in keep), correlation=result.correlation[pick],
                   information=result.information[pick], history_values=result.history_values[:, :n],
                   correlated=tuple(c for c in result.correlated if c[0] in names and c[1] in names),
                   prior=None if result.prior is None else result.prior[:n],
                   prior_std=None if result.prior_std is None else result.prior_std[:n])


def record(hist_v: list, hist_c: list, values: np.ndarray, cost: float, new_cost: float, tolerance: float) -> bool:
    """Append an accepted iterate to the histories; True when the relative change of the cost is below tolerance."""
    hist_v.append(values.copy())
    hist_c.append(new_cost)
    return abs(new_cost - cost) / max(abs(cost), 1e-300) < tolerance
