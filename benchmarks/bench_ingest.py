"""Acceptance 4 (issue 7): ingesting a 30-minute log at realistic ArduPlane rates takes under 30 s.

The log is a synthetic record exported by toolkit.io (IMU 50 Hz, ATT/RCOU/RCIN/AETR/CTUN/XKF1/XKF2 25 Hz,
ARSP/BARO/AOA 10 Hz, GPS 5 Hz; about 20 MB, 0.47 M records). The figures: export time, read time,
full ingest (read + decode + resample + surfaces through servos.toml), segment listing, and the ratio to the
30 s target. A second run with IMU at 400 Hz (ATTITUDE_FAST/IMU_FAST-style high-rate logging) shows the
scaling. For comparison, pymavlink's message-by-message recv_match over the needed types is timed on a
1/10 slice (and extrapolated). Last, a 30-minute tlog at 10 Hz telemetry rates.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

TARGET_S = 30.0
DURATION_S = 1800.0


def _one(rates: dict[str, float] | None, label: str, tmp: Path) -> None:
    from toolkit.io import export_record, find_segments, ingest, read_log
    from toolkit.io.demo import synthetic_record

    imu_rate = (rates or {}).get("IMU", 50.0)
    rec = synthetic_record(duration_s=DURATION_S, rate_hz=max(50.0, imu_rate), seed=0)
    path = tmp / f"bench_{label}.bin"
    t = time.perf_counter()
    export_record(rec, "dataflash", path, rates=rates)
    t_export = time.perf_counter() - t
    size = path.stat().st_size
    t = time.perf_counter()
    log = read_log(path)
    t_read = time.perf_counter() - t
    n_records = sum(log.counts.values())
    t = time.perf_counter()
    th = ingest(path, "trainer")
    t_ingest = time.perf_counter() - t
    t = time.perf_counter()
    segs = find_segments(log)
    t_seg = time.perf_counter() - t
    print(f"   {label}: {DURATION_S / 60:.0f} min log, {size / 1e6:.1f} MB, {n_records} records "
          f"(IMU {log.streams['IMU[0]'].rate_hz:.0f} Hz)")
    print(f"     export {t_export:.2f} s | read+decode {t_read:.2f} s | ingest (read, resample, servos) "
          f"{t_ingest:.2f} s -> {th.n} x {len(th.names)} | segments {t_seg:.2f} s ({len(segs)} found)")
    print(f"     ingest / target = {t_ingest / TARGET_S:.3f} ({'PASS' if t_ingest < TARGET_S else 'FAIL'} "
          f"< {TARGET_S:g} s); {n_records / t_ingest / 1e3:.0f} k records/s")


def _pymavlink_reference(tmp: Path) -> None:
    from pymavlink import DFReader

    from toolkit.io import export_record
    from toolkit.io.demo import synthetic_record

    path = tmp / "slice.bin"
    export_record(synthetic_record(duration_s=DURATION_S / 10, seed=0), "dataflash", path)
    t = time.perf_counter()
    r = DFReader.DFReader_binary(str(path), zero_time_base=True)
    n = 0
    while r.recv_match(type=["IMU", "ATT", "RCOU", "ARSP", "BARO", "XKF1", "XKF2", "CTUN"]) is not None:
        n += 1
    dt = time.perf_counter() - t
    print(f"   reference: pymavlink recv_match over the 8 needed types, 3-min slice: {n} messages in {dt:.2f} s "
          f"-> about {dt * 10:.0f} s for 30 min (our vectorised decode avoids this)")


def _tlog(tmp: Path) -> None:
    """A 30-minute telemetry log at 10 Hz streams: pymavlink parses every frame (CRC-checked), so it is slower."""
    from toolkit.io import export_record, ingest
    from toolkit.io.demo import synthetic_record

    rec = synthetic_record(duration_s=DURATION_S, rate_hz=50.0, seed=0)
    path = tmp / "bench.tlog"
    t = time.perf_counter()
    export_record(rec, "tlog", path)
    t_export = time.perf_counter() - t
    t = time.perf_counter()
    th = ingest(path, "trainer")
    t_ingest = time.perf_counter() - t
    print(f"   tlog: {DURATION_S / 60:.0f} min, {path.stat().st_size / 1e6:.1f} MB | export {t_export:.2f} s | "
          f"ingest {t_ingest:.2f} s -> {th.n} x {len(th.names)} | ingest / target = {t_ingest / TARGET_S:.3f}")


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        _one(None, "default rates", tmp)
        _one({"IMU": 400.0, "ATT": 400.0}, "IMU+ATT 400 Hz", tmp)
        _pymavlink_reference(tmp)
        _tlog(tmp)


# Log set-ups of the FEM round trip (docs/logs.md, "Logging rates, PWM inputs and the estimator"); not part of
# `make bench` (minutes): `python -m benchmarks.bench_ingest --fem SEED SETUP [SOURCE]`.
_MESSAGES = ("IMU", "ATT", "RCOU", "RCIN", "AETR", "CTUN", "XKF1", "XKF2", "ARSP", "BARO", "AOA", "GPS")
FEM_SETUPS: dict[str, dict[str, float] | None] = {
    "all100": dict.fromkeys(_MESSAGES, 100.0),  # what tests/recovery/test_io_fem_roundtrip.py asserts
    "loop100": {"IMU": 100.0, "ATT": 100.0, "XKF1": 100.0, "XKF2": 100.0, "RCOU": 100.0, "AETR": 100.0},
    "loop100arsp": {"IMU": 100.0, "ATT": 100.0, "XKF1": 100.0, "XKF2": 100.0, "RCOU": 100.0, "AETR": 100.0,
                    "ARSP": 100.0},
    "in25": {**dict.fromkeys(_MESSAGES, 100.0), "RCOU": 25.0, "RCIN": 25.0, "AETR": 25.0, "CTUN": 25.0},
    "default": None,  # toolkit.io.dfwrite.RATES_HZ: ArduPlane's default logging
}


def fem_agreement(seed: int, setup: str, source: str = "aetr", tolerance: float | None = None,
                  max_iterations: int | None = None) -> dict[str, dict]:
    """Trainer study (maneuvers/trainer.toml) flown with ``seed``; filter error on the direct records and on the
    records exported with the ``setup`` rates and ingested (surfaces from ``source``) on the 100 Hz grid. Where
    a slow message ends the ingested grid early, the direct record is cut to the same span. Per model: largest
    |Δθ|/σ, the parameters above 0.2σ and both stop reasons. ``tolerance``/``max_iterations`` override the
    spec's [estimation] stopping rule (to tell the optimiser's stopping point from the log path)."""
    import dataclasses

    import numpy as np

    from toolkit.io import export_record, ingest
    from toolkit.study import stages
    from toolkit.study.experiment import fly, identify, prepare
    from toolkit.study.spec import load_study_spec

    spec = load_study_spec(Path(__file__).resolve().parents[1] / "maneuvers" / "trainer.toml")
    spec = dataclasses.replace(spec, models=tuple(dataclasses.replace(m, methods=("fem",)) for m in spec.models))
    est = spec.estimation
    spec = dataclasses.replace(spec, estimation=dataclasses.replace(
        est, tolerance=tolerance or est.tolerance, max_iterations=max_iterations or est.max_iterations))
    ctx = prepare(spec)
    records = fly(spec, ctx, seed)
    delays = stages.channel_delays(spec.sensor_suite)
    logged = {}
    with tempfile.TemporaryDirectory() as d:
        for name in sorted({n for m in spec.models for n in m.maneuvers}):
            rec = records[name]
            path = export_record(rec.measured, "dataflash", Path(d) / f"{name}.bin", rates=FEM_SETUPS[setup])
            m = ingest(path, "trainer", input_source=source, rate_hz=1.0 / rec.measured.dt)
            m = m.select(rec.measured.names).with_meta(**rec.measured.meta)
            logged[name] = dataclasses.replace(rec, measured=m, aligned=stages.align(m, delays))
            if m.n < rec.measured.n:
                a, b = float(m.time[0]) - 1e-9, float(m.time[-1]) + 1e-9
                records[name] = dataclasses.replace(rec, measured=rec.measured.window(a, b),
                                                    aligned=rec.aligned.window(a, b))
    with np.errstate(all="ignore"):
        direct = identify(spec, ctx, records).results
        via = identify(spec, ctx, {**records, **logged}).results
    out = {}
    for (model, _), a in direct.items():
        b = via[(model, "fem")]
        free = np.flatnonzero(a.free)
        z = {a.names[i]: float((b.values[i] - a.values[i]) / a.std[i]) for i in free}
        worst = max(z, key=lambda k: abs(z[k]))
        out[model] = {"max": (worst, round(z[worst], 3)), "above_0.2": {k: round(v, 2) for k, v in z.items()
                                                                         if abs(v) > 0.2},
                      "stop": (a.stop_reason, a.iterations, b.stop_reason, b.iterations)}
    return out


def fem_sensitivity(seed: int, amp_deg: float = 0.005, model: str = "longitudinal") -> dict[str, float]:
    """|Δθ|/σ of the filter error when the direct records' φ θ α β get uniform ±``amp_deg`` noise (seeded; no log
    involved): how far the estimator moves under a perturbation the size of the log's attitude quantization."""
    import dataclasses

    import numpy as np

    from toolkit.study import stages
    from toolkit.study.experiment import fly, identify, prepare
    from toolkit.study.spec import load_study_spec
    from toolkit.units import DEG

    spec = load_study_spec(Path(__file__).resolve().parents[1] / "maneuvers" / "trainer.toml")
    spec = dataclasses.replace(spec, models=tuple(dataclasses.replace(m, methods=("fem",))
                                                  for m in spec.models if m.name == model))
    ctx = prepare(spec)
    records = fly(spec, ctx, seed)
    delays = stages.channel_delays(spec.sensor_suite)
    rng = np.random.default_rng(99)
    pert = {}
    for name, rec in records.items():
        m = rec.measured
        new = {c: m[c] + rng.uniform(-amp_deg, amp_deg, m.n) * DEG for c in ("phi", "theta", "alpha", "beta")
               if c in m}
        m = m.with_channels(new, {c: m.units[c] for c in new})
        pert[name] = dataclasses.replace(rec, measured=m, aligned=stages.align(m, delays))
    with np.errstate(all="ignore"):
        a = identify(spec, ctx, records).results[(model, "fem")]
        b = identify(spec, ctx, pert).results[(model, "fem")]
    free = np.flatnonzero(a.free)
    z = {a.names[i]: round(float((b.values[i] - a.values[i]) / a.std[i]), 3) for i in free}
    return dict(sorted(z.items(), key=lambda kv: -abs(kv[1])))


if __name__ == "__main__":
    import sys

    if len(sys.argv) > 1 and sys.argv[1] == "--sensitivity":  # --sensitivity SEED [AMP_DEG [MODEL]]
        print(fem_sensitivity(int(sys.argv[2]), *(float(a) for a in sys.argv[3:4]), *sys.argv[4:5]))
        raise SystemExit(0)

    if len(sys.argv) > 1 and sys.argv[1] == "--fem":  # --fem SEED SETUP [SOURCE [TOLERANCE MAX_ITERATIONS]]
        extra = (float(sys.argv[5]), int(sys.argv[6])) if len(sys.argv) > 6 else ()
        for model, row in fem_agreement(int(sys.argv[2]), sys.argv[3], *sys.argv[4:5], *extra).items():
            print(model, row)
    else:
        main()
