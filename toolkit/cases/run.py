"""Running a loaded case: one estimator with the case's settings, equation-error start values, a split into
estimation and validation parts."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from toolkit.cases.case import Case
from toolkit.cases.settings import METHODS, _options
from toolkit.errors import InputError, SpecError
from toolkit.estimation import delays
from toolkit.estimation.problem import Maneuver, Problem, build_problem
from toolkit.estimation.result import EstimationResult


def split_case(case: Case, at_s: float) -> Case:
    """The case estimated on its single maneuver up to ``at_s`` seconds and validated on the rest (a
    [[validation]] segment starting at the measured states, as ``load_case`` builds one)."""
    if len(case.problem.maneuvers) != 1:
        raise SpecError(f"{case.path}: splitting needs a case with one maneuver, it has "
                        f"{len(case.problem.maneuvers)}")
    m = case.problem.maneuvers[0]
    k = int(np.searchsorted(m.time, m.time[0] + float(at_s)))
    if not 2 <= k <= m.n - 2:
        raise InputError(f"{case.path}: split at {at_s:g} s leaves fewer than two samples on one side "
                         f"(record {m.time[-1] - m.time[0]:g} s)")
    model = case.model
    x0 = m.x0.copy()
    for j, s in enumerate(model.states):
        if s in model.outputs:
            x0[j] = m.z[k, model.outputs.index(s)]
    est = Maneuver(m.name, m.time[:k], m.u[:k], m.z[:k], m.x0, m.input_rule)
    val = Maneuver(f"{m.name}_after_{at_s:g}s", m.time[k:] - m.time[k], m.u[k:], m.z[k:], x0, m.input_rule)
    p = case.problem
    return replace(case, problem=Problem(model, (est,), p.parameters, p.sys_index, p.noise_index, p.x0_index,
                                         p.output_names), validation=(val, *case.validation))


def start_from_equation_error(case: Case) -> Case:
    """The case with the free model parameters started at their equation-error estimates (book Ch. 6)."""
    from toolkit.estimation.eem import EEMOptions, equation_error

    eem = equation_error(delays.applied(case.problem), _options(EEMOptions, case.settings.get("eem", {}),
                                                f"{case.path} [settings.eem]"))
    est = dict(zip(eem.names, eem.values, strict=True))
    values = np.array([est[p.name] if p.kind == "model" and p.free and p.name in est else p.value
                       for p in case.problem.parameters])
    return replace(case, problem=case.problem.with_values(values))


def estimate(case: Case, method: str = "fem", **overrides: Any) -> Any:
    """Run ``method`` (fem, fem-linear, oem, eem) on a loaded case with its settings (plus overrides)."""
    from toolkit.estimation.eem import EEMOptions, equation_error
    from toolkit.estimation.fem import FEMOptions, filter_error
    from toolkit.estimation.fem_linear import filter_error_linear
    from toolkit.estimation.oem import OEMOptions, output_error

    if method not in METHODS:
        raise InputError(f"unknown method '{method}' (use {', '.join(METHODS)})")
    given = {**case.settings.get(method, {}), **overrides}
    where = f"{case.path} [settings.{method}]"
    if method == "oem":
        return output_error(case.problem, _options(OEMOptions, given, where))
    if method == "eem":  # the inputs as given: shifted by the start values of any [delays]
        return equation_error(delays.applied(case.problem), _options(EEMOptions, given, where))
    if case.problem.noise_index is None:
        raise SpecError(f"{case.path}: filter error needs a [process_noise] table (one entry per state)")
    if method == "fem":
        return filter_error(case.problem, _options(FEMOptions, given, where))
    if any(p.kind == "delay" and p.free for p in case.problem.parameters):
        raise SpecError(f"{case.path} [delays]: fem-linear has analytic sensitivities without the input shift; "
                        "estimate the delays with fem or oem (or fix them: free = false)")
    return filter_error_linear(delays.applied(case.problem), _options(FEMOptions, given, where))


def validation_values(case: Case, result: EstimationResult) -> dict[str, np.ndarray]:
    """Per validation maneuver with ``biases``: the result's value vector with those parameters set — given, or
    "estimated" by output error on that maneuver with every other parameter fixed at the result. The values go
    where the validation reads a new maneuver's θ (the shared entry, or the first maneuver's copy)."""
    from toolkit.estimation.oem import OEMOptions, output_error
    from toolkit.estimation.validation.metrics import result_problem

    p = result_problem(result, case.problem)
    base = np.asarray(result.values, float)
    theta0 = {n: float(base[p.sys_index[0, j]]) for j, n in enumerate(case.model.parameters)}
    out = {}
    for m in case.validation:
        spec = case.validation_biases.get(m.name)
        if not spec:
            continue
        values = dict(theta0)
        values.update({n: float(v) for n, v in spec.items() if v != "estimated"})
        fit = [n for n, v in spec.items() if v == "estimated"]
        if fit:
            sub = build_problem(case.model, [m], {n: {"start": values[n], "free": n in fit} for n in values})
            res = output_error(sub, OEMOptions())
            values.update({n: res.value(n) for n in fit})
        v = base.copy()
        for j, n in enumerate(case.model.parameters):
            v[p.sys_index[0, j]] = values[n]
        out[m.name] = v
    return out
