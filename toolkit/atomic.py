"""Atomic file output: a file appears complete or not at all, never half-written.

Every failure to write (a missing or read-only folder, a path through a file, a full disk) is one
:class:`~toolkit.errors.OutputError` naming the path and the cause, and leaves nothing behind: neither the
temporary file nor a folder the write created. :func:`check_writable` answers the same question before any work
is done (so a verb with several outputs does not write the first and fail on the second).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from toolkit.errors import OutputError


def _where(target: Path, option: str | None) -> str:
    return f"{option} {target}" if option else str(target)


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_writable(path: str | os.PathLike[str], option: str | None = None) -> Path:
    """Raise OutputError unless ``path`` could be written (its folder exists or can be made, and is writable);
    creates nothing. ``option`` (e.g. ``--json``) is named in the message."""
    target = Path(path)
    where = _where(target, option)
    if target.is_dir():
        raise OutputError(f"{where}: is a folder, not a file")
    parent = target.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{where}: cannot be written ({parent} is not a folder)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: cannot be written (folder {parent} is not writable)")
    return target


def _make_parents(folder: Path, where: str) -> list[Path]:
    """Create ``folder`` and its missing parents; the ones created, deepest first."""
    missing = []
    p = folder
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    if not p.is_dir():
        raise OutputError(f"{where}: cannot be written ({p} is not a folder)")
    folder.mkdir(parents=True, exist_ok=True)
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for d in folders:
        with contextlib.suppress(OSError):
            d.rmdir()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], option: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on error it is removed (and the
    folders made for it). An OSError on the way is an OutputError naming ``path`` (and ``option``).

    The temporary name keeps the suffix of ``path`` so writers that dispatch on it (numpy, scipy) work.
    """
    target = Path(path)
    where = _where(target, option)
    if target.is_dir():
        raise OutputError(f"{where}: is a folder, not a file")
    created: list[Path] = []
    try:
        created = _make_parents(target.parent, where)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix or ".tmp", dir=target.parent)
    except OSError as exc:
        _remove_empty(created)
        raise OutputError(f"{where}: cannot be written ({_reason(exc)})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():
            # mkstemp creates mode 0600; give the file the mode an ordinary open() would (0666 less umask).
            os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, target)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        _remove_empty(created)
        raise OutputError(f"{where}: cannot be written ({_reason(exc)})") from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        _remove_empty(created)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike[str], text: str, option: str | None = None) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path, option) as tmp:
        tmp.write_text(text, encoding="utf-8")
