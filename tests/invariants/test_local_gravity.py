"""The trim's apparent gravity and the longitudinal structures' equilibrium at the trim (physical invariants and an
analytic solution).

JSBSim integrates over a rotating Earth: with ``simulation/gravity-model = 0`` the gravitation is GM/r² and the
trimmed flight balances it less the centrifugal acceleration Ω²·r·cos λ. A flat-Earth model taking standard gravity
(9.80665) instead puts 0.042 m/s² into ẇ at the trainer's trim — its trim is then no equilibrium of the model, and
in moderate turbulence that offset biased lon_gust's CLα, Cmα, Cmq by +0.28, −0.26, +0.26 σ_CRB (docs/study.md,
item 18).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from toolkit.simulate.trim import TrimPoint, trim, trimmed_fdm
from toolkit.study import catalog
from toolkit.study.blocks import local_gravity
from toolkit.study.spec import load_study_spec
from toolkit.study.stages import truth
from toolkit.units import FT, G0

ROOT = Path(__file__).resolve().parents[2]
# WGS-84 (NIMA TR8350.2, 3rd ed., Table 3.1): GM [m³/s²] and the Earth's rotation rate [rad/s]
GM_WGS84 = 3.986004418e14
OMEGA_EARTH = 7.292115e-5
# JSBSim's own constants (in ft) and the trim's residual accelerations (FGTrim's tolerance): measured 3.7e-5 m/s²
# between the trim's specific force and GM/r² − Ω²r at the trainer's trim; 2e-4 is five times that
TOL_GRAVITY = 2e-4
# the model's state derivatives at the trim with the simulator's derivatives: the trim's residuals and the finite
# differences of the truth (measured 4.6e-6 rad/s² in q̇, below 6e-7 elsewhere); with standard gravity lon_gust's ẇ
# is 0.042 m/s², lon_nonlinear's α̇ 2.3e-3 rad/s and both q̇ 5.4e-3 rad/s² (through the α̇ terms)
TOL_EQUILIBRIUM = 1e-4  # m/s², rad/s, rad/s²


@pytest.fixture(scope="module")
def trainer_trim() -> TrimPoint:
    return trim("trainer", 17.9, 100.0)


@pytest.mark.jsbsim
def test_trim_gravity_is_gravitation_less_centrifugal(trainer_trim: TrimPoint) -> None:
    _, props, _ = trimmed_fdm("trainer", 17.9, 100.0, 0.0)  # the trim's position (radius, latitude)
    r = props.get("position/radius-to-vehicle-ft") * FT
    lat = props.get("position/lat-gc-rad")
    # gravitation −GM/r² along the radius, centrifugal Ω²·r·cos λ away from the axis: the magnitude of their sum
    grav = np.array([-GM_WGS84 / r**2 * math.cos(lat), -GM_WGS84 / r**2 * math.sin(lat)])
    cent = np.array([OMEGA_EARTH**2 * r * math.cos(lat), 0.0])
    expected = float(np.linalg.norm(grav + cent))
    assert abs(trainer_trim.gravity_mps2 - expected) < TOL_GRAVITY
    assert local_gravity(trainer_trim) == trainer_trim.gravity_mps2
    assert G0 - trainer_trim.gravity_mps2 > 0.04  # the trainer flies on the equator: 0.43 % under standard gravity


def test_local_gravity_falls_back_to_standard_gravity() -> None:
    class Old:  # a trim from before the field (a pickled or JSON trim point)
        pass

    assert local_gravity(Old()) == G0


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["lon_nonlinear", "lon_gust"])
def test_trim_is_an_equilibrium_of_the_longitudinal_structures(trainer_trim: TrimPoint, name: str) -> None:
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    st = catalog.build(name, trainer_trim, spec.scenario(), ())
    model = st.model
    tru, _ = truth("trainer", trainer_trim)
    th = np.array([tru.get(n, 0.0) for n in model.parameters])
    s = trainer_trim.state
    values = {"V": s["V"], "alpha": s["alpha"], "u": s["u"], "w": s["w"], "theta": s["theta"], "q": 0.0}
    x = np.array([values.get(n, 0.0) for n in model.states])  # gust states 0: calm air at the trim
    inputs = {"de": trainer_trim.controls["de"], "thrust": trainer_trim.thrust_N, "psi": s["psi"]}
    u = np.array([inputs.get(n, 0.0) for n in model.inputs])
    xdot = model.f(0.0, x, u, th)
    rigid = [model.states.index(n) for n in model.states if n in ("V", "alpha", "u", "w", "theta", "q")]
    assert np.max(np.abs(xdot[rigid])) < TOL_EQUILIBRIUM, dict(zip(model.states, xdot, strict=True))
    # and with standard gravity it would not be one (the test can fail)
    trainer_trim_g0 = TrimPoint(**{**trainer_trim.to_dict(), "gravity_mps2": G0})
    xdot0 = catalog.build(name, trainer_trim_g0, spec.scenario(), ()).model.f(0.0, x, u, th)
    assert np.max(np.abs(xdot0[rigid])) > 10 * np.max(np.abs(xdot[rigid]))
