"""The figures flight-test engineers expect, as matplotlib ``Figure`` objects (no pyplot, no global state).

Measured vs estimated responses with the inputs, parameter convergence, cost reduction, residuals and their
autocorrelation, input energy spectra against the predicted modes, estimate vs truth vs prediction with σ
bars, and validation overlays. Every axis says its unit; angles are shown in degrees.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from scipy.signal import welch

from toolkit.report.content import ManeuverRecord, Mode, StudyReport
from toolkit.report.display import display_unit
from toolkit.study.scoring import Fit, Scorecard, ValidationRecord

MEASURED = dict(color="0.25", lw=1.0, label="measured")
ESTIMATED = dict(color="tab:red", lw=1.0, ls="--", label="estimated")


DENSE_POINTS = 400  # a line with more points than this is drawn as an embedded raster inside the SVG
RASTER_DPI = 150  # resolution of those rasters: sharp in print at the report's figure widths


def svg_bytes(fig: Figure) -> bytes:
    """The figure as SVG: axes, ticks, labels and sparse lines as vectors (text as paths, so it looks the same
    everywhere); lines of more than ``DENSE_POINTS`` points (measured time histories, residuals) as embedded
    rasters, which keeps the file a few hundred kB and its rendering fast without a visible difference."""
    for ax in fig.axes:
        for line in ax.get_lines():
            if np.size(line.get_xdata()) > DENSE_POINTS:
                line.set_rasterized(True)
        for coll in ax.collections:
            if np.shape(coll.get_offsets())[0] > DENSE_POINTS or sum(len(p) for p in coll.get_paths()) > DENSE_POINTS:
                coll.set_rasterized(True)
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", dpi=RASTER_DPI)
    return buf.getvalue()


def _concat_time(fit_time: np.ndarray, segments: Sequence[tuple[str, int, int]], dt: float) -> np.ndarray:
    """Segments laid end to end on one axis (each keeps its own duration)."""
    out = np.empty_like(fit_time, dtype=float)
    offset = 0.0
    for _, a, b in segments or (("", 0, len(fit_time)),):
        t = fit_time[a:b] - fit_time[a]
        out[a:b] = t + offset
        offset += (t[-1] if b > a else 0.0) + dt
    return out


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if t.size > 1 else 1.0


def _segment_lines(ax, t: np.ndarray, segments: Sequence[tuple[str, int, int]]) -> None:
    for _, a, _b in list(segments)[1:]:
        ax.axvline(t[a], color="0.6", lw=0.6, ls=":")


def responses_figure(fit: Fit) -> Figure:
    """Measured vs estimated outputs, then the inputs; maneuvers laid end to end."""
    ny, nu = len(fit.output_names), len(fit.input_names)
    fig = Figure(figsize=(8.5, 1.45 * (ny + nu) + 0.6))
    axes = fig.subplots(ny + nu, 1, sharex=True, squeeze=False)[:, 0]
    t = _concat_time(fit.time, fit.segments, _dt(fit.time))
    for i, name in enumerate(fit.output_names):
        unit, k = display_unit(fit.output_units[i])
        axes[i].plot(t, k * fit.measured[:, i], **MEASURED)
        axes[i].plot(t, k * fit.estimated[:, i], **ESTIMATED)
        axes[i].set_ylabel(f"{name} [{unit}]")
        _segment_lines(axes[i], t, fit.segments)
    for j, name in enumerate(fit.input_names):
        unit, k = display_unit(fit.input_units[j])
        ax = axes[ny + j]
        ax.plot(t, k * fit.inputs[:, j], color="tab:blue", lw=1.0)
        ax.set_ylabel(f"{name} [{unit}]")
        _segment_lines(ax, t, fit.segments)
    axes[0].legend(loc="upper right", fontsize=7, ncol=2)
    axes[0].set_title(f"{fit.model} — {fit.method.upper()}: measured and estimated responses, inputs "
                      f"({', '.join(s[0] for s in fit.segments)})", fontsize=9)
    axes[-1].set_xlabel("time, maneuvers end to end [s]")
    fig.align_ylabels(axes)
    return fig


def convergence_figure(fit: Fit) -> Figure:
    """Parameter convergence: each free parameter divided by its final value per iteration (left, final ±1σ as a
    band per parameter would crowd the axis, so σ/|value| is in the legend), and the cost per iteration (right)."""
    fig = Figure(figsize=(8.5, 3.3))
    ax, cax = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2.2, 1]})
    it = np.arange(fit.param_history.shape[0])
    for i, name in enumerate(fit.names):
        final = fit.values[i]
        if not final or name.startswith(("x0_",)):
            continue
        rel = 100.0 * fit.std[i] / abs(final) if np.isfinite(fit.std[i]) else float("nan")
        ax.plot(it, fit.param_history[:, i] / final, "o-", ms=2.5, lw=0.9, label=f"{name} (σ {rel:.1f} %)")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xlabel("iteration [-]")
    ax.set_ylabel("value / final value [-]")
    ax.set_title(f"{fit.model} — {fit.method.upper()}: parameter convergence", fontsize=9)
    ax.legend(fontsize=5.5, ncol=2, loc="best")
    j = np.maximum(fit.cost_history, 1e-300)
    cax.semilogy(np.arange(j.size), j, "s-", ms=3, color="tab:red")
    cax.set_xlabel("iteration [-]")
    cax.set_ylabel("cost J = det R [-]")
    cax.set_title("cost reduction", fontsize=9)
    cax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def autocorrelation(e: np.ndarray, max_lag: int) -> np.ndarray:
    """Normalised sample autocorrelation r(k)/r(0), k = 0..max_lag (Box & Jenkins 1976, Eq. 2.1.12)."""
    e = e - e.mean()
    r0 = float(e @ e)
    if r0 == 0:
        return np.zeros(max_lag + 1)
    return np.array([float(e[: e.size - k] @ e[k:]) / r0 for k in range(max_lag + 1)])


def residuals_figure(fit: Fit, max_lag: int = 40) -> Figure:
    """Residual time histories (left), their autocorrelation with the 95 % whiteness bounds ±1.96/√N (middle) and
    their power spectral density (right; Welch, Hann window, 50 % overlap): white residuals have a flat spectrum
    at the dashed level (the variance spread over 0..f_Nyquist), coloured ones show where the model misses."""
    ny = len(fit.output_names)
    fig = Figure(figsize=(8.5, 1.4 * ny + 0.6))
    axes = fig.subplots(ny, 3, squeeze=False, gridspec_kw={"width_ratios": [2.0, 1, 1]})
    dt = _dt(fit.time)
    t = _concat_time(fit.time, fit.segments, dt)
    res = fit.residuals
    n = res.shape[0]
    lag_s = np.arange(max_lag + 1) * dt
    for i, name in enumerate(fit.output_names):
        unit, k = display_unit(fit.output_units[i])
        axes[i, 0].plot(t, k * res[:, i], color="0.3", lw=0.7)
        axes[i, 0].set_ylabel(f"Δ{name} [{unit}]", fontsize=8)
        ac = autocorrelation(res[:, i], min(max_lag, n - 1))
        axes[i, 1].vlines(lag_s[: ac.size], 0.0, ac, color="tab:purple", lw=1.2)
        b = 1.96 / math.sqrt(n)
        axes[i, 1].axhline(b, color="k", ls="--", lw=0.7)
        axes[i, 1].axhline(-b, color="k", ls="--", lw=0.7)
        axes[i, 1].set_ylabel("autocorr. [-]", fontsize=8)
        f, psd = welch(k * res[:, i], fs=1.0 / dt, nperseg=min(256, n))
        axes[i, 2].semilogy(f[1:], psd[1:], color="tab:blue", lw=0.9)
        axes[i, 2].axhline(float(np.var(k * res[:, i])) * 2 * dt, color="k", ls="--", lw=0.7)
        axes[i, 2].set_ylabel(f"[{unit}²/Hz]", fontsize=8)
    axes[-1, 0].set_xlabel("time, maneuvers end to end [s]")
    axes[-1, 1].set_xlabel("lag [s]")
    axes[-1, 2].set_xlabel("frequency [Hz]")
    axes[0, 0].set_title(f"{fit.model} — {fit.method.upper()}: residuals", fontsize=9)
    axes[0, 1].set_title("autocorrelation, 95 % bounds", fontsize=9)
    axes[0, 2].set_title("PSD (white: dashed)", fontsize=9)
    fig.tight_layout()
    return fig


def energy_spectrum(signal: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided energy spectral density |U(f)|²·dt² of a finite signal: frequencies [Hz], energy [unit²·s²].

    For a multistep this is the sampled form of Jategaonkar 2015, Eq. 2.8.
    """
    n = max(4096, 1 << (math.ceil(math.log2(max(signal.size, 2))) + 2))
    u = np.fft.rfft(signal, n=n) * dt
    f = np.fft.rfftfreq(n, dt)
    return f, np.abs(u) ** 2


