"""Monte Carlo runner: deterministic per-run seeds, persistence, kill-and-resume, a real Dask cluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from toolkit.design import RunSpec, run_all, run_seed
from toolkit.design.tasks import noise_statistics
from toolkit.errors import InputError, ToolkitError

ROOT = Path(__file__).resolve().parents[2]
MASTER = 12345


def _specs(n: int, **params: object) -> list[RunSpec]:
    return [RunSpec(f"case/{k:04d}", {"n": 200, **params}, k) for k in range(n)]


def _table(summary) -> list[dict]:
    return [r["result"] for r in summary.results]


def test_seed_streams_are_independent_and_reproducible() -> None:
    a = np.random.default_rng(run_seed(MASTER, 3)).normal(size=5)
    assert np.array_equal(a, np.random.default_rng(run_seed(MASTER, 3)).normal(size=5))
    assert not np.array_equal(a, np.random.default_rng(run_seed(MASTER, 4)).normal(size=5))
    assert not np.array_equal(a, np.random.default_rng(run_seed(MASTER + 1, 3)).normal(size=5))


def test_results_do_not_depend_on_worker_count_or_resume(tmp_path: Path) -> None:
    serial = run_all(noise_statistics, _specs(8), tmp_path / "a", MASTER, workers=0, progress=False)
    pooled = run_all(noise_statistics, _specs(8), tmp_path / "b", MASTER, workers=2, progress=False)
    assert _table(serial) == _table(pooled)
    run_all(noise_statistics, _specs(8)[::3], tmp_path / "c", MASTER, workers=2, progress=False)
    resumed = run_all(noise_statistics, _specs(8), tmp_path / "c", MASTER, workers=2, progress=False)
    assert resumed.skipped == [s.key for s in _specs(8)[::3]]
    assert len(resumed.computed) == 5
    assert _table(resumed) == _table(serial)
    again = run_all(noise_statistics, _specs(8), tmp_path / "c", MASTER, workers=2, progress=False)
    assert again.computed == [] and _table(again) == _table(serial)


def test_run_directory_of_other_settings_is_refused(tmp_path: Path) -> None:
    run_all(noise_statistics, _specs(2), tmp_path, MASTER, workers=0, progress=False)
    with pytest.raises(InputError, match="other settings"):
        run_all(noise_statistics, _specs(2, std=2.0), tmp_path, MASTER, workers=0, progress=False)


def test_failed_runs_are_named_and_the_others_kept(tmp_path: Path) -> None:
    specs = [*_specs(3), RunSpec("bad/0000", {"fail": True}, 9)]
    with pytest.raises(ToolkitError, match="bad/0000"):
        run_all(noise_statistics, specs, tmp_path, MASTER, workers=2, progress=False)
    assert len(list((tmp_path / "runs").glob("case__*.json"))) == 3


KILL_SCRIPT = """
import sys
from toolkit.design import RunSpec, run_all
from toolkit.design.tasks import noise_statistics
specs = [RunSpec(f"case/{k:04d}", {"n": 200, "sleep_s": 0.25}, k) for k in range(24)]
run_all(noise_statistics, specs, sys.argv[1], 12345, workers=2, progress=False)
"""


def test_kill_and_resume_recomputes_nothing_finished(tmp_path: Path) -> None:
    """Really kill a running study (SIGKILL to its process group), restart it, compare with a clean run."""
    run_dir = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT, str(run_dir)], cwd=ROOT, start_new_session=True)
    runs = run_dir / "runs"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(runs.glob("*.json"))) < 6:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    finished = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in runs.glob("*.json")
                if not p.name.startswith(".")}  # a kill may leave a hidden temporary file, never a partial run
    assert 6 <= len(finished) < 24, "the study was not interrupted mid-run"
    for _, data in finished.values():
        assert json.loads(data)["result"]["std"] > 0
    specs = [RunSpec(f"case/{k:04d}", {"n": 200, "sleep_s": 0.25}, k) for k in range(24)]
    resumed = run_all(noise_statistics, specs, run_dir, MASTER, workers=2, progress=False)
    assert sorted(s.replace("/", "__") + ".json" for s in resumed.skipped) == sorted(finished)
    assert len(resumed.computed) == 24 - len(finished)
    assert not [p for p in runs.iterdir() if p.name.startswith(".")]  # stale temporary files are cleared
    for name, (mtime, data) in finished.items():
        assert (runs / name).stat().st_mtime_ns == mtime and (runs / name).read_bytes() == data
    clean = run_all(noise_statistics, specs, tmp_path / "clean", MASTER, workers=2, progress=False)
    assert _table(resumed) == _table(clean)
    assert json.dumps(_table(resumed)) == json.dumps(_table(clean))


def test_workers_end_with_a_study_killed_alone(tmp_path: Path) -> None:
    """SIGKILL to the study's own pid (not its group, as the out-of-memory killer does it): its pool workers, their
    forkserver and the resource tracker end too (they used to keep running, holding each other's pipes open)."""
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT.replace('"sleep_s": 0.25', '"sleep_s": 1.0'),
                             str(tmp_path)], cwd=ROOT, start_new_session=True)
    runs = tmp_path / "runs"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(runs.glob("*.json")):
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    left = True
    deadline = time.monotonic() + ORPHAN_GRACE_S
    while left and time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)  # anything left of the study's process group?
            time.sleep(0.1)
        except ProcessLookupError:
            left = False
    if left:
        os.killpg(proc.pid, signal.SIGKILL)
    assert not left, f"processes of the killed study still ran {ORPHAN_GRACE_S} s later"


# Time the workers get to notice their parent's death: the watch thread wakes at once (a closed pipe), a worker in
# the middle of a 1 s task ends with it; the resource tracker then cleans up and exits. Measured: under 1 s.
ORPHAN_GRACE_S = 15.0


def test_same_runs_on_a_local_dask_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    local = run_all(noise_statistics, _specs(6), tmp_path / "local", MASTER, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster:
        dask = run_all(noise_statistics, _specs(6), tmp_path / "dask", MASTER, scheduler=cluster.scheduler_address,
                       progress=False)
    assert _table(dask) == _table(local)
    assert {r["worker_pid"] for r in dask.results}.isdisjoint({os.getpid()})  # ran in the cluster's workers


def test_kept_runs_are_keyed_by_the_toolkits_code(tmp_path: Path) -> None:
    """A kept comparison run is reused only under the same code (``manifest.source_fingerprint``): an edited source
    file changes the fingerprint, and a comparison run's parameters carry it."""
    from toolkit.design.compare import _run_extra
    from toolkit.manifest import source_fingerprint, tree_fingerprint

    (tmp_path / "pkg").mkdir()
    src = tmp_path / "pkg" / "model.py"
    src.write_text("K = 1\n")
    before = tree_fingerprint(tmp_path / "pkg", "numpy 2")
    assert tree_fingerprint(tmp_path / "pkg", "numpy 2") == before
    src.write_text("K = 2\n")
    assert tree_fingerprint(tmp_path / "pkg", "numpy 2") != before
    assert tree_fingerprint(tmp_path / "pkg", "numpy 3") != tree_fingerprint(tmp_path / "pkg", "numpy 2")
    here = tree_fingerprint(tmp_path / "pkg")
    (tmp_path / "pkg" / ".#lock.py").symlink_to(tmp_path / "gone")  # an editor's dangling lock link: not source
    assert tree_fingerprint(tmp_path / "pkg") == here
    assert _run_extra(object())["code_sha256"] == source_fingerprint()  # type: ignore[arg-type]
