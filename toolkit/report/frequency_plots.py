"""Bode plots of measured frequency responses with coherence, and a model's response overlaid (issue 25).

Reads ``toolkit.estimation.frequency.response.FrequencyResponse`` only; matplotlib ``Figure`` objects, no pyplot.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from toolkit.atomic import atomic_path
from toolkit.estimation.frequency.response import FrequencyResponse, magnitude_db, phase_deg

COHERENCE_LINE = 0.8  # guide line on the coherence panel: the level above which responses are compared (issue 25)


def bode_figure(fr: FrequencyResponse, output: str, inp: str,
                models: Mapping[str, np.ndarray] | None = None) -> Figure:
    """Magnitude [dB], phase [deg] and coherence of one pair; ``models``: label -> H (nf,) on ``fr.f_hz``."""
    h, coh = fr.pair(output, inp)
    fig = Figure(figsize=(7.5, 7.0), layout="constrained")
    ax_m, ax_p, ax_c = fig.subplots(3, 1, sharex=True)
    f = fr.f_hz
    good = coh >= COHERENCE_LINE
    for ax, y in ((ax_m, magnitude_db(h)), (ax_p, phase_deg(h))):
        ax.semilogx(f, y, color="0.6", lw=1.0, label="measured")
        ax.semilogx(np.where(good, f, np.nan), y, color="k", lw=1.4, label=f"measured, γ² ≥ {COHERENCE_LINE}")
    for label, hm in (models or {}).items():
        ax_m.semilogx(f, magnitude_db(hm), lw=1.2, label=label)
        pm = phase_deg(hm)
        pm += 360.0 * np.round((np.nanmedian(phase_deg(h)[good] - pm[good]) if good.any() else 0.0) / 360.0)
        ax_p.semilogx(f, pm, lw=1.2, label=label)
    ax_c.semilogx(f, coh, color="k", lw=1.0)
    ax_c.axhline(COHERENCE_LINE, color="tab:red", lw=0.8, ls="--")
    ax_m.set_ylabel(f"|{output}/{inp}| [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_c.set_ylabel("coherence γ²")
    ax_c.set_ylim(0, 1.05)
    ax_c.set_xlabel("frequency [Hz]")
    for ax in (ax_m, ax_p, ax_c):
        ax.grid(alpha=0.3, which="both")
    ax_m.legend(loc="best", fontsize="small")
    ax_m.set_title(f"frequency response {output}/{inp}")
    return fig


def write_bode_plots(fr: FrequencyResponse, folder: Path, stem: str,
                     models: Mapping[str, np.ndarray] | None = None) -> list[Path]:
    """One PNG per input-output pair; ``models``: label -> H (nf, ny, nu) on ``fr.f_hz``. Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for i, y in enumerate(fr.outputs):
        for j, u in enumerate(fr.inputs):
            fig = bode_figure(fr, y, u, {k: v[:, i, j] for k, v in (models or {}).items()})
            path = folder / f"{stem}_{y}_{u}.png"
            with atomic_path(path) as tmp:
                fig.savefig(tmp, dpi=110)
            out.append(path)
    return out
