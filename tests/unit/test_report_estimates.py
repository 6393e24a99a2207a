"""estimates.json for downstream tools (issue 24, acceptance 5): run, verdicts, units, correlation matrix, modes,
whiteness, Theil U, Monte Carlo statistics and the decision, from a real (small, numpy) study result."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
from test_report_fixture import build_report

from toolkit.report.estimates import deterministic, study_document


def _tables(rep):
    return {c.model: {c.method: {"converged": c.converged}} for c in rep.scorecards}


def test_document_carries_what_downstream_tools_need() -> None:
    rep = build_report()
    mc_row = {"model": "longitudinal", "method": "oem", "name": "Mq", "truth": -2.04, "runs": 3, "mean": -2.05,
              "bias": -0.01, "std": 0.02, "rmse": 0.022, "mean_crb": 0.018, "std_over_crb": 1.11,
              "coverage_2sigma": 1.0}
    rep = replace(rep, monte_carlo={"runs": 3, "rows": [mc_row]})
    doc = study_document(rep, _tables(rep))
    json.dumps(doc, allow_nan=True)  # JSON-serialisable as it stands
    assert doc["run"]["run_id"] == rep.run_id and doc["run"]["spec_sha256"] == rep.spec.sha256
    assert doc["decision"]["go"] in (True, False) and doc["decision"]["differences"]
    entry = doc["models"]["longitudinal"]["oem"]
    fit = rep.fits[0]
    assert entry["converged"] is True  # the estimate tables are kept as they are
    assert entry["verdict"] in ("ACCEPT", "REVIEW") and entry["verdict_line"].startswith(entry["verdict"])
    assert entry["units"]["Zw"] == "(m/s²)/(m/s)" and entry["units"]["Mde"] == "(rad/s²)/(rad)"
    rho = np.array(entry["correlation"]["matrix"])
    assert entry["correlation"]["names"] == list(fit.names) and rho.shape == (len(fit.names),) * 2
    assert np.allclose(np.diag(rho), 1.0) and np.allclose(rho, rho.T)
    assert set(entry["validation"]) == {v.maneuver for v in rep.validations}
    theil = next(iter(entry["validation"].values()))["theil_u"]
    assert set(theil) == set(rep.validations[0].output_names) and all(0 <= u < 1 for u in theil.values())
    mq = entry["monte_carlo"]["parameters"]["Mq"]
    assert entry["monte_carlo"]["runs"] == 3 and abs(mq["bias_sigma"] + 0.5) < 1e-12
    assert mq["std_over_crb"] == 1.11 and mq["coverage"] == 1.0


def test_deterministic_part_is_the_same_for_two_run_ids() -> None:
    rep = build_report()
    a = study_document(rep, _tables(rep))
    b = study_document(replace(rep, run_id="other"), _tables(rep))
    assert a != b and deterministic(a) == deterministic(b)


def test_a_rehearsal_beyond_a_limit_makes_the_card_not_flyable() -> None:
    """Issue 23, defect 2: a maneuver whose rehearsal breaks a knock-it-off limit is named with the quantity and
    both values; the decision is NO-GO and says NOT FLYABLE AS PLANNED."""
    from toolkit.report.cards import envelope_violations
    from toolkit.report.decision import decide

    rep = build_report()
    assert envelope_violations(rep) == []
    m = rep.maneuvers[0]
    bad = replace(m, excursions={**m.excursions, "bank_rad": 1.0, "nz_max": 3.44})
    rep = replace(rep, maneuvers=(bad, *rep.maneuvers[1:]))
    lines = envelope_violations(rep)
    assert any(f"'{m.spec.name}': bank 57° in the rehearsal, limit 45°" in x for x in lines), lines
    assert any("load factor" in x and "0.0–2.5 g" in x for x in lines), lines
    d = decide(rep)
    assert not d.go and any("NOT FLYABLE AS PLANNED" in r for r in d.reasons)
