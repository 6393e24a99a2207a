"""``run_study(spec)``: the whole study, stage by stage, into ``reports/<aircraft>/<run-id>/``.

trim → prediction → truth → input design timed from the predicted modes → simulate every maneuver with
turbulence and sensors → equation error start values → filter error and output error per model structure →
score against truth and prediction → the report's figures → briefing.pdf with one ArduPilot Lua script per card
(scripts/) → the Monte Carlo → estimates.json, report.html, report.pdf, manifest.json. The figures and the
briefing are drawn before the Monte Carlo and its runs fly alone on the workers: made beside them, a third process
on the 2 cores slowed the runs more than it saved (docs/study.md, "Cost of the Monte Carlo"). A rehearsal that
breaks the briefing's knock-it-off limits stops the study after the flights unless the spec accepts it.

The run is written into a hidden staging folder and renamed into place only when every file is complete; a
failed run leaves nothing behind. ``reports/<aircraft>/latest`` is then switched to the new run atomically.
``estimates.json`` (``toolkit.report.estimates``) holds the run (id, time) and, beside it, only numbers that depend
on the spec and the seeds: two runs with the same spec and seeds differ in the "run" entry's id and time alone.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import gc
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from toolkit.atomic import reserve_staging, safe_name, write_text
from toolkit.errors import InputError
from toolkit.estimation.validation.compatibility import REQUIRED as COMPAT_CHANNELS
from toolkit.estimation.validation.compatibility import attitude_compatibility
from toolkit.io.servos import ServoSet, servos_for
from toolkit.jsonutil import json_default
from toolkit.manifest import build_manifest, write_manifest
from toolkit.paths import project_root
from toolkit.report.content import ManeuverRecord, Mode, StudyReport, response_excursions
from toolkit.study import amplitude, experiment
from toolkit.study.monte_carlo import MapRuns, monte_carlo
from toolkit.study.scoring import BIAS_SIGMA, Scorecard, score, scorecard_table
from toolkit.study.spec import StudySpec
from toolkit.study.stages import SURFACE_CHANNEL

Progress = Callable[[str], None]
STAGES = ("trim, prediction, truth, input design", "simulate + sensors", "estimation", "scoring", "figures",
          "briefing", "report")
MC_STAGE = "monte carlo"


@dataclass(frozen=True)
class StudyRun:
    run_id: str
    run_dir: Path
    report: StudyReport
    result: experiment.ExperimentResult
    seconds: float
    files: dict[str, Path]

    def primary_within(self, k: float = BIAS_SIGMA) -> dict[str, bool]:
        return {f"{c.model}/{c.method}": c.primary_within(k) for c in self.report.scorecards}


class _Stages:
    def __init__(self, progress: Progress | None, count: int) -> None:
        self.say = progress or (lambda _m: None)
        self.seconds: dict[str, float] = {}
        self.t0 = time.perf_counter()
        self.count = count

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        k = len(self.seconds) + 1
        self.say(f"[{k}/{self.count}] {name} …")
        t = time.perf_counter()
        yield
        self.seconds[name] = time.perf_counter() - t
        total = time.perf_counter() - self.t0
        self.say(f"[{k}/{self.count}] {name}: {self.seconds[name]:.1f} s (total {total:.1f} s)")


@contextmanager
def gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off while the report is drawn (matplotlib, WeasyPrint): their millions of
    short-lived objects triggered collections that traversed the study's whole heap each time, 20-30 % of the
    report's CPU (docs/study.md, "Cost of the Monte Carlo"). Reference counting still frees everything acyclic; the
    cycles left are collected once when it is switched back on. No number depends on it."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def default_run_id(spec: StudySpec) -> str:
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{spec.sha256[:8]}-s{spec.seed}"


def reports_root() -> Path:
    return project_root() / "reports"


def maneuver_records(spec: StudySpec, ctx: experiment.StudyContext,
                     records: dict[str, experiment.FlightRecord]) -> tuple[ManeuverRecord, ...]:
    out = []
    for m in spec.maneuvers:
        d = ctx.designs[m.name]
        step, omega, rule = ctx.timing[m.name]
        rec = records[m.name]
        out.append(ManeuverRecord(spec=m, time=d.time, signal=d.signals[SURFACE_CHANNEL[m.surface]], step_s=step,
                                  target_omega=omega, timing_rule=rule, excursions=response_excursions(rec.true),
                                  rehearsal=rec.measured))
    return tuple(out)


def trim_summary(trim: Any) -> dict[str, float]:
    s, c = trim.state, trim.controls
    out = {"V": s["V"], "h": s["h"], "alpha": s["alpha"], "theta": s["theta"]}
    out.update({k: c[k] for k in ("de", "da", "dr", "throttle") if k in c})
    out["thrust"] = trim.thrust_N
    return out


def estimate_tables(cards: tuple[Scorecard, ...], result: experiment.ExperimentResult) -> dict[str, Any]:
    """Seed- and spec-determined numbers only (no time stamps): compared byte for byte between runs."""
    out: dict[str, Any] = {}
    for card in cards:
        res = result.results[(card.model, card.method)]
        out.setdefault(card.model, {})[card.method] = {
            "converged": res.converged, "iterations": res.iterations, "cost": res.cost,
            "stop_reason": res.stop_reason,
            "all_parameters": {n: {"value": float(v), "std": None if not math.isfinite(s) else float(s)}
                               for n, v, s in zip(res.names, res.values, res.std, strict=True)
                               if not n.startswith("x0_")},
            "derivatives": scorecard_table(card),
            "priors": res.prior_table(),  # constrained parameters: prior, σ, posterior σ, ratio, shift
        }
    return out


def check_envelope(spec: StudySpec, trim: dict[str, float], maneuvers: tuple[ManeuverRecord, ...]) -> None:
    """Stop the study when a rehearsed maneuver breaks the briefing's knock-it-off limits (issue 23), unless the
    spec accepts it (``[briefing] accept_limit_violations``; its cards are then marked NOT FLYABLE AS PLANNED)."""
    from toolkit.report.cards import envelope_violations

    if spec.briefing.accept_limit_violations:
        return
    probe = StudyReport(spec=spec, run_id="", manifest={}, trim=trim, modes=(), maneuvers=maneuvers, fits=(),
                        scorecards=())
    bad = envelope_violations(probe)
    if bad:
        raise InputError(f"{spec.path}: the rehearsal breaks the briefing's knock-it-off limits: {'; '.join(bad)} "
                         "(fly a smaller amplitude, or set [briefing] accept_limit_violations = true to run the "
                         "study with these cards marked NOT FLYABLE AS PLANNED)")


def compatibility_checks(records: dict[str, experiment.FlightRecord]) -> dict[str, Any]:
    """Attitude kinematic consistency of every measured record that has rates and attitude (data compatibility)."""
    out = {}
    for name, rec in records.items():
        th = rec.measured
        if all(c in th for c in COMPAT_CHANNELS):
            out[name] = attitude_compatibility(th.time, {c: th[c] for c in COMPAT_CHANNELS})
    return out


def _servos(aircraft: str) -> ServoSet | None:
    """The aircraft's servo calibration, or None (the cards then say they have no script)."""
    try:
        return servos_for(aircraft)
    except InputError:
        return None


