"""Physical constants, SI, one per line with its unit and source.

Standard library only: this module ships inside the FMUs.
"""

import math

MU_EARTH = 3.986004418e14  # m3/s2, Earth's gravitational parameter (IERS Conventions 2010, Table 1.1; WGS 84)
R_EARTH = 6378137.0  # m, Earth's equatorial radius (WGS 84)
OMEGA_EARTH = 7.2921159e-5  # rad/s, Earth's sidereal rotation rate (Vallado, Fundamentals of Astrodynamics, 4th ed., p. 1041)
B0_DIPOLE = 7.943e15  # T.m3, dipole constant l/(4 pi mu0) (Wertz, Spacecraft Attitude Determination and Control, 1978, App. H; report (20))
DEG = math.pi / 180.0  # rad/deg
AU = 149597870700.0  # m, astronomical unit (IAU 2012 Resolution B2)
P_SUN_1AU = 4.56e-6  # N/m2, solar radiation pressure at 1 AU on an absorbing surface (1361 W/m2 / c; Wertz 1978, sec. 17.2.3)
SIGMA_ALUMINIUM = 3.5e7  # S/m, electrical conductivity of aluminium near room temperature (CRC Handbook: 3.5-3.8e7 for alloys to pure)
