"""Issue 20: which engine-model parameters (toolkit.study.engine) the trainer's maneuvers identify, by Cramér-Rao
bounds — as flown (the throttle held through the elevator inputs) and with a throttle doublet added.

The calm-air longitudinal rehearsal of tests/recovery/data/trainer_engine.toml (lon_nonlinear with the engine model,
fti noise): one flight gives the segments' inputs and initial states; the CRB (output-error information,
``toolkit.estimation.crb``) at the truth (kT = 1, nV the JSBSim thrust's own speed exponent, ndt = 1), with the
structure's a priori information (CLq, CLα̇, Cmα̇ from the prediction, kT ± 5 %). The throttle doublet: ±DOUBLET_FRAC
of the trim throttle for DOUBLET_S each, from 1 s into every estimation segment; the engine's airspeed input is
the model's own response to it (one fixed-point pass). ``.venv/bin/python -m benchmarks engine_crb``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "tests" / "recovery" / "data" / "trainer_engine.toml"
DOUBLET_FRAC, DOUBLET_S = 0.2, 1.5
# fti suite noise σ of the outputs (toolkit/sensors/suites/fti.toml)
NOISE = {"V": 0.1, "alpha": 0.002, "theta": 0.001, "q": 0.001, "ax": 0.01, "az": 0.01}
SHOWN = ("CD0", "CDalpha", "CLalpha", "Cmalpha", "Cmq", "Cmde", "kT", "nV", "ndt")


def _doublet(man, model, theta, throttle0):
    from dataclasses import replace

    from toolkit.estimation.input_rule import midpoints
    from toolkit.estimation.simulate import simulate_outputs

    u = man.u.copy()
    t = man.time
    i_thr, i_v = model.inputs.index("throttle"), model.inputs.index("V")
    step = np.where((t >= 1.0) & (t < 1.0 + DOUBLET_S), 1.0, 0.0) - np.where(
        (t >= 1.0 + DOUBLET_S) & (t < 1.0 + 2 * DOUBLET_S), 1.0, 0.0)
    u[:, i_thr] += DOUBLET_FRAC * throttle0 * step
    y = simulate_outputs(model, t, u, man.x0, theta[None], midpoints(u, man.input_rule))[0]  # the segment's rule
    u[:, i_v] = y[:, model.outputs.index("V")]
    return replace(man, u=u)


def main() -> None:
    from toolkit.errors import IdentifiabilityError
    from toolkit.estimation.crb import cramer_rao
    from toolkit.study import catalog, experiment
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(SPEC)
    ctx = experiment.prepare(spec)
    records = experiment.fly(spec, ctx, np.random.SeedSequence([spec.seed, 0x4D43, 0]))
    trim = ctx.trims["cruise"]
    model_spec = spec.models[0]
    names = [m.name for m in spec.estimation_maneuvers(model_spec)]
    structure = catalog.build(model_spec.structure, trim, spec.scenario(), tuple(records[names[0]].measured.names)
                              ).with_priors(model_spec.priors)
    m = structure.model
    segs = [structure.segment(records[n], trim, spec.estimation.input_rule) for n in names]
    x = np.concatenate([np.log(records[n].true["V"]) for n in names])
    y = np.concatenate([np.log(records[n].true["thrust"]) for n in names])
    nv = float(np.polyfit(x - x.mean(), y, 1)[0])
    values = {**structure.start_values(ctx.prediction), **{k: v for k, v in ctx.truth.items() if k in m.parameters},
              "kT": 1.0, "nV": nv, "ndt": 1.0}
    theta = np.array([values[n] for n in m.parameters])
    R = [NOISE[o] ** 2 for o in m.outputs]
    priors = {k: s for k, (_, s) in structure.prior_values(ctx.prediction).items()}
    throttle0 = float(trim.controls["throttle"])
    print(f"JSBSim speed exponent at the trim {nv:+.3f}; V range of the records "
          f"{float(np.exp(x.min())):.2f}-{float(np.exp(x.max())):.2f} m/s")
    cases = {"as flown (throttle held)": segs,
             f"with a ±{100 * DOUBLET_FRAC:.0f} % throttle doublet": [_doublet(s, m, theta, throttle0) for s in segs]}
    for label, mans in cases.items():
        for free in (list(m.parameters), [n for n in m.parameters if n != "ndt"]):
            try:
                _, sd = cramer_rao(m, mans, values, R, free=free, prior_std=priors)
            except IdentifiabilityError as exc:
                print(f"{label}, {len(free)} free: not identifiable ({exc})")
                continue
            sig = dict(zip(free, sd, strict=True))
            print(f"{label}, {'ndt free' if 'ndt' in free else 'ndt held'}: " + ", ".join(
                f"{n} {sig[n]:.3g}" + (f" ({100 * sig[n] / abs(values[n]):.1f} %)" if values[n] else "")
                for n in SHOWN if n in sig), flush=True)


if __name__ == "__main__":
    main()
