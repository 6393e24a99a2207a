"""``report.pdf``: the same content as report.html on A4 pages (matplotlib PdfPages)."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from toolkit.atomic import atomic_path
from toolkit.report import figures as fg
from toolkit.report import tables as tb
from toolkit.report.content import StudyReport

A4 = (8.27, 11.69)


def _text_page(title: str, blocks: Sequence[tuple[str, Sequence[str]]]) -> Figure:
    fig = Figure(figsize=A4)
    wrapped = textwrap.wrap(title, 62)
    for i, part in enumerate(wrapped):
        fig.text(0.07, 0.955 - 0.022 * i, part, fontsize=13, weight="bold", va="top")
    y = 0.93 - 0.022 * len(wrapped)
    for head, lines in blocks:
        if y < 0.08:
            break
        fig.text(0.07, y, head, fontsize=10.5, weight="bold", va="top")
        y -= 0.025
        for line in lines:
            for part in textwrap.wrap(line, 105) or [""]:
                fig.text(0.09, y, part, fontsize=7.6, va="top", family="DejaVu Sans")
                y -= 0.0165
                if y < 0.05:
                    break
        y -= 0.012
    return fig


def _table_page(title: str, header: Sequence[str], rows: Sequence[Sequence[str]], note: str = "",
                colours: Sequence[str] | None = None, last_wide: bool = False) -> Figure:
    fig = Figure(figsize=(A4[1], A4[0]))  # landscape
    ax = fig.add_axes((0.03, 0.08, 0.94, 0.82))
    ax.axis("off")
    fig.text(0.03, 0.95, title, fontsize=12, weight="bold", va="top")
    if rows:
        n = len(header)
        widths = [0.62 / (n - 1)] * (n - 1) + [0.36] if last_wide else None
        table = ax.table(cellText=[list(r) for r in rows], colLabels=list(header), loc="upper center",
                         cellLoc="right", colLoc="center", colWidths=widths)
        if last_wide:
            for i in range(1, len(rows) + 1):
                table[i, n - 1].set_text_props(ha="left")
                table[i, n - 1].PAD = 0.02
        table.auto_set_font_size(False)
        table.set_fontsize(7)
        table.scale(1.0, 1.25)
        if colours:
            for i, c in enumerate(colours, start=1):
                for j in range(len(header)):
                    table[i, j].set_facecolor(c)
    if note:
        fig.text(0.03, 0.04, note, fontsize=7, va="bottom")
    return fig


_COLOURS = {"good": "#e3f4e3", "fair": "#fdf6d8", "poor": "#f8dede"}

# Stacked tables on one landscape page: row height and gaps in figure fractions (7-pt text at 1.25 line scale).
ROW_H, HEAD_GAP, SECTION_GAP, PAGE_TOP, PAGE_BOTTOM = 0.03, 0.035, 0.025, 0.9, 0.1

Section = tuple[str, Sequence[str], Sequence[Sequence[str]]]


def _sections_pages(title: str, sections: Sequence[Section], note: str = "",
                    colours: dict[int, Sequence[str]] | None = None) -> list[Figure]:
    """Several titled tables stacked on landscape pages (a new page when the next one does not fit)."""
    pages: list[Figure] = []
    fig, y = None, PAGE_TOP
    for k, (head, header, rows) in enumerate(sections):
        height = ROW_H * (len(rows) + 1)
        if fig is None or y - HEAD_GAP - height < PAGE_BOTTOM:
            fig = Figure(figsize=(A4[1], A4[0]))
            fig.text(0.03, 0.95, title + (" (continued)" if pages else ""), fontsize=12, weight="bold", va="top")
            if note:
                fig.text(0.03, 0.04, "\n".join(textwrap.wrap(note, 190)), fontsize=7, va="bottom")
            pages.append(fig)
            y = PAGE_TOP
        fig.text(0.03, y, head, fontsize=9, weight="bold", va="top")
        y -= HEAD_GAP
        if rows:
            ax = fig.add_axes((0.03, y - height, 0.94, height))
            ax.axis("off")
            table = ax.table(cellText=[list(r) for r in rows], colLabels=list(header), cellLoc="right",
                             colLoc="center", bbox=Bbox.from_bounds(0.0, 0.0, 1.0, 1.0))
            table.auto_set_font_size(False)
            table.set_fontsize(7)
            for i, c in enumerate((colours or {}).get(k, ()), start=1):
                for j in range(len(header)):
                    table[i, j].set_facecolor(c)
        y -= height + SECTION_GAP
    return pages


def check_pages(rep: StudyReport) -> list[Figure]:
    """"Residuals, modes and signs of the identified models" (as in report.html): per model and method the
    validation verdict, the Ljung-Box whiteness per output, identified modes vs truth/prediction, signs."""
    sections: list[Section] = []
    for c in tb.check_rows(rep):
        label = f"{c['model']} — {c['method']}"
        sections.append((f"{c['model']} — {c['verdict']}", ["output", "Ljung-Box Q", "dof", "p", "residuals"],
                         c["white"]))
        if c["modes"]:
            sections.append((f"{label}: identified modes", ["mode", "reference", "identified ωn | λ",
                                                            "identified ζ | τ", "reference ωn | λ", "reference ζ | τ",
                                                            "eigenvalue error [%]"], c["modes"]))
        if c["signs"]:
            sections.append((f"{label}: signs of the primary derivatives", ["derivative", "estimate",
                                                                             "expected sign", "check"], c["signs"]))
    if not sections:
        return []
    note = ("Whiteness: Ljung-Box over the innovations (filter error) or output residuals (output error) of the "
            "estimation maneuvers, 5 % level. Eigenvalues of the identified linearised model against the simulator "
            "truth's and the prediction's; expected signs from toolkit/estimation/data/expected_signs.csv.")
    return _sections_pages("Residuals, modes and signs of the identified models", sections, note)


def prior_pages(rep: StudyReport) -> list[Figure]:
    """"A priori information": per model and method the constrained parameters, prior vs posterior σ, shift."""
    sections: list[Section] = []
    colours: dict[int, Sequence[str]] = {}
    for r in tb.prior_rows(rep):
        head = f"{r['model']} — {r['method']}"
        if r["not_applied"]:
            head += f" (requested but not applied: {', '.join(r['not_applied'])})"
        colours[len(sections)] = [_COLOURS["fair"] if c[-1] == "prior-dominated" else "white" for c in r["rows"]]
        sections.append((head, tb.PRIOR_HEADER, r["rows"]))
    if not sections:
        return []
    note = (f"A priori weighting: cost + ½ Σ ((θ − θp)/σp)², information + diag(1/σp²); posterior σ ≤ prior σ. "
            f"σ_post/σ_prior > {tb.PRIOR_DOMINATED:g}: prior-dominated (the data added almost nothing); shift = "
            "(estimate − prior)/σ_prior.")
    return _sections_pages("A priori information", sections, note, colours)


def report_pages(rep: StudyReport, figs: dict[str, Figure] | None = None) -> list[Figure]:
    figs = fg.report_figures(rep) if figs is None else figs
    verdicts, good, poor = tb.summary_lists(rep)
    man = rep.manifest
    pages = [_text_page(rep.spec.title, [
        ("Run", [f"aircraft {rep.spec.aircraft}; run {rep.run_id}; created {man.get('created_utc', '')}",
                 f"spec {rep.spec.path} (sha256 {rep.spec.sha256[:16]}); master seed {rep.spec.seed}",
                 rep.spec.description]),
        ("Summary: one verdict per model structure and method", verdicts),
        ("Identified well (within 2σ of truth, σ small)", [good or "none"]),
        *([("A priori information", tb.prior_summary(rep))] if tb.prior_summary(rep) else []),
        ("Identified poorly, and why", poor or ["none"]),
        ("Notes", list(rep.notes) or ["none"]),
        ("Flight condition and trim", [f"{a}: {b} {c}" for a, b, c in tb.trim_rows(rep)]
         + [f"sensors: suite {rep.spec.sensor_suite}; turbulence: {tb.turbulence_text(rep)} (Dryden, MIL-F-8785C)"]),
        ("Modes", [f"{r[0]}: ω_n {r[1]} rad/s ({r[2]} Hz), ζ {r[3]} ({r[4]})" for r in tb.mode_rows(rep)]),
    ])]
    pages.append(_table_page("Maneuvers", ["maneuver", "surface", "design", "timing", "Δt [s]", "ampl. [deg]",
                                           "length [s]", "repeats", "use", "|φ| [deg]", "|Δθ| [deg]", "n_z [g]",
                                           "|ΔV| [m/s]"], [tb.maneuver_row(m) for m in rep.maneuvers]))
    if "inputs/spectra" in figs:
        pages.append(figs["inputs/spectra"])
    head = ["parameter", "estimate", "CRB σ", "σ [%]", "truth", "prediction", "error [σ]", "error [%]",
            "pred. err. [%]", "verdict"]
    for name, structure, pairs in tb.model_groups(rep):
        for fit, card in pairs:
            cells = [tb.score_cells(r) for r in card.rows]
            rows = [[c["name"], c["estimate"], c["std"], c["rel"], c["truth"], c["prediction"], c["err_sigma"],
                     c["err_pct"], c["pred_pct"], textwrap.shorten(f"{c['verdict']}: {c['reason']}", 75)]
                    for c in cells]
            settings = "; ".join(f"{k}: {v}" for k, v in tb.fit_settings(fit))
            pages.append(_table_page(f"{name} ({structure}) — {fit.method.upper()}", head, rows,
                                     note="\n".join(textwrap.wrap(card.verdict_line() + " | " + settings, 190)),
                                     colours=[_COLOURS[c["verdict"]] for c in cells], last_wide=True))
            key = f"{fit.model}/{fit.method}"
            pages += [figs[f"{key}/responses"], figs[f"{key}/convergence"], figs[f"{key}/residuals"]]
    pages += prior_pages(rep)
    if "comparison" in figs:
        pages.append(figs["comparison"])
    mc = tb.monte_carlo_rows(rep)
    if mc:
        assert rep.monte_carlo is not None  # rows come from it
        pages.append(_table_page(f"Monte Carlo ({rep.monte_carlo['runs']} runs)",
                                 ["model", "method", "parameter", "truth", "mean", "bias", "std", "RMSE", "mean CRB",
                                  "std/CRB", "2σ cover"], mc))
    outputs, vrows = tb.validation_rows(rep)
    if vrows:
        pages.append(_table_page("Validation (maneuvers not used for estimation): Theil U",
                                 ["model", "method", "maneuver", *outputs, "result"],
                                 [[v["model"], v["method"], v["maneuver"], *v["cells"], v["result"]] for v in vrows]))
        pages += [figs[f"validation/{v['record'].model}/{v['record'].method}/{v['record'].maneuver}"] for v in vrows]
    pages += check_pages(rep)
    return pages


def write_pdf(rep: StudyReport, path: Path, figs: dict[str, Figure] | None = None) -> Path:
    with atomic_path(path) as tmp, PdfPages(tmp) as pdf:
        for page in report_pages(rep, figs):
            pdf.savefig(page)
        info = pdf.infodict()
        info["Title"] = rep.spec.title
        info["Subject"] = f"system-identification study {rep.run_id}"
    return path
