"""Every output of the LorentzTorque unit from its parameters, the time and its inputs: the
one pipeline (elements -> propagate -> dipole axis -> field -> normalized q -> A(q) -> torque)
that the FMU slave, the monolithic reference and the cross-check all call.

Standard library only (runs inside the FMU).
"""

from __future__ import annotations

import math
from dataclasses import asdict

from .attitude import dcm
from .field import dipole_axis, dipole_field, eta_m_at
from .orbit import Elements, OrbitState, initial_mean_anomaly, propagate
from .reference import TorqueParameters
from .torque import charge_moment_torque, report_torque
from .vec import Mat3, Vec3, matvec, norm, tmatvec

Quat = tuple[float, float, float, float]

# The unit's outputs in value-reference order; the first nine depend on the attitude inputs.
ATTITUDE_OUTPUTS = ("Mx", "My", "Mz", "MX", "MY", "MZ", "Bx", "By", "Bz")
ORBIT_OUTPUTS = ("BX", "BY", "BZ", "B", "X", "Y", "Z", "VX", "VY", "VZ", "f", "r")
OUTPUTS = (*ATTITUDE_OUTPUTS[:6], *ORBIT_OUTPUTS[:3], *ATTITUDE_OUTPUTS[6:], *ORBIT_OUTPUTS[3:])


class TorqueUnitModel:
    """The unit's physics for one parameter set (the orbit's constants computed once)."""

    def __init__(self, p: TorqueParameters):
        self.p = p
        self.elements = Elements(p.a, p.e, p.inc, p.raan, p.argp, p.f0, p.mu)
        self.M0 = initial_mean_anomaly(self.elements)  # rad

    def orbit(self, t: float) -> tuple[OrbitState, Vec3]:
        """The orbit state and the field B_N [T] at t [s]: (22)-(33), (20) with (34)-(36)."""
        p = self.p
        st = propagate(self.elements, t, self.M0)
        k_m = dipole_axis(p.beta_m, eta_m_at(p.eta_m0, p.omega_earth, t))
        return st, dipole_field(st.i_o, st.r, k_m, p.B0)

    def orbit_outputs(self, st: OrbitState, B_N: Vec3) -> tuple[float, ...]:
        """The ORBIT_OUTPUTS [T, m, m/s, rad, m]: they need no input."""
        return (*B_N, norm(B_N), *st.r_N, *st.v_N, st.f, st.r)

    def torque_B(self, A_BN: Mat3, w_B: Vec3, st: OrbitState, B_N: Vec3) -> Vec3:
        """M_B [N.m], the electric torque in B by the chosen model."""
        p = self.p
        if p.torque_model == 1:
            return report_torque(A_BN, w_B, B_N, st.r, p.Q, p.d, p.h, p.B0, p.omega_earth)
        offset = (p.cx, p.cy, p.cz)
        return charge_moment_torque(A_BN, w_B, st.r_N, st.v_N, B_N, p.Q, p.d, p.h, p.omega_earth, offset)

    def attitude_outputs(self, q_unit: Quat, w_B: Vec3, st: OrbitState, B_N: Vec3) -> tuple[float, ...]:
        """The ATTITUDE_OUTPUTS [N.m, T] for a unit quaternion q (scalar last)."""
        A_BN = dcm(q_unit)
        M_B = self.torque_B(A_BN, w_B, st, B_N)
        return (*M_B, *tmatvec(A_BN, M_B), *matvec(A_BN, B_N))

    def outputs(self, t: float, q: Quat, w_B: Vec3) -> dict[str, float]:
        """Every output at t [s] for the inputs q (any non-zero norm) and w_B [rad/s]."""
        st, B_N = self.orbit(t)
        n = math.sqrt(sum(x * x for x in q))
        att = self.attitude_outputs((q[0] / n, q[1] / n, q[2] / n, q[3] / n), w_B, st, B_N)
        values = dict(zip(ATTITUDE_OUTPUTS, att, strict=True))
        values.update(zip(ORBIT_OUTPUTS, self.orbit_outputs(st, B_N), strict=True))
        return {k: values[k] for k in OUTPUTS}

    def torque_function(self):
        """f(t, q, w_B) -> M_B [N.m]: the unit's torque as a plain function of the attitude."""

        def torque(t: float, q: Quat, w_B: Vec3) -> Vec3:
            st, B_N = self.orbit(t)
            n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
            return self.torque_B(dcm((q[0] / n, q[1] / n, q[2] / n, q[3] / n)), w_B, st, B_N)

        return torque


def torque_parameters(overrides: dict | None = None) -> TorqueParameters:
    """The reference scenario's TorqueParameters with ``overrides`` (FMU names) applied;
    an unknown name is a TypeError naming it."""
    return TorqueParameters(**{**asdict(TorqueParameters()), **(overrides or {})})
