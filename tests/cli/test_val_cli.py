"""``python -m toolkit validate``: split a record, validate, --json keys, figures, priors and validation
segments from a case file, one clear error for a bad split."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from toolkit.cases import estimate, load_case
from toolkit.cli import main
from toolkit.errors import ToolkitWarning
from toolkit.paths import project_root

UNSTABLE = project_root() / "maneuvers" / "reference" / "unstable_ac.toml"


def test_split_validation_json_and_figures(tmp_path: Path, capsys, shared_file) -> None:
    shared_file("flight_test/unstable_ac_sim/unStabAC_sim.asc")
    out = tmp_path / "v.json"
    assert main(["validate", str(UNSTABLE), "--method", "fem-linear", "--split-at", "8", "--json", str(out),
                 "--plots", str(tmp_path), "--gain", "recomputed"]) == 0
    doc = json.loads(out.read_text())
    val = doc["validation"]
    assert {m["mode"] for m in val["matches"]} == {"open-loop", "filter"}
    assert {f["output"] for f in val["matches"][0]["fits"]} == {"az", "w", "q"}
    assert val["matches"][0]["samples"] == 251 - 160  # rows after 8 s at dt 0.05
    assert {"verdict", "whiteness", "bounds", "modes", "signs"} <= set(val)
    assert len(doc["plots"]) == 3 and all(Path(p).stat().st_size > 5000 for p in doc["plots"])
    printed = capsys.readouterr().out
    assert "Theil U" in printed and "Ljung-Box" in printed


def test_a_split_outside_the_record_is_one_clear_error(capsys, shared_file) -> None:
    shared_file("flight_test/unstable_ac_sim/unStabAC_sim.asc")
    assert main(["validate", str(UNSTABLE), "--split-at", "100"]) == 2
    assert "split at 100 s" in capsys.readouterr().err


def test_case_file_priors_and_validation_segments(tmp_path: Path, capsys, shared_file) -> None:
    """[parameters.X] prior/prior_std and [[validation]] rows in a case file reach the estimator and validate."""
    shared_file("flight_test/unstable_ac_sim/unStabAC_sim.asc")
    text = UNSTABLE.read_text()
    assert "[parameters]" in text
    case_file = tmp_path / "unstable_prior.toml"
    extra = '\n[[maneuvers]]\nname = "first"\nrows = [1, 160]\n\n[[validation]]\nname = "rest"\nrows = [161, 251]\n'
    case_file.write_text(text + extra)
    case = load_case(case_file)
    assert [m.name for m in case.validation] == ["rest"] and case.problem.maneuvers[0].n == 160
    prior_case = tmp_path / "unstable_prior2.toml"
    with_prior = text.replace("[parameters]", "[parameters.Mq]  # no start: starts at the prior\nprior = -3.7\n"
                              "prior_std = 0.1\n\n[parameters]").replace("\nMq = ", "\n# Mq = ")
    prior_case.write_text(with_prior + extra)
    with pytest.warns(ToolkitWarning, match="correlation"):  # (Zw, Mde) on the 8 s segment
        res = estimate(load_case(prior_case), "fem-linear")
    assert res.prior_names == ("Mq",) and res.sigma("Mq") <= 0.1
    out = tmp_path / "p.json"
    assert main(["validate", str(prior_case), "--method", "fem-linear", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["estimation"]["priors"][0]["name"] == "Mq"
    assert doc["validation"]["matches"][0]["maneuver"] == "rest"
    capsys.readouterr()
    assert main(["estimate", str(prior_case), "--method", "fem-linear"]) == 0
    assert "prior Mq: -3.7 ± 0.1 ->" in capsys.readouterr().out
