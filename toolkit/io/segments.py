"""Find excitation segments in a log: surface inputs clearly away from their trim level, and SystemID sweeps.

Method (../shared/notes/mavlink.md section 7): for every surface output (SERVOn_FUNCTION aileron, elevator,
rudder) the servo PWM is turned into ArduPilot's normalised command u ∈ [−1, 1] with the log's own
SERVOn_MIN/TRIM/MAX/REVERSED (AETR/4500 when the log has no servo parameters); the trim level is a running
median over ``TRIM_WINDOW_S``; an input is active where |u − trim| > ``ACTIVE_THRESHOLD``. Active stretches
closer than ``MERGE_GAP_S`` are merged, shorter than ``MIN_ACTIVE_S`` dropped, and each segment is padded by
``PAD_BEFORE_S``/``PAD_AFTER_S`` so the free response after the input is kept. SystemID (SIDS/SIDD) sweeps
are segments of their own. Each segment lists the inputs, peak |u − trim|, the flight mode and rate advice.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import median_filter

from toolkit.errors import LogError
from toolkit.io.logdata import LogData

TRIM_WINDOW_S = 5.0  # long against a doublet/3-2-1-1 (≤ 4 s of input), short against trim changes
ACTIVE_THRESHOLD = 0.05  # 5 % of full throw: piloted trim holding stays within ~1-2 %, doublets use ≥ 10 %
MERGE_GAP_S = 1.0  # pulses of one manoeuvre (a 3-2-1-1 has sign changes and short holds) belong together
MIN_ACTIVE_S = 0.2  # shorter deflections are stick noise or switch glitches, not an excitation
PAD_BEFORE_S = 1.0  # quasi-steady lead-in for the estimator's initial state
PAD_AFTER_S = 3.0  # free response after the input (several short-period/roll time constants of a trainer)
INPUT_RATE_ADVICE_HZ = 25.0  # mavlink.md section 6: servo logging below 25 Hz blurs input timing
SENSOR_RATE_ADVICE_HZ = 50.0

_SURFACE_FUNCTIONS = {4: "aileron", 19: "elevator", 21: "rudder"}
_AETR = {"Ail": "aileron", "Elev": "elevator", "Rudd": "rudder"}


@dataclass(frozen=True)
class Segment:
    index: int
    t0: float
    t1: float
    inputs: tuple[str, ...]
    peak: dict[str, float]
    mode: str
    source: str  # "inputs", "switch RCn", "SystemID" or "card script (SIDX)"
    advice: tuple[str, ...] = field(default_factory=tuple)
    maneuver_id: int = 0  # the card script's SIDX id (0: the segment was not found by a card script)
    pass_number: int = 0

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    def as_dict(self) -> dict:
        return {"index": self.index, "t0_s": round(self.t0, 3), "t1_s": round(self.t1, 3),
                "duration_s": round(self.duration, 3), "inputs": list(self.inputs),
                "peak_normalised": {k: round(v, 3) for k, v in self.peak.items()}, "mode": self.mode,
                "source": self.source, "advice": list(self.advice), "maneuver_id": self.maneuver_id,
                "pass": self.pass_number}


def normalised_inputs(log: LogData) -> tuple[np.ndarray, dict[str, np.ndarray], str]:
    """Time [s] and ArduPilot-normalised surface commands by axis name; plus where they came from."""
    rcou = log.stream("RCOU")
    out: dict[str, np.ndarray] = {}
    if rcou is not None:
        for k in range(1, 15):
            fn = int(log.params.get(f"SERVO{k}_FUNCTION", -1))
            if fn not in _SURFACE_FUNCTIONS or f"C{k}" not in rcou.fields:
                continue
            pwm = rcou.fields[f"C{k}"]
            lo, trim, hi = (log.params.get(f"SERVO{k}_{n}", d) for n, d in (("MIN", 1100), ("TRIM", 1500),
                                                                           ("MAX", 1900)))
            d = pwm - trim
            u = np.where(d > 0, d / max(hi - trim, 1.0), d / max(trim - lo, 1.0))
            out[_SURFACE_FUNCTIONS[fn]] = -u if log.params.get(f"SERVO{k}_REVERSED", 0) else u
        if out:
            return rcou.time, out, "RCOU with the log's SERVOn parameters"
    aetr = log.stream("AETR")
    if aetr is not None:
        for f, name in _AETR.items():
            if aetr.has(f):
                out[name] = aetr.fields[f] / 4500.0
        return aetr.time, out, "AETR demands"
    return np.zeros(0), {}, "none (no RCOU with surface functions, no AETR)"


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _switch_runs(log: LogData, switch: tuple[int, float]) -> list[tuple[float, float]]:
    """Time spans with RCIN channel ``switch[0]`` above ``switch[1]`` µs (the test card's trigger switch)."""
    rcin = log.stream("RCIN")
    ch, level = switch
    if rcin is None or f"C{ch}" not in rcin.fields:
        raise LogError(f"{log.path}: --switch RC{ch}: the log has no RCIN channel C{ch}")
    on = rcin.fields[f"C{ch}"] > level
    return [(float(rcin.time[a]), float(rcin.time[b])) for a, b in _runs(on)]


def _deviations(log: LogData) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time and |u − running-median trim| of every surface input (empty when the log has none)."""
    t, inputs, _ = normalised_inputs(log)
    if t.size < 3 or not inputs:
        return t, {}
    rate = (t.size - 1) / max(t[-1] - t[0], 1e-9)
    win = max(3, round(TRIM_WINDOW_S * rate) | 1)
    return t, {n: np.abs(u - median_filter(u, size=win, mode="nearest")) for n, u in inputs.items()}


def _active_runs(t: np.ndarray, dev: dict[str, np.ndarray]) -> list[tuple[float, float]]:
    """Stretches with any input above the threshold, merged across short gaps, short ones dropped."""
    active = np.zeros(t.size, dtype=bool)
    for d in dev.values():
        active |= d > ACTIVE_THRESHOLD
    merged: list[list[float]] = []
    for a, b in _runs(active):
        if merged and t[a] - merged[-1][1] < MERGE_GAP_S:
            merged[-1][1] = float(t[b])
        else:
            merged.append([float(t[a]), float(t[b])])
    return [(a, b) for a, b in merged if b - a >= MIN_ACTIVE_S]


def find_segments(log: LogData, switch: tuple[int, float] | None = None) -> list[Segment]:
    """Excitation segments. ``switch=(n, us)``: the pilot's trigger (RCIN.Cn above ``us`` µs while the input
    runs, as on the test card) marks the segments instead of the input detector. SystemID sweeps always count."""
    t, dev = _deviations(log)
    t_lo, t_hi = log.time_span
    scripted = _script_runs(log) if switch is None else []
    runs = (_switch_runs(log, switch) if switch is not None else
            [] if scripted else _active_runs(t, dev))
    source = f"switch RC{switch[0]}" if switch is not None else "inputs"
    found: list[tuple[float, float, set[str], dict[str, float], str, int, int]] = []
    for a, b in runs:
        m = (t >= a) & (t <= b)
        peak = {n: float(d[m].max()) for n, d in dev.items() if m.any() and d[m].max() > ACTIVE_THRESHOLD}
        found.append((max(t_lo, a - PAD_BEFORE_S), min(t_hi, b + PAD_AFTER_S), set(peak) or {"switch"}, peak,
                      source, 0, 0))
    for a, b, ident, npass in scripted:  # the script logs through the free response: lead-in padding only
        m = (t >= a) & (t <= b)
        peak = {n: float(d[m].max()) for n, d in dev.items() if m.any() and d[m].max() > ACTIVE_THRESHOLD}
        found.append((max(t_lo, a - PAD_BEFORE_S), b, set(peak) or {"script"}, peak, "card script (SIDX)", ident,
                      npass))
    sidd = log.stream("SIDD")
    if sidd is not None and sidd.n > 1:
        gaps = np.flatnonzero(np.diff(sidd.time) > 1.0)  # same rule as toolkit.io.build.SWEEP_GAP_S
        starts = np.concatenate(([0], gaps + 1))
        ends = np.concatenate((gaps, [sidd.n - 1]))
        for a, b in zip(starts, ends, strict=True):
            found.append((float(sidd.time[a]), float(sidd.time[b]), {"SystemID"}, {}, "SystemID", 0, 0))
    found.sort(key=lambda s: s[0])
    advice = _advice(log)
    return [Segment(k, a, b, tuple(sorted(ins)), peak, _mode_at(log, a), src, advice, ident, npass)
            for k, (a, b, ins, peak, src, ident, npass) in enumerate(found, start=1)]


def _script_runs(log: LogData) -> list[tuple[float, float, int, int]]:
    """(t0, t1, maneuver id, pass) of every pass the toolkit's card script logged (SIDX: one record per loop
    from the press to the end of the free response or the abort; a new pass or id, or a gap of more than
    ``MERGE_GAP_S``, starts the next run)."""
    sx = log.stream("SIDX")
    if sx is None or not (sx.has("Id") and sx.has("Pass")):
        return []
    ident = np.asarray(sx.fields["Id"], dtype=int)
    npass = np.asarray(sx.fields["Pass"], dtype=int)
    cut = np.flatnonzero((np.diff(ident) != 0) | (np.diff(npass) != 0) | (np.diff(sx.time) > MERGE_GAP_S)) + 1
    starts = np.concatenate(([0], cut))
    ends = np.concatenate((cut - 1, [sx.n - 1]))
    return [(float(sx.time[a]), float(sx.time[b]), int(ident[a]), int(npass[a]))
            for a, b in zip(starts, ends, strict=True) if ident[a] > 0]


def segment_of_maneuver(segments: list[Segment], maneuver_id: int, pass_number: int | None = None) -> Segment:
    """The segment the card script logged for ``maneuver_id`` (its first pass, or ``pass_number``)."""
    hits = [g for g in segments if g.maneuver_id == maneuver_id
            and (pass_number is None or g.pass_number == pass_number)]
    if not hits:
        known = sorted({(g.maneuver_id, g.pass_number) for g in segments if g.maneuver_id})
        raise LogError(f"no card-script segment of maneuver id {maneuver_id}"
                       + (f" pass {pass_number}" if pass_number is not None else "")
                       + f" (the log has {', '.join(f'{i}/{p}' for i, p in known) or 'none'})")
    return hits[0]


def _mode_at(log: LogData, t: float) -> str:
    mode = "unknown"
    for tm, name in log.modes:
        if tm <= t:
            mode = name
    return mode


def _advice(log: LogData) -> tuple[str, ...]:
    out = []
    for name in ("RCOU", "AETR"):
        s = log.stream(name)
        if s is not None and 0 < s.rate_hz < INPUT_RATE_ADVICE_HZ * 0.98:
            out.append(f"input rate {name} {s.rate_hz:.1f} Hz is below {INPUT_RATE_ADVICE_HZ:g} Hz")
            break
    imu = log.stream("IMU[0]")
    if imu is not None and 0 < imu.rate_hz < SENSOR_RATE_ADVICE_HZ * 0.98:
        out.append(f"sensor rate {imu.name} {imu.rate_hz:.1f} Hz is below {SENSOR_RATE_ADVICE_HZ:g} Hz")
    return tuple(out)


def format_listing(log: LogData, segments: list[Segment]) -> str:
    s = log.summary()
    lines = [f"log {s['file']} ({s['kind']}, {s['firmware']})",
             f"  {s['duration_s']:.3f} s of log time ({s['time_span_s'][0]:.3f}..{s['time_span_s'][1]:.3f} s "
             f"since boot); units: {s['schema'].get('units', '?')}"]
    main = ("IMU[0]", "IMU[1]", "ATT", "ARSP[0]", "BARO[0]", "GPS[0]", "XKF1[0]", "NKF1[0]", "RCOU", "RCIN",
            "AETR", "CTUN", "SIDD")
    rates = ", ".join(f"{k} {s['rates_hz'][k]:.1f}" for k in main if k in s["rates_hz"])
    lines.append(f"  rates [Hz]: {rates}")
    servos = _servo_setup(log)
    if servos:
        lines.append(f"  servos (SERVOn MIN/TRIM/MAX, r = reversed): {servos}")
    for sp in s["lost"]:
        lines.append(f"  lost: {sp}")
    for a in _advice(log):
        lines.append(f"  advice: {a}")
    for a in s["logging_setup"]:
        lines.append(f"  set-up: {a}")
    if not segments:
        lines.append("  no excitation segments found (no input more than "
                     f"{ACTIVE_THRESHOLD:.0%} of throw away from trim, no SystemID sweep)")
        return "\n".join(lines)
    lines.append(f"  {'#':>3} {'t0 [s]':>10} {'t1 [s]':>10} {'dur [s]':>8}  {'mode':<10} {'id/pass':<8} "
                 "inputs (peak |u - trim|)")
    for g in segments:
        ins = ", ".join(f"{n} {g.peak[n]:.2f}" if n in g.peak else n for n in g.inputs)
        sid = f"{g.maneuver_id}/{g.pass_number}" if g.maneuver_id else "-"
        lines.append(f"  {g.index:>3} {g.t0:>10.3f} {g.t1:>10.3f} {g.duration:>8.3f}  {g.mode:<10} {sid:<8} {ins}")
    lines.append("  pick one with --segment T0:T1, --segment N or --segment id:ID[/PASS] (card scripts)")
    return "\n".join(lines)


def _servo_setup(log: LogData) -> str:
    from toolkit.io.servos import FUNCTIONS

    out = []
    for k in range(1, 17):
        fn = int(log.params.get(f"SERVO{k}_FUNCTION", -1))
        if fn in FUNCTIONS:
            g = [log.params.get(f"SERVO{k}_{n}", float("nan")) for n in ("MIN", "TRIM", "MAX")]
            rev = " r" if log.params.get(f"SERVO{k}_REVERSED", 0) else ""
            out.append(f"{k} {FUNCTIONS[fn]} {g[0]:g}/{g[1]:g}/{g[2]:g}{rev}")
    return "; ".join(out)
