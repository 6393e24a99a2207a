"""``briefing.pdf``: kneeboard cards (5.5 × 8.5 in) a pilot can read at arm's length.

Page 1 is the set-up card (what every card shares: condition, scripts and switch, logging, knock-it-off actions,
rationale), page 2 the line-up card (order, passes, time, battery), then one card per maneuver with only what is
specific to it (``toolkit.report.cards``): set-up in key numbers, the input in stick terms with counts, the passes
drawn (build-up, full, reversed), knock-it-off limits beside the rehearsal's predictions, the run in plan, a record
line. Body text is 11 pt, key numbers 14 pt, titles 16 pt: every text on a card, ticks included, is ≥ 11 pt
(legibility at arm's length in a cockpit; the 6 pt of the earlier cards was about 60 % of it). Template:
../shared/notes/input_design.md §5.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrow

from toolkit.atomic import atomic_path
from toolkit.io.advice import logging_advice
from toolkit.report.cards import (
    ManeuverCard,
    input_runs,
    lineup_rows,
    maneuver_cards,
    pass_time_s,
    setup_lines,
    stick_words,
)
from toolkit.report.content import StudyReport
from toolkit.report.display import deg

CARD_IN = (5.5, 8.5)  # kneeboard card, inches
BODY_PT = 11.0  # smallest text anywhere on a card
KEY_PT = 14.0  # key numbers
TITLE_PT = 16.0
MARGIN_IN = 0.3
LEAD = 1.28  # line pitch / font size
DIAGRAM_IN = 1.45  # height of the input diagram
CHAR_EM = 0.56  # mean advance of DejaVu Sans, in em: wrap width from the text width


class _Page:
    """A card page written top-down in inches; starts a continuation page when full."""

    def __init__(self, pdf_pages: list[Figure], title: str) -> None:
        self.pages, self.title, self.count = pdf_pages, title, 0
        self._new()

    def _new(self) -> None:
        self.fig = Figure(figsize=CARD_IN)
        self.pages.append(self.fig)
        self.count += 1
        self.y = MARGIN_IN
        self.text(self.title + (" (cont.)" if self.count > 1 else ""), TITLE_PT, bold=True)
        self.y += 0.04

    def room(self, inches: float) -> None:
        if self.y + inches > CARD_IN[1] - MARGIN_IN:
            self._new()

    def _xy(self, x_in: float) -> tuple[float, float]:
        return x_in / CARD_IN[0], 1.0 - self.y / CARD_IN[1]

    def text(self, s: str, size: float = BODY_PT, bold: bool = False, x_in: float = MARGIN_IN,
             width_in: float | None = None, advance: bool = True) -> int:
        width = (width_in or CARD_IN[0] - x_in - MARGIN_IN) * 72.0
        parts = textwrap.wrap(s, max(8, int(width / (CHAR_EM * size)))) or [""]
        y0 = self.y
        for part in parts:
            self.room(size * LEAD / 72.0)
            self.fig.text(*self._xy(x_in), part, fontsize=size, weight="bold" if bold else "normal", va="top")
            self.y += size * LEAD / 72.0
        if not advance:
            self.y = y0
        return len(parts)

    def head(self, s: str) -> None:
        self.room(0.5)
        self.y += 0.05
        self.fig.add_artist(Line2D([MARGIN_IN / CARD_IN[0], 1 - MARGIN_IN / CARD_IN[0]], [self._xy(0)[1]] * 2,
                                   lw=0.8, color="0.3"))
        self.y += 0.03
        self.text(s, BODY_PT, bold=True)

    def table(self, rows: Sequence[Sequence[str]], cols_in: Sequence[float], bold_first: bool = False,
              x_in: float = MARGIN_IN) -> None:
        for k, row in enumerate(rows):
            self.room(BODY_PT * LEAD / 72.0)
            x, n = x_in, 1
            y0 = self.y
            for cell, w in zip(row, cols_in, strict=True):
                self.y = y0
                n = max(n, self.text(cell, BODY_PT, bold=bold_first and k == 0, x_in=x, width_in=w - 0.05,
                                     advance=False))
                x += w
            self.y = y0 + n * BODY_PT * LEAD / 72.0

    def axes(self, height_in: float, x_in: float = MARGIN_IN + 0.55, width_in: float | None = None):
        self.room(height_in)
        w = width_in or CARD_IN[0] - x_in - MARGIN_IN - 0.1
        ax = self.fig.add_axes((x_in / CARD_IN[0], 1 - (self.y + height_in) / CARD_IN[1], w / CARD_IN[0],
                                height_in / CARD_IN[1]))
        ax.tick_params(labelsize=BODY_PT)
        return ax


def _input_diagram(page: _Page, c: ManeuverCard, throw: float | None) -> None:
    """The passes drawn: stick position in % of throw (or degrees) against time from the press."""
    m = c.maneuver
    runs = input_runs(m)
    if not runs:
        return
    page.y += 0.22  # room for the axis title
    ax = page.axes(DIAGRAM_IN, width_in=CARD_IN[0] - 2 * MARGIN_IN - 0.55 - 1.05)
    scale = (100.0 / throw) if throw else deg(1.0)
    t, v = [0.0], [0.0]
    for d, val in runs:
        t += [t[-1], t[-1] + d]
        v += [val * scale, val * scale]
    t += [t[-1], t[-1] + 0.4]
    v += [0.0, 0.0]
    styles = {0: ("tab:orange", "--", 1.6), 1: ("tab:blue", "-", 2.2), 2: ("tab:red", ":", 2.2)}
    for k, p in enumerate(c.passes[:3]):
        col, ls, lw = styles[min(k, 2)]
        ax.plot(t, np.asarray(v) * p.factor, color=col, ls=ls, lw=lw, label=f"pass {p.label}")
    ax.axhline(0, color="0.5", lw=0.6)
    top = 1.15 * max(abs(x) for x in v)
    ax.set_ylim(-top, top)
    ax.set_yticks([-round(max(abs(x) for x in v)), 0, round(max(abs(x) for x in v))])
    plus, minus = stick_words(m.spec.surface, 1.0), stick_words(m.spec.surface, -1.0)
    ax.set_title(f"{'% of throw' if throw else 'deflection, deg'} from trim", fontsize=BODY_PT, loc="left", pad=2)
    ax.text(0.01, 0.97, plus, transform=ax.transAxes, fontsize=BODY_PT, va="top", weight="bold")
    ax.text(0.01, 0.03, minus, transform=ax.transAxes, fontsize=BODY_PT, va="bottom", weight="bold")
    ax.set_xlabel("s from the press", fontsize=BODY_PT, labelpad=1)
    ax.set_xticks(np.round(np.linspace(0, t[-2], 3), 2))
    ax.legend(fontsize=BODY_PT, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False, handlelength=1.4,
              borderaxespad=0.2)
    ax.grid(True, alpha=0.3)
    page.y += DIAGRAM_IN + 0.42


def _plan_view(page: _Page, c: ManeuverCard, x_in: float, y_in: float, size_in: float) -> None:
    """The run in plan: pilot at the centre of the line-of-sight circle, the run across the field into the wind,
    the rehearsal's ground track from the start point."""
    g = c.geometry
    fig = page.fig
    ax = fig.add_axes((x_in / CARD_IN[0], 1 - (y_in + size_in) / CARD_IN[1], size_in / CARD_IN[0],
                       size_in / CARD_IN[1]))
    r = g.vlos_m
    ax.add_patch(Circle((0, 0), r, fill=False, ls="--", lw=1.0, color="0.4"))
    off = 0.45 * r
    start = -0.5 * g.run_m
    if g.track_xy_m:
        xs = np.array([p[0] for p in g.track_xy_m])
        ys = np.array([p[1] for p in g.track_xy_m])
        ax.plot(off + ys, start + xs, color="tab:blue", lw=2.0)
    else:
        ax.plot([off, off], [start, start + g.run_m], color="tab:blue", lw=2.0)
    ax.plot([off], [start], "o", color="tab:green", ms=6)
    ax.plot([0], [0], "k^", ms=6)
    ax.add_artist(FancyArrow(-0.75 * r, -0.95 * r, 0, 0.35 * r, width=0.03 * r, color="0.3"))
    ax.text(-0.7 * r, -0.55 * r, "wind", fontsize=BODY_PT, va="bottom")
    ax.set_xlim(-1.05 * r, 1.05 * r)
    ax.set_ylim(-1.05 * r, 1.05 * r)
    ax.set_aspect("equal")
    ax.axis("off")
    fig.text((x_in + 0.02) / CARD_IN[0], 1 - (y_in + size_in + 0.02) / CARD_IN[1],
             f"{g.run_m:.0f} m run · ○ {r:.0f} m", fontsize=BODY_PT, va="top")