def input_spectra_figure(maneuvers: Sequence[ManeuverRecord], modes: Sequence[Mode]) -> Figure:
    """Energy spectrum of every designed input (normalised to its peak), predicted mode frequencies marked."""
    fig = Figure(figsize=(8.5, 3.4))
    ax = fig.subplots()
    fmax = 0.5
    for m in maneuvers:
        if m.time.size < 2:
            continue
        f, e = energy_spectrum(m.signal, _dt(m.time))
        if e.max() <= 0:
            continue
        ax.plot(f, e / e.max(), lw=1.1, label=f"{m.spec.name} ({m.spec.design}, {m.spec.surface})")
        above = f[e > 0.05 * e.max()]
        fmax = max(fmax, float(above.max()) if above.size else fmax)
    for mode in (m for m in modes if m.source == "prediction"):
        fn = mode.omega_n / (2 * math.pi)
        ax.axvline(fn, color="k", ls="--", lw=0.8)
        ax.text(fn, 1.02, f" {mode.name} {fn:.2f} Hz", rotation=90, va="bottom", fontsize=7)
    ax.set_xlim(0, min(fmax * 1.3, 25.0))
    ax.set_ylim(0, 1.35)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("energy / peak [-]")
    ax.set_title("input energy spectra and predicted modes", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


# Display window of value/|truth|: derivatives whose truth is nearly zero (Np, Yda …) would otherwise stretch the
# axis; points outside are drawn on the edge as open triangles.
# estimate / truth: 1 is the truth for every derivative whatever its sign; the window shows 0..2 (a sign error or a
# value off by more than 100 % is drawn as a marker at the edge)
RATIO_WINDOW = (0.0, 2.0)


def _clip(x: float) -> tuple[float, bool]:
    lo, hi = RATIO_WINDOW
    return (min(max(x, lo), hi), not lo <= x <= hi)


def estimate_vs_truth_figure(cards: Sequence[Scorecard]) -> Figure:
    """Estimates ±2σ (per method) and the prediction divided by the truth (signed), so the truth is 1 for every
    derivative and a negative derivative 1 % off lies at 0.99 or 1.01 like a positive one."""
    names = list(dict.fromkeys(r.name for c in cards for r in c.rows if r.truth))
    fig = Figure(figsize=(8.5, max(2.8, 0.28 * len(names) + 1.2)))
    ax = fig.subplots()
    width = 0.6 / max(1, len(cards))
    for k, card in enumerate(cards):
        xs, ys, es, ox, oy = [], [], [], [], []
        for r in card.rows:
            if not r.truth:
                continue
            y = names.index(r.name) - 0.3 + (k + 0.5) * width
            x, out = _clip(r.estimate / r.truth)
            if out:
                ox.append(x)
                oy.append(y)
            else:
                xs.append(x)
                ys.append(y)
                es.append(2 * r.std / abs(r.truth))
        line = ax.errorbar(xs, ys, xerr=es, fmt="o", ms=3.5, capsize=2, label=f"{card.model} {card.method.upper()} ±2σ")
        if ox:
            ax.plot(ox, oy, ">", ms=5, mfc="none", color=line[0].get_color())
    tx, ty, px, py = [], [], [], []
    for c in cards:
        for r in c.rows:
            if r.truth and r.name in names:
                tx.append(1.0)
                ty.append(names.index(r.name))
                if r.prediction is not None:
                    px.append(_clip(r.prediction / r.truth)[0])
                    py.append(names.index(r.name))
    ax.plot(tx, ty, "k|", ms=14, mew=2, label="truth")
    if px:
        ax.plot(px, py, "D", color="tab:green", ms=4, mfc="none", label="prediction")
    ax.set_yticks(np.arange(len(names)), names, fontsize=7)
    ax.set_xlim(RATIO_WINDOW[0] - 0.1, RATIO_WINDOW[1] + 0.1)
    ax.invert_yaxis()
    ax.set_xlabel("value / truth [-]  (▷ outside the window: off by more than 100 % or of the wrong sign)")
    ax.set_title("estimate vs truth vs prediction", fontsize=9)
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def validation_figure(v: ValidationRecord) -> Figure:
    ny = len(v.output_names)
    fig = Figure(figsize=(8.5, 1.3 * ny + 0.6))
    axes = fig.subplots(ny, 1, sharex=True, squeeze=False)[:, 0]
    theil = v.theil()
    for i, name in enumerate(v.output_names):
        unit, k = display_unit(v.output_units[i])
        axes[i].plot(v.time, k * v.measured[:, i], **MEASURED)
        axes[i].plot(v.time, k * v.predicted[:, i], color="tab:green", lw=1.0, ls="--", label="model prediction")
        axes[i].set_ylabel(f"{name} [{unit}]", fontsize=8)
        axes[i].text(0.99, 0.9, f"Theil U = {theil[name]:.3f}", transform=axes[i].transAxes, ha="right",
                     va="top", fontsize=7)
    axes[0].legend(fontsize=7, loc="upper left", ncol=2)
    axes[0].set_title(f"validation of {v.model} ({v.method.upper()}) on {v.maneuver} (not used for estimation)",
                      fontsize=9)
    axes[-1].set_xlabel("time [s]")
    fig.align_ylabels(axes)
    return fig


def report_figures(rep: StudyReport) -> dict[str, Figure]:
    """Every figure of the report (none reads the Monte Carlo), made once and shared by report.html and report.pdf
    (both show the SVG of ``svg_bytes``)."""
    figs: dict[str, Figure] = {}
    if rep.maneuvers:
        figs["inputs/spectra"] = input_spectra_figure(rep.maneuvers, rep.modes)
    for fit in rep.fits:
        key = f"{fit.model}/{fit.method}"
        figs[f"{key}/responses"] = responses_figure(fit)
        figs[f"{key}/convergence"] = convergence_figure(fit)
        figs[f"{key}/residuals"] = residuals_figure(fit)
    if any(r.truth for c in rep.scorecards for r in c.rows):
        figs["comparison"] = estimate_vs_truth_figure(rep.scorecards)
    for v in rep.validations:
        figs[f"validation/{v.model}/{v.method}/{v.maneuver}"] = validation_figure(v)
    return figs


def report_svgs(rep: StudyReport) -> dict[str, bytes]:
    """``report_figures`` as SVG (``svg_bytes``), each figure drawn once and released: what ``render_html`` embeds.
    The study draws them before its Monte Carlo (``pipeline.run_study``)."""
    out = {}
    for key, fig in report_figures(rep).items():
        out[key] = svg_bytes(fig)
    return out
