"""Issue 19, acceptance 1 and 4 (longitudinal): the c172p's elevator maneuvers at the shipped 2°, calm air, the
study's seed and fti sensors. The model-structure check of the shipped spec (lon_nonlinear against lon_slipstream
lon_power and the gust-state lon_gust, lon_gust_power) picks lon_power by BIC alone, and under it the filter error's
primaries are within 3σ of the truth; under lon_nonlinear they lie farther from it (the structure problem the report
names): beyond 3σ before session 14, 1.7σ at worst since the cubic input rule and the exact-phase alignment (lon_power
0.6σ), so the BIC, not a 3σ miss, is what tells the structures apart.
The gust structures, which turbulence needs (test_study_c172p_turbulence.py), do not win in calm air. About 60 s:
five filter errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from toolkit.study import experiment
from toolkit.study.amplitude import fly_model
from toolkit.study.spec import validate_text

pytestmark = pytest.mark.jsbsim
ROOT = Path(__file__).resolve().parents[2]
ACCEPT_SIGMA = 3.0  # the study's acceptance: every primary within 3σ of the truth


def test_structure_check_picks_the_power_effects_on_the_c172p() -> None:
    path = ROOT / "maneuvers" / "c172p.toml"
    text = path.read_text(encoding="utf-8").replace('[turbulence]\nlevel = "light"', '[turbulence]\nlevel = "none"')
    spec = validate_text(text, path)
    lon = next(m for m in spec.models if m.name == "longitudinal")
    assert lon.structure == "lon_nonlinear"
    assert lon.candidates == ("lon_slipstream", "lon_power", "lon_gust", "lon_gust_power",
                              "lon_gust6_power")
    # the gust-state candidates (turbulence: test_study_c172p_turbulence.py) are left out of this calm-air check
    ctx = experiment.prepare(spec)
    records = fly_model(spec, ctx, lon.maneuvers)
    check = experiment.check_structures(spec, ctx, records, lon, (lon.structure, *lon.candidates[:2]))
    assert check.winner == "lon_power", check.evidence()
    sigmas = {}
    for c in check.candidates:
        if c.structure.startswith("lon_gust"):  # gust states in calm air: refused or beaten, never the winner
            continue
        res = c.result
        assert res is not None and c.converged, c.note
        sigmas[c.structure] = {n: (res.value(n) - ctx.truth[n]) / res.std[res.names.index(n)] for n in lon.primary}
    assert all(abs(s) <= ACCEPT_SIGMA for s in sigmas["lon_power"].values()), sigmas
    worst = {k: max(abs(s) for s in v.values()) for k, v in sigmas.items()}
    assert worst["lon_nonlinear"] > worst["lon_power"], sigmas
    problem = check.problem()
    assert "cannot represent" in problem and "slipstream" in problem and "T·zT" in problem
