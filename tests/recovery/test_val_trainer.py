"""Trainer eigenvalues against the simulator truth (issue 8, acceptance 2), with the study's own experiment.

One rehearsal flight of ``maneuvers/trainer.toml`` (calm air, the spec's master seed) through the study's
``experiment.prepare``/``fly``/``identify``; every filter-error and output-error result is then validated with
``toolkit.estimation.validation.validate`` on the spec's validation maneuvers. About a minute: marked long.
Uses ``Structure.segment`` (the study's maneuver builder) so that the validation data are exactly what the
study feeds the estimators.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import pytest

pytestmark = [pytest.mark.jsbsim, pytest.mark.long]

ROOT = Path(__file__).resolve().parents[2]
TOL_EIGENVALUE = 0.10  # acceptance 2: |λ̂ − λ| / |λ| within 10 % of the truth's eigenvalue


@pytest.fixture(scope="module")
def reports() -> dict:
    from toolkit.estimation import build_problem
    from toolkit.estimation.problem import Problem
    from toolkit.estimation.validation import validate
    from toolkit.study import catalog, stages, surface_states
    from toolkit.study import experiment as ex
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctx = ex.prepare(spec)
        truth_modes = stages.truth(spec.aircraft, ctx.trims[spec.conditions[0].name])[1]
        records = ex.fly(spec, ctx, spec.seed)
        result = ex.identify(spec, ctx, records)
        out = {}
        for model in spec.models:
            trim = ctx.trims[spec.maneuver(model.maneuvers[0]).condition]
            first = records[spec.estimation_maneuvers(model)[0].name]
            st = catalog.build(model.structure, trim, spec.scenario(), tuple(first.measured.names))
            est = [st.segment(records[m.name], ctx.trims[m.condition]) for m in spec.estimation_maneuvers(model)]
            val = [st.segment(records[m.name], ctx.trims[m.condition]) for m in spec.validation_maneuvers(model)]
            for method in model.methods:
                res = result.results.get((model.name, method))
                if res is None:
                    continue
                res = surface_states.plain_result(res, st.model)  # the sensed aileron's chain dropped (FE)
                noise = st.process_noise if method == "fem" else None
                prob = build_problem(st.model, est, {n: res.value(n) for n in st.model.parameters},
                                     process_noise=noise)
                params = tuple(replace(p, free=bool(res.free[res.names.index(p.name)])) for p in prob.parameters)
                prob = Problem(prob.model, prob.maneuvers, params, prob.sys_index, prob.noise_index, prob.x0_index,
                               prob.output_names)
                t = {"V": trim.state["V"], "alpha": trim.state["alpha"], "theta": trim.state["theta"]}
                out[(model.name, method)] = validate(res, prob, val, trim=t, reference_modes=truth_modes)
    return out


@pytest.mark.parametrize(("model", "mode"), [("longitudinal", "short_period"), ("lateral", "dutch_roll")])
def test_filter_error_modes_within_10_percent_of_truth(reports, model: str, mode: str) -> None:
    rep = reports[(model, "fem")]
    (cmp,) = [c for c in rep.mode_comparison if c.name == mode and c.source == "truth"]
    assert cmp.eigenvalue_error < TOL_EIGENVALUE, cmp.to_dict()


def test_every_structure_passes_the_proof_of_match(reports) -> None:
    for key, rep in reports.items():
        assert rep.matches, key
        assert rep.match_ok, (key, [m.theil() for m in rep.matches])
        assert not rep.wrong_signs, key
