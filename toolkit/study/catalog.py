"""The registry with the built-in structures in it: what the spec validator and the experiment import.

Importing this module registers ``lon_nonlinear``, ``lon_gust``, ``lon_slipstream``, ``lon_power``, ``lon_drag``,
``lon_gust_power``, ``lon_gust6_power``, ``lon_gust6_power_beta``, ``lat_linear``, ``lat_gust``, ``lat_gust_ned`` and
``lat_gust_slipstream``
(``toolkit.study.structures``, ``toolkit.study.lon_gust``, ``toolkit.study.lon_power``, ``toolkit.study.lat_gust``);
a user's own structure is added with ``toolkit.study.registry.register`` (docs/study.md, "Adding a model structure").
"""

from __future__ import annotations

from typing import Any

from toolkit.study import registry
from toolkit.study.engine import EngineSetting, with_engine
from toolkit.study.lat_gust import LatGustNed, LatGustSlipstream
from toolkit.study.lon_gust import LonGust
from toolkit.study.lon_power import (
    LonDrag,
    LonGust6Power,
    LonGust6PowerBeta,
    LonGustPower,
    LonPower,
    LonSlipstream,
)
from toolkit.study.registry import Structure, names, register, structure_class
from toolkit.study.scenario import Scenario
from toolkit.study.structures import LatGust, LatLinear, LonNonlinear

BUILT_IN = (LonNonlinear, LonGust, LatLinear, LatGust, LonSlipstream, LonPower, LonGustPower, LatGustNed,
            LatGustSlipstream, LonGust6Power, LonDrag, LonGust6PowerBeta)
for _cls in BUILT_IN:
    register(_cls)


def build(name: str, trim: Any, scenario: Scenario, measured: tuple[str, ...] = ()) -> Structure:
    """The registered structure ``name`` for the trim and scenario, with the engine model in place of its thrust
    input when the spec's [thrust] and the suite ask for it (``toolkit.study.engine``)."""
    built = registry.build(name, trim, scenario, measured)
    return with_engine(built, trim, EngineSetting.of(scenario.thrust), scenario.sensor_suite)


__all__ = ["BUILT_IN", "build", "names", "register", "structure_class"]
