"""The reference scenario of MODEL.md, SI: a spin-stabilised drum in a 750 km, 25° orbit.

Illustrative numbers, not a real satellite's data. The FMU parameters default to it.
Standard library only: this module ships inside the FMUs.
"""

from dataclasses import dataclass

from .constants import B0_DIPOLE, DEG, MU_EARTH, OMEGA_EARTH, SIGMA_ALUMINIUM
from .environment import eddy_coefficient_sphere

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
JD0 = 2451545.0  # d, Julian date (UTC) of t = 0: J2000.0 (used by field_model 2 and 3 only)
PERIOD = 5989.0  # s, orbital period (2π sqrt(a³/μ) = 5988.6 s)


@dataclass(frozen=True)
class TorqueParameters:
    """The LorentzTorque unit's parameters, SI, under the FMU's names; the defaults are the
    reference scenario. One record for the unit's start values, the monolithic reference
    and the cross-check."""

    a: float = A  # m
    e: float = E  # 1
    inc: float = INC  # rad
    raan: float = RAAN  # rad
    argp: float = ARGP  # rad
    f0: float = F0  # rad
    mu: float = MU_EARTH  # m3/s2
    Q: float = CHARGE  # C
    d: float = D_SHELL  # m
    h: float = H_SHELL  # m
    beta_m: float = BETA_M  # rad
    eta_m0: float = ETA_M0  # rad
    B0: float = B0_DIPOLE  # T.m3
    omega_earth: float = OMEGA_EARTH  # rad/s
    torque_model: int = 1  # 1: the report's (50)-(52); 2: charge-moment
    cx: float = 0.0  # m, charge centre offset, body x (model 2)
    cy: float = 0.0  # m
    cz: float = 0.0  # m
    # The real sky (issue 12); the defaults keep the report's dipole and Kepler orbit.
    jd0: float = JD0  # d, Julian date (UTC) of t = 0
    field_model: int = 1  # 1: the report's dipole; 2: IGRF-14 to degree nmax; 3: IGRF-14's dipole of jd0
    nmax: int = 13  # degree of the IGRF-14 expansion (field_model 2)
    orbit_model: int = 1  # 1: Kepler; 2: Kepler with J2's secular drift


@dataclass(frozen=True)
class AttitudeParameters:
    """The RigidBodyAttitude unit's parameters, SI, under the FMU's names; the defaults are
    the reference scenario's body and the integrator's default tolerances."""

    Ix: float = INERTIA[0]  # kg.m2
    Iy: float = INERTIA[1]  # kg.m2
    Iz: float = INERTIA[2]  # kg.m2
    q1_0: float = Q0[0]  # 1
    q2_0: float = Q0[1]  # 1
    q3_0: float = Q0[2]  # 1
    q4_0: float = Q0[3]  # 1
    wx_0: float = W0[0]  # rad/s
    wy_0: float = W0[1]  # rad/s
    wz_0: float = W0[2]  # rad/s
    rtol: float = 1e-12  # 1
    atol: float = 1e-12  # 1 (quaternion) and rad/s (rates)
    max_step: float = 10.0  # s
    max_steps: int = 100_000  # internal steps per doStep


TORQUE = TorqueParameters()
ATTITUDE = AttitudeParameters()


# The environment torques (issue 13): the reference drum's budget values, MODEL.md "Other torques".
M_RES = (0.0, 0.0, 0.1)  # A.m2, residual dipole along the spin axis (small satellites: 0.01-1 A.m2)
SHELL_WALL = 0.002  # m, aluminium shell wall δ for the eddy-current coefficient
SHELL_RADIUS = 0.6  # m, radius R of the equivalent thin spherical shell
K_EDDY = eddy_coefficient_sphere(SIGMA_ALUMINIUM, SHELL_WALL, SHELL_RADIUS)  # N.m.s/T2, about 1.90e4
DRAG_COEFFICIENT = 2.2  # 1, C_D of a convex body in free-molecular flow (Vallado, 4th ed., sec. 8.6.2)
REFLECTIVITY_COEFFICIENT = 1.3  # 1, C_R between 1 (absorbing) and 2 (mirror); 1.3 a typical painted body
CP_OFFSET = (0.0, 0.0, 0.05)  # m, centre of pressure from the centre of mass, body frame


@dataclass(frozen=True)
class EnvironmentParameters:
    """The EnvironmentTorques unit's parameters, SI, under the FMU's names; the defaults are the
    reference drum. The orbit, field and epoch parameters and d, h are LorentzTorque's (same
    names and defaults, so that one parameter set binds both units); a switch off (False) makes
    that torque zero."""

    a: float = A  # m
    e: float = E  # 1
    inc: float = INC  # rad
    raan: float = RAAN  # rad
    argp: float = ARGP  # rad
    f0: float = F0  # rad
    mu: float = MU_EARTH  # m3/s2
    beta_m: float = BETA_M  # rad
    eta_m0: float = ETA_M0  # rad
    B0: float = B0_DIPOLE  # T.m3
    omega_earth: float = OMEGA_EARTH  # rad/s (the dipole and the atmosphere co-rotate)
    jd0: float = JD0  # d, Julian date (UTC) of t = 0 (the Sun's position always uses it)
    field_model: int = 1  # 1: the report's dipole; 2: IGRF-14 to degree nmax; 3: IGRF-14's dipole of jd0
    nmax: int = 13  # degree of the IGRF-14 expansion (field_model 2)
    orbit_model: int = 1  # 1: Kepler; 2: Kepler with J2's secular drift
    d: float = D_SHELL  # m, drum diameter (projected area)
    h: float = H_SHELL  # m, drum length (projected area)
    Ix: float = INERTIA[0]  # kg.m2
    Iy: float = INERTIA[1]  # kg.m2
    Iz: float = INERTIA[2]  # kg.m2
    m_res_x: float = M_RES[0]  # A.m2
    m_res_y: float = M_RES[1]  # A.m2
    m_res_z: float = M_RES[2]  # A.m2
    k_eddy: float = K_EDDY  # N.m.s/T2
    CD: float = DRAG_COEFFICIENT  # 1
    CR: float = REFLECTIVITY_COEFFICIENT  # 1
    cp_x: float = CP_OFFSET[0]  # m
    cp_y: float = CP_OFFSET[1]  # m
    cp_z: float = CP_OFFSET[2]  # m
    gravity_gradient: bool = True
    residual_dipole: bool = True
    eddy_current: bool = True
    aerodynamic: bool = True
    solar_pressure: bool = True


ENVIRONMENT = EnvironmentParameters()
