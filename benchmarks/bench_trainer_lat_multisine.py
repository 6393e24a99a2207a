"""Issue 20, acceptance 3: one lateral design of the trainer's default comparison (``compare-inputs
maneuvers/trainer.toml``) flown and estimated alone, FE from the truth, with one thing changed at a time, to bisect a
bias (docs/inputs.md, "The lateral multisine's Lδa bias and the non-converged lateral runs").

Environment: ``SYSID_LATMS_DESIGN`` the design (``multisine``, default; ``spec``, ``3211``, ``doublet``),
``SYSID_LATMS_SEEDS`` the comparison's seed indices as ``first:end`` (default ``0:20``), ``SYSID_LATMS_VARIANT`` a
comma list of: ``calm`` (no turbulence), ``fti_white`` (the fti suite's white noise only), ``r4800`` (JSBSim at
4800 Hz, its default integrators), ``half`` (half the amplitude), ``unsmoothed`` (the aileron reading not smoothed:
``SMOOTHED_SURFACES`` empty), ``true_surfaces`` (the estimator reads the simulator's surface positions on the sensor
grid, no potentiometer noise). ``SYSID_LATMS_RULES`` a comma list of the estimator's input rules between samples
(``toolkit.estimation.input_rule``; default the spec's, ``cubic``): every flight is estimated once per rule, and the
rules after the first get the mean paired shift against the first. ``.venv/bin/python -m benchmarks
trainer_lat_multisine``.

Prints per run the primaries' error in % of the truth, whether FE converged and its iterations; then per rule and
primary the bias in % and in σ_emp, σ_emp / mean CRB, the 2σ coverage, and the converged count.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import numpy as np

PRIMARY = ("Lp", "Lda", "Nv", "Ndr")
VARIANTS = ("calm", "fti_white", "r4800", "half", "unsmoothed", "true_surfaces")


def _setup(design: str, variants: set[str]) -> tuple[Any, np.ndarray, Any]:
    from toolkit.design.compare import prepare
    from toolkit.design.study_compare import load_configs
    from toolkit.paths import project_root

    over: dict[str, Any] = {}
    if "calm" in variants:
        over["turbulence"] = "none"
    if "fti_white" in variants:
        over["sensors"] = "fti_white"
    if "r4800" in variants:
        over.update(integration_hz=4800.0, integrators={})
    if "unsmoothed" in variants:
        import toolkit.study.structures as st

        st.SMOOTHED_SURFACES = ()  # read when the structure is built (below, once per process)
    cfg = next(c for c in load_configs(project_root() / "maneuvers" / "trainer.toml") if c.plant["model"] == "lateral")
    cfg = cfg.with_(designs=tuple(d for d in cfg.designs if d["name"] == design), plant={**cfg.plant, **over})
    if not cfg.designs:
        raise SystemExit(f"no lateral design '{design}' in the trainer's comparison")
    plant, preps = prepare(cfg)
    return cfg, preps[0].u * (0.5 if "half" in variants else 1.0), plant


def main() -> None:
    from toolkit.design.runner import run_seed
    from toolkit.design.study_flight import fly, identify

    design = os.environ.get("SYSID_LATMS_DESIGN", "multisine")
    first, end = (int(v) for v in os.environ.get("SYSID_LATMS_SEEDS", "0:20").split(":"))
    variants = {v for v in os.environ.get("SYSID_LATMS_VARIANT", "").split(",") if v}
    bad = variants - set(VARIANTS)
    if bad:
        raise SystemExit(f"unknown variant(s) {sorted(bad)} (known: {', '.join(VARIANTS)})")
    cfg, u, plant = _setup(design, variants)
    truth = plant.truth()
    run_spec, ctx = plant._run_spec(u, ("fem",))
    rules = [r for r in os.environ.get("SYSID_LATMS_RULES", run_spec.estimation.input_rule).split(",") if r]
    specs = {rule: dataclasses.replace(run_spec, estimation=dataclasses.replace(run_spec.estimation, input_rule=rule))
             for rule in rules}
    rows: dict[str, dict[int, tuple]] = {rule: {} for rule in rules}
    cpu = dict.fromkeys(rules, 0.0)
    c0 = time.process_time()
    for s in range(first, end):
        rec = fly(run_spec, ctx, run_seed(cfg.seed, s), plant.settings)
        if "true_surfaces" in variants:
            new = {ch: np.interp(rec.aligned.time, rec.true.time, rec.true[ch]) for ch in ("da", "dr")}
            rec = dataclasses.replace(rec, aligned=rec.aligned.with_channels(new, {n: "rad" for n in new}))
        for rule in rules:
            c1 = time.process_time()
            r = identify(specs[rule], ctx, rec, ("fem",), plant._structure(rec.measured.names), None,
                         plant.estimation, truth)["fem"]
            cpu[rule] += time.process_time() - c1
            if isinstance(r, str):
                print(f"   seed {s} {rule}: {r}")
                continue
            v = dict(zip(r.names, map(float, r.values), strict=True))
            sd = dict(zip(r.names, map(float, r.std), strict=True))
            rows[rule][s] = (v, sd, bool(r.converged))
            print(f"   seed {s} {rule}: " + ", ".join(f"{p} {100 * (v[p] - truth[p]) / abs(truth[p]):+.2f} %"
                                                  for p in PRIMARY)
                  + f"; {'converged' if r.converged else 'NOT converged'} in {r.iterations} ({r.stop_reason})",
                  flush=True)
    for rule in rules:
        _summary(rule, rows[rule], rows[rules[0]] if rule != rules[0] else None, truth)
        print(f"   {design} {sorted(variants) or 'as shipped'} {rule}: {len(rows[rule])} runs, estimation CPU "
              f"{cpu[rule]:.0f} s, all CPU {time.process_time() - c0:.0f} s (load {os.getloadavg()[0]:.1f}), "
              f"converged {sum(c for *_, c in rows[rule].values())}")


def _summary(rule: str, runs: dict[int, tuple], base: dict[int, tuple] | None, truth: dict[str, float]) -> None:
    """Per primary the bias, σ_emp/CRB, coverage and (against ``base``, the first rule) the mean paired shift."""
    if len(runs) < 2:
        return
    for p in PRIMARY:
        e = np.array([v[p] - truth[p] for v, _, _ in runs.values()])
        crb = np.array([sd[p] for _, sd, _ in runs.values()])
        s_emp = float(e.std(ddof=1))
        line = (f"   {rule} {p}: bias {100 * e.mean() / abs(truth[p]):+.2f} % = {e.mean() / s_emp:+.2f} σ_emp, "
                f"σ_emp/CRB {s_emp / crb.mean():.2f}, coverage {np.mean(np.abs(e) < 2 * crb):.2f}")
        common = [k for k in runs if base and k in base]
        if base is not None and len(common) > 1:
            d = np.array([runs[k][0][p] - base[k][0][p] for k in common]) / abs(truth[p]) * 100
            line += f"; shift {d.mean():+.3f} ± {d.std(ddof=1) / np.sqrt(d.size):.3f} % of the truth"
        print(line)


if __name__ == "__main__":
    main()
