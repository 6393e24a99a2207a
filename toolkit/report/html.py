"""``report.html``: one self-contained file (jinja2 template, every figure embedded as a base64 PNG)."""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any

import jinja2

from toolkit.atomic import write_text
from toolkit.report import figures as fg
from toolkit.report import tables as tb
from toolkit.report.content import StudyReport

TEMPLATES = Path(__file__).resolve().parent / "templates"


def _img(fig: Any, alt: str) -> dict[str, str]:
    return {"alt": alt, "data": base64.b64encode(fg.png_bytes(fig)).decode("ascii")}


def html_context(rep: StudyReport, figs: dict[str, Any] | None = None) -> dict[str, Any]:
    figs = fg.report_figures(rep) if figs is None else figs
    verdicts, good, poor = tb.summary_lists(rep)
    man = rep.manifest
    models = []
    for name, structure, pairs in tb.model_groups(rep):
        fits = []
        for fit, card in pairs:
            key = f"{fit.model}/{fit.method}"
            images = [_img(figs[f"{key}/responses"], f"{name} {fit.method} measured vs estimated"),
                      _img(figs[f"{key}/convergence"], f"{name} {fit.method} parameter convergence and cost"),
                      _img(figs[f"{key}/residuals"], f"{name} {fit.method} residuals")]
            fits.append({"method_label": {"fem": "Filter error", "oem": "Output error"}.get(fit.method, fit.method),
                         "verdict": card.verdict_line(), "settings": tb.fit_settings(fit),
                         "rows": [tb.score_cells(r) for r in card.rows], "images": images,
                         "priors": tb.fit_priors(rep, fit)})
        models.append({"name": name, "structure": structure, "fits": fits})
    outputs, vrows = tb.validation_rows(rep)
    for v in vrows:
        r = v.pop("record")
        v["images"] = [_img(figs[f"validation/{r.model}/{r.method}/{r.maneuver}"],
                            f"validation {v['model']} {v['maneuver']}")]
    input_images = [_img(figs["inputs/spectra"], "input energy spectra")] if "inputs/spectra" in figs else []
    return {
        "title": rep.spec.title, "aircraft": rep.spec.aircraft, "run_id": rep.run_id,
        "created": man.get("created_utc", ""), "spec_path": str(rep.spec.path), "spec_sha": rep.spec.sha256[:16],
        "seed": rep.spec.seed, "version": man.get("versions", {}).get("toolkit", ""),
        "commit": str(man.get("git_commit", ""))[:10], "description": rep.spec.description,
        "verdicts": verdicts, "good_list": good, "poor_list": poor, "small_pct": f"{tb.SMALL_PCT:g}",
        "notes": list(rep.notes), "trim_rows": tb.trim_rows(rep), "sensor_suite": rep.spec.sensor_suite,
        "sensor_rate": f"{rep.spec.sensor_rate_hz:g}", "turbulence": tb.turbulence_text(rep),
        "mode_rows": tb.mode_rows(rep), "maneuver_rows": [tb.maneuver_row(m) for m in rep.maneuvers],
        "input_images": input_images, "models": models,
        "scorecard_image": _img(figs["comparison"], "estimate vs truth vs prediction") if "comparison" in figs
        else None,
        "validations": vrows, "validation_outputs": outputs, "theil_ok": tb.THEIL_OK,
        "checks": tb.check_rows(rep),
        "prior_header": tb.PRIOR_HEADER, "prior_dominated": f"{tb.PRIOR_DOMINATED:g}",
        "prior_summary": tb.prior_summary(rep),
        "mc_rows": tb.monte_carlo_rows(rep), "mc_runs": (rep.monte_carlo or {}).get("runs", 0),
        "stage_rows": [(k, f"{v:.2f}") for k, v in rep.stage_seconds.items()],
        "versions": sorted(man.get("versions", {}).items()), "seeds": json.dumps(man.get("seeds", {})),
    }


def render_html(rep: StudyReport, figs: dict[str, Any] | None = None) -> str:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    return env.get_template("report.html.j2").render(**html_context(rep, figs))


def write_html(rep: StudyReport, path: Path, figs: dict[str, Any] | None = None) -> Path:
    write_text(path, render_html(rep, figs))
    return path
