"""The resolved scenario of a study condition: what the simulation stage and the model structures both read.

Built once from the spec (``StudySpec.scenario``): the aircraft, the one gust height, the turbulence resolved to one
wind speed at 20 ft, the sensor suite and its noise σ per channel. The structures never read the spec itself.

Gust height: the condition's altitude above sea level, the height JSBSim's Milspec turbulence takes
(../shared/notes/jsbsim.md: FGWinds uses the height ASL, not AGL). Turbulence: calm air exactly when the wind
speed at 20 ft is 0 (level "none", or an explicit ``windspeed_20ft_mps = 0``); a level "none" with a non-zero wind
speed is a spec error (``toolkit.study.spec``), so the simulator and the structures cannot read it two ways. Above
1000 ft JSBSim also reads the level's probability-of-exceedance curve (``severity_index``, ``milspec.SEVERITY_INDEX``),
which the simulation stage hands it with the wind speed (``stages.turbulence_of``).

Flow angles (issue 20): a vane measures the aerodynamic α, β (of the air-relative velocity); a data system without
vanes logs the flow angles of the inertial velocity less a wind estimate that does not follow the gusts (ArduPilot's
AOA/SSA; the sensor sources ``alpha_inertial``, ``beta_inertial`` of ``toolkit.sensors``). ``inertial_angles`` names
the channels the suite measures that way; the gust structures output the angle the channel measures (in calm air
the two are one).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from toolkit import milspec

# The derived sensor sources that are a flow angle of the inertial velocity (``toolkit.sensors.DERIVED``), by channel.
INERTIAL_SOURCES = {"alpha": "alpha_inertial", "beta": "beta_inertial"}


@dataclass(frozen=True)
class Turbulence:
    """JSBSim-Milspec turbulence of a study: the spec's level and the wind speed at 20 ft it resolves to."""

    level: str  # "none" | "light" | "moderate" | "severe"
    w20_mps: float  # the level's W20 or the spec's override; 0: calm air
    override: bool = False  # the spec gave windspeed_20ft_mps

    @property
    def calm(self) -> bool:
        return self.w20_mps == 0.0

    @property
    def severity_index(self) -> int:
        """The level's probability-of-exceedance curve (MIL-F-8785C Fig. 7) JSBSim reads above 1000 ft; 0: calm."""
        return 0 if self.calm else milspec.severity_index(self.level)

    def intensities(self, h_m: float) -> tuple[float, float]:
        """(σu = σv, σw) [m/s] of this turbulence at the height h [m] ASL (``milspec.gust_intensities``)."""
        if self.calm:
            return 0.0, 0.0
        return milspec.gust_intensities(h_m, self.w20_mps, self.severity_index)

    @classmethod
    def resolve(cls, level: str, windspeed_20ft_mps: float | None) -> Turbulence:
        """Level "none" is calm air whatever the wind speed (the spec refuses a non-zero one with it); otherwise the
        spec's wind speed at 20 ft when given, else the level's."""
        if level == "none":
            return cls(level, 0.0, windspeed_20ft_mps is not None)
        return cls(level, milspec.w20_mps(level, windspeed_20ft_mps), windspeed_20ft_mps is not None)


@dataclass(frozen=True)
class Scenario:
    """What a model structure knows of the study besides the trim: aircraft, gust height, turbulence, sensors."""

    aircraft: str
    gust_height_m: float  # above sea level (module docstring)
    turbulence: Turbulence
    sensor_suite: str
    noise_std: Mapping[str, float] = field(default_factory=dict)  # σ of each channel the suite measures with noise
    thrust: Mapping[str, object] = field(default_factory=dict)  # the spec's [thrust] table (toolkit.study.engine)
    inertial_angles: frozenset[str] = frozenset()  # "alpha", "beta" when measured inertially (module docstring)

    def inertial(self, channel: str) -> bool:
        """Whether the suite measures the flow angle ``channel`` ("alpha", "beta") of the inertial velocity."""
        return channel in self.inertial_angles


def inertial_angles_of(sensors: Mapping[str, object]) -> frozenset[str]:
    """The flow-angle channels a suite's sensors (``SensorSuite.sensors``) measure inertially."""
    return frozenset(ch for ch, src in INERTIAL_SOURCES.items()
                     if ch in sensors and getattr(sensors[ch], "source", None) == src)
