"""Geomagnetic field as a tilted dipole turning with the Earth, report section 2.5.

Standard library only: this module ships inside the FMUs.
"""

import math

from .vec import Vec3


def dipole_axis(beta_m: float, eta_m: float) -> Vec3:
    """1: unit vector k_m of the dipole axis in N, third row of L (35), (39).

    beta_m [rad] is the tilt of the dipole from Z, eta_m [rad] the right ascension of the
    ascending node of the geomagnetic equator. k_m points to the boreal geomagnetic pole,
    so that the field on the magnetic equator points along +k_m (northward), as Earth's.
    """
    sb = math.sin(beta_m)
    return (sb * math.sin(eta_m), -sb * math.cos(eta_m), math.cos(beta_m))


def eta_m_at(eta_m0: float, omega_earth: float, t: float) -> float:
    """rad: ηm(t) = ηm0 + ω_E t; the report holds ηm fixed, the dipole turns with the Earth."""
    return eta_m0 + omega_earth * t


def dipole_field(i_o: Vec3, r: float, k_m: Vec3, B0: float) -> Vec3:
    """T: field B in N at distance r [m] along unit vector i_o, (20), (42)-(44).

    B = (B0 / r³) [k_m - 3 (i_o · k_m) i_o], B0 [T.m3] = l / (4π μ0).
    """
    scale = B0 / (r * r * r)
    c = 3.0 * (i_o[0] * k_m[0] + i_o[1] * k_m[1] + i_o[2] * k_m[2])  # 3 (i_o · k_m), (40)
    return (
        scale * (k_m[0] - c * i_o[0]),
        scale * (k_m[1] - c * i_o[1]),
        scale * (k_m[2] - c * i_o[2]),
    )
