"""Run manifests: versions, seeds and the spec hash, so that any run can be reproduced."""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import importlib.metadata
import json
import platform
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from toolkit.atomic import write_text
from toolkit.errors import ToolkitError
from toolkit.paths import project_root

_PACKAGES = ("numpy", "scipy", "numba", "jsbsim", "pymavlink", "matplotlib", "dask", "distributed", "jinja2")


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    from toolkit import __version__

    out["toolkit"] = __version__
    return out


def git_commit() -> str:
    try:
        res = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=project_root(), capture_output=True, text=True, timeout=5, check=False
        )
        return res.stdout.strip() or "unknown"
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """sha256 of what a computed result depends on besides its inputs: every source and data file of the toolkit
    package (``*.py``, ``*.toml``: the sensor suites) by relative path and content, and the installed versions of
    the packages it runs on (``package_versions``). A kept Monte Carlo run is reused only under the same one."""
    return tree_fingerprint(Path(__file__).resolve().parent, json.dumps(package_versions(), sort_keys=True))


def tree_fingerprint(root: Path, salt: str = "") -> str:
    """sha256 of ``salt`` and the ``*.py``/``*.toml`` files under ``root`` (relative path and bytes, sorted)."""
    h = hashlib.sha256(salt.encode())
    files = sorted(x for x in root.rglob("*") if x.suffix in (".py", ".toml") and "__pycache__" not in x.parts
                   and x.is_file())  # a dangling link (an editor's lock file) is not source
    for f in files:
        try:
            data = f.read_bytes()
        except OSError as exc:
            raise ToolkitError(f"cannot read {f} to fingerprint the toolkit's code: {exc}") from exc
        name = f.relative_to(root).as_posix().encode()
        h.update(len(name).to_bytes(4, "little") + name + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def spec_hash(data: bytes | str | Mapping[str, Any]) -> str:
    """sha256 of a spec: raw bytes/text as given, or a mapping in canonical (sorted-key) JSON."""
    if isinstance(data, Mapping):
        data = json.dumps(data, sort_keys=True, default=str)
    if isinstance(data, str):
        data = data.encode("utf-8")
    return hashlib.sha256(data).hexdigest()


def build_manifest(*, seeds: Mapping[str, Any], spec_sha256: str, extra: Mapping[str, Any] | None = None) -> dict:
    return {
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "versions": package_versions(),
        "git_commit": git_commit(),
        "platform": platform.platform(),
        "seeds": dict(seeds),
        "spec_sha256": spec_sha256,
        **(dict(extra) if extra else {}),
    }


def write_manifest(path: Path, manifest: Mapping[str, Any]) -> None:
    write_text(path, json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")
