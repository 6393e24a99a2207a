"""WGS-84 normal gravity at a geodetic latitude and height: the g of a flat-Earth model flown at a log's GPS
position (the local plumb-line gravity, gravitation plus the centrifugal acceleration of the Earth's rotation).

NIMA TR8350.2, *Department of Defense World Geodetic System 1984*, 3rd ed. (2000): Somigliana's closed formula,
Eq. 4-1, and its Taylor series in height, Eq. 4-3; the defining and derived constants, Tables 3.1, 3.3 and 3.4.
"""

from __future__ import annotations

import math

A_M = 6378137.0  # semi-major axis (Table 3.1)
F = 1.0 / 298.257223563  # flattening (Table 3.1)
GAMMA_E = 9.7803253359  # m/s², normal gravity at the equator (Table 3.4)
K_SOMIGLIANA = 0.00193185265241  # k = b·γp/(a·γe) − 1 (Table 3.4)
E2 = 6.69437999014e-3  # first eccentricity squared (Table 3.3)
M_RATIO = 0.00344978650684  # m = ω²a²b/GM (Table 3.4)


def normal_gravity_surface(latitude_rad: float) -> float:
    """γ on the ellipsoid [m/s²]: γe (1 + k sin²φ) / √(1 − e² sin²φ) (TR8350.2 Eq. 4-1)."""
    s2 = math.sin(latitude_rad) ** 2
    return GAMMA_E * (1.0 + K_SOMIGLIANA * s2) / math.sqrt(1.0 - E2 * s2)


def normal_gravity(latitude_rad: float, height_m: float = 0.0) -> float:
    """γ at ellipsoidal height h [m/s²]: γ [1 − (2/a)(1 + f + m − 2f sin²φ) h + 3h²/a²] (TR8350.2 Eq. 4-3; the
    GPS height is ellipsoidal, within the geoid undulation, ±100 m, of the height above sea level)."""
    s2 = math.sin(latitude_rad) ** 2
    h = float(height_m)
    return normal_gravity_surface(latitude_rad) * (1.0 - 2.0 / A_M * (1.0 + F + M_RATIO - 2.0 * F * s2) * h
                                                   + 3.0 * h * h / A_M**2)