def _json(obj: Any) -> str:
    return json.dumps(obj, indent=1, sort_keys=True, default=json_default, allow_nan=True) + "\n"


def _point_latest(aircraft_dir: Path, run_id: str) -> None:
    link = aircraft_dir / "latest"
    tmp = aircraft_dir / f".latest.{os.getpid()}"
    tmp.unlink(missing_ok=True)
    tmp.symlink_to(run_id, target_is_directory=True)
    os.replace(tmp, link)


def run_study(spec: StudySpec, *, out_root: Path | None = None, run_id: str | None = None,
              progress: Progress | None = print, map_runs: MapRuns | None = None) -> StudyRun:
    """Run the whole study of ``spec``; every artefact goes to ``<out_root>/<aircraft>/<run-id>/``. ``map_runs``:
    how the Monte Carlo flies its runs (``toolkit.study.monte_carlo``; default one after the other here)."""
    from toolkit.report.briefing import write_briefing
    from toolkit.report.estimates import study_document
    from toolkit.report.figures import report_svgs
    from toolkit.report.html import render_html
    from toolkit.report.lua_script import card_scripts, write_lua
    from toolkit.report.pdf import PdfEngineMissingError, engine, write_pdf

    st = _Stages(progress, len(STAGES) + (1 if spec.monte_carlo.runs else 0))
    root = (out_root or reports_root()) / safe_name(spec.aircraft, "aircraft")  # issue 23: checked before mkdir
    made_root = not root.exists()  # removed again if the study fails and leaves it empty (issue 23: no leftovers)
    run_id, staging = reserve_staging(root, run_id or default_run_id(spec), exact=run_id is not None)  # unique id,
    final = root / run_id  # stale staging folders of dead runs removed (toolkit.atomic)
    try:
        with st.stage(STAGES[0]):
            ctx = experiment.prepare(spec)
            amplitude_checks: dict[str, Any] = {}
            if any(m.choose_amplitude for m in spec.models):  # issue 19: the amplitude the structure allows
                spec, ctx, amplitude_checks = amplitude.choose(spec, ctx, st.say)
        with st.stage(STAGES[1]):
            records = experiment.fly(spec, ctx, spec.seed)
            for name, rec in records.items():
                rec.measured.save(staging / "records" / f"{name}.npz")
                rec.true.save(staging / "records" / f"{name}.true.npz")
            first = ctx.trims[spec.conditions[0].name]
            maneuvers = maneuver_records(spec, ctx, records)
            check_envelope(spec, trim_summary(first), maneuvers)
        with st.stage(STAGES[2]):
            result = experiment.identify(spec, ctx, records, progress=lambda m: st.say(f"      {m}"))
        with st.stage(STAGES[3]):
            primary = {m.name: m.primary for m in spec.models}
            cards = tuple(score(f, ctx.truth, ctx.prediction, primary[f.model]) for f in result.fits)
            tables = estimate_tables(cards, result)
        # everything but the Monte Carlo's numbers first: flown beside the workers (a third process on the 2 cores)
        # the figures and the briefing made the study slower, 185 s against 176 s wall (docs/study.md)
        rep = StudyReport(spec=spec, run_id=run_id, manifest={}, trim=trim_summary(first),
                          modes=tuple(Mode(m.name.replace("_", " "), m.omega_n, m.zeta, m.source)
                                      for m in (*ctx.modes, *ctx.truth_modes)),
                          maneuvers=maneuvers, fits=result.fits, scorecards=cards,
                          validations=result.validations, truth=ctx.truth, prediction=ctx.prediction,
                          monte_carlo=None, stage_seconds=st.seconds, notes=ctx.notes + result.notes,
                          checks=result.checks,
                          priors={k: r.prior_table() for k, r in result.results.items()},
                          compatibility=compatibility_checks(records), structure_checks=result.structure_checks,
                          amplitude_checks=amplitude_checks)
        with st.stage(STAGES[4]), gc_paused():
            svgs = report_svgs(rep)
            with contextlib.suppress(PdfEngineMissingError):  # said when the report stage needs it
                engine()
        with st.stage(STAGES[5]), gc_paused():
            servos = _servos(spec.aircraft)
            scripts = card_scripts(rep, servos.by_channel()) if servos is not None else {}
            for name, cs in scripts.items():
                write_lua(cs, staging / "scripts" / name)
            write_briefing(rep, staging / "briefing.pdf", tuple(scripts))
        mc = None
        if spec.monte_carlo.runs:
            winners = {k: c.winner for k, c in result.structure_checks.items() if c.winner}
            with st.stage(MC_STAGE):
                mc = monte_carlo(spec, ctx, progress=st.say, map_runs=map_runs, structures=winners)
            write_text(staging / "monte_carlo.json", _json(mc))
        manifest = build_manifest(
            seeds={"master": spec.seed, "turbulence": {k: r.seeds["turbulence"] for k, r in records.items()},
                   "sensors": "numpy SeedSequence children of the master seed, one per maneuver"},
            spec_sha256=spec.sha256,
            extra={"aircraft": spec.aircraft, "run_id": run_id, "spec_path": str(spec.path),
                   "trim": first.to_dict(), "input_rule": spec.estimation.input_rule,
                   "actuator": {k: r.true.meta.get("actuator") for k, r in records.items()}})
        rep = replace(rep, manifest=manifest, monte_carlo=mc)
        write_text(staging / "estimates.json", _json(study_document(rep, tables)))
        with st.stage(STAGES[6]), gc_paused():
            html = render_html(rep, svgs)
            write_text(staging / "report.html", html)
            try:
                write_pdf(rep, staging / "report.pdf", html=html)
            except PdfEngineMissingError as exc:  # a machine without Pango: every other artefact is still written
                st.say(f"warning: no report.pdf: {exc}")
        write_text(staging / "spec.toml", spec.path.read_text(encoding="utf-8"))
        write_manifest(staging / "manifest.json", {**manifest, "stage_seconds": st.seconds,
                                                   "files": sorted(p.name for p in staging.iterdir())})
        for p in staging.rglob("*"):
            p.chmod(0o755 if p.is_dir() else 0o644)
        os.replace(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if made_root:
            with contextlib.suppress(OSError):  # not empty: another run of the aircraft wrote into it meanwhile
                root.rmdir()
        raise
    _point_latest(root, run_id)
    files = {p.name: p for p in final.iterdir() if p.is_file()}
    total = time.perf_counter() - st.t0
    st.say(f"study done in {total:.1f} s: {final}")
    for card in cards:
        st.say("  " + card.verdict_line())
    return StudyRun(run_id, final, rep, result, total, files)
