"""``compare-inputs`` end to end: CRB ranking under all normalizations, kill-and-resume, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"


def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "toolkit", "compare-inputs", *args]


def test_crb_comparison_all_normalizations(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    res = subprocess.run(_cmd(str(DATA / "compare_small.toml"), "--normalization", "all", "--run-dir",
                              str(tmp_path), "--json", str(out)), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    norms = [c["normalization"] for c in data["comparisons"]]
    assert norms == ["equal_peak_input", "equal_energy", "equal_peak_output"]
    for c in data["comparisons"]:
        assert sorted(c["ranking"]) == ["3211", "doublet", "multisine"]
        assert Path(c["figure"]).stat().st_size > 10_000
    assert "ranking 3211" in res.stdout


def _stable(path: Path) -> str:
    d = json.loads(path.read_text())
    d.pop("monte_carlo")
    d.pop("figure")
    d.pop("figure_rmse")
    return json.dumps(d, sort_keys=True)


def test_kill_and_resume_gives_the_uninterrupted_table(tmp_path: Path) -> None:
    """Kill a running comparison (SIGKILL to its process group), restart it: nothing finished is recomputed and
    the final table equals that of an uninterrupted run."""
    study = str(DATA / "compare_mc.toml")
    killed = tmp_path / "killed"
    proc = subprocess.Popen(_cmd(study, "--run-dir", str(killed), "--no-progress"), cwd=ROOT,
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs = killed / "runs"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len([p for p in runs.glob("*.json") if not p.name.startswith(".")]) < 4:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    before = {p.name: p.stat().st_mtime_ns for p in runs.glob("*.json") if not p.name.startswith(".")}
    assert 4 <= len(before) < 16, "the comparison was not interrupted mid-run"
    res = subprocess.run(_cmd(study, "--run-dir", str(killed), "--no-progress", "--json", str(tmp_path / "k.json")),
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    info = json.loads((tmp_path / "k.json").read_text())["monte_carlo"]
    assert info["skipped"] == len(before) and info["computed"] == 16 - len(before)
    for name, mtime in before.items():
        assert (runs / name).stat().st_mtime_ns == mtime
    clean = subprocess.run(_cmd(study, "--run-dir", str(tmp_path / "clean"), "--no-progress", "--workers", "1",
                                "--json", str(tmp_path / "c.json")), capture_output=True, text=True, cwd=ROOT)
    assert clean.returncode == 0, clean.stderr
    assert _stable(tmp_path / "k.json") == _stable(tmp_path / "c.json")


def test_bad_study_file_gives_a_message(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text("[sensors]\nsuite = 'hobby'\n")
    res = subprocess.run(_cmd(str(f)), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and str(f) in res.stderr and "[compare]" in res.stderr
    f.write_text("[study]\naircraft = 'trainer'\n")  # a study spec: its default comparison, validated first
    res = subprocess.run(_cmd(str(f)), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and str(f) in res.stderr and "Traceback" not in res.stderr
    f.write_text("[compare]\nnormalisation = 'x'\n[[compare.designs]]\nkind = 'doublet'\n")
    res = subprocess.run(_cmd(str(f)), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and "normalisation" in res.stderr
    acceptance = (ROOT / "tests" / "cli" / "data" / "compare_trainer_lon_gust.toml").read_text()
    f.write_text(acceptance.replace("[compare.plant]\n", "[compare.plant]\npriors = 'datcom'\n", 1))
    res = subprocess.run(_cmd(str(f), "--runs", "0"), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and str(f) in res.stderr and "plant.priors 'datcom'" in res.stderr  # file and key


PRIMARY = {"longitudinal": ["CLalpha", "Cmalpha", "Cmq", "Cmde"], "lateral": ["Lp", "Lda", "Nv", "Ndr"]}
KEYS = {"truth", "crb", "mean", "bias", "std", "rmse", "coverage", "bias_over_std", "std_over_crb"}


@pytest.mark.jsbsim
def test_trainer_default_flies_jsbsim_on_both_axes(tmp_path: Path) -> None:
    """No option but --runs 2: the trainer's [compare] flies the JSBSim trainer with the study's structures on the
    longitudinal and the lateral axis, four designs each (3211, doublet, orthogonal multisine, the spec's own), FE
    and OE on the same runs, the ranking with its normalization and significance, the RMSE figure."""
    out = tmp_path / "out.json"
    res = subprocess.run(_cmd("maneuvers/trainer.toml", "--runs", "2", "--run-dir", str(tmp_path), "--no-progress",
                              "--json", str(out)), capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert data["plant"]["kind"] == "jsbsim" and data["plant"]["screening"] is False
    assert data["plant"]["aircraft"] == "trainer" and data["runs"] == 2
    models = data["plant"]["models"]
    lon_priors = models["longitudinal"].pop("priors")  # start = "truth": the study's σ, drawn about the truth
    assert lon_priors.startswith("the study's σ (CLq σ 1.63, CLadot σ 0.432, Cmadot σ 1.14), each value drawn per "
                                 "run about the simulator truth")
    assert models["lateral"].pop("priors") == "none (the model has no a priori information)"
    assert models == {
        "longitudinal": {"structure": "lon_gust", "surfaces": ["de"], "other_axes": "wings_level"},
        "lateral": {"structure": "lat_gust", "surfaces": ["da", "dr"], "other_axes": "free"}}
    assert "a priori information: the study's σ (CLq σ 1.63" in res.stdout
    assert set(data["axes"]) == {"longitudinal", "lateral"}
    for axis, r in data["axes"].items():
        assert r["plant"]["kind"] == "jsbsim" and r["primary"] == PRIMARY[axis]
        assert [d["name"] for d in r["designs"]] == ["3211", "doublet", "multisine", "spec"]
        for d in r["designs"]:
            assert d["surfaces"] == (["de"] if axis == "longitudinal" else ["da", "dr"]), (axis, d["name"])
            for n in PRIMARY[axis]:
                p = d["parameters"][n]
                assert KEYS <= set(p), (axis, d["name"], n)
                assert p["rmse"] is not None and p["crb"] > 0
                for m in ("fem", "oem"):
                    assert p[m]["runs_used"] == 2 and p[m]["coverage"] is not None, (axis, d["name"], n, m)
            assert d["ranking_statistic"]["runs"] == 2
        assert "equal peak input" in r["ranking_normalization"]
        assert len(r["ranking_significance"]) == 3
        assert all(s["verdict"] in ("distinguishable", "not distinguishable") for s in r["ranking_significance"])
        assert Path(r["figure_rmse"]).stat().st_size > 10_000
    assert "lateral axis on JSBSim trainer" in res.stdout


def test_numpy_stand_in_is_labelled_for_screening(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    res = subprocess.run(_cmd(str(DATA / "compare_small.toml"), "--run-dir", str(tmp_path), "--json", str(out)),
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert data["plant"]["kind"] == "numpy_stand_in" and data["plant"]["screening"] is True
    assert "SCREENING ONLY" in data["plant"]["label"] and "SCREENING ONLY" in res.stdout
