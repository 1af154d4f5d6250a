"""The reference scenario of MODEL.md, SI: a spin-stabilised drum in a 750 km, 25° orbit.

Illustrative numbers, not a real satellite's data. The FMU parameters default to it.
Standard library only: this module ships inside the FMUs.
"""

from .constants import DEG

A = 7128137.0  # m, semi-major axis (750 km altitude)
E = 0.001  # 1, eccentricity
INC = 25.0 * DEG  # rad, inclination
RAAN = 30.0 * DEG  # rad, right ascension of the ascending node
ARGP = 40.0 * DEG  # rad, argument of perigee
F0 = 10.0 * DEG  # rad, true anomaly at t = 0
BETA_M = 11.5 * DEG  # rad, dipole tilt from Z
ETA_M0 = 0.0  # rad, right ascension of the geomagnetic equator's node at t = 0
INERTIA = (8.5, 9.1, 12.4)  # kg.m2, principal moments Ix, Iy, Iz
W0 = (0.01, 0.02, 3.56)  # rad/s, initial body rates (34 rpm spin about z)
Q0 = (0.0, 0.0, 0.0, 1.0)  # 1, initial attitude quaternion, scalar last
D_SHELL = 1.0  # m, diameter d of the charged cylindrical shell
H_SHELL = 1.45  # m, length h of the shell
CHARGE = 1e-6  # C, a realistic charge (studies of the torque's effect raise it on purpose)
PERIOD = 5989.0  # s, orbital period (2π sqrt(a³/μ) = 5988.6 s)
