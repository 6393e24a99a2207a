"""Issue 20: the Monte Carlo verdict per derivative, the data systems side by side, the change that fixes a failing
derivative, and the GO / NO-GO reading the flight's data system (toolkit.report.data_systems, decision, estimates)."""

from __future__ import annotations

from dataclasses import replace

from test_report_fixture import build_report

from toolkit.report.data_systems import comparison, fixes, mc_verdict
from toolkit.report.decision import decide
from toolkit.report.estimates import study_document
from toolkit.report.html import render_html


def _row(name: str, bias: float, std: float, ratio: float, truth: float = -10.0) -> dict:
    rmse = (bias**2 + std**2) ** 0.5
    return {"model": "longitudinal", "method": "fem", "name": name, "truth": truth, "runs": 20, "converged": 20,
            "mean": truth + bias, "bias": bias, "std": std, "rmse": rmse, "mean_crb": std / ratio,
            "std_over_crb": ratio, "bias_sigma": bias / std, "coverage_2sigma": 0.9}


def _mc(suites: dict[str, list[dict]]) -> dict:
    first = next(iter(suites))
    return {"runs": 20, "rows": suites[first], "suite": first,
            "suites": {s: {"description": f"{s} data system. More words.", "rows": r} for s, r in suites.items()}}


GOOD = [_row(n, 0.01, 0.2, 1.0) for n in ("CLalpha", "Cmalpha", "Cmq", "Cmde")]


def test_mc_verdict_reads_bias_bound_and_accuracy() -> None:
    assert mc_verdict(_row("Cmq", 0.01, 0.2, 1.0)).word == "good"
    assert mc_verdict(_row("Cmq", 0.1, 0.2, 1.0)).word == "fair"  # bias 0.5 σ_emp
    assert mc_verdict(_row("Cmq", 0.3, 0.2, 1.0)).word == "poor"  # bias 1.5 σ_emp
    assert mc_verdict(_row("Cmq", 0.01, 0.2, 2.0)).text() == "fair (σ_emp/CRB 2.00)"
    assert mc_verdict(_row("Cmq", 0.01, 3.0, 1.0)).word == "poor"  # RMSE 30 % of |truth|
    assert mc_verdict({**_row("Cmq", 0.0, 0.2, 1.0), "std": None}).word == "fair"  # one run


def test_failing_derivative_names_the_flown_change_that_fixes_it() -> None:
    rep = build_report()
    bad = [*GOOD[:2], _row("Cmq", 0.5, 0.2, 1.0), GOOD[3]]
    rep = replace(rep, monte_carlo=_mc({"fti": GOOD, "ardupilot": bad, "ardupilot_fastlog": GOOD}))
    lines = fixes(rep)
    assert len(lines) == 1 and lines[0].startswith("Cmq (longitudinal FEM): poor (bias +2.50 σ_emp")
    assert "'fti' (fti data system.)" in lines[0] and "'ardupilot_fastlog'" in lines[0]
    d = decide(rep)
    assert not d.go
    assert any("data system 'ardupilot'" in r and "Cmq bias +2.50" in r for r in d.reasons)
    assert any(r.startswith("fix: Cmq") for r in d.reasons)
    assert not any("did not fly the flight's data system" in r for r in d.reasons)
    table = comparison(rep)
    assert [s["name"] for s in table["suites"]] == ["fti", "ardupilot", "ardupilot_fastlog"]
    cmq = next(r for r in table["rows"] if r["name"] == "Cmq")
    assert cmq["primary"] and cmq["cells"][1].endswith("— poor") and cmq["cells"][0].endswith("— good")
    html = render_html(rep)
    assert 'id="data-systems"' in html
    assert "ardupilot_fastlog" in html and "measured by flying the change" in html
    entry = study_document(rep, {"longitudinal": {"fem": {}}})["models"]["longitudinal"]["fem"]
    ds = entry["monte_carlo"]["data_systems"]
    assert set(ds) == {"fti", "ardupilot", "ardupilot_fastlog"}
    assert ds["ardupilot"]["Cmq"]["verdict"].startswith("poor") and ds["fti"]["Cmq"]["verdict"] == "good"
    assert entry["monte_carlo"]["parameters"]["Cmq"]["bias_sigma"] == GOOD[2]["bias"] / GOOD[2]["std"]


def test_decision_without_the_flight_data_system_is_no_go() -> None:
    rep = build_report()
    rep = replace(rep, monte_carlo=_mc({"fti": GOOD}))
    d = decide(rep)
    assert any("did not fly the flight's data system" in r for r in d.reasons)
    assert any("data system 'fti'" in e for e in d.evidence)  # the planned suite's Monte Carlo holds
    assert fixes(rep) == []


def test_without_a_good_alternative_the_most_accurate_flown_one_is_named() -> None:
    rep = build_report()
    bad = [*GOOD[:2], _row("Cmq", 0.5, 0.2, 1.0), GOOD[3]]
    closer = [*GOOD[:2], _row("Cmq", 0.2, 0.2, 2.0), GOOD[3]]  # fair (σ/CRB 2), RMSE 2.8 % against 5.4 %
    worse = [*GOOD[:2], _row("Cmq", 0.5, 0.4, 1.0), GOOD[3]]
    rep = replace(rep, monte_carlo=_mc({"ardupilot": bad, "ardupilot_vanes": worse, "ardupilot_fastlog": closer}))
    (line,) = fixes(rep)
    assert "no flown data system identifies it well" in line
    assert line.endswith("the most accurate flown: 'ardupilot_fastlog' (RMSE 2.8 % of truth)")


def test_differences_say_how_the_rehearsal_moved_the_surfaces() -> None:
    from toolkit.report.decision import differences

    rep = build_report()
    own = next(d for d in differences(rep) if d.startswith("input:"))
    assert "aircraft's own flight-control system" in own and "measured positions" in own
    note = "actuator: the c172p FCS moves da, dr to a step command within one frame"
    lagged = next(d for d in differences(replace(rep, notes=(*rep.notes, note))) if d.startswith("input:"))
    assert "rehearsal actuator" in lagged
    for suite in ("ardupilot", "ardupilot_vanes_fastlog"):  # every suite that logs servo commands
        logged = replace(rep, spec=replace(rep.spec, sensor_suite=suite))
        assert "logged servo outputs" in next(d for d in differences(logged) if d.startswith("input:"))
