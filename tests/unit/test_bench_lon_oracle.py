"""The oracle of ``benchmarks.bench_compare_lon_bias`` (brief G, session 14): ``lon_gust`` with JSBSim's own gust
record as known inputs. Its open-loop outputs at the simulator truth, fed the true inputs, follow the true record
(the bench's bisection rests on that); without the gusts they do not."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_oracle_reproduces_the_true_record() -> None:
    pytest.importorskip("jsbsim")
    from benchmarks.bench_compare_lon_bias import ORACLE_GUSTS, oracle_structure
    from toolkit.design.plants import plant_from_mapping
    from toolkit.estimation.simulate import simulate_outputs

    given = {"type": "study", "spec": str(ROOT / "maneuvers" / "trainer.toml"), "model": "longitudinal",
             "structure": "lon_gust", "other_axes": "wings_level",
             "turbulence": "light", "sensors": "fti_white", "integration_hz": 1000.0}
    plant = plant_from_mapping(given, 0.01)
    n = 1201
    u = np.zeros((n, len(plant.input_names)))
    u[100:150, 0], u[150:200, 0] = 0.03, -0.03
    rec = plant._fly(u, np.random.SeedSequence(3))
    tr, t = rec.true, rec.aligned.time
    true_ch = {c: np.interp(t, tr.time, tr[c]) for c in rec.aligned.names if c in tr.names}
    rec = dataclasses.replace(rec, aligned=rec.aligned.with_channels(true_ch, {c: rec.aligned.units[c]
                                                                                for c in true_ch}))
    errors = {}
    for known in ("all", "none"):
        st = oracle_structure(plant, tuple(rec.measured.names), known)
        m = st.model
        assert m.states == ("u", "w", "theta", "q") and m.inputs[-6:] == ORACLE_GUSTS
        values = {**dict(st.defaults), **plant.truth()}
        theta = np.array([values.get(p, 0.0) for p in m.parameters])[None]
        U = np.column_stack([st.channel(rec, c) for c in m.inputs])
        y = simulate_outputs(m, t, U, st.x0(rec), theta)[0]
        errors[known] = {c: float(np.sqrt(np.mean((y[:, j] - true_ch[c]) ** 2)) / np.std(true_ch[c]))
                         for j, c in enumerate(m.outputs) if c in ("alpha", "q", "az")}
    for c, e in errors["all"].items():
        assert e < 0.05, (c, errors)
        assert e < 0.2 * errors["none"][c], (c, errors)


def test_filtered_structure_delays_a_ramp_by_the_butterworth_delay() -> None:
    """The anti-alias prototype: the filtered output of a ramp lags by √2/(2π·fc), the unfiltered one not."""
    from benchmarks.bench_compare_lon_bias import filtered_structure
    from toolkit.estimation import Model, pack, unpack
    from toolkit.estimation.simulate import simulate_outputs
    from toolkit.study.alignment import butterworth_delay_s
    from toolkit.study.registry import Structure
    from toolkit.study.stages import channel_delays

    model = Model(name="ramp", states=("x",), inputs=("u",), outputs=("q", "theta"), parameters=("k",),
                  f=lambda t, x, u, th: pack(unpack(th)[0] * unpack(u)[0]),
                  g=lambda t, x, u, th: pack(unpack(x)[0], unpack(x)[0]))
    built = Structure(model, lambda rec, n: np.ones(3), lambda rec: np.zeros(1), {"x": {"start": 0.0}}, {"k": 1.0})
    st = filtered_structure(built, "fti")
    assert st.model.states == ("x", "yf_q", "ydf_q") and "yf_q" in st.process_noise
    t = np.arange(0.0, 0.2, 0.001)
    y = simulate_outputs(st.model, t, np.ones((t.size, 1)), st.x0(None), np.array([[1.0]]))[0]
    lag = t[-1] - y[-1, 0]
    assert abs(lag - butterworth_delay_s(channel_delays("fti")["q"].antialias_hz)) < 1e-4
    assert abs(y[-1, 1] - t[-1]) < 1e-9