def card_pages(rep: StudyReport, c: ManeuverCard) -> list[Figure]:
    br = rep.spec.briefing
    throw = br.surface_throw_rad.get(c.maneuver.spec.surface)
    pages: list[Figure] = []
    p = _Page(pages, f"{c.card_id}  {c.title}")
    p.fig.text(1 - MARGIN_IN / CARD_IN[0], 1 - MARGIN_IN / CARD_IN[1], f"{c.use} {c.number}/{c.total}",
               fontsize=KEY_PT, weight="bold", ha="right", va="top")
    p.text(c.objective)
    p.head("SET")
    p.text(c.setup_key, KEY_PT, bold=True)
    for s in c.setup_lines:
        p.text(s)
    p.head("INPUT")
    p.text(c.input_key, KEY_PT, bold=True)
    for s in c.input_lines:
        p.text(s)
    _input_diagram(p, c, throw)
    for ps in c.passes:
        p.text(f"{ps.label}  {ps.text}")
    p.head("KNOCK-IT-OFF: RELEASE → " + br.recovery_mode)
    top = p.y
    rows = [["", "predicted", "limit"]] + [[r.quantity, r.predicted, r.limit + (" ✗" if r.exceeded else
                                                                                 " ⚠" if r.close else "")]
                                          for r in c.limits]
    if any(r.exceeded for r in c.limits):
        p.text("NOT FLYABLE AS PLANNED: the rehearsal broke a limit (✗)", KEY_PT, bold=True)
    p.table(rows, (1.25, 1.05, 1.0), bold_first=True)
    _plan_view(p, c, x_in=CARD_IN[0] - MARGIN_IN - 1.55, y_in=top, size_in=1.5)
    p.head("RECORD")
    p.text("pass ___  run ___  log ________  GO / NO-GO ___")
    return pages


