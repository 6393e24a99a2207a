"""Issue 20, acceptance 3 (brief B of session 13): the trainer's longitudinal comparison, its filter-error biases
bisected by paired variants. Runs ``S0..S1-1`` of the comparison's seeds (``maneuvers/trainer.toml`` [compare], the
longitudinal axis: 1000 Hz AB2, light turbulence, fti sensors, start from the truth) of one design, each run flown
once per flight variant and estimated with filter error; per variant FE bias/σ_emp, σ_emp/mean CRB, 2σ coverage
and, against the ``base`` variant on the same runs, the mean paired shift of each estimate in σ_emp of the base
(± its standard error).

Variants: ``base`` (the study's priors at the prediction, the shipped comparison before session 13), ``draw`` (the
priors about the truth with a per-run draw: ``[compare.plant] priors = "truth"``), ``priortruth`` (the priors fixed
at the truth), ``noprior``, ``ekf`` (FE along the EKF), ``hz4800`` (JSBSim at 4800 Hz: another turbulence
realisation, so its shift is not paired), ``v22`` (trim at 22 m/s), ``white`` (sensors ``fti_white``), ``nobias`` and
``nofilt`` (the fti suite without its constant biases, without its filters and latencies: written to a temporary
suite folder), ``fftalign`` (the time-skew correction by a band-limited FFT shift instead of linear interpolation),
``linear`` (the base's flight estimated with the textbook's linear input rule between samples instead of the
study's ``cubic``, ``toolkit.estimation.input_rule``). ``SYSID_BENCH_CALM=1`` flies every variant in calm air,
``SYSID_BENCH_TRUE_SURFACES=1`` has the estimator read the simulator's elevator on the sensor grid
(``SYSID_BENCH_TRUE_INPUTS=1``: also φ, ψ, p, r, β), ``oracle`` (``oracle_tr``, ``oracle_rot``) the base's flight
estimated with JSBSim's own gusts (their translational, rotary part) as known inputs instead of gust states
(``oracle_structure``), ``white_d``, ``nobias_d``, ``nofilt_d``, ``nolat_d`` (no latencies), ``noaa_d`` (no anti-alias
filters), ``rate200_d`` (fti sampled at 200 Hz) the sensor variants with the draw's priors, ``deconv`` the
alignment dividing the anti-alias gain out (``_deconv_align``),
``SYSID_BENCH_SENSORS`` replaces every variant's sensor suite, ``SYSID_BENCH_METHOD=oem`` estimates by output error.
CPU per run 0.6-1.4 s (FE), ``hz4800`` +0.4 s, ``ekf`` 2.6 s.

``SYSID_BENCH_DESIGN=spec SYSID_BENCH_VARIANTS=base,priortruth,white S0=0 S1=40 .venv/bin/python -m
benchmarks.bench_compare_lon_bias`` (``SYSID_BENCH_OUT``: a JSON-lines file of every run's estimates, appended)
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PRIMARY = ("CLalpha", "Cmalpha", "Cmq", "Cmde", "CLq", "CLadot", "Cmadot")
PLANT = {"base": {"priors": "prediction"}, "draw": {}, "priortruth": {"priors": "prediction"},
         "noprior": {"priors": "none"}, "ekf": {"priors": "prediction", "fem_formulation": "ekf"},
         "hz4800": {"priors": "prediction", "integration_hz": 4800.0},
         "v22": {"priors": "prediction", "airspeed_mps": 22.0},
         "white": {"priors": "prediction", "sensors": "fti_white"},
         "nobias": {"priors": "prediction", "sensors": "fti_nobias"},
         "nofilt": {"priors": "prediction", "sensors": "fti_nofilt"}, "fftalign": {"priors": "prediction"},
         "linear": {"priors": "prediction"},
         # the draw's priors (the shipped comparison) with the fti suite's parts taken out one at a time
         "white_d": {"sensors": "fti_white"}, "nobias_d": {"sensors": "fti_nobias"},
         "nofilt_d": {"sensors": "fti_nofilt"}, "nolat_d": {"sensors": "fti_nolat"},
         "noaa_d": {"sensors": "fti_noaa"}, "deconv": {},
         "rate200_d": {"sensors": "fti_200"}, "aamodel": {}}
OWN_FLIGHT = ("hz4800", "v22", "white", "nobias", "nofilt", "fftalign", "white_d", "nobias_d", "nofilt_d",
              "nolat_d", "noaa_d", "deconv", "rate200_d", "aamodel")  # the others estimate the base's flight
# the oracle variants: the base's flight estimated with the simulator's own gusts as known inputs (oracle_structure)
ORACLES = {"oracle": "all", "oracle_tr": "translational", "oracle_rot": "rotary"}
PLANT.update({v: {} for v in ORACLES})
ORACLE_GUSTS = ("oracle_ug", "oracle_vg", "oracle_wg", "oracle_pg", "oracle_qg", "oracle_rg")


def oracle_structure(pl: Any, measured: tuple[str, ...], known: str = "all") -> Any:
    """The plant's ``lon_gust`` structure with JSBSim's own gust record as known inputs instead of gust states (the
    brief's oracle): states u, w, θ, q; the body gusts of rec.true (ug, vg, wg, pg, qg, rg) turned into the six gust
    states of ``lon_gust`` (all carried) at each evaluation, exactly (the same rotation by the state θ and the
    measured φ, ψ, the same √(V/V0) scale), so the structure's aerodynamics is unchanged and only the gust model is
    replaced by the truth. ``known``: "translational" keeps the rotary gusts at 0, "rotary" the translational ones,
    "none" both.
    Process noise: calm air's small free F on u, w (``lon_gust`` without turbulence)."""
    from toolkit import milspec
    from toolkit.design.study_plant import _study
    from toolkit.estimation import Model, pack, unpack
    from toolkit.study.blocks import F_START
    from toolkit.study.catalog import EngineSetting, structure_class, with_engine
    from toolkit.study.lon_gust import GUST_STATES

    spec, mspec, _, ctx = _study(pl.key)
    cond = spec.maneuvers[0].condition
    trim, scenario = ctx.trims[cond], spec.scenario(cond)
    cls = type("LonGustOracle", (structure_class(mspec.structure),), {"carried_gusts": GUST_STATES})
    s6 = with_engine(cls(trim, scenario, measured).build(), trim, EngineSetting.of(scenario.thrust),
                     scenario.sensor_suite).with_priors(mspec.priors)
    m6 = s6.model
    if m6.states[4:] != GUST_STATES or float(getattr(trim, "wind_azimuth_rad", 0.0)) != 0.0:
        raise SystemExit(f"oracle: states {m6.states}, wind azimuth {getattr(trim, 'wind_azimuth_rad', 0.0)}")
    n_in, i_phi, i_psi = len(m6.inputs), m6.inputs.index("phi"), m6.inputs.index("psi")
    v0, b = float(trim.state["V"]), float(trim.geometry["b_m"])
    k_q, k_r = milspec.pitch_gust_wavenumber(b), milspec.yaw_gust_wavenumber(b)
    if known not in ("all", "translational", "rotary", "none"):
        raise ValueError(f"oracle: known = {known!r}")
    use_tr, use_rot = known in ("all", "translational"), known in ("all", "rotary")

    def full(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ui, wi, the, q = unpack(x)
        uu = unpack(u)
        bx, by, bz, bp, bq, br = uu[n_in:]
        phi, psi = uu[i_phi], uu[i_psi]
        st, ct, sf, cf, sp, cp = np.sin(the), np.cos(the), np.sin(phi), np.cos(phi), np.sin(psi), np.cos(psi)
        rx, ry, rz = ((ct * cp, ct * sp, -st), (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
                      (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct))  # NED -> body rows

        def ned(a: Any, b_: Any, c: Any) -> tuple[Any, Any, Any]:  # body -> NED: the transpose
            return tuple(rx[i] * a + ry[i] * b_ + rz[i] * c for i in range(3))

        scale = np.sqrt(np.sqrt(ui * ui + wi * wi) / v0)
        gn, ge, gd = ned(bx, by, bz) if use_tr else (0.0 * ui, 0.0 * ui, 0.0 * ui)
        pn, qn, rn = ned(bp, bq, br) if use_rot else (0.0 * ui, 0.0 * ui, 0.0 * ui)
        x6 = pack(ui, wi, the, q, gn / scale, ge / scale, gd / scale, pn / scale, qn - k_q * gd, rn - k_r * ge)
        return x6, pack(*uu[:n_in])

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        x6, u6 = full(x, u)
        return pack(*unpack(m6.f(t, x6, u6, th))[:4])

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        x6, u6 = full(x, u)
        return m6.g(t, x6, u6, th)

    model = dataclasses.replace(m6, name=m6.name + "_oracle", states=m6.states[:4],
                                inputs=(*m6.inputs, *ORACLE_GUSTS), f=f, g=g, linear=None)
    assert isinstance(model, Model)

    def channel(rec: Any, name: str) -> np.ndarray:
        if name in ORACLE_GUSTS:
            meas = rec.aligned if rec.aligned is not None else rec.measured
            return np.interp(meas.time, rec.true.time, rec.true[name[len("oracle_"):]])
        return s6.channel(rec, name)

    noise = {"u": {"start": F_START, "lower": 0.0}, "w": {"start": F_START, "lower": 0.0},
             "theta": {"start": 0.0, "free": False}, "q": {"start": 0.0, "free": False}}
    return dataclasses.replace(s6, model=model, channel=channel, x0=lambda rec: s6.x0(rec)[:4],
                               process_noise=noise, fem_options={})


def _suites(folder: Path) -> None:
    """The shipped suites plus fti without its biases and fti without its filters and latencies, in ``folder``."""
    import toolkit.sensors as ts

    for p in ts.SUITES_DIR.glob("*.toml"):
        (folder / p.name).write_text(p.read_text(encoding="utf-8"), encoding="utf-8")
    fti = (ts.SUITES_DIR / "fti.toml").read_text(encoding="utf-8")
    (folder / "fti_nobias.toml").write_text(re.sub(r"^bias = .*\n", "", fti, flags=re.M)
                                            .replace('name = "fti"', 'name = "fti_nobias"'), encoding="utf-8")
    (folder / "fti_nofilt.toml").write_text(re.sub(r"^(latency_s|antialias_hz) = .*\n", "", fti, flags=re.M)
                                            .replace('name = "fti"', 'name = "fti_nofilt"'), encoding="utf-8")
    for tag, key in (("nolat", "latency_s"), ("noaa", "antialias_hz")):  # one of the two taken out
        (folder / f"fti_{tag}.toml").write_text(re.sub(rf"^{key} = .*\n", "", fti, flags=re.M)
                                                .replace('name = "fti"', f'name = "fti_{tag}"'), encoding="utf-8")
    (folder / "fti_200.toml").write_text(fti.replace("rate_hz = 100.0", "rate_hz = 200.0")
                                         .replace('name = "fti"', 'name = "fti_200"'), encoding="utf-8")
    ts.SUITES_DIR = folder


def _fft_align(th: Any, delays: dict[str, float]) -> Any:
    """Advance each channel by its delay with a band-limited shift (FFT of the mirrored record)."""
    dt = float(th.time[1] - th.time[0])
    new = {}
    for n in th.names:
        if delays.get(n):
            x = np.asarray(th[n], float)
            ext = np.concatenate([x, x[::-1]])
            f = np.fft.rfftfreq(ext.size, dt)
            new[n] = np.fft.irfft(np.fft.rfft(ext) * np.exp(2j * np.pi * f * delays[n]), ext.size)[: x.size]
    return th.with_channels(new, {n: th.units[n] for n in new}).with_meta(time_aligned_s=dict(delays))


def _deconv_align(th: Any, chains: Any) -> Any:
    """The exact phase of each chain removed and the anti-alias filter's gain divided out of the filtered channels
    (``alignment.align(..., matched_gain=False)`` then 1/|B|): every channel then estimates the unfiltered signal at
    the grid instead of all carrying |B| (the shipped matched gain); at 30 Hz on a 100 Hz grid 1/|B| is at most 2.9
    (the Nyquist frequency)."""
    from toolkit.study import alignment as al

    out = al.align(th, chains, matched_gain=False)
    f = np.fft.rfftfreq(2 * th.n, al._step(th))
    new = {n: al._filtered(np.asarray(out[n], float), (1.0 / np.abs(al.butterworth_response(f, c.antialias_hz)))
                           .astype(complex))
           for n, c in chains.items() if isinstance(c, al.Acquisition) and c.antialias_hz and not c.hold_s
           and n in out}
    return out.with_channels(new, {n: out.units[n] for n in new})


def _latency_align(th: Any, chains: Any) -> Any:
    """The latencies (and holds) alone removed: the anti-alias filters are left in the data for ``filtered_structure``
    to model."""
    from toolkit.study import alignment as al

    lat = {n: al.Acquisition(latency_s=c.latency_s, hold_s=c.hold_s) if isinstance(c, al.Acquisition) else c
           for n, c in chains.items()}
    return al.align(th, {n: c for n, c in lat.items() if c}, matched_gain=False)


def filtered_structure(built: Any, suite: str) -> Any:
    """``built`` with the suite's 2nd-order Butterworth anti-alias filters in its measurement model (the prototype of
    the fix the bisection points to): per filtered output two states, ÿ + √2ωc·ẏ + ωc²·y = ωc²·g(x, u), and the
    output is y; for records aligned by ``_latency_align`` (the filters' phase and gain left in the data)."""
    from toolkit.estimation import pack, unpack
    from toolkit.study.stages import channel_delays

    m = built.model
    acq = channel_delays(suite)
    filt = [(j, 2.0 * math.pi * acq[n].antialias_hz) for j, n in enumerate(m.outputs)
            if n in acq and acq[n].antialias_hz]
    nx = len(m.states)
    names = tuple(f"{pre}_{m.outputs[j]}" for j, _ in filt for pre in ("yf", "ydf"))

    def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        xs = unpack(x)
        xb = pack(*xs[:nx])
        yb = unpack(m.g(t, xb, u, th))
        rates = list(unpack(m.f(t, xb, u, th)))
        for i, (j, wc) in enumerate(filt):
            y, yd = xs[nx + 2 * i], xs[nx + 2 * i + 1]
            rates += [yd, wc * wc * (yb[j] - y) - math.sqrt(2.0) * wc * yd]
        return pack(*rates)

    def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
        xs = unpack(x)
        yb = list(unpack(m.g(t, pack(*xs[:nx]), u, th)))
        for i, (j, _) in enumerate(filt):
            yb[j] = xs[nx + 2 * i]
        return pack(*yb)

    model = dataclasses.replace(m, name=m.name + "_aa", states=(*m.states, *names), f=f, g=g, linear=None)

    def x0(rec: Any) -> np.ndarray:
        xb = built.x0(rec)
        u0 = np.array([built.channel(rec, n)[0] for n in m.inputs])
        th = np.array([built.defaults.get(n, 0.0) for n in m.parameters])
        y0 = unpack(m.g(0.0, xb, u0, th))
        return np.concatenate([xb, *([y0[j], 0.0] for j, _ in filt)])

    noise = {**built.process_noise, **{n: {"start": 0.0, "free": False} for n in names}}
    return dataclasses.replace(built, model=model, x0=x0, process_noise=noise)


def run(design: str, variants: list[str], seeds: range, out: Path | None) -> list[dict[str, Any]]:
    from toolkit.design.compare import prepare
    from toolkit.design.plants import plant_from_mapping
    from toolkit.design.runner import run_seed
    from toolkit.design.study_compare import load_configs
    from toolkit.design.study_flight import comparison_priors, fly, identify
    from toolkit.paths import project_root
    from toolkit.study import stages

    cfg = load_configs(project_root() / "maneuvers" / "trainer.toml")[0]
    u = next(p for p in prepare(cfg)[1] if p.design.name == design).u
    calm: dict[str, Any] = {"turbulence": "none"} if os.environ.get("SYSID_BENCH_CALM") == "1" else {}
    if os.environ.get("SYSID_BENCH_SENSORS"):
        calm["sensors"] = os.environ["SYSID_BENCH_SENSORS"]
    method = os.environ.get("SYSID_BENCH_METHOD", "fem")
    all_inputs = os.environ.get("SYSID_BENCH_TRUE_INPUTS") == "1"
    true_surfaces = os.environ.get("SYSID_BENCH_TRUE_SURFACES") == "1" or all_inputs
    # with all_inputs also the measured inputs the longitudinal structures take besides the elevator (LON_GUST_INPUTS)
    true_inputs = ("de", "phi", "psi", "p", "r", "beta") if all_inputs else ("de",)
    plants = {v: plant_from_mapping({**cfg.plant, **PLANT[v], **calm}, cfg.dt) for v in variants}
    linear = stages.align
    rows = []
    for k in seeds:
        flights: dict[str, Any] = {}
        for v in variants:
            pl = plants[v]
            run_spec, ctx = pl._run_spec(u, (method,))
            c0 = time.process_time()
            fv = v if v in OWN_FLIGHT else "base"
            if fv not in flights:
                stages.align = {"fftalign": _fft_align, "deconv": _deconv_align,
                                "aamodel": _latency_align}.get(v, linear)  # type: ignore[assignment]
                flights[fv] = fly(run_spec, ctx, run_seed(cfg.seed, k), pl.settings)
                stages.align = linear
                if true_surfaces:
                    r0 = flights[fv]
                    new = {n: np.interp(r0.aligned.time, r0.true.time, r0.true[n]) for n in true_inputs
                           if n in r0.aligned.names}
                    flights[fv] = dataclasses.replace(r0, aligned=r0.aligned.with_channels(
                        new, {n: r0.aligned.units[n] for n in new}))
            if v == "linear":
                run_spec = dataclasses.replace(run_spec, estimation=dataclasses.replace(run_spec.estimation,
                                                                                        input_rule="linear"))
            rec, truth = flights[fv], pl.truth()
            if v == "priortruth":
                ctx = dataclasses.replace(ctx, prediction={**ctx.prediction, **{n: truth[n] for n in PRIMARY[4:]}})
            built = (oracle_structure(pl, tuple(rec.measured.names), ORACLES[v]) if v in ORACLES
                     else pl._structure(rec.measured.names))
            if v == "aamodel":
                built = filtered_structure(built, pl._ctx()[0].sensor_suite)
            structure = comparison_priors(built, ctx.prediction, truth, pl.prior_source,
                                          run_seed(cfg.seed, k))
            r = identify(run_spec, ctx, rec, (method,), structure, None, pl.estimation, truth)[method]
            row = {"seed": k, "variant": v, "cpu_s": time.process_time() - c0, "truth": truth}
            keep(rows, row, r, out)
            print(f"   run {k} {v}: CPU {row['cpu_s']:.2f} s (load {os.getloadavg()[0]:.1f})", flush=True)
    return rows


def keep(rows: list[dict[str, Any]], row: dict[str, Any], r: Any, out: Path | None) -> None:
    """``row`` with the estimate ``r`` (values, σ, converged; an error string leaves them out) appended to ``rows``
    and, with ``out``, to that JSON-lines file."""
    if not isinstance(r, str):
        row.update(values=dict(zip(r.names, map(float, r.values), strict=True)),
                   std=dict(zip(r.names, map(float, r.std), strict=True)), converged=bool(r.converged))
    rows.append(row)
    if out:
        with out.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(row) + "\n")


def summary(rows: list[dict[str, Any]], names: tuple[str, ...] = PRIMARY) -> None:
    by: dict[str, dict[int, dict]] = {}
    for r in rows:
        if "values" in r:
            by.setdefault(r["variant"], {})[r["seed"]] = r
    base = by.get("base", {})
    for v, runs in by.items():
        tr = next(iter(runs.values()))["truth"]
        cells = []
        for p in names:
            x = np.array([r["values"][p] for r in runs.values()])
            sd = np.array([r["std"][p] for r in runs.values()])
            s = x.std(ddof=1)
            cell = (f"{p} {(x.mean() - tr[p]) / s:+.2f} ({100 * (x.mean() - tr[p]) / abs(tr[p]):+.2f} %), "
                    f"{s / sd.mean():.2f}, {np.mean(np.abs(x - tr[p]) <= 2 * sd):.2f}")
            common = [k for k in runs if k in base]
            if v != "base" and len(common) > 1:
                sb = np.std([base[k]["values"][p] for k in common], ddof=1)
                d = np.array([runs[k]["values"][p] - base[k]["values"][p] for k in common]) / sb
                cell += f"; shift {d.mean():+.2f} ± {d.std(ddof=1) / math.sqrt(d.size):.2f}"
            cells.append(cell)
        conv = sum(r["converged"] for r in runs.values())
        print(f"{v} ({len(runs)} runs, {conv} converged): bias/σ_emp (% of truth), σ_emp/CRB, coverage")
        print("   " + "\n   ".join(cells))


def main() -> None:
    variants = os.environ.get("SYSID_BENCH_VARIANTS", "base,draw").split(",")
    bad = [v for v in variants if v not in PLANT]
    if bad:
        raise SystemExit(f"unknown variant(s) {bad}: {', '.join(PLANT)}")
    out = os.environ.get("SYSID_BENCH_OUT")
    seeds = range(int(os.environ.get("S0", "0")), int(os.environ.get("S1", "40")))
    with tempfile.TemporaryDirectory(prefix="sysid-suites-") as tmp:
        _suites(Path(tmp))
        rows = run(os.environ.get("SYSID_BENCH_DESIGN", "spec"), ["base", *[v for v in variants if v != "base"]],
                   seeds, Path(out) if out else None)
    summary(rows)


if __name__ == "__main__":
    main()
