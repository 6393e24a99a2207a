"""Split independent rows of work between this process and one forked worker (the second core).

The perturbed-parameter passes of a Gauss-Newton step are independent (book Sec. 5.5: each perturbed
parameter gets its own gain and filter run). With the compiled kernels (``toolkit.estimation.accel.kernel``)
their cost is proportional to the number of rows, so on a 2-core machine the upper half of the rows runs
in a worker process while this process computes the lower half.

The worker is made once by ``os.fork`` (a few ms; a fork per call would cost about as much again in
copy-on-write faults every time) and then serves requests over two pipes: the kernel's source (once per
kernel; the worker compiles it itself), the per-maneuver data (once per maneuver), and per call only the
rows (parameters, initial states, gains). It answers with raw float64 bytes and exits when its pipe is
closed (at interpreter exit, or when this process dies). Every row is computed by the same code either way,
so the result is bit-identical to the serial run. A worker that fails or dies is replaced by serial
computation of its rows. Without ``os.fork``, on one core, or with ``SYSID_WORKERS=1`` the rows run here.
"""

from __future__ import annotations

import atexit
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

import numpy as np

MIN_ROWS = 4  # fewer rows: the request and reply cost more than half the rows save
BUSY_LOAD = 0.5  # 1-min load average above cores - this (this process counts 1): no core is free
PIPE_BYTES = 1 << 20
MAX_STORED = 32  # kernels, and per-maneuver data sets, kept by the worker (then it is told to forget them)


def workers() -> int:
    """1 or 2: the processes a row batch may use. ``SYSID_WORKERS=1`` keeps it serial, ``=2`` uses the
    worker whenever there are two cores; unset (automatic): 1 inside a process of a multiprocessing or Dask
    pool (that pool already keeps the cores busy) and while the machine's load average says the other
    core is taken (``BUSY_LOAD``): the worker would then only wait for a core, and cost its overhead."""
    if not hasattr(os, "fork") or not sys.platform.startswith("linux"):  # fork without exec is safe on Linux
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    cap = os.environ.get("SYSID_WORKERS", "")
    if cap.isdigit():
        return 2 if min(cores, int(cap)) >= 2 else 1
    mp = sys.modules.get("multiprocessing")  # a pool's worker process has always imported it
    if mp is not None and mp.parent_process() is not None:
        return 1
    try:
        if os.getloadavg()[0] > cores - BUSY_LOAD:
            return 1
    except OSError:  # pragma: no cover - no load average on this platform
        pass
    return 2 if cores >= 2 else 1


