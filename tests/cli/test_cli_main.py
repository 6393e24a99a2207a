"""The CLI's own behaviour, common to every verb: exit codes, ``--json PATH`` written from the verb's result and
never on an error, and the start-up that imports only the verb named (toolkit/cli.py)."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit.commands
from toolkit.cli import build_parser, main
from toolkit.timehistory import TimeHistory

ROOT = Path(__file__).resolve().parents[2]
VERB_FILES = sorted(i.name for i in pkgutil.iter_modules(toolkit.commands.__path__) if not i.name.startswith("_"))
DOUBLET = ["design-input", "--kind", "doublet", "--omega-n", "5", "--amplitude-deg", "2", "--rate-hz", "50",
           "--no-figure"]


def test_no_verb_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage: python -m toolkit" in capsys.readouterr().out


def test_json_holds_the_verbs_result(tmp_path: Path) -> None:
    out, js = tmp_path / "u.csv", tmp_path / "r.json"
    assert main([*DOUBLET, "--out", str(out), "--json", str(js)]) == 0
    rep = json.loads(js.read_text(encoding="utf-8"))
    assert rep["input_file"] == str(out)
    assert rep["peak"] == pytest.approx(float(np.max(np.abs(TimeHistory.load(out)["de"]))))


def test_an_error_exits_2_and_leaves_the_json_file_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    js = tmp_path / "r.json"
    js.write_text("earlier result\n", encoding="utf-8")
    assert main([*DOUBLET, "--out", str(tmp_path / "u.txt"), "--json", str(js)]) == 2
    assert capsys.readouterr().err.startswith(f"error: --out {tmp_path / 'u.txt'}: use a .csv or .npz file")
    assert js.read_text(encoding="utf-8") == "earlier result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]  # no input file, no temporary left


@pytest.mark.parametrize("module", VERB_FILES)
def test_each_verb_is_found_by_its_own_name(module: str) -> None:
    """``python -m toolkit VERB`` builds the parser of that verb alone (its module named after it): the others'
    imports (JSBSim, Dask, matplotlib) stay out of its start-up."""
    _, all_verbs = build_parser()
    verb = next(v for v, mod in all_verbs.items() if mod.__name__ == f"toolkit.commands.{module}")
    _, alone = build_parser(verb)
    assert list(alone) == [verb]


def test_a_verb_starts_without_importing_the_others() -> None:
    code = ("import sys; from toolkit.cli import build_parser; build_parser('design-input'); "
            "print(sorted(m for m in sys.modules if m.startswith('toolkit.commands.')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert res.stdout.strip() == "['toolkit.commands.design_input']"
