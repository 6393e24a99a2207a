"""``python -m toolkit trim|truth|simulate`` end to end, including the bad-input messages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from toolkit.cli import main
from toolkit.timehistory import TimeHistory

pytestmark = pytest.mark.jsbsim


def test_trim_json(tmp_path: Path) -> None:
    out = tmp_path / "trim.json"
    assert main(["trim", "--aircraft", "c172p", "--speed-kts", "100", "--altitude-ft", "3000", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["aircraft"] == "c172p" and data["speed_mps"] == pytest.approx(100 * 1852 / 3600)
    assert {"de", "da", "dr", "throttle"} <= set(data["controls"])


def test_trim_outside_envelope_exit_2() -> None:
    res = subprocess.run([sys.executable, "-m", "toolkit", "trim", "--speed-kts", "90"], capture_output=True,
                         text=True)
    assert res.returncode == 2
    assert res.stderr.startswith("error: trim failed for aircraft 'trainer' at 90.0 kt")
    assert "udot" in res.stderr
    # where the trainer does trim, and a speed inside it (the ladder of level trims, study.template.level_envelope)
    hint = res.stderr.strip().splitlines()[-1]
    assert hint.startswith("hint: trainer trims level from ") and "90.0 kt is above it: try --speed-kts" in hint


def test_a_failed_trim_inside_the_envelope_says_the_speed_is_not_the_cause() -> None:
    from toolkit.commands.trim import envelope_hint
    from toolkit.units import FT, KT

    assert "so the speed is not the cause" in envelope_hint("trainer", 35 * KT, 400 * FT)


def test_truth_json_has_the_documented_keys(tmp_path: Path) -> None:
    out = tmp_path / "truth.json"
    assert main(["truth", "--aircraft", "trainer", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {"condition", "axes", "nondimensional", "dimensional"} <= set(data)
    assert {"Cmalpha", "Clp", "Cnbeta", "CLadot"} <= set(data["nondimensional"])
    assert {"Lp", "Nv", "Yv", "Zw", "Mq", "Mde"} <= set(data["dimensional"])


def test_simulate_doublet_with_sensors_writes_a_record(tmp_path: Path) -> None:
    out = tmp_path / "rec.npz"
    args = ["simulate", "--doublet", "elevator:3:0.4", "--turbulence", "light", "--sensors", "hobby", "--seed", "4",
            "--duration", "5", "--out", str(out)]
    assert main(args) == 0
    rec = TimeHistory.load(out)
    assert rec.dt == pytest.approx(0.02) and rec.duration == pytest.approx(5.0)
    assert rec.meta["seeds"]["turbulence"] == 4 and rec.meta["sensors"]["name"] == "hobby"
    assert main([*args[:-1], str(tmp_path / "again.npz")]) == 0
    assert TimeHistory.load(tmp_path / "again.npz").equals(rec)  # same seeds: bit-identical, metadata included


def test_simulate_csv_inputs(tmp_path: Path) -> None:
    csv = tmp_path / "in.csv"
    csv.write_text("time[s],de[deg],rudder[deg]\n0,0,0\n1,2,0\n1.5,-2,1\n2,0,0\n")
    out = tmp_path / "rec.csv"
    assert main(["simulate", "--inputs", str(csv), "--duration", "3", "--out", str(out)]) == 0
    rec = TimeHistory.load(out)
    trim_de = rec["de"][0]
    assert np.max(rec["de"]) == pytest.approx(trim_de + np.radians(2), abs=1e-12)
    assert np.max(np.abs(rec["r"])) > 0  # the rudder input moved the aircraft in yaw


@pytest.mark.parametrize(("args", "message"), [
    (["--doublet", "elevator:3"], "is not SURFACE:AMPLITUDE_DEG:STEP_S"),
    (["--doublet", "flaps:3:0.4"], "surface 'flaps'"),
    (["--doublet", "elevator:40:0.4"], "outside its travel"),
    (["--turbulence", "stormy"], "turbulence severity 'stormy'"),
    (["--record-hz", "100"], "must divide the integration rate"),
])
def test_simulate_bad_input_messages(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                                     message: str) -> None:
    out = tmp_path / "x.npz"
    assert main(["simulate", "--duration", "3", "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()  # nothing half-written
