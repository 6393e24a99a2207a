"""Digitised handbook charts (``toolkit/predict/data/*.csv``) and their interpolation.

Every CSV begins with ``#`` lines that name the chart (book, section, figure where known) and the public source
of the digitised values; a ``# columns:`` line names the columns. Two layouts:

- a single curve, columns ``x, y`` (:func:`curve`);
- a family of curves, columns ``p, x, y`` (one curve per parameter value ``p``; :func:`family`): interpolated
  linearly in x on each curve, then linearly in p between the two neighbouring curves;
- a family of families, columns ``p1, p2, x, y`` (:func:`family2`): :func:`family` on each ``p1`` value, then
  linearly in ``p1``.

Outside the digitised range the end values are held (the charts do not extrapolate); each method that uses a
chart says so in its docstring.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data"


@lru_cache(maxsize=32)
def _table(name: str) -> np.ndarray:
    arr = np.loadtxt(DATA / f"{name}.csv", delimiter=",", comments="#", ndmin=2)
    arr.setflags(write=False)
    return arr


def source_lines(name: str) -> list[str]:
    """The ``#`` header lines of chart ``name`` (its source), without the ``#``."""
    lines = (DATA / f"{name}.csv").read_text(encoding="utf-8").splitlines()
    return [ln.lstrip("# ").rstrip() for ln in lines if ln.startswith("#")]


def curve(name: str, x: float) -> float:
    """Value of the single-curve chart ``name`` at ``x`` (end values held outside the range)."""
    t = _table(name)
    return float(np.interp(x, t[:, 0], t[:, 1]))


@lru_cache(maxsize=32)
def _curves(name: str) -> tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...]]:
    t = _table(name)
    params = np.unique(t[:, 0])
    out = []
    for pv in params:
        rows = t[t[:, 0] == pv]
        order = np.argsort(rows[:, 1])
        out.append((rows[order, 1], rows[order, 2]))
    return params, tuple(out)


def family(name: str, p: float, x: float) -> float:
    """Value of the chart family ``name`` at parameter ``p`` and abscissa ``x`` (end curves and values held)."""
    params, curves = _curves(name)
    values = np.array([np.interp(x, xs, ys) for xs, ys in curves])
    return float(np.interp(p, params, values))


@lru_cache(maxsize=16)
def _families(name: str) -> tuple[np.ndarray, tuple[tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...]], ...]]:
    t = _table(name)
    outer = np.unique(t[:, 0])
    out = []
    for p1 in outer:
        rows = t[t[:, 0] == p1]
        inner = np.unique(rows[:, 1])
        curves = []
        for p2 in inner:
            r = rows[rows[:, 1] == p2]
            order = np.argsort(r[:, 2])
            curves.append((r[order, 2], r[order, 3]))
        out.append((inner, tuple(curves)))
    return outer, tuple(out)


def family2(name: str, p1: float, p2: float, x: float) -> float:
    """Value of the two-parameter chart ``name`` (columns p1, p2, x, y) at (p1, p2, x): linear in x on each curve,
    then in p2 between neighbouring curves, then in p1 (end curves and values held)."""
    outer, fams = _families(name)
    values = []
    for inner, curves in fams:
        v = np.array([np.interp(x, xs, ys) for xs, ys in curves])
        values.append(np.interp(p2, inner, v))
    return float(np.interp(p1, outer, np.array(values)))
