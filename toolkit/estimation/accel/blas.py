"""Run the estimators with single-threaded BLAS.

The estimators work on many tiny matrices (2-16 states); OpenBLAS threads only add synchronisation, and on
a busy 2-core machine they slow a linear filter-error run by more than 10x (measured: 6.9 s vs 0.4 s on the
DHC-2 case). ``single_threaded_blas`` sets the thread count of every OpenBLAS copy loaded in the process
(numpy's and scipy's) to 1 and restores it afterwards; where the library cannot be found it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import sys
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

_SYMBOLS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
            ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
            ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
            ("openblas_get_num_threads", "openblas_set_num_threads"))
_handles: list[tuple[Any, Any]] | None = None
_with_scipy = False

T = TypeVar("T")


def _find() -> list[tuple[Any, Any]]:
    """Thread-count functions of the loaded OpenBLAS copies (scanned again once scipy has been imported)."""
    global _handles, _with_scipy
    scipy_loaded = "scipy.linalg" in sys.modules
    if _handles is None or (scipy_loaded and not _with_scipy):
        _with_scipy = scipy_loaded
        found = []
        try:
            with open("/proc/self/maps", encoding="utf-8") as fh:
                paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower() and ln.split()[-1][0] == "/"})
        except OSError:
            paths = []
        for p in paths:
            try:
                lib = ctypes.CDLL(p)
            except OSError:
                continue
            for get, set_ in _SYMBOLS:
                if hasattr(lib, get) and hasattr(lib, set_):
                    found.append((getattr(lib, get), getattr(lib, set_)))
                    break
        _handles = found
    return _handles


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    handles = _find()
    before = [get() for get, _ in handles]
    for _, set_ in handles:
        set_(1)
    try:
        yield
    finally:
        for (_, set_), n in zip(handles, before, strict=True):
            set_(n)


def single_threaded(func: Callable[..., T]) -> Callable[..., T]:
    """Decorator: run ``func`` inside ``single_threaded_blas()``."""
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> T:
        with single_threaded_blas():
            return func(*args, **kwargs)
    return wrapper
