"""Acceptance 4 of issue 18: a model structure defined only here, registered through the public API
(``toolkit.study.registry``), named by a study spec in a temporary folder: the whole study runs and scores it.
Nothing in ``toolkit/`` knows this structure. Kept short: one 3-2-1-1 of 9 s, output error only, 8 iterations.

The structure is the textbook linear short-period approximation in body-axis plunge velocity w = V0·α and pitch
rate q (Jategaonkar 2015, Eq. 5.80 form; Etkin & Reid 1996, Sect. 6.3): ẇ = Zw·w + V0·q + Zδe·δe,
q̇ = Mw·w + Mq·q + Mδe·δe, outputs α = w/V0 and q, perturbations from the trim.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from toolkit.estimation import Model, pack, unpack
from toolkit.pipeline import run_study
from toolkit.study.blocks import pick
from toolkit.study.registry import ModelStructure, Structure, names, register, unregister
from toolkit.study.spec import load_study_spec

NAME = "test_short_period"
# Generic start values of a small aircraft's short period at 18 m/s [1/s, 1/(m s), 1/s, 1/s², m/s² per rad]
START = {"Zw": -8.0, "Zde": -5.0, "Mw": -3.0, "Mq": -8.0, "Mde": -80.0}


class ShortPeriod(ModelStructure):
    """Linear short period in (w, q) about the trim (module docstring)."""

    name = NAME
    axis = "longitudinal"
    surfaces = ("elevator",)
    derivatives = ("Zw", "Zde", "Mw", "Mq", "Mde")

    def build(self) -> Structure:
        V0, alpha0 = self.trim.state["V"], self.trim.state["alpha"]
        de0 = self.trim.controls.get("de", 0.0)

        def f(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            w, q = unpack(x)
            (de,) = unpack(u)
            Zw, Zde, Mw, Mq, Mde = unpack(th)
            return pack(Zw * w + V0 * q + Zde * de, Mw * w + Mq * q + Mde * de)

        def g(t: Any, x: np.ndarray, u: np.ndarray, th: np.ndarray) -> np.ndarray:
            w, q = unpack(x)
            return pack(w / V0, q)

        model = Model(name=f"{self.scenario.aircraft}_sp", states=("w", "q"), inputs=("de",), outputs=("alpha", "q"),
                      parameters=self.parameters(), f=f, g=g, constants={"V0": V0},
                      description="linear short period (test structure)")
        trims = {"alpha": alpha0, "de": de0}

        def channel(rec: Any, name: str) -> np.ndarray:
            return pick(rec, name) - trims.get(name, 0.0)

        def x0(rec: Any) -> np.ndarray:
            return np.zeros(2)

        return Structure(model, channel, x0, {}, START)


SPEC = """
[study]
aircraft = "trainer"

[[conditions]]
name = "cruise"
airspeed_mps = 17.9
altitude_m = 100.0

[sensors]
suite = "fti"
rate_hz = 100.0

[turbulence]
level = "none"

[[maneuvers]]
name = "elevator_3211"
surface = "elevator"
design = "3211"
amplitude_deg = 2.0
quiet_before_s = 1.0
free_response_s = 2.0

[[models]]
name = "short_period"
structure = "test_short_period"
maneuvers = ["elevator_3211"]
methods = ["oem"]
primary = ["Mq", "Mde"]

[estimation]
max_iterations = 8
start = "prediction"

[seeds]
master = 18

[briefing]
airspeed_min_mps = 12.0
airspeed_max_mps = 25.0
altitude_floor_m = 30.0
altitude_ceiling_m = 120.0
"""


@pytest.fixture
def registered() -> Any:
    register(ShortPeriod)
    yield ShortPeriod
    unregister(NAME)


def test_unregistered_structure_is_a_spec_error(tmp_path: Path) -> None:
    from toolkit.errors import SpecError

    assert NAME not in names()
    (tmp_path / "sp.toml").write_text(SPEC)
    with pytest.raises(SpecError, match=r"'models\[0\]\.structure' = 'test_short_period' is not allowed"):
        load_study_spec(tmp_path / "sp.toml")


@pytest.mark.jsbsim
def test_a_registered_test_structure_is_run_and_scored_by_the_study(tmp_path: Path, registered: Any) -> None:
    (tmp_path / "sp.toml").write_text(SPEC)
    spec = load_study_spec(tmp_path / "sp.toml")
    run = run_study(spec, out_root=tmp_path / "reports", run_id="custom", progress=None)
    (card,) = run.report.scorecards
    assert card.model == "short_period" and (run.run_dir / "estimates.json").is_file()
    rows = {r.name: r for r in card.rows}
    assert set(rows) == set(ShortPeriod.derivatives)
    # scored against the simulator truth: every derivative the truth knows has a truth value and an error in σ
    for name in ("Mq", "Mde", "Mw", "Zw"):
        assert rows[name].truth is not None and np.isfinite(rows[name].error_sigma or np.nan), name
    assert tuple(r.name for r in card.primary) == ("Mq", "Mde")
