"""Monte Carlo runner: many independent runs of one picklable task, locally or on a Dask cluster.

- Each run is a ``RunSpec`` (a unique key, JSON parameters and a seed index). Its random stream is
  ``numpy.random.SeedSequence(master_seed, spawn_key=(seed_index,))``: it depends on the master seed and the
  run's seed index only, never on the worker count, the completion order or on which runs were resumed.
- Runs execute in local worker processes (``concurrent.futures.ProcessPoolExecutor``, forkserver start) or,
  given a scheduler address, on a Dask distributed cluster; ``workers=0`` runs them in this process. A local
  worker ends when the study process dies, however it dies (``_exit_with_parent``).
- Every finished run is written at once to ``<run_dir>/runs/<key>.json`` (atomically, by the coordinating
  process); a restarted study loads those files and computes only the missing runs. Results are always
  returned as loaded back from the JSON files, so a resumed study gives bit-identical numbers. A run's file also
  holds its seconds in the worker (``elapsed_s`` wall, ``worker_cpu_s``) and ``worker_seq`` (0: the worker's first).
- ``prestart`` starts the workers (or submits to a Dask cluster's) a warm-up of the task's one-time set-up ahead of
  ``run_all``, so it overlaps the caller's own set-up instead of the first runs.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.atomic import write_text
from toolkit.errors import InputError, ToolkitError
from toolkit.jsonutil import json_default
from toolkit.manifest import spec_hash

Task = Callable[[Mapping[str, Any], np.random.SeedSequence], Mapping[str, Any]]
RUN_FORMAT = 1
# Worker processes use single-threaded BLAS unless the user set these: the runs are the parallelism, and BLAS
# threads on the tiny matrices of an estimation only compete for the same cores.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_KEY = re.compile(r"^[A-Za-z0-9_.\-/]+$")


@dataclass(frozen=True)
class RunSpec:
    """One run: a unique key (letters, digits, ``_.-/``), JSON-serialisable parameters and its seed index."""

    key: str
    params: Mapping[str, Any]
    seed_index: int

    def __post_init__(self) -> None:
        if not _KEY.match(self.key) or ".." in self.key:
            raise InputError(f"run key '{self.key}' may hold only letters, digits and _ . - /")
        if self.seed_index < 0:
            raise InputError(f"run '{self.key}': seed_index must be ≥ 0, got {self.seed_index}")

    @property
    def params_hash(self) -> str:
        return spec_hash(json.loads(json.dumps(self.params, sort_keys=True, default=json_default)))

    @property
    def filename(self) -> str:
        return self.key.replace("/", "__") + ".json"


@dataclass
class RunSummary:
    """What happened: results in spec order (as loaded from the run files) and the counts."""

    results: list[dict[str, Any]]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0
    workers: int | str = 0


def run_seed(master_seed: int, seed_index: int) -> np.random.SeedSequence:
    """The deterministic random stream of one run."""
    return np.random.SeedSequence(int(master_seed), spawn_key=(int(seed_index),))


_RUNS_HERE = [0]  # runs this process has executed (a worker's first run pays its set-up: plant, kernels' load)


def _execute(task: Task, params: Mapping[str, Any], master_seed: int,
             seed_index: int) -> tuple[dict, float, int, dict[str, float]]:
    """Worker side: run one task; returns (result, elapsed seconds, worker pid, timing). BLAS single-threaded for
    the run (the runs are the parallelism; a Dask worker does not get the local pool's environment, and its OpenBLAS
    threads competed with the other worker for the same cores). ``timing``: this process's CPU seconds for the run
    (``cpu_s``) and how many runs the process had executed before it (``worker_seq``: 0 is a worker's first run,
    which carries the process's one-time costs)."""
    from toolkit.estimation.accel.blas import single_threaded_blas

    t0, c0 = time.perf_counter(), time.process_time()
    seq = _RUNS_HERE[0]
    _RUNS_HERE[0] += 1
    with single_threaded_blas():
        res = task(params, run_seed(master_seed, seed_index))
    out = json.loads(json.dumps(dict(res), default=json_default))
    timing = {"cpu_s": time.process_time() - c0, "worker_seq": seq}
    return out, time.perf_counter() - t0, os.getpid(), timing


def _load(path: Path, spec: RunSpec, master_seed: int) -> dict[str, Any] | None:
    """A finished run's record, or None when the file is missing or unreadable (it is then recomputed)."""
    if not path.is_file():
        return None
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    if rec.get("params_hash") != spec.params_hash or rec.get("master_seed") != master_seed \
            or rec.get("seed_index") != spec.seed_index:
        raise InputError(
            f"{path}: this run directory holds run '{spec.key}' made with other settings or seeds (or another "
            f"version of the toolkit's code or the aircraft's files); "
            f"use another run directory or remove it"
        )
    return rec


def _exit_with_parent() -> None:
    """Pool initializer: end this worker when the study process that started the pool dies. Killed on its own
    (SIGKILL to its pid, the out-of-memory killer), a study left its forkserver workers and their forkserver
    running for good: they hold each other's pipes open, so no end-of-file ever reaches a worker."""
    parent = multiprocessing.parent_process()
    if parent is None:  # pragma: no cover - a pool worker always has one
        return

    def watch() -> None:
        parent.join()  # returns when the parent's sentinel closes, i.e. the parent has exited
        os._exit(0)

    threading.Thread(target=watch, name="toolkit-parent-watch", daemon=True).start()


def _init_worker(warm: Callable[[], Any] | None) -> None:
    """Pool initializer: end with the parent (``_exit_with_parent``), then ``warm()``: the task's one-time set-up
    in this process (imports, the plant, the kernels' load). A failing warm-up is ignored: the runs report their
    own errors."""
    _exit_with_parent()
    if warm is not None:
        try:
            warm()
        except Exception:  # the runs themselves meet the error and report it per run
            pass


def _new_pool(workers: int, warm: Callable[[], Any] | None = None) -> ProcessPoolExecutor:
    for var in _BLAS_THREADS:  # inherited by the forkserver and its workers: parallelism is across runs
        os.environ.setdefault(var, "1")
    ctx = multiprocessing.get_context("forkserver")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(warm,))


