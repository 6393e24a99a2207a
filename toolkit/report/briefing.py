"""``briefing.pdf``: one kneeboard card (5.5 × 8.5 in) per maneuver, the nine blocks of the test-card template.

Header and objective; test condition and trim; environment limits; set-up and logging (ArduPilot); the input
as a timing diagram (surface degrees and % of servo throw) with counted timing, hold time and repeats;
predicted excursions from the rehearsal; knock-it-off limits with recovery actions; post-maneuver data-quality
checks; a record block. Template: ../shared/notes/input_design.md §5.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from toolkit.atomic import atomic_path
from toolkit.report.content import ManeuverRecord, StudyReport
from toolkit.report.display import deg

CARD = (5.5, 8.5)  # kneeboard, inches
FONT = 6.2
LINE = 0.0118  # figure fraction per text line at FONT
WRAP = 100


def input_steps(m: ManeuverRecord) -> list[tuple[float, float]]:
    """The input as (duration [s], deflection [rad]) runs of constant value, from the first non-zero sample."""
    s = np.asarray(m.signal)
    nz = np.flatnonzero(np.abs(s) > 1e-12)
    if nz.size == 0:
        return []
    dt = float(np.median(np.diff(m.time)))
    runs: list[tuple[float, float]] = []
    start = nz[0]
    for k in range(nz[0] + 1, nz[-1] + 2):
        if k > nz[-1] or not math.isclose(s[k], s[start], rel_tol=1e-9, abs_tol=1e-12):
            runs.append(((k - start) * dt, float(s[start])))
            start = k
    return runs


def describe_input(m: ManeuverRecord, throw: float | None) -> list[str]:
    spec = m.spec
    amp = deg(spec.amplitude_rad)
    pct = f" = {100 * spec.amplitude_rad / throw:.0f} % of throw" if throw else ""
    lines = [f"Axis {spec.surface}; {spec.design} input, peak ±{amp:.1f}°{pct}; timing: {m.timing_rule}."]
    runs = input_steps(m)
    if spec.design in ("sweep", "schroeder", "multisine"):
        lines.append(f"Continuous signal for {m.input_end_s:.1f} s: fly it from the autopilot (SystemID or a "
                     "script), not by hand.")
    elif runs and len(runs) <= 12:
        base = m.step_s or min(d for d, _ in runs)
        counts = [f"{'+' if v > 0 else '−' if v < 0 else '0'}{abs(round(d / base)):d}" for d, v in runs]
        lines.append(f"Count: {' '.join(counts)} at {base:.2f} s per count (the step list, first run: "
                     + ", ".join(f"{deg(v):+.1f}° for {d:.2f} s" for d, v in runs[:8])
                     + ("…" if len(runs) > 8 else "") + ").")
    if spec.other_axes == "wings_level":
        lines.append("Hold the wings level and the heading with aileron and rudder throughout, elevator alone moves "
                     "(the rehearsal flew it with the wing leveller and heading hold: a wandering heading turns the "
                     "roll gust into a pitch gust).")
    lines.append(f"Then hands off / stick fixed for ≥ {spec.free_response_s:.0f} s (free response), recover, "
                 f"re-trim. Repeats: {spec.repeats}" + (", alternate polarity." if spec.alternate_polarity
                                                         and spec.repeats > 1 else "."))
    return lines


class _Writer:
    def __init__(self, fig: Figure) -> None:
        self.fig, self.y = fig, 0.975

    def head(self, text: str) -> None:
        self.y -= 0.004
        self.fig.text(0.05, self.y, text, fontsize=FONT + 1.6, weight="bold", va="top")
        self.fig.add_artist(_rule(self.y - 0.015))
        self.y -= 0.0185

    def line(self, text: str, bold: bool = False, indent: float = 0.06) -> None:
        for part in textwrap.wrap(text, WRAP) or [""]:
            self.fig.text(indent, self.y, part, fontsize=FONT, va="top", weight="bold" if bold else "normal")
            self.y -= LINE

    def columns(self, rows: list[tuple[str, str]], split: float = 0.42) -> None:
        for a, b in rows:
            self.fig.text(0.06, self.y, a, fontsize=FONT, va="top")
            parts = textwrap.wrap(b, int(WRAP * (1 - split))) or [""]
            for part in parts:
                self.fig.text(split, self.y, part, fontsize=FONT, va="top")
                self.y -= LINE


def _rule(y: float):
    from matplotlib.lines import Line2D

    return Line2D([0.05, 0.95], [y, y], lw=0.5, color="0.4")


def _objective(rep: StudyReport, m: ManeuverRecord) -> str:
    models = [x for x in rep.spec.models if m.spec.name in x.maneuvers]
    prim = sorted({p for x in models for p in x.primary})
    mode = m.spec.target_mode.replace("_", " ")
    what = "estimation" if m.spec.use == "estimation" else "validation (not used for estimation)"
    return f"{what}: {', '.join(prim) or 'derivatives'}; {mode} mode ({', '.join(x.name for x in models)})"


def card_figure(rep: StudyReport, m: ManeuverRecord, number: int) -> Figure:
    spec, br = rep.spec, rep.spec.briefing
    cond = spec.condition(m.spec.condition)
    throw = br.surface_throw_rad.get(m.spec.surface)
    fig = Figure(figsize=CARD)
    w = _Writer(fig)
    card_id = f"{br.card_prefix}-{number:02d}"
    fig.text(0.05, w.y, f"{card_id}  rev A   {m.spec.name}", fontsize=10, weight="bold", va="top")
    fig.text(0.95, w.y, f"{spec.aircraft} · {'EST' if m.spec.use == 'estimation' else 'VAL'}", fontsize=8,
             ha="right", va="top")
    w.y -= 0.022
    w.line(f"Objective — {_objective(rep, m)}")
    ex = m.excursions
    big = (ex.get("bank_rad", 0) > 0.5 * br.bank_max_rad or ex.get("nz_max", 1) > 0.5 * (br.load_factor_max + 1))
    w.line(f"Priority {'1' if m.spec.use == 'estimation' else '2'} · risk {'MEDIUM' if big else 'LOW'} · design "
           f"hash {spec.sha256[:12]} · run {rep.run_id}")
    w.line("Date ________  RC pilot ____________  safety pilot ____________  GCS ____________")
    w.head("1  Test condition")
    trim = rep.trim
    thr = f"{100 * trim['throttle']:.0f} %" if "throttle" in trim else "as trimmed"
    w.columns([
        ("height AGL / airspeed", f"{cond.height_agl_m:.0f} ± 10 m  /  {cond.airspeed_mps:.1f} ± 1 m/s "
                                  f"({3.6 * cond.airspeed_mps:.0f} km/h)"),
        ("configuration / throttle", f"{cond.configuration} / {thr}"),
        ("trim (rehearsal)", ", ".join(f"{k} {deg(trim[k]):.1f}°" for k in ("alpha", "theta", "de") if k in trim)),
        ("control mode", f"{br.control_mode} during the input; wings level, 1 g, steady ≥ 5 s before the mark"),
    ])
    w.head("2  Environment limits")
    w.line(f"Wind ≤ {br.wind_max_mps:.0f} m/s; turbulence ≤ {br.turbulence_max}; no thermals (fly early or late); "
           f"VLOS ≤ {br.vlos_range_m:.0f} m; stay inside the geofence box; battery ≥ {br.battery_min_pct:.0f} % "
           "at the start of each run.")
    w.head("3  Set-up and logging (ArduPilot)")
    from toolkit.io.advice import logging_advice  # the ArduPlane logging facts live with the log reader

    for text in logging_advice(spec, compact=True):
        w.line(text)
    w.line("Event marker on the trigger.")
    w.line(f"Trigger: {br.trigger}. First run at {br.first_run_amplitude_pct:.0f} % amplitude "
           f"(±{deg(m.spec.amplitude_rad) * br.first_run_amplitude_pct / 100:.1f}°).")
    w.head("4  Input sequence")
    for text in describe_input(m, throw):
        w.line(text)
    h = 0.17
    ax = fig.add_axes((0.12, w.y - h, 0.74, h - 0.02))
    ax.step(m.time, [deg(v) for v in m.signal], where="post", color="tab:blue", lw=1.2)
    ax.axhline(0, color="0.5", lw=0.5)
    ax.set_xlabel("time from the mark [s]", fontsize=FONT)
    ax.set_ylabel(f"{m.spec.surface} [deg]", fontsize=FONT)
    ax.tick_params(labelsize=FONT - 0.5)
    ax.grid(True, alpha=0.3)
    end = m.input_end_s
    ax.axvspan(end, end + m.spec.free_response_s, color="tab:green", alpha=0.12, lw=0)
    ax.text(end + 0.1, 0.92, "hands off", transform=ax.get_xaxis_transform(), fontsize=FONT, va="top")
    if throw:
        lo, hi = ax.get_ylim()
        ax2 = ax.twinx()
        ax2.set_ylim(100 * lo / deg(throw), 100 * hi / deg(throw))
        ax2.set_ylabel("% of servo throw", fontsize=FONT)
        ax2.tick_params(labelsize=FONT - 0.5)
    w.y -= h + 0.045
    w.head("5  Predicted response (rehearsal, full amplitude)")
    nz = f"{ex['nz_min']:.2f} … {ex['nz_max']:.2f} g" if "nz_min" in ex else "—"
    w.line(f"peak bank {deg(ex.get('bank_rad', 0.0)):.1f}°, pitch change {deg(ex.get('pitch_rad', 0.0)):.1f}°, "
           f"α change {deg(ex.get('alpha_rad', 0.0)):.1f}°, β {deg(ex.get('beta_rad', 0.0)):.1f}°, load factor {nz}, "
           f"airspeed change {ex.get('dV_mps', 0.0):.1f} m/s; rates p/q/r {deg(ex.get('p_radps', 0.0)):.0f}/"
           f"{deg(ex.get('q_radps', 0.0)):.0f}/{deg(ex.get('r_radps', 0.0)):.0f} °/s.")
    w.head("6  Knock-it-off (call KIO, release the switch, then the action)")
    w.columns(_kio_rows(rep), split=0.45)
    w.head("7  After the maneuver: data-quality checks")
    w.line("Input as planned (timing, amplitude, no clipping at the servo limit); trim steady ≥ 5 s before the mark; "
           "excursions within the predicted values ×1.5 (linear range); IMU, ATT, RCOU, CTUN, ARSP present in the "
           "log; repeat agrees with the first; note turbulence and pilot comments; GO / NO-GO for the next run.")
    w.head("8  Record")
    for row in ("time ________  height AGL ______ m  airspeed ______ m/s  temperature ______ °C",
                "battery ______ %  weight ______ kg  wind ______ m/s from ______°  turbulence ______",
                "run numbers / log file ______________________________  GO / NO-GO ______",
                "remarks ____________________________________________________________"):
        w.y -= 0.004
        w.line(row)
    return fig


def _kio_rows(rep: StudyReport) -> list[tuple[str, str]]:
    br = rep.spec.briefing
    rec = br.recovery_mode
    return [
        (f"airspeed < {br.airspeed_min_mps:.0f} or > {br.airspeed_max_mps:.0f} m/s",
         "wings level, pitch to trim attitude, throttle as needed"),
        (f"height < {br.altitude_floor_m:.0f} m or > {br.altitude_ceiling_m:.0f} m AGL",
         f"stop the input, {rec}, climb/descend back into the box"),
        (f"bank > {deg(br.bank_max_rad):.0f}° or pitch > {deg(br.pitch_max_rad):.0f}°",
         "release, roll wings level, recover to trim attitude"),
        (f"load factor outside {br.load_factor_min:.1f} … {br.load_factor_max:.1f} g",
         "release, unload, wings level"),
        ("uncommanded or growing oscillation", f"release, {rec}; no further runs on this axis"),
        ("link loss / low RSSI", "failsafe: RTL (check FS_* parameters before flight)"),
        (f"battery < {br.battery_min_pct:.0f} %", "end the test, land"),
        (f"beyond VLOS {br.vlos_range_m:.0f} m or geofence", f"{rec}, fly back, then RTL if needed"),
    ]


def write_briefing(rep: StudyReport, path: Path) -> Path:
    with atomic_path(path) as tmp, PdfPages(tmp) as pdf:
        for i, m in enumerate(rep.maneuvers, start=1):
            pdf.savefig(card_figure(rep, m, i))
        pdf.infodict()["Title"] = f"{rep.spec.aircraft} test cards, run {rep.run_id}"
    return path

