"""Issue 22 acceptance 1: the HFB-320 filter-error reference from the same data in other file forms.

(a) a MATLAB ``.mat`` written by the ``export`` verb (columns by the variables' names), (b) a CSV with a header
line and named columns (other names than the model's, mapped in [data.columns]) reproduce the reference case's
estimates and σ to the printed digits (6 significant, ``estimate``'s table); (c) the rows split into two files,
estimated together as two maneuvers starting at measured initial states, land within 1σ of the reference
table. The converted files are written in tmp_path; the shared data are read in place, never copied here.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from toolkit.cases import estimate, load_case
from toolkit.cli import main
from toolkit.errors import ToolkitWarning
from toolkit.paths import project_root
from toolkit.timehistory import TimeHistory

pytestmark = pytest.mark.reference

CASE = project_root() / "maneuvers" / "reference" / "hfb320_lon.toml"
DATA = "flight_test/hfb320_lon/hfb320_1_10.asc"
COLUMNS = {"de": 2, "thrust": 4, "V": 5, "alpha": 6, "theta": 7, "q": 8, "qdot": 9, "ax": 10, "az": 11}
UNITS = {"de": "rad", "thrust": "N", "V": "m/s", "alpha": "rad", "theta": "rad", "q": "rad/s", "qdot": "rad/s^2",
         "ax": "m/s^2", "az": "m/s^2"}
SPLIT_ROW = 300  # rows 1-300 and 301-601: the 3-2-1-1 and the pulse of the record in separate files
WITHIN_SIGMA = 1.0  # acceptance 1(c)


def _fmt(x: float) -> str:
    return f"{x:.6g}"  # the digits estimate's table prints


def _tail(case_text: str) -> str:
    """The reference case file from [model] on (model, initial states, parameters, noise, settings)."""
    return case_text[case_text.index("[model]"):]


def _run(path: Path):
    with pytest.warns(ToolkitWarning):
        return estimate(load_case(path), "fem")


@pytest.fixture(scope="module")
def rows() -> np.ndarray:
    from tests.conftest import require_shared

    return np.loadtxt(require_shared(DATA))


@pytest.fixture(scope="module")
def reference():
    return _run(CASE)


def _same_digits(res, ref) -> None:
    assert res.converged and res.iterations == ref.iterations
    for name in ref.names:
        assert _fmt(res.value(name)) == _fmt(ref.value(name)), name
        assert _fmt(res.sigma(name)) == _fmt(ref.sigma(name)), name
    assert _fmt(res.cost) == _fmt(ref.cost)


def test_mat_written_by_export_reproduces_the_reference(tmp_path: Path, rows: np.ndarray, reference) -> None:
    rec = TimeHistory(rows[:, 0], {n: rows[:, c - 1] for n, c in COLUMNS.items()}, UNITS)
    rec.save(tmp_path / "hfb.npz")
    assert main(["export", str(tmp_path / "hfb.npz"), "--format", "mat", "--out", str(tmp_path / "hfb.mat")]) == 0
    text = CASE.read_text(encoding="utf-8")
    # columns by the .mat variable names (the model's channel names): no [data.columns]; time rebuilt as k*dt as the
    # reference case does (the time variable of the file would do, but CmV, 0.99-correlated with Cm0, moves in
    # its 6th digit with the 1e-17 s rounding of the written times)
    (tmp_path / "hfb.toml").write_text(f'name = "hfb_mat"\n[data]\nfile = "hfb.mat"\ndt = 0.1\n{_tail(text)}',
                                       encoding="utf-8")
    _same_digits(_run(tmp_path / "hfb.toml"), reference)


def _csv(path: Path, rows: np.ndarray) -> None:
    head = ["t[s]"] + [f"{n.upper()}_meas[{UNITS[n]}]" for n in COLUMNS]
    lines = [",".join(head)] + [",".join(repr(float(v)) for v in (r[0], *(r[c - 1] for c in COLUMNS.values())))
                                for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _columns_by_name() -> str:
    return "[data.columns]\n" + "".join(f'{n} = "{n.upper()}_meas"\n' for n in COLUMNS)


def test_csv_with_a_header_reproduces_the_reference(tmp_path: Path, rows: np.ndarray, reference) -> None:
    _csv(tmp_path / "hfb.csv", rows)
    text = CASE.read_text(encoding="utf-8")
    (tmp_path / "hfb.toml").write_text(f'name = "hfb_csv"\n[data]\nfile = "hfb.csv"\ndt = 0.1\n{_columns_by_name()}'
                                       f"{_tail(text)}", encoding="utf-8")
    _same_digits(_run(tmp_path / "hfb.toml"), reference)


def test_two_files_as_two_maneuvers_from_measured_states_within_one_sigma(tmp_path: Path, rows: np.ndarray,
                                                                         reference) -> None:
    _csv(tmp_path / "part1.csv", rows[:SPLIT_ROW])
    _csv(tmp_path / "part2.csv", rows[SPLIT_ROW:])
    tail = re.sub(r"\[initial_state\][^\[]*", "", _tail(CASE.read_text("utf-8")))  # the given x0 out
    (tmp_path / "hfb.toml").write_text(
        f'name = "hfb_two"\ninitial_state = "measured"\n[data]\nfile = ["part1.csv", "part2.csv"]\ndt = 0.1\n'
        f"{_columns_by_name()}{tail}", encoding="utf-8")
    case = load_case(tmp_path / "hfb.toml")
    assert [m.name for m in case.problem.maneuvers] == ["part1", "part2"]
    assert case.problem.maneuvers[1].x0[0] == pytest.approx(rows[SPLIT_ROW, 4], abs=0.5)  # V about 105 m/s
    with pytest.warns(ToolkitWarning):
        res = estimate(case, "fem")
    assert res.converged, res.stop_reason
    off = {n: (res.value(n) - reference.value(n)) / reference.sigma(n) for n in reference.free_names}
    assert all(abs(v) <= WITHIN_SIGMA for v in off.values()), {n: round(v, 2) for n, v in off.items()}