def setup_pages(rep: StudyReport) -> list[Figure]:
    br = rep.spec.briefing
    pages: list[Figure] = []
    p = _Page(pages, f"{br.card_prefix}-00  SET-UP (all cards)")
    p.text(f"{rep.spec.title}. Run {rep.run_id}; design {rep.spec.sha256[:12]}.")
    for title, lines in setup_lines(rep, logging_advice(rep.spec, compact=True)):
        p.head(title.upper())
        for s in lines:
            p.text(s)
    p.head("KNOCK-IT-OFF ACTIONS (every card)")
    rec = br.recovery_mode
    p.table([["airspeed / height out", f"release; {rec}; wings level, back into the box"],
             ["bank, pitch, α, β, g out", "release; unload, roll wings level, trim attitude"],
             ["growing oscillation", f"release; {rec}; no more runs on this axis"],
             ["link loss", "failsafe RTL (check FS_* before flight)"],
             [f"battery < {br.battery_min_pct:.0f} %", "end the test and land"]], (1.9, 3.0))
    return pages


def lineup_pages(rep: StudyReport, cards: Sequence[ManeuverCard]) -> list[Figure]:
    br = rep.spec.briefing
    pages: list[Figure] = []
    p = _Page(pages, f"{br.card_prefix}-LU  LINE-UP")
    rows, total = lineup_rows(cards)
    p.text("Fly in this order: estimation maneuvers first, validation last; one script loaded per card.")
    p.head("ORDER")
    p.table([["#", "card", "maneuver", "passes", "min"], *rows], (0.35, 0.75, 2.35, 0.75, 0.6), bold_first=True)
    p.head("TIME AND BATTERY")
    per = [pass_time_s(c.geometry) for c in cards]
    p.text(f"{total / 60:.0f} min of test runs ({min(per):.0f}–{max(per):.0f} s per pass: the run, a 180° turn at "
           "30° bank, the way back), plus climb-out, checks and landing.")
    p.text(f"Land or swap the battery before {br.battery_min_pct:.0f} %; split the line-up over flights if the "
           "test time exceeds about half the endurance.")
    return pages


def write_briefing(rep: StudyReport, path: Path, script_names: Sequence[str] = ()) -> Path:
    cards = maneuver_cards(rep, script_names)
    with atomic_path(path) as tmp, PdfPages(tmp) as pdf:
        for fig in (*setup_pages(rep), *lineup_pages(rep, cards), *(f for c in cards for f in card_pages(rep, c))):
            pdf.savefig(fig)
        pdf.infodict()["Title"] = f"{rep.spec.aircraft} test cards, run {rep.run_id}"
    return path


def card_count(rep: StudyReport) -> int:
    """Pages of the briefing without continuation pages: set-up, line-up and one per maneuver."""
    return 2 + len(rep.maneuvers)


__all__ = ["BODY_PT", "KEY_PT", "card_count", "write_briefing"]
