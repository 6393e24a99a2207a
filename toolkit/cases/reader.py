"""Data files of a case: whitespace or comma text (with or without a header line), MATLAB ``.mat`` and the
toolkit's own ``.npz`` records, read into one ``DataTable`` (columns by 1-based number and/or by name).

Formats (chosen by the suffix; docs/estimation.md "Data files"):

- ``.npz``: a ``TimeHistory`` record written by ``simulate``, ``ingest`` or ``export --format npz``: channels by
  name with their units, time from the record.
- ``.mat``: MATLAB v4/v5/v7 (``scipy.io.loadmat``): each 1-D numeric variable of the record's length is a column
  by name; one 2-D numeric variable (or the one named by ``[data] variable``) gives the numbered columns. The
  ``units`` struct that ``export --format mat`` writes declares the variables' units.
- anything else is text: rows of numbers separated by blanks and/or commas, ``#`` comments and blank lines
  skipped. A first line that is not a row of numbers is a header: one name per column, ``NAME`` or
  ``NAME[UNIT]`` (the toolkit's CSV writes ``time[s],V[m/s],...``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.errors import InputError, SpecError
from toolkit.units import TO_SI

SI_UNITS = frozenset({"m", "m/s", "m/s^2", "rad", "rad/s", "rad/s^2", "N", "Pa", "kg", "kg*m^2", "s", "-", "1"})
_HEAD = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(?:\[([^\]]*)\])?\s*$")


@dataclass(frozen=True)
class DataTable:
    """One data file: numbered columns (``matrix``, may have zero columns) and named ones (``named``), with the
    units the file itself declares (``units``) and the file line of each row (text formats, for messages)."""

    path: Path
    n_rows: int
    matrix: np.ndarray
    named: dict[str, np.ndarray] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    lines: tuple[int, ...] | None = None

    def where(self, row: int) -> str:
        """``file, line L (row R)`` for a 0-based row."""
        if self.lines is None:
            return f"{self.path.name}, row {row + 1}"
        return f"{self.path.name}, line {self.lines[row]} (row {row + 1})"

    def column(self, ref: int | str, where: str) -> tuple[np.ndarray, str | None]:
        """A column by 1-based number or by name, raw (file units), and the unit the file declares for it."""
        if isinstance(ref, bool) or not isinstance(ref, int | str):
            raise SpecError(f"{where}: a column is a 1-based number or a name in the file, got {ref!r}")
        if isinstance(ref, int):
            if not 1 <= ref <= self.matrix.shape[1]:
                raise SpecError(f"{where} = {ref}: column index out of range, {self.path.name} has "
                                f"{self.matrix.shape[1]} numbered columns")
            return self.matrix[:, ref - 1], None
        if ref not in self.named:
            known = ", ".join(self.named) or "none: the file has no header or names"
            raise SpecError(f"{where} = '{ref}': no column '{ref}' in {self.path.name} (named columns: {known})")
        return self.named[ref], self.units.get(ref)


def unit_factor(unit: str, where: str) -> float:
    """Factor from ``unit`` to SI (``toolkit.units.TO_SI``); SI unit names give 1; anything else is an error."""
    if unit in TO_SI:
        return TO_SI[unit][0]
    if unit in SI_UNITS:
        return 1.0
    raise SpecError(f"{where}: unknown unit '{unit}' (known: {', '.join(sorted(TO_SI))}; SI: "
                    f"{', '.join(sorted(SI_UNITS))})")


def read_table(path: Path, where: str, variable: str | None = None) -> DataTable:
    """Read one data file (format by suffix); errors name the file, line and column."""
    if not path.is_file():
        raise InputError(f"{where} [data]: data file {path} not found")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _read_npz(path)
    if suffix == ".mat":
        return _read_mat(path, where, variable)
    if variable is not None:
        raise SpecError(f"{where} [data]: 'variable' applies to .mat files only, {path.name} is text")
    return _read_text(path)


def _finite(table: DataTable) -> DataTable:
    bad = np.argwhere(~np.isfinite(table.matrix))
    if bad.size:
        i, j = bad[0]
        raise InputError(f"{table.where(int(i))}, column {j + 1}: value is not finite (NaN/inf)")
    for name, v in table.named.items():
        idx = np.flatnonzero(~np.isfinite(v))
        if idx.size:
            raise InputError(f"{table.where(int(idx[0]))}, column '{name}': value is not finite (NaN/inf)")
    return table


def _split(text: str) -> list[str]:
    return text.replace(",", " ").split()


def _header(text: str, path: Path, line_no: int) -> tuple[list[str], dict[str, str]]:
    names: list[str] = []
    units: dict[str, str] = {}
    cells = [c for c in (text.split(",") if "," in text else text.split())]
    for col, cell in enumerate(cells, start=1):
        m = _HEAD.match(cell)
        if not m:
            raise InputError(f"{path}, line {line_no}, column {col}: header '{cell.strip()}' is not NAME or "
                             f"NAME[UNIT]")
        name = m.group(1)
        if name in names:
            raise InputError(f"{path}, line {line_no}, column {col}: header name '{name}' repeated")
        names.append(name)
        if m.group(2):
            units[name] = m.group(2).strip()
    return names, units


def _read_text(path: Path) -> DataTable:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file; data files are text (rows of numbers, optionally a header "
                         f"line), .mat or .npz (by the suffix)") from None
    header: list[str] | None = None
    units: dict[str, str] = {}
    rows: list[list[float]] = []
    line_nos: list[int] = []
    for line_no, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        try:
            rows.append([float(v) for v in _split(text)])
        except ValueError:
            if header is None and not rows:
                header, units = _header(text, path, line_no)
                continue
            raise InputError(f"{path}, line {line_no}: not a row of numbers") from None
        line_nos.append(line_no)
    if not rows:
        raise InputError(f"{path}: no data rows")
    width = len(header) if header is not None else len(rows[0])
    for line_no, r in zip(line_nos, rows, strict=True):
        if len(r) != width:
            what = "the header has" if header is not None else "the first row has"
            raise InputError(f"{path}, line {line_no}: {len(r)} columns, {what} {width}")
    data = np.array(rows)
    named = {} if header is None else {n: data[:, j] for j, n in enumerate(header)}
    return _finite(DataTable(path, data.shape[0], data, named, units, tuple(line_nos)))


def _read_npz(path: Path) -> DataTable:
    from toolkit.timehistory import TimeHistory

    rec = TimeHistory.load(path)
    named = {"time": rec.time, **{n: rec[n] for n in rec.names}}
    units = {"time": "s", **{n: rec.units[n] for n in rec.names}}
    return _finite(DataTable(path, rec.n, np.zeros((rec.n, 0)), named, units))


def _mat_units(value: Any) -> dict[str, str]:
    """The ``units`` struct of a toolkit export (field name -> unit string)."""
    out: dict[str, str] = {}
    names = getattr(getattr(value, "dtype", None), "names", None)
    if not names:
        return out
    for n in names:
        v = np.asarray(value[n]).ravel()
        while v.size == 1 and v.dtype == object:
            v = np.asarray(v[0]).ravel()
        if v.size == 1 and v.dtype.kind in "US":
            out[n] = str(v[0])
    return out


def _read_mat(path: Path, where: str, variable: str | None) -> DataTable:
    from scipy.io import loadmat

    try:
        raw = loadmat(path, squeeze_me=False)
    except (ValueError, OSError, NotImplementedError, TypeError) as exc:
        raise InputError(f"{path}: not a readable MATLAB .mat file ({exc})") from None
    units = _mat_units(raw["units"]) if "units" in raw else {}
    numeric = {k: np.asarray(v, dtype=float) for k, v in raw.items()
               if not k.startswith("__") and isinstance(v, np.ndarray) and v.dtype.kind in "fiu" and v.size > 1}
    vectors = {k: v.ravel() for k, v in numeric.items() if min(v.shape) == 1}
    matrices = {k: v for k, v in numeric.items() if v.ndim == 2 and min(v.shape) > 1}
    if variable is not None:
        if variable not in matrices:
            raise SpecError(f"{where} [data].variable = '{variable}': no 2-D numeric variable of that name in "
                            f"{path.name} (matrices: {', '.join(matrices) or 'none'})")
        mat = matrices[variable]
    elif len(matrices) == 1:
        mat = next(iter(matrices.values()))
    elif matrices:
        raise SpecError(f"{where} [data]: {path.name} holds several matrices ({', '.join(matrices)}); name one "
                        f"with 'variable'")
    else:
        mat = None
    lengths = {v.size for v in vectors.values()}
    n = mat.shape[0] if mat is not None else (max(lengths, key=lambda s: sum(v.size == s for v in vectors.values()))
                                              if lengths else 0)
    if n == 0:
        raise InputError(f"{path}: no numeric variables (vectors or a matrix) in the .mat file")
    named = {k: v for k, v in vectors.items() if v.size == n}
    return _finite(DataTable(path, n, mat if mat is not None else np.zeros((n, 0)), named,
                             {k: u for k, u in units.items() if k in named}))
