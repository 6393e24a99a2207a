"""What the kneeboard cards say, as plain text and numbers (``briefing`` draws them; no plotting here).

One card per maneuver with only what is specific to it — the set-up in three key numbers, the input in the pilot's
terms (PUSH/PULL, LEFT/RIGHT in % of servo throw from trim, counted), the passes (build-up, full, reversed), the
knock-it-off limits beside the rehearsal's predicted values and the run geometry — plus one set-up card for what is
common to every card (logging, scripts, switch, rationale) and one line-up card (order, passes, time, battery).

Stick sense (toolkit/simulate SIGN_CONVENTIONS): elevator + is trailing edge down, i.e. a PUSH; aileron + rolls
right wing down, a RIGHT stick; rudder + yaws the nose left, a LEFT pedal.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.report.content import ManeuverRecord, StudyReport
from toolkit.report.display import deg
from toolkit.units import G0

STICK = {"elevator": ("PUSH", "PULL"), "aileron": ("RIGHT", "LEFT"), "rudder": ("LEFT", "RIGHT")}
CONTINUOUS = frozenset({"sweep", "schroeder", "multisine"})
STEADY_S = 5.0  # steady, trimmed flight before the press (the card's own rule; the estimator needs a trim segment)
TURN_BANK_RAD = math.radians(30.0)  # the turn-around between passes, for the time per pass
MARGIN_ENTRY = 1.5  # predicted excursions x 1.5 must stay inside a limit, or the row is marked CLOSE


@dataclass(frozen=True)
class Pass:
    label: str  # "1", "2", ...
    factor: float  # signed amplitude factor
    text: str  # "build-up 50 %: PUSH first, 8 % throw"


@dataclass(frozen=True)
class LimitRow:
    quantity: str
    predicted: str
    limit: str
    close: bool  # the excursion from trim x MARGIN_ENTRY reaches the limit
    exceeded: bool = False  # the rehearsed value itself breaks the limit: not flyable as planned


@dataclass(frozen=True)
class RunGeometry:
    speed_mps: float
    run_s: float  # steady + input + free response
    run_m: float
    heading_change_rad: float  # the rehearsal's largest heading change during the run
    vlos_m: float
    wind_max_mps: float
    track_xy_m: tuple[tuple[float, float], ...]  # rehearsal ground track, x along the initial heading, y right


@dataclass(frozen=True)
class ManeuverCard:
    card_id: str
    number: int
    total: int
    title: str  # "ELEVATOR 3-2-1-1"
    use: str  # "EST" | "VAL"
    objective: str
    setup_key: str  # "18 m/s · 100 m AGL · MANUAL"
    setup_lines: tuple[str, ...]
    input_key: str  # "PUSH 3 · PULL 2 · PUSH 1 · PULL 1"
    input_lines: tuple[str, ...]
    passes: tuple[Pass, ...]
    limits: tuple[LimitRow, ...]
    geometry: RunGeometry
    script: str  # the Lua script that flies the input ("" when there is none)
    maneuver: ManeuverRecord


def stick_words(surface: str, value: float) -> str:
    """PUSH/PULL, RIGHT/LEFT or LEFT/RIGHT for a signed deflection of ``surface``."""
    plus, minus = STICK.get(surface, ("+", "−"))
    return plus if value > 0 else minus


def signal_runs(time: np.ndarray, signal: np.ndarray) -> list[tuple[float, float]]:
    """(duration [s], value) runs of constant value from the first to the last non-zero sample of a signal."""
    s = np.asarray(signal, dtype=float)
    nz = np.flatnonzero(np.abs(s) > 1e-12)
    if nz.size == 0:
        return []
    dt = float(np.median(np.diff(np.asarray(time, dtype=float))))
    runs: list[tuple[float, float]] = []
    start = nz[0]
    for k in range(nz[0] + 1, nz[-1] + 2):
        if k > nz[-1] or not math.isclose(s[k], s[start], rel_tol=1e-9, abs_tol=1e-12):
            runs.append(((k - start) * dt, float(s[start])))
            start = k
    return runs


def input_runs(m: ManeuverRecord) -> list[tuple[float, float]]:
    """The maneuver's input as (duration [s], deflection [rad]) runs, from the first non-zero sample."""
    return signal_runs(m.time, m.signal)


