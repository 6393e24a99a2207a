"""Monte Carlo runner: workers started ahead (``runner.prestart``) run their warm-up, the runs then run in them with
the same numbers, and a pool no run took is stopped (``discard_prestarted``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolkit.design import RunSpec, run_all, runner
from toolkit.design.tasks import mark_warm, noise_statistics

MASTER = 12345


def _specs(n: int, **params: object) -> list[RunSpec]:
    return [RunSpec(f"case/{k:04d}", {"n": 200, **params}, k) for k in range(n)]


def test_prestarted_workers_are_warm_and_give_the_same_numbers(tmp_path: Path) -> None:
    runner.prestart(2, mark_warm)
    warm = run_all(noise_statistics, _specs(4, warm=True), tmp_path / "w", MASTER, workers=2, progress=False)
    assert [r["result"]["warm"] for r in warm.results] == [True] * 4  # every run in a warmed-up worker
    assert not runner._started  # run_all took the pool
    cold = run_all(noise_statistics, _specs(4, warm=True), tmp_path / "c", MASTER, workers=2, progress=False)
    assert [r["result"]["warm"] for r in cold.results] == [False] * 4  # a pool of its own: no warm-up
    runner.prestart(2, mark_warm)
    ahead = run_all(noise_statistics, _specs(6), tmp_path / "a", MASTER, workers=2, progress=False)
    plain = run_all(noise_statistics, _specs(6), tmp_path / "b", MASTER, workers=0, progress=False)
    assert [r["result"] for r in ahead.results] == [r["result"] for r in plain.results]
    seqs = [r["worker_seq"] for r in ahead.results]  # the runs each worker had done before a run
    assert min(seqs) == 0 and max(seqs) < 6
    assert all(r["worker_cpu_s"] >= 0 for r in ahead.results)


def test_a_pool_no_run_took_is_stopped() -> None:
    runner.prestart(3, mark_warm)
    procs = list(runner._started[3]._processes.values())
    assert procs
    runner.discard_prestarted()
    assert not runner._started
    for p in procs:
        p.join(timeout=10)
        assert not p.is_alive()


def test_dask_workers_warm_up_ahead_of_the_runs(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster:
        runner.prestart(0, mark_warm, cluster.scheduler_address)
        warm = run_all(noise_statistics, _specs(4, warm=True), tmp_path / "w", MASTER,
                       scheduler=cluster.scheduler_address, progress=False)
        assert not runner._dask_started  # run_all took the client
        runner.prestart(0, mark_warm, cluster.scheduler_address)
        runner.discard_prestarted()
        assert not runner._dask_started
    assert [r["result"]["warm"] for r in warm.results] == [True] * 4


def test_a_dask_warm_up_that_fails_midway_leaves_no_client_open(monkeypatch: pytest.MonkeyPatch) -> None:
    """The client is registered before the warm-up is submitted: the caller's ``discard_prestarted`` (compare's
    ``finally``) closes it when the cluster fails in between (it stayed open, unreferenced, before)."""
    closed: list[bool] = []

    class Client:
        def scheduler_info(self) -> dict:
            raise OSError("the scheduler went away")

        def cancel(self, futs: list) -> None:
            pass

        def close(self) -> None:
            closed.append(True)

    monkeypatch.setattr(runner, "_dask_client", lambda scheduler: Client())
    try:
        with pytest.raises(OSError):
            runner.prestart(0, mark_warm, "tcp://127.0.0.1:1")
    finally:
        runner.discard_prestarted()
    assert closed == [True] and not runner._dask_started
