"""The JSBSim aircraft files themselves: which XML a model loads from, its α̇/β̇ terms, and its reference data.

- ``frozen_rate_copy(folder, model)``: a private copy of the aircraft folder (XML files only) in which every
  reading of JSBSim's α̇ and β̇ (``aero/alphadot-rad_sec``, ``aero/alphadot-deg_sec``, ``aero/betadot-*``) reads
  a property of ours instead (``FROZEN_PREFIX``). The truth loads that copy: it holds α̇ = β̇ = 0 while it
  differences the other variables, and sets them itself to difference the α̇ and β̇ terms — whatever functions,
  tables or nesting the aircraft uses, on every axis, with the transfer to the c.g. done by JSBSim.
- ``rate_terms(folder, model)``: which ``<axis>`` functions read α̇ or β̇ (directly or through other functions), for the
  truth's report.
- ``metric_line(xml, tag)``: the line of an element, for error messages.

No ``jsbsim`` import: the paths come from ``toolkit.simulate.fdm``.
"""

from __future__ import annotations

import atexit
import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from toolkit.errors import InputError

FROZEN_PREFIX = "aero/toolkit-frozen/"
# JSBSim's own rate properties (FGAuxiliary) -> (our variable, factor from rad/s)
RATE_PROPERTIES: dict[str, tuple[str, float]] = {
    "aero/alphadot-rad_sec": ("alphadot", 1.0),
    "aero/alphadot-deg_sec": ("alphadot", 57.29577951308232),
    "aero/betadot-rad_sec": ("betadot", 1.0),
    "aero/betadot-deg_sec": ("betadot", 57.29577951308232),
}
_RATE_RE = re.compile("|".join(re.escape(p) for p in RATE_PROPERTIES))

_COPIES: dict[tuple[str, str, int], Path] = {}
_TMP: list[tempfile.TemporaryDirectory[str]] = []


def frozen_name(prop: str) -> str:
    """Our replacement of a JSBSim rate property (``aero/alphadot-rad_sec`` → ``<FROZEN_PREFIX>alphadot-rad_sec``)."""
    return FROZEN_PREFIX + prop.removeprefix("aero/")


def _stamp(folder: Path) -> int:
    return max((p.stat().st_mtime_ns for p in folder.rglob("*.xml")), default=0)


def scratch_dir() -> Path:
    """This process's private temporary folder (model copies, JSBSim's own output files); removed at exit."""
    if not _TMP:
        _TMP.append(tempfile.TemporaryDirectory(prefix="toolkit-jsbsim-"))
        atexit.register(_TMP[0].cleanup)
    return Path(_TMP[0].name)


def frozen_rate_copy(folder: Path, model: str) -> Path:
    """A copy of ``folder`` (the folder holding ``<model>.xml`` and its Engines/Systems) with the rate properties
    replaced; returns the copy's folder (load ``<copy>/<model>.xml``). Cached per process while the files are
    unchanged; removed at exit."""
    key = (str(folder.resolve()), model, _stamp(folder))
    if key in _COPIES:
        return _COPIES[key]
    if not (folder / f"{model}.xml").is_file():
        raise InputError(f"{folder / (model + '.xml')}: JSBSim model file not found")
    dest = scratch_dir() / f"{len(_COPIES)}" / model
    for src in folder.rglob("*.xml"):
        rel = src.relative_to(folder)
        if any(part in ("source", "__pycache__") or part.startswith(".") for part in rel.parts[:-1]):
            continue
        out = dest / rel
        out.parent.mkdir(parents=True, exist_ok=True)
        text = src.read_text(encoding="utf-8", errors="surrogateescape")
        out.write_text(_RATE_RE.sub(lambda m: frozen_name(m.group(0)), text), encoding="utf-8",
                       errors="surrogateescape")
    _COPIES[key] = dest
    return dest


def _reads(fn: ET.Element) -> set[str]:
    """Properties a function reads anywhere in its expression (``<property>``, table ``<independentVar>``)."""
    out = set()
    for el in fn.iter():
        if el.tag in ("property", "independentVar") and el.text:
            out.add(el.text.strip().lstrip("-"))
    return out


def rate_terms(folder: Path, model: str) -> dict[str, dict[str, list[str]]]:
    """``{"alphadot": {"LIFT": [function names], "PITCH": [...]}, "betadot": {...}}`` over ``<model>.xml`` and the
    XML files in the subfolders of ``folder`` (Systems, Engines; not sibling models such as fokker100's
    fokker70.xml): axis functions that read α̇ or β̇ directly or through other functions (transitively)."""
    functions: dict[str, set[str]] = {}
    axes: list[tuple[str, str]] = []
    files = [p for p in folder.rglob("*.xml") if p.parent != folder or p.name == f"{model}.xml"]
    for path in sorted(files):
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError:
            continue  # JSBSim reports unparsable files itself when it loads them
        for fn in root.iter("function"):
            if fn.get("name"):
                functions[fn.get("name", "")] = _reads(fn)
        for axis in root.iter("axis"):
            for fn in axis.findall("function"):
                axes.append((axis.get("name", "?").upper(), fn.get("name", "")))
    memo: dict[str, set[str]] = {}

    def rates(name: str, seen: frozenset[str] = frozenset()) -> set[str]:
        if name in memo:
            return memo[name]
        found: set[str] = set()
        for prop in functions.get(name, set()):
            if prop in RATE_PROPERTIES:
                found.add(RATE_PROPERTIES[prop][0])
            elif prop in functions and prop not in seen:
                found |= rates(prop, seen | {name})
        memo[name] = found
        return found

    out: dict[str, dict[str, list[str]]] = {"alphadot": {}, "betadot": {}}
    for axis_name, name in axes:
        for var in sorted(rates(name)):
            out[var].setdefault(axis_name, []).append(name)
    return out


def metric_line(xml: Path, tag: str) -> str:
    """``file:line`` of the first ``<tag`` in ``xml`` (``file`` alone when not found), for error messages."""
    try:
        for i, line in enumerate(xml.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if f"<{tag}" in line:
                return f"{xml}:{i}"
    except OSError:
        pass
    return str(xml)