_started: dict[int, ProcessPoolExecutor] = {}  # pools of prestart() not yet taken by run_all, by worker count
_dask_started: dict[str, tuple[Any, list]] = {}  # scheduler address -> (its client, the workers' warm-up futures)


def _warm_here(warm: Callable[[], Any]) -> None:
    """A Dask worker's warm-up task (as ``_init_worker``'s: errors are the runs' to report)."""
    from toolkit.estimation.accel.blas import single_threaded_blas

    try:
        with single_threaded_blas():
            warm()
    except Exception:  # the runs themselves meet the error and report it per run
        pass


def prestart(workers: int, warm: Callable[[], Any] | None = None, scheduler: str | None = None) -> None:
    """Start ``workers`` local worker processes now and run ``warm()`` (picklable) in each, so that their set-up
    overlaps what the caller does before ``run_all(..., workers=workers)``, which then takes this pool (the
    comparison's own trim, designs and fingerprint: otherwise one core idles through them, and every worker pays its
    set-up after them). With ``scheduler`` (a Dask cluster) ``warm()`` is submitted to each of its workers instead,
    ahead of the runs, and run_all takes that client. ``discard_prestarted()`` stops what no run_all took."""
    if scheduler:
        if warm is None or scheduler in _dask_started:
            return
        client = _dask_client(scheduler)
        futs: list = []
        _dask_started[scheduler] = (client, futs)  # registered first: discard_prestarted closes it if a step fails
        futs.extend(client.submit(_warm_here, warm, workers=[w], allow_other_workers=False, pure=False,
                                  key=f"warm-{w}-{os.getpid()}") for w in client.scheduler_info()["workers"])
        return
    if workers <= 0 or workers in _started:
        return
    pool = _started[workers] = _new_pool(workers, warm)  # registered first, as the client above
    for _ in range(workers):  # one submission per worker: each starts a process (the pool spawns on demand)
        pool.submit(int)


def discard_prestarted() -> None:
    """Stop the worker processes of every prestarted pool no ``run_all`` took (and close such Dask clients)."""
    while _started:
        _stop_workers(_started.popitem()[1])
    while _dask_started:
        client, futs = _dask_started.popitem()[1]
        client.cancel(futs)
        client.close()


