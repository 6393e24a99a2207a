"""TimeHistory: the one time-history type that flows through every stage.

Time in seconds, named channels with units (SI inside the toolkit: m, s, rad, N, Pa ...), and metadata
(aircraft, condition, seeds, versions: anything JSON-serialisable). Layout is (time, channel): every
channel is a 1-D array with one value per time sample.

Storage: ``.npz`` is lossless (float64 arrays, units and metadata as JSON); ``.csv`` and MATLAB ``.mat``
are exports. ``TimeHistory.load`` reads ``.npz`` and ``.csv``.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolkit.atomic import atomic_path
from toolkit.errors import InputError
from toolkit.jsonutil import json_default

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(?:\[([^\]]*)\])?\s*$")


@dataclass(frozen=True)
class TimeHistory:
    """Time [s] plus named channels (1-D float arrays of the same length) with units and metadata."""

    time: np.ndarray
    channels: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise InputError(f"time must be a non-empty 1-D array, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            bad = int(np.flatnonzero(~np.isfinite(t))[0])
            raise InputError(f"time is not finite at sample {bad}")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            bad = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise InputError(f"time does not increase at sample {bad} (t = {t[bad]:.6g} s after {t[bad - 1]:.6g} s)")
        chans: dict[str, np.ndarray] = {}
        for name, values in self.channels.items():
            v = np.asarray(values, dtype=float)
            if v.shape != t.shape:
                raise InputError(f"channel '{name}' has shape {v.shape}, time has {t.shape}")
            chans[name] = v
        missing = [n for n in chans if n not in self.units]
        if missing:
            raise InputError(f"no unit given for channel(s) {', '.join(missing)}")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "channels", chans)
        object.__setattr__(self, "units", {n: str(self.units[n]) for n in chans})
        object.__setattr__(self, "meta", dict(self.meta))

    # ------------------------------------------------------------------ access
    @property
    def names(self) -> list[str]:
        return list(self.channels)

    @property
    def n(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    @property
    def dt(self) -> float:
        """Sample interval [s]; raises when the record is not uniformly sampled (0.1 % tolerance)."""
        if self.n < 2:
            raise InputError("a record of one sample has no sample interval")
        d = np.diff(self.time)
        dt = float(np.median(d))
        if np.max(np.abs(d - dt)) > 1e-3 * dt:
            raise InputError(f"record is not uniformly sampled (intervals {d.min():.6g} to {d.max():.6g} s)")
        return dt

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.channels[name]
        except KeyError:
            raise InputError(f"no channel '{name}' in the record (channels: {', '.join(self.names)})") from None

    def unit(self, name: str) -> str:
        self[name]
        return self.units[name]

    def matrix(self, names: Sequence[str]) -> np.ndarray:
        """Channels stacked as columns: shape (n, len(names))."""
        if not names:
            return np.zeros((self.n, 0))
        return np.column_stack([self[n] for n in names])

    # ------------------------------------------------------------------ derived records
    def select(self, names: Iterable[str]) -> TimeHistory:
        names = list(names)
        return TimeHistory(self.time, {n: self[n] for n in names}, {n: self.units[n] for n in names}, self.meta)

    def window(self, t0: float, t1: float) -> TimeHistory:
        """Samples with t0 <= t <= t1 (time keeps its original origin)."""
        mask = (self.time >= t0 - 1e-9) & (self.time <= t1 + 1e-9)
        if not np.any(mask):
            raise InputError(
                f"window {t0:g}..{t1:g} s holds no sample (record spans {self.time[0]:g}..{self.time[-1]:g} s)"
            )
        return TimeHistory(
            self.time[mask], {k: v[mask] for k, v in self.channels.items()}, self.units,
            {**self.meta, "window_s": [float(t0), float(t1)]},
        )

    def with_channels(self, values: Mapping[str, np.ndarray], units: Mapping[str, str]) -> TimeHistory:
        """A copy with channels added or replaced."""
        return TimeHistory(self.time, {**self.channels, **values}, {**self.units, **units}, self.meta)

    def with_meta(self, **meta: Any) -> TimeHistory:
        return TimeHistory(self.time, self.channels, self.units, {**self.meta, **meta})

    def resample(self, dt: float, t0: float | None = None, t1: float | None = None) -> TimeHistory:
        """Linear interpolation onto a uniform grid of step ``dt`` [s] from t0 to t1 (default: the span)."""
        if not dt > 0:
            raise InputError(f"resample step must be positive, got {dt}")
        start = self.time[0] if t0 is None else t0
        stop = self.time[-1] if t1 is None else t1
        n = math.floor((stop - start) / dt + 1e-9) + 1
        t = start + dt * np.arange(n)
        return TimeHistory(
            t, {k: np.interp(t, self.time, v) for k, v in self.channels.items()}, self.units,
            {**self.meta, "resampled": {"dt_s": dt, "method": "linear interpolation"}},
        )

    # ------------------------------------------------------------------ equality
    def equals(self, other: TimeHistory) -> bool:
        """Bit-identical time, channels, units and metadata."""
        return (
            np.array_equal(self.time, other.time)
            and self.names == other.names
            and all(np.array_equal(self.channels[k], other.channels[k]) for k in self.names)
            and dict(self.units) == dict(other.units)
            and _canonical(self.meta) == _canonical(other.meta)
        )

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write losslessly (``.npz``) or as an export (``.csv``, ``.mat``), chosen by the suffix."""
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix == ".npz":
            arrays: dict[str, Any] = {"time": self.time}  # Any: unpacked beside savez's allow_pickle keyword
            arrays.update({f"ch_{i}": v for i, v in enumerate(self.channels.values())})
            header = {"names": self.names, "units": dict(self.units), "meta": self.meta}
            with atomic_path(p) as tmp:
                np.savez(tmp, header=np.array(json.dumps(header, default=json_default)), **arrays)
        elif suffix == ".csv":
            self.to_csv(p)
        elif suffix == ".mat":
            self.to_mat(p)
        else:
            raise InputError(f"{p}: unknown time-history format '{suffix}' (use .npz, .csv or .mat)")
        return p

    @classmethod
    def load(cls, path: str | Path) -> TimeHistory:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{p}: no such file")
        suffix = p.suffix.lower()
        if suffix == ".npz":
            try:
                with np.load(p, allow_pickle=False) as z:
                    header = json.loads(str(z["header"]))
                    chans = {n: z[f"ch_{i}"] for i, n in enumerate(header["names"])}
                    return cls(z["time"], chans, header["units"], header["meta"])
            except (KeyError, ValueError, OSError) as exc:
                raise InputError(f"{p}: not a toolkit time-history file ({exc})") from exc
        if suffix == ".csv":
            return cls.from_csv(p)
        raise InputError(f"{p}: cannot load '{suffix}' (use .npz or .csv)")

    def to_csv(self, path: str | Path) -> None:
        """CSV with a header row ``time[s],NAME[UNIT],...``; values with 17 significant digits (lossless)."""
        with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["time[s]"] + [f"{n}[{self.units[n]}]" for n in self.names])
            data = self.matrix(self.names)
            for k in range(self.n):
                w.writerow([repr(float(self.time[k]))] + [repr(float(x)) for x in data[k]])

    @classmethod
    def from_csv(cls, path: str | Path, meta: Mapping[str, Any] | None = None) -> TimeHistory:
        """Read a CSV whose header row is ``time[s],NAME[UNIT],...`` (the first column is time in s)."""
        p = Path(path)
        with p.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise InputError(f"{p}: empty file")
        names, units = [], []
        for col, head in enumerate(rows[0], start=1):
            m = _HEADER.match(head)
            if not m:
                raise InputError(f"{p}, line 1, column {col}: header '{head}' is not NAME or NAME[UNIT]")
            names.append(m.group(1))
            units.append(m.group(2) or "-")
        if names[0] != "time":
            raise InputError(f"{p}, line 1: the first column must be 'time[s]', found '{rows[0][0]}'")
        values = np.empty((len(rows) - 1, len(names)))
        for line, row in enumerate(rows[1:], start=2):
            if len(row) != len(names):
                raise InputError(f"{p}, line {line}: {len(row)} values, header has {len(names)}")
            for col, text in enumerate(row):
                try:
                    values[line - 2, col] = float(text)
                except ValueError:
                    raise InputError(f"{p}, line {line}, column '{names[col]}': '{text}' is not a number") from None
        bad = ~np.isfinite(values)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise InputError(f"{p}, line {r + 2}, column '{names[c]}': value is not finite")
        return cls(
            values[:, 0], {n: values[:, i + 1] for i, n in enumerate(names[1:])},
            dict(zip(names[1:], units[1:], strict=True)), {"source": str(p), **(meta or {})},
        )

    def to_mat(self, path: str | Path) -> None:
        """MATLAB ``.mat`` (v5): variables ``time``, one per channel, ``units`` and ``meta_json``."""
        from scipy.io import savemat

        data: dict[str, Any] = {"time": self.time}
        for n in self.names:
            data[_mat_name(n)] = self.channels[n]
        data["units"] = {_mat_name(n): u for n, u in self.units.items()}
        data["meta_json"] = json.dumps(self.meta, default=json_default)
        with atomic_path(path) as tmp:
            savemat(tmp, data, oned_as="column")


def _canonical(meta: Mapping[str, Any]) -> str:
    return json.dumps(meta, sort_keys=True, default=str)


def _mat_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", name)

