"""Every output of the EnvironmentTorques unit from its parameters, the time and its inputs:
the one pipeline (orbit -> field, density, Sun -> normalized q -> A(q) -> each torque) that
the FMU slave, the tests and the torque budget call.

The orbit and the field are LorentzTorque's (torque_unit.TorqueUnitModel, the same parameters
by the same names), so that both units see the same sky. Standard library only (runs inside
the FMU).
"""

from __future__ import annotations

import math
from dataclasses import asdict, fields
from typing import NamedTuple

from .atmosphere import density_at
from .attitude import dcm
from .environment import (
    aerodynamic_force,
    drum_projected_area,
    eddy_torque,
    gravity_gradient_torque,
    illumination_cylindrical,
    pressure_torque,
    relative_wind_N,
    residual_dipole_torque,
    solar_pressure_force,
)
from .orbit import OrbitState
from .reference import EnvironmentParameters, TorqueParameters
from .sun import sun_from_satellite_N
from .torque_unit import TorqueUnitModel
from .vec import Vec3, matvec, tmatvec

Quat = tuple[float, float, float, float]
ZERO: Vec3 = (0.0, 0.0, 0.0)
AXIS_B: Vec3 = (0.0, 0.0, 1.0)  # the drum's axis, body z

TORQUES = ("gg", "mag", "eddy", "aero", "srp")  # output prefixes M<name>X..Z, in this order
SWITCHES = ("gravity_gradient", "residual_dipole", "eddy_current", "aerodynamic", "solar_pressure")
# The unit's outputs in value-reference order; the last five need no input.
ATTITUDE_OUTPUTS = (
    *(f"M{k}{ax}" for k in TORQUES for ax in "XYZ"),
    "MX",
    "MY",
    "MZ",
    "Mx",
    "My",
    "Mz",
)
ORBIT_OUTPUTS = ("rho", "sunX", "sunY", "sunZ", "illumination")
OUTPUTS = (*ATTITUDE_OUTPUTS, *ORBIT_OUTPUTS)
_SHARED = tuple(
    f.name for f in fields(TorqueParameters) if f.name in {g.name for g in fields(EnvironmentParameters)}
)


class Environment(NamedTuple):
    """What the torques need at one time that does not depend on the attitude (N frame)."""

    st: OrbitState  # position r_N [m], velocity v_N [m/s]
    B_N: Vec3  # T, geomagnetic field
    rho: float  # kg/m3, atmospheric density
    wind_N: Vec3  # m/s, velocity relative to the co-rotating atmosphere
    sun_N: Vec3  # 1, unit vector from the satellite to the Sun
    sun_distance: float  # m, satellite to Sun
    illumination: float  # 1, 1 lit, 0 in the cylindrical shadow