def _pct(rad: float, throw: float | None) -> str:
    return f"{100 * abs(rad) / throw:.0f} %" if throw else f"{abs(deg(rad)):.1f}°"


def _counts(m: ManeuverRecord) -> tuple[str, str]:
    """(key line, timing line) of the input in the pilot's terms."""
    surface, design = m.spec.surface, m.spec.design
    runs = input_runs(m)
    if design in CONTINUOUS or not runs or len(runs) > 12:
        return (f"{design.upper()} {m.input_end_s:.0f} s — script only", "continuous signal: not flyable by hand")
    base = m.step_s or min(d for d, _ in runs)
    words = [f"{stick_words(surface, v)} {max(1, round(d / base))}" for d, v in runs]
    return " · ".join(words), f"1 count = {base:.2f} s; input {sum(d for d, _ in runs):.2f} s"


def passes(m: ManeuverRecord, first_pct: float, throw: float | None) -> tuple[Pass, ...]:
    """Build-up at ``first_pct`` % (below 100), then the repeats at full amplitude, alternating when briefed."""
    runs = input_runs(m)
    first = runs[0][1] if runs else m.spec.amplitude_rad
    out: list[Pass] = []
    factors = ([first_pct / 100.0] if first_pct < 100.0 else [])
    factors += [(-1.0 if m.spec.alternate_polarity and k % 2 else 1.0) for k in range(max(1, m.spec.repeats))]
    for i, f in enumerate(factors, start=1):
        kind = "build-up" if f < 1.0 and f > 0 else ("full, reversed" if f < 0 else "full")
        out.append(Pass(str(i), f, f"{kind} {100 * abs(f):.0f} %: {stick_words(m.spec.surface, f * first)} first, "
                                   f"{_pct(f * m.spec.amplitude_rad, throw)} throw"))
    return tuple(out)


def limit_rows(rep: StudyReport, m: ManeuverRecord) -> tuple[LimitRow, ...]:
    """Knock-it-off limits beside the rehearsal's predicted values (full amplitude). ``close``: the excursions
    from trim × ``MARGIN_ENTRY`` reach the limit; ``exceeded``: the predicted values themselves do."""
    br, ex, trim = rep.spec.briefing, m.excursions, rep.trim
    cond = rep.spec.condition(m.spec.condition)
    rows: list[LimitRow] = []

    def row(quantity: str, predicted: str, limit: str, out: Callable[[float], bool]) -> None:
        rows.append(LimitRow(quantity, predicted, limit, out(MARGIN_ENTRY), out(1.0)))

    v0, dv = cond.airspeed_mps, ex.get("dV_mps", 0.0)
    row("airspeed", f"{v0 - dv:.0f}–{v0 + dv:.0f} m/s", f"{br.airspeed_min_mps:.0f}–{br.airspeed_max_mps:.0f} m/s",
        lambda k: v0 - k * dv < br.airspeed_min_mps or v0 + k * dv > br.airspeed_max_mps)
    row("height AGL", f"{cond.height_agl_m:.0f} m", f"{br.altitude_floor_m:.0f}–{br.altitude_ceiling_m:.0f} m",
        lambda k: not br.altitude_floor_m <= cond.height_agl_m <= br.altitude_ceiling_m)
    bank = ex.get("bank_rad", 0.0)
    row("bank", f"{deg(bank):.0f}°", f"{deg(br.bank_max_rad):.0f}°", lambda k: k * bank > br.bank_max_rad)
    th0, dth = abs(trim.get("theta", 0.0)), ex.get("pitch_rad", 0.0)
    row("pitch", f"{deg(th0 + dth):.0f}°", f"{deg(br.pitch_max_rad):.0f}°",
        lambda k: th0 + k * dth > br.pitch_max_rad)
    a0, da = trim.get("alpha", 0.0), ex.get("alpha_rad", 0.0)
    a_lim = br.alpha_max_rad
    row("α (AoA)", f"{deg(a0 + da):.1f}°", f"{deg(a_lim):.0f}°" if a_lim else "not given",
        lambda k: a_lim is not None and a0 + k * da > a_lim)
    beta = ex.get("beta_rad", 0.0)
    b_lim = br.beta_max_rad
    row("β (sideslip)", f"{deg(beta):.1f}°", f"{deg(b_lim):.0f}°" if b_lim else "not given",
        lambda k: b_lim is not None and k * beta > b_lim)
    lo, hi = ex.get("nz_min", 1.0), ex.get("nz_max", 1.0)
    row("load factor", f"{lo:.1f}–{hi:.1f} g", f"{br.load_factor_min:.1f}–{br.load_factor_max:.1f} g",
        lambda k: 1 - k * (1 - lo) < br.load_factor_min or 1 + k * (hi - 1) > br.load_factor_max)
    return tuple(rows)


