"""The exponential atmosphere of Vallado, *Fundamentals of Astrodynamics and Applications*
(4th ed., 2013, sec. 8.6.2, Table 8-4): ρ = ρ0 exp(−(h_ellp − h0)/H) in altitude bands.

The altitude is taken over a sphere of radius 6378.137 km (MODEL.md), not the ellipsoid: at
the reference orbit's 25° inclination the difference is at most 3.8 km (WGS 84 flattening at 25°
latitude), 4.4% in density at the 88.7 km scale height of 700-800 km.
Standard library only: this module ships inside the FMUs.
"""

import math

from .constants import R_EARTH

# Vallado Table 8-4, the whole table: (h0 [km] = the band's base altitude, ρ0 [kg/m3], H [km]).
# A band runs from its h0 to the next band's h0; the last one (1000 km) has no upper bound.
EXPONENTIAL_BANDS: tuple[tuple[float, float, float], ...] = (
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
)


def exponential_density(altitude: float) -> float:
    """kg/m3: the density at ``altitude`` [m] over the sphere, by the band of Table 8-4 that
    holds it (Vallado 2013, eq. 8-33); below 0 m the sea-level band, above 1000 km the last."""
    km = altitude / 1000.0
    h0, rho0, H = EXPONENTIAL_BANDS[0]
    for band in EXPONENTIAL_BANDS:
        if km < band[0]:
            break
        h0, rho0, H = band
    return rho0 * math.exp(-(km - h0) / H)


def density_at(r: float) -> float:
    """kg/m3: the density at geocentric distance r [m], altitude r − 6378.137 km."""
    return exponential_density(r - R_EARTH)