def _iter_local(task: Task, todo: Sequence[RunSpec], master_seed: int,
                workers: int) -> Iterator[tuple[RunSpec, Any, BaseException | None]]:
    if workers <= 0:
        for s in todo:
            try:
                yield s, _execute(task, s.params, master_seed, s.seed_index), None
            except Exception as exc:  # reported per run, the others still run
                yield s, None, exc
        return
    pool = _started.pop(workers, None) or _new_pool(workers)
    with pool:
        pending: dict[Future, RunSpec] = {
            pool.submit(_execute, task, s.params, master_seed, s.seed_index): s for s in todo
        }
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    s = pending.pop(fut)
                    err = fut.exception()
                    if isinstance(err, BrokenProcessPool):
                        raise ToolkitError(f"a worker process died while running '{s.key}' ({err}); finished "
                                           f"runs are kept, restart to resume") from err
                    yield s, (None if err else fut.result()), err
        except BaseException:  # Ctrl-C, SIGTERM (atomic.terminate_as_interrupt), an error: stop the running flights
            _stop_workers(pool)  # too — the pool's exit would wait for each (a minute a flight under load)
            raise
        finally:
            for fut in pending:
                fut.cancel()


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes and drop its queue (Python 3.11 has no public call for it:
    ``ProcessPoolExecutor.terminate_workers`` came in 3.14). Finished runs are already persisted."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=5.0)


def _dask_client(scheduler: str) -> Any:
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise ToolkitError(f"--scheduler needs dask.distributed ({exc})") from exc
    try:
        return Client(scheduler, timeout="10s")
    except OSError as exc:
        raise InputError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from exc


def _iter_dask(task: Task, todo: Sequence[RunSpec], master_seed: int,
               scheduler: str) -> Iterator[tuple[RunSpec, Any, BaseException | None]]:
    from distributed import as_completed

    client, _warming = _dask_started.pop(scheduler, (None, []))  # the warm-up futures: held until the runs end
    if client is None:
        client = _dask_client(scheduler)
    try:
        futs = {client.submit(_execute, task, s.params, master_seed, s.seed_index, key=f"mc-{s.key}-{master_seed}",
                              pure=False): s for s in todo}
        for fut in as_completed(list(futs)):
            s = futs[fut]
            if fut.status == "error":
                yield s, None, fut.exception()
            else:
                yield s, fut.result(), None
    finally:
        client.close()


def run_all(
    task: Task, specs: Sequence[RunSpec], run_dir: str | Path, master_seed: int, *, workers: int = 2,
    scheduler: str | None = None, progress: bool = True, description: str = "runs",
) -> RunSummary:
    """Run every spec not yet finished in ``run_dir``; persist each on completion; return all results.

    ``task(params, seed_sequence) -> dict`` must be a picklable (module-level) function returning JSON data.
    Raises ToolkitError naming the failed runs after all others have finished and been persisted.
    """
    keys = [s.key for s in specs]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise InputError(f"run key '{dup}' is used twice")
    runs = Path(run_dir) / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    for stale in runs.glob(".*.json"):  # temporary files of runs interrupted while being written
        stale.unlink(missing_ok=True)
    t0 = time.perf_counter()
    records: dict[str, dict] = {}
    todo: list[RunSpec] = []
    for s in specs:
        rec = _load(runs / s.filename, s, master_seed)
        if rec is None:
            todo.append(s)
        else:
            records[s.key] = rec
    summary = RunSummary(results=[], skipped=[s.key for s in specs if s.key in records],
                         workers=scheduler or workers)
    failures: list[str] = []
    from tqdm import tqdm

    bar = tqdm(total=len(specs), initial=len(records), desc=description, unit="run", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    try:
        stream = _iter_dask(task, todo, master_seed, scheduler) if scheduler else \
            _iter_local(task, todo, master_seed, workers)
        for s, out, exc in stream:
            if exc is not None:
                failures.append(f"{s.key}: {type(exc).__name__}: {exc}")
                bar.update(1)
                continue
            result, elapsed, pid, timing = out
            rec = {"format": RUN_FORMAT, "key": s.key, "seed_index": s.seed_index, "master_seed": master_seed,
                   "params_hash": s.params_hash, "params": s.params, "result": result,
                   "elapsed_s": elapsed, "worker_pid": pid, "worker_cpu_s": timing["cpu_s"],
                   "worker_seq": timing["worker_seq"]}
            text = json.dumps(rec, indent=1, default=json_default)
            write_text(runs / s.filename, text + "\n")
            records[s.key] = json.loads(text)
            summary.computed.append(s.key)
            bar.update(1)
    finally:
        bar.close()
    summary.elapsed_s = time.perf_counter() - t0
    if failures:
        raise ToolkitError(f"{len(failures)} of {len(specs)} runs failed (finished runs are kept in {runs}; "
                           f"a restart computes only the missing ones):\n  " + "\n  ".join(failures[:20]))
    summary.results = [records[s.key] for s in specs]
    return summary