def envelope_violations(rep: StudyReport) -> list[str]:
    """One line per maneuver and quantity whose rehearsed value breaks the briefing's knock-it-off limit: the card
    is not flyable as planned."""
    out = []
    for m in rep.maneuvers:
        for r in limit_rows(rep, m):
            if r.exceeded:
                out.append(f"maneuver '{m.spec.name}': {r.quantity} {r.predicted} in the rehearsal, limit {r.limit}")
    return out


def run_geometry(rep: StudyReport, m: ManeuverRecord) -> RunGeometry:
    """The run in plan: length from the speed and the time on the line, the rehearsal's ground track."""
    br = rep.spec.briefing
    v = rep.spec.condition(m.spec.condition).airspeed_mps
    run_s = STEADY_S + m.input_end_s + m.spec.free_response_s
    track: tuple[tuple[float, float], ...] = ()
    dpsi = 0.0
    rec = m.rehearsal
    if rec is not None and "psi" in rec and "V" in rec:
        t = np.asarray(rec.time)
        psi = np.unwrap(np.asarray(rec["psi"]))
        rel = psi - psi[0]
        vel = np.asarray(rec["V"])
        x = np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:] * np.cos(rel[1:]) + vel[:-1] * np.cos(rel[:-1]))
                                             * np.diff(t))])
        y = np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:] * np.sin(rel[1:]) + vel[:-1] * np.sin(rel[:-1]))
                                             * np.diff(t))])
        step = max(1, t.size // 60)
        track = tuple((float(a), float(b)) for a, b in zip(x[::step], y[::step], strict=True))
        dpsi = float(np.max(np.abs(rel)))
    return RunGeometry(v, run_s, v * run_s, dpsi, br.vlos_range_m, br.wind_max_mps, track)


def pass_time_s(g: RunGeometry) -> float:
    """Time per pass: the run, a 180° turn at 30° bank and the way back (coordinated turn radius V²/(g tan φ))."""
    radius = g.speed_mps ** 2 / (G0 * math.tan(TURN_BANK_RAD))
    return g.run_s + 2 * math.pi * radius / g.speed_mps + g.run_m / g.speed_mps


def card_mode(m: ManeuverRecord, control_mode: str) -> str:
    """The flight mode a card is flown in: the briefing's, except that a maneuver flown with the other axes held
    (``other_axes = "wings_level"``, as the rehearsal flies it with the aircraft's roll and heading holds) is flown in
    FBWA when the briefing says MANUAL: ArduPlane's roll loop keeps the wings level while the script overrides the
    excited surface alone."""
    return "FBWA" if m.spec.other_axes == "wings_level" and control_mode == "MANUAL" else control_mode


def _objective(rep: StudyReport, m: ManeuverRecord) -> str:
    models = [x for x in rep.spec.models if m.spec.name in x.maneuvers]
    prim = sorted({p for x in models for p in x.primary})
    mode = m.spec.target_mode.replace("_", " ")
    if m.spec.use != "estimation":
        return f"{mode} — validation (not used for estimation)"
    return f"{mode}: {', '.join(prim) or 'derivatives'}"


def maneuver_cards(rep: StudyReport, script_names: Sequence[str] = ()) -> tuple[ManeuverCard, ...]:
    """The cards of every maneuver, in the study's order (card numbers after the set-up and line-up cards);
    ``script_names``: the card scripts written (``<card id>.lua``); a card without one says so."""
    spec, br = rep.spec, rep.spec.briefing
    out = []
    n = len(rep.maneuvers)
    for i, m in enumerate(rep.maneuvers, start=1):
        card_id = f"{br.card_prefix}-{i:02d}"
        cond = spec.condition(m.spec.condition)
        throw = br.surface_throw_rad.get(m.spec.surface)
        key, timing = _counts(m)
        amp = m.spec.amplitude_rad
        script = f"{card_id}.lua" if f"{card_id}.lua" in script_names else ""
        mode = card_mode(m, br.control_mode)
        hold = (f"{mode} holds the wings level" if mode != br.control_mode else "other axes as flown")
        setup = (f"Trim, steady ≥ {STEADY_S:.0f} s, then press; {hold}; hands off the {m.spec.surface}.",)
        how = (f"Script {script}: HOLD the switch through input + {m.spec.free_response_s:.0f} s free response. "
               f"RELEASE = abort → {br.recovery_mode}." if script else
               "NO SCRIPT (no servo calibration for this surface): fly the counts by hand, then hands off for "
               f"{m.spec.free_response_s:.0f} s.")
        lines = (f"{timing}; full = {_pct(amp, throw)} throw ({deg(amp):.1f}°).", how)
        title = f"{m.spec.surface.upper()} {m.spec.design.upper().replace('3211', '3-2-1-1')}"
        out.append(ManeuverCard(
            card_id=card_id, number=i, total=n, title=title, use="EST" if m.spec.use == "estimation" else "VAL",
            objective=_objective(rep, m),
            setup_key=f"{cond.airspeed_mps:.0f} m/s · {cond.height_agl_m:.0f} m AGL · {mode}",
            setup_lines=setup, input_key=key, input_lines=lines,
            passes=passes(m, br.first_run_amplitude_pct, throw), limits=limit_rows(rep, m),
            geometry=run_geometry(rep, m), script=script, maneuver=m))
    return tuple(out)


def setup_lines(rep: StudyReport, logging: Sequence[str]) -> list[tuple[str, list[str]]]:
    """The set-up card's sections: what every card shares."""
    spec, br = rep.spec, rep.spec.briefing
    trim = rep.trim
    thr = f"{100 * trim['throttle']:.0f} %" if "throttle" in trim else "as trimmed"
    cards = [f"{br.card_prefix}-{i:02d}.lua" for i in range(1, len(rep.maneuvers) + 1)]
    return [
        ("Aircraft and condition", [
            f"{spec.aircraft}: {spec.conditions[0].configuration}; throttle {thr} for level flight.",
            f"Fly into the wind; wind ≤ {br.wind_max_mps:.0f} m/s, turbulence ≤ {br.turbulence_max}, no thermals.",
            f"VLOS ≤ {br.vlos_range_m:.0f} m; battery ≥ {br.battery_min_pct:.0f} % at each start."]),
        ("Scripts and switch", [
            "SCR_ENABLE = 1; copy the card scripts to APM/scripts/: " + ", ".join(cards[:4])
            + (" …" if len(cards) > 4 else "") + ".",
            "Load ONE card's script at a time (remove the others): the switch flies whichever is loaded.",
            f"Trigger: {br.trigger}.",
            "Each press flies the next pass of the card; the script logs SIDX with the card id."]),
        ("Logging (ArduPilot)", list(logging)),
        ("Why", [
            f"Build-up first at {br.first_run_amplitude_pct:.0f} %: check the response before full amplitude.",
            "The script flies the timing: counts of 0.2 s are not flyable by hand.",
            "Free response hands off: it carries the damping and frequency information."]),
    ]


def lineup_rows(cards: Sequence[ManeuverCard]) -> tuple[list[list[str]], float]:
    """Rows (order, card, maneuver, passes, minutes) and the total time [s]."""
    rows, total = [], 0.0
    order = sorted(cards, key=lambda c: (c.use != "EST", c.maneuver.spec.surface, c.number))
    for k, c in enumerate(order, start=1):
        t = len(c.passes) * pass_time_s(c.geometry)
        total += t
        rows.append([str(k), c.card_id, c.maneuver.spec.name, str(len(c.passes)), f"{t / 60:.1f}"])
    return rows, total
