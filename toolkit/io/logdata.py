"""What a flight log holds once read: per-message streams on the log's own clock, parameters, events.

Both readers (DataFlash ``.bin`` in ``toolkit.io.dataflash``, telemetry ``.tlog`` in ``toolkit.io.tlog``)
return a :class:`LogData`. Values are in the units the log states (``Stream.units``: ArduPilot unit labels
such as ``rad/s``, ``deg``, ``m/s/s``, ``us``); conversion to SI happens once, in ``toolkit.io.build``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.errors import LogError
from toolkit.io.advice import check_logging
from toolkit.units import to_si

SETUP_CHECK_RATE_HZ = 50.0  # summary's set-up check: the sensor rate ../shared/notes/mavlink.md section 6 asks for

# ArduPilot unit labels (AP_Logger LogStructure.h UNIT table) → names toolkit.units knows.
_LABEL_ALIASES: dict[str, str] = {
    "m/s/s": "m/s^2",
    "rad/s/s": "rad/s^2",
    "degheading": "deg",
    "deglatitude": "deg",
    "deglongitude": "deg",
    "deg/s/s": "deg/s^2",
    "PWM": "us",
    "Pa": "Pa",
}


@dataclass(frozen=True)
class Stream:
    """One message type (one instance) of a log: time [s on the log's boot clock] and named fields."""

    name: str
    time: np.ndarray
    fields: dict[str, np.ndarray]
    units: dict[str, str]

    @property
    def n(self) -> int:
        return int(self.time.size)

    @property
    def rate_hz(self) -> float:
        """(count − 1) / time span; 0 for fewer than two records."""
        if self.n < 2 or self.time[-1] <= self.time[0]:
            return 0.0
        return float((self.n - 1) / (self.time[-1] - self.time[0]))

    def has(self, name: str) -> bool:
        return name in self.fields

    def si(self, name: str, expected: str, where: str = "") -> np.ndarray:
        """Field ``name`` converted to the SI unit ``expected`` (LogError when the unit does not convert)."""
        if name not in self.fields:
            raise LogError(f"{where}message {self.name} has no field '{name}' (fields: {', '.join(self.fields)})")
        unit = self.units.get(name, "")
        label = _LABEL_ALIASES.get(unit, unit)
        if not label:
            raise LogError(f"{where}{self.name}.{name}: the log states no unit and the reader table has none")
        factor, si_unit = to_si(1.0, label)
        if si_unit != expected:
            raise LogError(f"{where}{self.name}.{name}: unit '{unit}' does not convert to '{expected}'")
        return np.asarray(self.fields[name], dtype=float) * factor


@dataclass(frozen=True)
class LostSpan:
    """Bytes of a log that could not be read, with the time span they covered."""

    offset: int
    nbytes: int
    t0: float
    t1: float

    def describe(self) -> str:
        head = f"{self.nbytes} unreadable bytes at offset {self.offset}"
        if not np.isfinite(self.t0):  # a prefix that is not DataFlash (some uploaded .BIN files have one)
            return f"{head}, before the first record (t = {self.t1:.3f} s): skipped"
        return f"{head}: data between t = {self.t0:.3f} s and {self.t1:.3f} s lost ({self.t1 - self.t0:.3f} s)"


@dataclass(frozen=True)
class LogData:
    """Everything the ingest path needs from a log, on the log's own clock (seconds since boot)."""

    path: Path
    kind: str  # "dataflash" or "tlog"
    streams: dict[str, Stream]
    counts: dict[str, int]
    params: dict[str, float]
    texts: list[tuple[float, str]] = field(default_factory=list)
    modes: list[tuple[float, str]] = field(default_factory=list)
    schema: dict[str, str] = field(default_factory=dict)
    lost: list[LostSpan] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    span: tuple[float, float] = (float("nan"), float("nan"))  # first and last time stamp of any record [s]
    param_history: dict[str, list[tuple[float, float]]] = field(default_factory=dict)  # changed ones: (t, value)

    def params_at(self, t: float) -> dict[str, float]:
        """Parameters in effect at time ``t`` [s]: the last value set at or before t (changes mid-log count)."""
        out = dict(self.params)
        for name, changes in self.param_history.items():
            before = [v for tc, v in changes if tc <= t]
            out[name] = before[-1] if before else changes[0][1]
        return out

    def stream(self, *names: str) -> Stream | None:
        """The first of ``names`` present with at least one record."""
        for n in names:
            s = self.streams.get(n)
            if s is not None and s.n > 0:
                return s
        return None

    def require(self, *names: str, what: str) -> Stream:
        s = self.stream(*names)
        if s is None:
            raise LogError(f"{self.path}: no {what} in the log (looked for {', '.join(names)})")
        return s

    @property
    def time_span(self) -> tuple[float, float]:
        if np.isfinite(self.span[0]) and np.isfinite(self.span[1]):
            return float(self.span[0]), float(self.span[1])
        t0 = min((float(s.time[0]) for s in self.streams.values() if s.n), default=0.0)
        t1 = max((float(s.time[-1]) for s in self.streams.values() if s.n), default=0.0)
        return t0, t1

    @property
    def firmware(self) -> str:
        for _, text in self.texts:
            if text.startswith(("ArduPlane", "ArduCopter", "ArduRover", "APM:", "PX4", "Ardu")):
                return text
        return "unknown"

    def summary(self) -> dict:
        """Message counts, rates, duration and schema: what ``ingest --list-segments`` prints first; with
        ``logging_setup``, what the log's LOG_BITMASK/SCHED_LOOP_RATE lack (``toolkit.io.advice.check_logging``)."""
        t0, t1 = self.time_span
        return {
            "file": str(self.path),
            "kind": self.kind,
            "firmware": self.firmware,
            "duration_s": t1 - t0,
            "time_span_s": [t0, t1],
            "counts": dict(sorted(self.counts.items())),
            "rates_hz": {k: round(s.rate_hz, 3) for k, s in sorted(self.streams.items()) if s.n > 1},
            "schema": dict(self.schema),
            "lost": [sp.describe() for sp in self.lost],
            "notes": list(self.notes),
            "logging_setup": check_logging(self, rate_hz=SETUP_CHECK_RATE_HZ, measured=False),
        }
