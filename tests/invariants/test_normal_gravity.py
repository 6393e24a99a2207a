"""WGS-84 normal gravity (toolkit.gravity) against the values NIMA TR8350.2 (3rd ed.) tabulates."""

from __future__ import annotations

import math

import pytest

from toolkit.gravity import GAMMA_E, normal_gravity, normal_gravity_surface

GAMMA_P = 9.8321849378  # m/s², normal gravity at the pole (TR8350.2 Table 3.4)
TOL_TABLE = 1e-9  # m/s²: the table's 10 decimals, the formula's own rounding far below
FREE_AIR_GRADIENT = -3.086e-6  # 1/s², the textbook free-air gradient of normal gravity (Eq. 4-3's first term at 45°)


def test_equator_and_pole_equal_the_table() -> None:
    assert normal_gravity_surface(0.0) == pytest.approx(GAMMA_E, abs=TOL_TABLE)
    assert normal_gravity_surface(math.pi / 2) == pytest.approx(GAMMA_P, abs=TOL_TABLE)


def test_height_gradient_is_the_free_air_gradient() -> None:
    lat = math.radians(45.0)
    grad = (normal_gravity(lat, 1000.0) - normal_gravity(lat, 0.0)) / 1000.0
    assert grad == pytest.approx(FREE_AIR_GRADIENT, rel=1e-3)


def test_symmetric_in_latitude_and_increasing_poleward() -> None:
    values = [normal_gravity(math.radians(d), 100.0) for d in (0, 30, 60, 90)]
    assert values == sorted(values)
    assert normal_gravity(math.radians(-40), 100.0) == normal_gravity(math.radians(40), 100.0)
