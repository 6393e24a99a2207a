"""Issue 20, acceptance 3 (brief B of session 14): the fti acquisition in the trainer's longitudinal comparison.
Runs ``S0..S1-1`` of the comparison's seeds (``maneuvers/trainer.toml`` [compare], the longitudinal axis, its shipped
plant: 1000 Hz AB2, light turbulence, fti sensors, start and priors about the truth) of one design, each run flown
once per variant (the same JSBSim and sensor seeds: paired) and estimated with filter error; per variant FE
bias/σ_emp, σ_emp/mean CRB, 2σ coverage and the paired shift against the first variant
(``bench_compare_lon_bias.summary``).

Variants (which of the three changes of the session are in):
``old`` (main before: the sensor filter pre-warped at fc, the delay approximation by linear interpolation, no
output biases), ``bias`` (old + ``lon_gust``'s by_q, by_ax, by_az), ``nowarp`` (bias + the sensor filter without
pre-warping), ``exact`` (biases, filter without pre-warping, ``alignment.align``'s exact phase alone),
``matched`` (the shipped tree: exact + the common filter gain on the unfiltered channels), ``exactnb`` (exact
without the biases),
``eproxy`` (exact + the elevator the estimator reads pre-compensated for its input rule, ũ = u − Δ²u/12: a stand-in
for a higher-order input rule between samples, docs/inputs.md, the lateral multisine). A suffix ``:ns`` (``old:ns``)
flies the variant with no surface smoothed (``structures.SMOOTHED_SURFACES`` empty: the lateral aileron).

``SYSID_BENCH_DESIGN=spec SYSID_BENCH_VARIANTS=old,bias,exact S0=0 S1=40 .venv/bin/python -m
benchmarks.bench_compare_lon_acq`` (``SYSID_BENCH_AXIS=lateral``: the lateral comparison, ``lat_gust``, instead;
``SYSID_BENCH_OUT``: a JSON-lines file of every run's estimates, appended)
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

VARIANTS = ("old", "bias", "nowarp", "exact", "matched", "exactnb", "eproxy")


def _prewarped(cutoff_hz: float, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The sensor filter before this session: the bilinear transform pre-warped at fc."""
    k = math.tan(math.pi * cutoff_hz / fs_hz)
    q = math.sqrt(2.0)
    norm = 1.0 / (1.0 + q * k + k * k)
    return (np.array([k * k, 2 * k * k, k * k]) * norm,
            np.array([1.0, 2 * (k * k - 1) * norm, (1 - q * k + k * k) * norm]))


def _linear_align(th: Any, chains: Any) -> Any:
    """The alignment before this session: every channel advanced by its low-frequency delay, linear interpolation."""
    d = {n: (c.delay_s if hasattr(c, "delay_s") else float(c)) for n, c in chains.items()}
    new = {n: np.interp(th.time + d[n], th.time, th[n]) for n in th.names if d.get(n)}
    return th.with_channels(new, {n: th.units[n] for n in new}).with_meta(time_aligned_s=d)


@contextmanager
def _variant(v: str) -> Iterator[None]:
    import toolkit.sensors as ts
    from toolkit.study import alignment, stages, structures
    from toolkit.study.lon_gust import LonGust

    v, _, mod = v.partition(":")
    saved = ts.butter2_coefficients, stages.align, LonGust.biases, structures.SMOOTHED_SURFACES
    if mod == "ns":
        structures.SMOOTHED_SURFACES = ()
    if v in ("old", "bias"):
        ts.butter2_coefficients = _prewarped  # type: ignore[assignment]
    if v in ("old", "bias", "nowarp"):
        stages.align = _linear_align  # type: ignore[assignment]
    if v in ("exact", "exactnb", "eproxy"):
        stages.align = lambda th, c: alignment.align(th, c, matched_gain=False)  # type: ignore[assignment]
    if v in ("old", "exactnb"):
        LonGust.biases = ()
    try:
        yield
    finally:
        ts.butter2_coefficients, stages.align, LonGust.biases, structures.SMOOTHED_SURFACES = saved


def _precompensated(rec: Any) -> Any:
    th = rec.aligned
    de = np.asarray(th["de"], float)
    d2 = np.zeros_like(de)
    d2[1:-1] = de[2:] - 2.0 * de[1:-1] + de[:-2]
    return dataclasses.replace(rec, aligned=th.with_channels({"de": de - d2 / 12.0}, {"de": th.units["de"]}))


def _config(axis: str) -> Any:
    """The trainer's comparison of one axis (the spec's models in order: longitudinal, lateral)."""
    from toolkit.design.study_compare import load_configs
    from toolkit.paths import project_root

    return load_configs(project_root() / "maneuvers" / "trainer.toml")[0 if axis == "longitudinal" else 1]


def run(design: str, variants: list[str], seeds: range, out: Path | None, axis: str = "longitudinal"
        ) -> list[dict[str, Any]]:
    from benchmarks.bench_compare_lon_bias import keep
    from toolkit.design import study_plant
    from toolkit.design.compare import prepare
    from toolkit.design.plants import plant_from_mapping
    from toolkit.design.runner import run_seed
    from toolkit.design.study_flight import comparison_priors, fly, identify

    cfg = _config(axis)
    u = next(p for p in prepare(cfg)[1] if p.design.name == design).u
    pl = plant_from_mapping(dict(cfg.plant), cfg.dt)
    rows = []
    for k in seeds:
        for v in variants:
            c0 = time.process_time()
            run_spec, ctx = pl._run_spec(u, ("fem",))
            seed = run_seed(cfg.seed, k)
            with _variant(v):
                rec = fly(run_spec, ctx, seed, pl.settings)
                if v.startswith("eproxy"):
                    rec = _precompensated(rec)
                truth = pl.truth()
                base = study_plant._structure.__wrapped__(pl.key, tuple(rec.measured.names))  # type: ignore[attr-defined]
                structure = comparison_priors(base, ctx.prediction, truth, pl.prior_source, seed)
                r = identify(run_spec, ctx, rec, ("fem",), structure, None, pl.estimation, truth)["fem"]
            row = {"seed": k, "variant": v, "cpu_s": time.process_time() - c0, "truth": truth, "design": design,
                   "axis": axis}
            keep(rows, row, r, out)
            print(f"   {design} run {k} {v}: CPU {row['cpu_s']:.2f} s (load {os.getloadavg()[0]:.1f})", flush=True)
    return rows


def main() -> None:
    from benchmarks.bench_compare_lon_bias import PRIMARY, summary

    variants = os.environ.get("SYSID_BENCH_VARIANTS", "old,exact").split(",")
    bad = [v for v in variants if v.partition(":")[0] not in VARIANTS]
    if bad:
        raise SystemExit(f"unknown variant(s) {bad}: {', '.join(VARIANTS)}")
    out = os.environ.get("SYSID_BENCH_OUT")
    seeds = range(int(os.environ.get("S0", "0")), int(os.environ.get("S1", "40")))
    axis = os.environ.get("SYSID_BENCH_AXIS", "longitudinal")
    rows = run(os.environ.get("SYSID_BENCH_DESIGN", "spec"), variants, seeds, Path(out) if out else None, axis)
    names = PRIMARY if axis == "longitudinal" else _config(axis).primary
    summary([{**r, "variant": "base" if r["variant"] == variants[0] else r["variant"]} for r in rows], names)


if __name__ == "__main__":
    main()
