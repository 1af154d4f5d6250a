"""The Sun's position: the Astronomical Almanac's low-precision formula (Vallado, *Fundamentals
of Astrodynamics and Applications*, 4th ed., 2013, Algorithm 29, eqs. 5-1 to 5-3), good to
about 0.01° between 1950 and 2050, in the mean equator and equinox of date: the frame N of
an epoch jd0 (physics/epoch.py) to the precession of the run (50″ per year).

Standard library only: this module ships inside the FMUs.
"""

import math

from .constants import AU, DEG
from .epoch import DAYS_PER_CENTURY, JD_J2000, SECONDS_PER_DAY
from .vec import Vec3, norm


def sun_position_N(jd: float) -> Vec3:
    """m: the geocentric position of the Sun in N at Julian date ``jd`` (UTC taken for UT1
    and TDB, which moves the Sun by at most 0.001° for a minute's difference)."""
    T = (jd - JD_J2000) / DAYS_PER_CENTURY  # Julian centuries from J2000.0
    lam_M = (280.460 + 36000.771 * T) * DEG  # mean longitude (aberration included), Alg. 29
    M = (357.5291092 + 35999.05034 * T) * DEG  # mean anomaly
    lam = lam_M + (1.914666471 * math.sin(M) + 0.019994643 * math.sin(2.0 * M)) * DEG  # ecliptic longitude
    eps = (23.439291 - 0.0130042 * T) * DEG  # obliquity of the ecliptic
    r = (1.000140612 - 0.016708617 * math.cos(M) - 0.000139589 * math.cos(2.0 * M)) * AU  # eq. 5-2
    cl, sl = math.cos(lam), math.sin(lam)
    return (r * cl, r * math.cos(eps) * sl, r * math.sin(eps) * sl)  # eq. 5-3 (ecliptic latitude 0)


def sun_from_satellite_N(jd0: float, t: float, r_N: Vec3) -> tuple[Vec3, float, Vec3]:
    """(ŝ [1], d_sun [m], ŝ_E [1]) at t [s] after jd0 [d] for a satellite at r_N [m]: the unit
    vector from the satellite to the Sun in N, its distance, and the geocentric unit vector to
    the Sun (the shadow cylinder's axis). The parallax between the two is at most 4.7e-5 rad."""
    sun = sun_position_N(jd0 + t / SECONDS_PER_DAY)
    d_E = norm(sun)
    rel = (sun[0] - r_N[0], sun[1] - r_N[1], sun[2] - r_N[2])
    d = norm(rel)
    return (rel[0] / d, rel[1] / d, rel[2] / d), d, (sun[0] / d_E, sun[1] / d_E, sun[2] / d_E)
