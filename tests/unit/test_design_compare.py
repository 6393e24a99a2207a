"""Input-design comparison on the numpy short-period plant: CRB table, normalizations, Monte Carlo path."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.design.compare import compare, config_from_mapping, prepare
from toolkit.inputs import metrics

# input_design.md §4 "The ranking flips with the normalisation" [computed, not published — a regression oracle]:
# book short-period example, outputs α, q with noise 0.1° and 0.2°/s, 50 Hz, 20 s, 2° peak elevator, inputs from
# t = 1 s. Relative CRB of Mq in %. The note rounds to 0.01 % and our step widths are rounded to whole 0.02 s
# samples (≤ 1 % in Δt), so agreement within 0.04 percentage points is expected.
NOTE_MQ = {  # design: (equal peak input, equal peak Δα = 2°)
    "doublet": (2.06, 1.87), "3211": (1.33, 1.47), "schroeder": (1.86, 1.31),
}
NOTE_TOL = 0.04

BASE = {
    "plant": {"type": "linear_short_period", "sensor_std_deg": [0.1, 0.2]},
    "designs": [{"name": "doublet", "kind": "doublet"}, {"name": "3211", "kind": "3211"},
                {"name": "schroeder", "kind": "schroeder", "band_hz": [0.1, 1.5], "duration_s": 10.0,
                 "harmonics": {"de": list(range(1, 16))}, "quiet_before_s": 1.0}],
    "record_s": 20.0, "reference_peak_deg": 2.0, "reference_output_peak_deg": 2.0, "dt_s": 0.02,
    "primary": ["Malpha", "Mq", "Mde"],
}


def _mq(res: dict) -> dict[str, float]:
    return {d["name"]: 100 * d["parameters"]["Mq"]["crb"] / 2.04 for d in res["designs"]}


def test_crb_table_reproduces_the_note_and_the_ranking_flips() -> None:
    peak_in = compare(config_from_mapping({**BASE, "normalization": "equal_peak_input"}), progress=False)
    peak_out = compare(config_from_mapping({**BASE, "normalization": "equal_peak_output"}), progress=False)
    for name, (a, b) in NOTE_MQ.items():
        assert _mq(peak_in)[name] == pytest.approx(a, abs=NOTE_TOL), name
        assert _mq(peak_out)[name] == pytest.approx(b, abs=NOTE_TOL), name
    assert peak_in["ranking"][0] == "3211"  # square waves carry the most energy per unit peak
    assert peak_out["ranking"][0] == "schroeder"  # multisines win at equal output excursion
    assert peak_in["normalization"] == "equal_peak_input" and peak_in["runs"] == 0
    d = peak_in["designs"][0]
    assert set(d) >= {"name", "kind", "energy", "peak", "rpf", "parameters"}
    assert set(d["parameters"]["Mq"]) >= {"truth", "crb", "mean", "bias", "std", "rmse"}


def test_normalizations_equalise_what_they_say() -> None:
    for norm in ("equal_peak_input", "equal_energy", "equal_peak_output"):
        cfg = config_from_mapping({**BASE, "normalization": norm})
        _, prepared = prepare(cfg)
        peaks = [metrics.peak(p.u) for p in prepared]
        energies = [metrics.energy(p.u, cfg.dt) for p in prepared]
        outs = [p.output_peak for p in prepared]
        check = {"equal_peak_input": peaks, "equal_energy": energies, "equal_peak_output": outs}[norm]
        assert np.allclose(check, check[0], rtol=1e-9), norm
    res = compare(config_from_mapping({**BASE, "normalization": "equal_energy"}), progress=False)
    mq = _mq(res)
    assert abs(mq["doublet"] / mq["3211"] - 1) < 0.06  # note: well-tuned designs within about ±6 %


SMALL_MC = {
    "plant": {"type": "linear_short_period", "turbulence_std_deg": [0.2, 0.4]},
    "designs": [{"name": "doublet", "kind": "doublet"}, {"name": "3211", "kind": "3211"}],
    "record_s": 12.0, "reference_peak_deg": 3.0, "primary": ["Malpha", "Mq", "Mde"], "runs": 2, "seed": 3,
}


def test_monte_carlo_path_is_deterministic_across_workers(tmp_path) -> None:
    cfg = config_from_mapping(SMALL_MC)
    serial = compare(cfg, tmp_path / "serial", workers=0, progress=False)
    pooled = compare(cfg, tmp_path / "pooled", workers=2, progress=False)
    for a, b in zip(serial["designs"], pooled["designs"], strict=True):
        assert a["parameters"] == b["parameters"]
    p = serial["designs"][1]["parameters"]["Mq"]
    for key in ("mean", "bias", "std", "rmse"):
        assert np.isfinite(p[key])
    assert p["fem"]["runs_used"] == 2 and p["oem"]["runs_used"] == 2
    assert p["bias"] == pytest.approx(p["mean"] - p["truth"])
    assert p["rmse"] ** 2 == pytest.approx(p["bias"] ** 2 + p["std"] ** 2 * (2 - 1) / 2)
    assert serial["ranking"] and serial["monte_carlo"]["computed"] == 4
    # the output says which estimator produced the numbers (the linear FE for the linear plant)
    assert serial["monte_carlo"]["estimators"] == {"fem": ["fem-linear"], "oem": ["oem"]}
    more = compare(cfg.with_(runs=3, workers=1), tmp_path / "serial", progress=False)  # extend the study
    assert more["monte_carlo"]["skipped"] == 4 and more["monte_carlo"]["computed"] == 2


def test_monte_carlo_comparison_on_a_local_dask_cluster(tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    cfg = config_from_mapping(SMALL_MC)
    local = compare(cfg, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=40) as cluster:
        dask = compare(cfg, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert dask["monte_carlo"]["workers"] == cluster.scheduler_address
    for a, b in zip(local["designs"], dask["designs"], strict=True):
        assert a["parameters"] == b["parameters"]
    assert local["ranking"] == dask["ranking"]


def test_bad_comparison_tables_name_the_key() -> None:
    from toolkit.errors import InputError

    with pytest.raises(InputError, match="normalisation"):
        config_from_mapping({**BASE, "normalisation": "equal_energy"})
    with pytest.raises(InputError, match="equal_power"):
        config_from_mapping({**BASE, "normalization": "equal_power"})
    with pytest.raises(InputError, match="omega"):
        prepare(config_from_mapping({**BASE, "designs": [{"name": "d", "kind": "doublet", "omega": 3.0}]}))
    with pytest.raises(InputError, match="record_s"):
        prepare(config_from_mapping({**BASE, "record_s": 5.0}))
    with pytest.raises(InputError, match="Cmq"):
        compare(config_from_mapping({**BASE, "primary": ["Cmq"]}), progress=False)


def test_a_runs_parameters_carry_the_plants_prior_source() -> None:
    """A finished run is reused only under the same a priori treatment (and the same files)."""
    from types import SimpleNamespace

    from toolkit.design.compare import _run_extra
    from toolkit.manifest import source_fingerprint

    plant = SimpleNamespace(content_digest=lambda: "abc", prior_source="truth")
    code = {"code_sha256": source_fingerprint()}  # and the same toolkit code (test_design_runner)
    assert _run_extra(plant) == {"content_sha256": "abc", "priors": "truth", **code}  # type: ignore[arg-type]
    assert _run_extra(SimpleNamespace()) == code  # type: ignore[arg-type]