@dataclass(frozen=True)
class Remote:
    """How the worker computes rows: ``namespace[func](*rows(lo, hi), *data)`` after exec of ``source``
    through ``make_namespace``; ``source`` and ``data`` are sent once per key."""

    source_key: Hashable
    source: str
    make_namespace: Callable[[str], dict[str, Any]]
    func: str
    data_key: Hashable
    data: tuple
    rows: Callable[[int, int], tuple]
    namespace: dict[str, Any] | None = None  # the compiled source here: a worker forked now inherits it


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _read_exact(fd: int, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        b = os.read(fd, min(n - got, 1 << 20))
        if not b:
            raise EOFError("worker pipe closed")
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


def _send(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    _write_all(fd, len(data).to_bytes(8, "little") + data)


def _recv(fd: int) -> bytes:
    return _read_exact(fd, int.from_bytes(_read_exact(fd, 8), "little"))


def _serve(rx: int, tx: int, errors: tuple[type[BaseException], ...], first: Remote) -> None:
    """The worker's loop (runs in the forked child; never returns). The job that made it is already here
    (copy-on-write memory of the parent): its kernel and data need not go through the pipe."""
    spaces: dict[Hashable, dict[str, Any]] = {}
    stored: dict[Hashable, tuple] = {first.data_key: first.data}
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
        spaces[first.source_key] = first.namespace or first.make_namespace(first.source)
        while True:
            try:
                msg = pickle.loads(_recv(rx))
            except EOFError:
                break
            kind = msg[0]
            if kind == "source":
                spaces[msg[1]] = msg[3](msg[2])
            elif kind == "data":
                stored[msg[1]] = msg[2]
            elif kind == "clear":
                stored.clear()
            elif kind == "forget":
                stored.clear()
                spaces.clear()
            elif kind == "run":
                _, skey, func, dkey, rows = msg
                try:
                    out = b"\x01" + np.array(spaces[skey][func](*rows, *stored[dkey]), dtype=float).tobytes()
                except errors:
                    out = b"\x00"
                except Exception as exc:  # anything else: the parent recomputes the rows and sees it itself
                    out = b"\x02" + repr(exc).encode()
                _write_all(tx, len(out).to_bytes(8, "little") + out)
    except BaseException:
        code = 1
    finally:
        os._exit(code)


def _widen(fd: int) -> None:
    """Room for a maneuver's data in the pipe, so that sending it does not wait for a busy worker (Linux)."""
    try:
        import fcntl

        fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, AttributeError, OSError):
        pass


class _Worker:
    def __init__(self, errors: tuple[type[BaseException], ...], first: Remote) -> None:
        r1, w1 = os.pipe()  # parent -> worker
        r2, w2 = os.pipe()  # worker -> parent
        for fd in (w1, w2):
            _widen(fd)
        pid = os.fork()
        if pid == 0:
            os.close(w1)
            os.close(r2)
            _serve(r1, w2, errors, first)
        os.close(r1)
        os.close(w2)
        self.pid, self.tx, self.rx, self.owner = pid, w1, r2, os.getpid()
        self.sources: set[Hashable] = {first.source_key}
        self.stored: set[Hashable] = {first.data_key}
        self.errors = errors

    def request(self, job: Remote, lo: int, hi: int) -> None:
        if job.source_key not in self.sources:
            if len(self.sources) >= MAX_STORED:
                _send(self.tx, ("forget",))
                self.sources.clear()
                self.stored.clear()
            _send(self.tx, ("source", job.source_key, job.source, job.make_namespace))
            self.sources.add(job.source_key)
        if job.data_key not in self.stored:
            if len(self.stored) >= MAX_STORED:
                _send(self.tx, ("clear",))
                self.stored.clear()
            _send(self.tx, ("data", job.data_key, job.data))
            self.stored.add(job.data_key)
        _send(self.tx, ("run", job.source_key, job.func, job.data_key, job.rows(lo, hi)))

    def reply(self) -> bytes:
        return _recv(self.rx)

    def close(self) -> None:
        if self.owner != os.getpid():
            return
        for fd in (self.tx, self.rx):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass
        self.owner = -1


_worker: _Worker | None = None
_lock = threading.Lock()


def _get_worker(errors: tuple[type[BaseException], ...], first: Remote) -> _Worker | None:
    global _worker
    if _worker is not None and _worker.owner == os.getpid():
        return _worker
    try:
        _worker = _Worker(errors, first)  # also after a fork of this process: the parent's worker is not ours
    except OSError:
        _worker = None
    return _worker


def _drop_worker() -> None:
    global _worker
    if _worker is not None:
        w, _worker = _worker, None
        if w.owner == os.getpid():
            try:
                os.kill(w.pid, signal.SIGKILL)
            except OSError:
                pass
            w.close()


@atexit.register
def shutdown() -> None:
    """Stop the worker (closing its pipe ends its loop)."""
    global _worker
    if _worker is not None:
        _worker.close()
        _worker = None


def split_rows(run: Callable[[int, int], list[list[float]]], n_rows: int, row_len: int,
               errors: tuple[type[BaseException], ...], remote: Remote | None = None) -> np.ndarray | None:
    """The (n_rows, row_len) array of all rows; ``run(lo, hi)`` computes rows lo..hi-1 here as flat float
    lists, ``remote`` describes the same computation for the worker, which takes the upper half. None when
    the rows raised one of ``errors`` (the caller's fallback)."""

    def local(lo: int, hi: int) -> np.ndarray | None:
        try:
            return np.array(run(lo, hi), dtype=float).reshape(hi - lo, row_len)
        except errors:
            return None

    if remote is None or n_rows < MIN_ROWS or workers() < 2 or not _lock.acquire(blocking=False):
        return local(0, n_rows)
    try:
        half = (n_rows + 1) // 2
        w = _get_worker(errors, remote)
        if w is None:
            return local(0, n_rows)
        try:
            w.request(remote, half, n_rows)
        except (OSError, pickle.PicklingError):
            _drop_worker()
            return local(0, n_rows)
        mine = None
        try:
            mine = local(0, half)
        finally:
            try:
                answer = w.reply()
            except (OSError, EOFError):
                _drop_worker()
                answer = b""
        if mine is None:
            return None
        if answer[:1] == b"\x01":
            rest = np.frombuffer(answer, dtype=float, offset=1).reshape(n_rows - half, row_len)
        elif answer[:1] == b"\x00":
            return None
        else:  # the worker failed otherwise or died: its rows here
            here = local(half, n_rows)
            if here is None:
                return None
            rest = here
        return np.concatenate([mine, rest])
    finally:
        _lock.release()
