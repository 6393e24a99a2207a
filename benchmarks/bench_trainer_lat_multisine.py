"""Issue 20, acceptance 3: one lateral design of the trainer's default comparison (``compare-inputs
maneuvers/trainer.toml``) flown and estimated alone, FE from the truth, with one thing changed at a time, to bisect a
bias (docs/inputs.md, "The lateral multisine's Lδa bias and the non-converged lateral runs").

Environment: ``SYSID_LATMS_DESIGN`` the design (``multisine``, default; ``spec``, ``3211``, ``doublet``),
``SYSID_LATMS_SEEDS`` the comparison's seed indices as ``first:end`` (default ``0:20``), ``SYSID_LATMS_VARIANT`` a
comma list of: ``calm`` (no turbulence), ``fti_white`` (the fti suite's white noise only), ``r4800`` (JSBSim at 4800
Hz, its default integrators), ``half`` (half the amplitude), ``unsmoothed`` (the aileron reading a plain input:
``SENSED_SURFACES`` and ``SMOOTHED_SURFACES`` empty), ``rts`` (the reading an input smoothed once by the RTS smoother
of the integrated random walk, ``structures.RTS_SURFACES``, instead of the surface a filter state; with ``rts_kinks``
kinks allowed, ``RTS_KINKS`` on), ``smoothed`` (session 13's: the reading an input smoothed by
``blocks.binomial_smooth``), ``rudder_sensed`` (the rudder reading a measurement too), ``true_surfaces`` (the
estimator reads the simulator's surface positions on the sensor grid, no potentiometer noise), ``free_fp`` (F_p free),
``ned`` (the structure ``lat_gust_ned``).
``SYSID_LATMS_ORDER``: the states per sensed surface (``surface_states.ORDER``); ``SYSID_LATMS_TAUP_SCALE``: the
structure's roll-gust τp times this; ``SYSID_LATMS_GUSTS=1``: print how JSBSim's body roll gust is made on each
record (``_gust_frame``).
``SYSID_LATMS_RULES`` a comma list of the estimator's input rules between samples (``toolkit.estimation.input_rule``;
default the spec's, ``cubic``): every flight is estimated once per rule, and the rules after the first get the mean
paired shift against the first. ``.venv/bin/python -m benchmarks trainer_lat_multisine``.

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
VARIANTS = ("calm", "fti_white", "r4800", "half", "unsmoothed", "rts", "rts_kinks", "smoothed", "rudder_sensed",
            "true_surfaces", "free_fp", "ned")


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
    import toolkit.study.structures as st

    if "unsmoothed" in variants:  # read when the structure is built (below, once per process)
        st.SENSED_SURFACES = st.SMOOTHED_SURFACES = ()
    if variants & {"rts", "rts_kinks"}:
        st.SENSED_SURFACES, st.RTS_SURFACES = (), ("da",)
        st.RTS_KINKS = "rts_kinks" in variants
    if "smoothed" in variants:
        st.SMOOTHED_SURFACES = ("da",)
    if "sensed" in variants:  # the aileron reading as a measurement (the option; the default is the smoother)
        st.SENSED_SURFACES, st.SMOOTHED_SURFACES = ("da",), ()
    if "rudder_sensed" in variants:
        st.SENSED_SURFACES, st.SMOOTHED_SURFACES = ("da", "dr"), ()
    if os.environ.get("SYSID_LATMS_TAUP_SCALE"):  # the structure's roll-gust time constant scaled (bisection only)
        from toolkit import milspec

        scale, tau = float(os.environ["SYSID_LATMS_TAUP_SCALE"]), milspec.roll_gust_time_constant
        milspec.roll_gust_time_constant = lambda b, h, V: scale * tau(b, h, V)  # type: ignore[assignment]
    if os.environ.get("SYSID_LATMS_ORDER"):
        from toolkit.study import surface_states

        surface_states.ORDER = int(os.environ["SYSID_LATMS_ORDER"])
    cfg = next(c for c in load_configs(project_root() / "maneuvers" / "trainer.toml") if c.plant["model"] == "lateral")
    cfg = cfg.with_(designs=tuple(d for d in cfg.designs if d["name"] == design), plant={**cfg.plant, **over})
    if not cfg.designs:
        raise SystemExit(f"no lateral design '{design}' in the trainer's comparison")
    plant, preps = prepare(cfg)
    return cfg, preps[0].u * (0.5 if "half" in variants else 1.0), plant


def _ned_structure(plant: Any, measured: Any) -> Any:
    from toolkit.design.study_plant import _study
    from toolkit.study import catalog

    spec, _, _, ctx = _study(plant.key)
    cond = spec.maneuvers[0].condition
    return catalog.build("lat_gust_ned", ctx.trims[cond], spec.scenario(cond), tuple(measured))


def _gust_frame(rec: Any, seed: int) -> None:
    """How JSBSim's body roll gust is made (FGWinds.cpp, Milspec: the NED rotary gusts (ξp, ξq, ξr), psiw = 0,
    rotated into body axes by Tl2b): the share of the body pg variance from ξq and ξr, and its AR(1) time
    constant on the record grid against the structure's τp."""
    t = rec.true
    phi, th, psi = t["phi"], t["theta"], t["psi"]
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
    body = np.column_stack([t["pg"], t["qg"], t["rg"]])
    # rows of Tl2b (Etkin & Reid 1996, Eq. 4.5,4); NED = Tl2bᵀ · body
    r1 = np.column_stack([ct * cp, ct * sp, -st])
    r2 = np.column_stack([sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct])
    r3 = np.column_stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct])
    ned = r1 * body[:, :1] + r2 * body[:, 1:2] + r3 * body[:, 2:3]
    parts = r1 * ned  # body pg = Σ_j r1_j · ned_j
    var = float(np.var(t["pg"]))
    dt = float(t.time[1] - t.time[0])
    x = ned[:, 0]
    a = float(np.dot(x[1:], x[:-1]) / np.dot(x[:-1], x[:-1]))
    share = [float(np.var(parts[:, j]) / var) for j in range(3)]
    print(f"   seed {seed} gusts: body pg σ {np.sqrt(var):.4f} rad/s; variance from ξp {share[0]:.3f}, "
          f"ξq {share[1]:.3f}, ξr {share[2]:.3f}; |Δψ| max {np.abs(psi - psi[0]).max():.2f} rad; "
          f"ξp AR(1) τ {-dt / np.log(a):.3f} s")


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
        structure = plant._structure(rec.measured.names)
        if "ned" in variants:  # the gusts north-east-down as JSBSim draws them (toolkit.study.lat_gust)
            structure = _ned_structure(plant, rec.measured.names)
        if "free_fp" in variants:  # process noise on ṗ free (a white rolling disturbance), from 0.01 rad/s/√s
            structure = dataclasses.replace(structure, process_noise={**structure.process_noise,
                                                                      "p": {"start": 0.01, "lower": 0.0}})
        if os.environ.get("SYSID_LATMS_GUSTS"):
            _gust_frame(rec, s)
        for rule in rules:
            c1 = time.process_time()
            r = identify(specs[rule], ctx, rec, ("fem",), structure, None, plant.estimation, truth)["fem"]
            cpu[rule] += time.process_time() - c1
            if isinstance(r, str):
                print(f"   seed {s} {rule}: {r}")
                continue
            v = dict(zip(r.names, map(float, r.values), strict=True))
            sd = dict(zip(r.names, map(float, r.std), strict=True))
            rows[rule][s] = (v, sd, bool(r.converged))
            print(f"   seed {s} {rule}: " + ", ".join(f"{p} {100 * (v[p] - truth[p]) / abs(truth[p]):+.2f} %"
                                                  for p in PRIMARY)
                  + "".join(f", {n} {v[n]:.4g}" for n in v if n.startswith("F_da"))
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