class EnvironmentUnitModel:
    """The unit's physics for one parameter set (the orbit's constants computed once)."""

    def __init__(self, p: EnvironmentParameters):
        """Raises ValueError naming jd0, field_model, nmax or orbit_model if one is invalid."""
        self.p = p
        # The orbit and the field exactly as LorentzTorque computes them for the same values.
        self.sky = TorqueUnitModel(TorqueParameters(**{n: getattr(p, n) for n in _SHARED}))
        self.inertia = (p.Ix, p.Iy, p.Iz)
        self.m_B = (p.m_res_x, p.m_res_y, p.m_res_z)
        self.cp_B = (p.cp_x, p.cp_y, p.cp_z)
        self.on = tuple(bool(getattr(p, s)) for s in SWITCHES)

    def environment(self, t: float) -> Environment:
        """The attitude-free part at t [s]: orbit, field, density, Sun and shadow. Raises
        ValueError under IGRF (field_model 2) if jd0 + t is outside 1900-2030."""
        p = self.p
        st, B_N = self.sky.orbit(t)
        sun_N, d_sun, sun_E = sun_from_satellite_N(p.jd0, t, st.r_N)
        return Environment(
            st,
            B_N,
            density_at(st.r),
            relative_wind_N(st.r_N, st.v_N, p.omega_earth),
            sun_N,
            d_sun,
            illumination_cylindrical(st.r_N, sun_E),
        )

    def orbit_outputs(self, env: Environment) -> tuple[float, ...]:
        """The ORBIT_OUTPUTS [kg/m3, 1, 1, 1, 1]: they need no input."""
        return (env.rho, *env.sun_N, env.illumination)

    def torques_B(self, A_BN, w_B: Vec3, env: Environment) -> tuple[Vec3, ...]:
        """N.m: the five torques in B (gravity gradient, residual dipole, eddy, aerodynamic,
        solar pressure), zero where switched off (and the solar one in the shadow)."""
        p = self.p
        on_gg, on_mag, on_eddy, on_aero, on_srp = self.on
        B_B = matvec(A_BN, env.B_N) if (on_mag or on_eddy) else ZERO
        gg = gravity_gradient_torque(p.mu, matvec(A_BN, env.st.r_N), self.inertia) if on_gg else ZERO
        mag = residual_dipole_torque(self.m_B, B_B) if on_mag else ZERO
        eddy = eddy_torque(p.k_eddy, w_B, B_B) if on_eddy else ZERO
        aero = ZERO
        if on_aero:
            wind_B = matvec(A_BN, env.wind_N)
            area = drum_projected_area(p.d, p.h, AXIS_B, wind_B)
            aero = pressure_torque(self.cp_B, aerodynamic_force(env.rho, p.CD, area, wind_B))
        srp = ZERO
        if on_srp and env.illumination > 0.0:
            sun_B = matvec(A_BN, env.sun_N)
            area = drum_projected_area(p.d, p.h, AXIS_B, sun_B)
            srp = pressure_torque(self.cp_B, solar_pressure_force(p.CR, area, sun_B, env.sun_distance))
        return gg, mag, eddy, aero, srp

    def attitude_outputs(self, q_unit: Quat, w_B: Vec3, env: Environment) -> tuple[float, ...]:
        """The ATTITUDE_OUTPUTS [N.m] for a unit quaternion q (scalar last) and body rates
        w_B [rad/s]: each torque in N, their sum in N, the sum in B."""
        A_BN = dcm(q_unit)
        parts = self.torques_B(A_BN, w_B, env)
        total_B = tuple(sum(m[i] for m in parts) for i in range(3))
        each_N = [tmatvec(A_BN, m) for m in parts]
        total_N = tuple(sum(m[i] for m in each_N) for i in range(3))
        return (*(x for m in each_N for x in m), *total_N, *total_B)

    def outputs(self, t: float, q: Quat, w_B: Vec3) -> dict[str, float]:
        """Every output at t [s] for the inputs q (any non-zero norm) and w_B [rad/s]."""
        env = self.environment(t)
        n = math.sqrt(sum(x * x for x in q))
        att = self.attitude_outputs((q[0] / n, q[1] / n, q[2] / n, q[3] / n), w_B, env)
        values = dict(zip(ATTITUDE_OUTPUTS, att, strict=True))
        values.update(zip(ORBIT_OUTPUTS, self.orbit_outputs(env), strict=True))
        return {k: values[k] for k in OUTPUTS}

    def torque_function(self):
        """f(t, q, w_B) -> M_B [N.m]: the unit's total torque in B as a plain function."""

        def torque(t: float, q: Quat, w_B: Vec3) -> Vec3:
            env = self.environment(t)
            n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
            parts = self.torques_B(dcm((q[0] / n, q[1] / n, q[2] / n, q[3] / n)), w_B, env)
            return (sum(m[0] for m in parts), sum(m[1] for m in parts), sum(m[2] for m in parts))

        return torque


def environment_parameters(overrides: dict | None = None) -> EnvironmentParameters:
    """The reference drum's EnvironmentParameters with ``overrides`` (FMU names) applied; an
    unknown name is a TypeError naming it."""
    return EnvironmentParameters(**{**asdict(EnvironmentParameters()), **(overrides or {})})
