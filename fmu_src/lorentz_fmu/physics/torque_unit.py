"""Every output of the LorentzTorque unit from its parameters, the time and its inputs: the
one pipeline (elements -> propagate -> field -> normalized q -> A(q) -> torque) that the FMU
slave, the monolithic reference and the cross-check all call.

The field and the orbit follow field_model and orbit_model (physics/sky.py, issue 12); with
both at 1 the pipeline is the report's, operation for operation.

Standard library only (runs inside the FMU).
"""

from __future__ import annotations

import math
from dataclasses import asdict

from . import sky
from .attitude import dcm
from .igrf import dipole_parameters
from .orbit import Elements, OrbitState, initial_mean_anomaly
from .orbit_j2 import mean_elements
from .reference import TorqueParameters
from .torque import charge_moment_torque, report_torque
from .vec import Mat3, Vec3, matvec, norm, tmatvec

Quat = tuple[float, float, float, float]

# The unit's outputs in value-reference order; the first nine depend on the attitude inputs.
ATTITUDE_OUTPUTS = ("Mx", "My", "Mz", "MX", "MY", "MZ", "Bx", "By", "Bz")
ORBIT_OUTPUTS = ("BX", "BY", "BZ", "B", "X", "Y", "Z", "VX", "VY", "VZ", "f", "r")
# Appended for charge control (issue 14): the torque per coulomb, M_q = M / Q, in N and in B.
CHARGE_OUTPUTS = ("MqX", "MqY", "MqZ", "Mqx", "Mqy", "Mqz")
OUTPUTS = (
    *ATTITUDE_OUTPUTS[:6],
    *ORBIT_OUTPUTS[:3],
    *ATTITUDE_OUTPUTS[6:],
    *ORBIT_OUTPUTS[3:],
    *CHARGE_OUTPUTS,
)


class TorqueUnitModel:
    """The unit's physics for one parameter set (the orbit's constants computed once)."""

    def __init__(self, p: TorqueParameters):
        """Raises ValueError naming jd0, field_model, nmax or orbit_model if one is invalid."""
        sky.check_sky_parameters(p.jd0, p.field_model, p.nmax, p.orbit_model)
        self.p = p
        given = Elements(p.a, p.e, p.inc, p.raan, p.argp, p.f0, p.mu)
        # J2's secular rates hold for mean elements; the given ones are osculating at t = 0.
        self.elements = mean_elements(given) if p.orbit_model == 2 else given
        self.M0 = initial_mean_anomaly(self.elements)  # rad
        # The dipole (B0 [T.m3], beta_m, eta_m0 [rad]): as given (1) or the epoch's (3). Under
        # IGRF (2) the report torque's D = Q B0/(4 r³) (52) takes the epoch's centred-dipole B0,
        # the dipole part of the field it is evaluated in.
        self.B0, self.beta_m, self.eta_m0 = sky.dipole_of(p.field_model, p.jd0, p.B0, p.beta_m, p.eta_m0)
        if p.field_model == 2:
            self.B0 = dipole_parameters(p.jd0)[0]

    def orbit(self, t: float) -> tuple[OrbitState, Vec3]:
        """The orbit state and the field B_N [T] at t [s]: (22)-(33) (with J2's drift for
        orbit_model 2), then (20) with (34)-(36) or IGRF-14 (field_model 2). Raises ValueError
        under IGRF if jd0 + t is outside 1900-2030."""
        p = self.p
        st = sky.propagate_of(p.orbit_model, self.elements, t, self.M0)
        B_N = sky.field_N_of(
            p.field_model, st, t, p.jd0, p.nmax, self.B0, self.beta_m, self.eta_m0, p.omega_earth
        )
        return st, B_N

    def orbit_outputs(self, st: OrbitState, B_N: Vec3) -> tuple[float, ...]:
        """The ORBIT_OUTPUTS [T, m, m/s, rad, m]: they need no input."""
        return (*B_N, norm(B_N), *st.r_N, *st.v_N, st.f, st.r)

    def torque_B(self, A_BN: Mat3, w_B: Vec3, st: OrbitState, B_N: Vec3, Q: float | None = None) -> Vec3:
        """M_B [N.m], the electric torque in B by the chosen model, for the charge Q [C]
        (default: the parameter Q)."""
        p = self.p
        Q = p.Q if Q is None else Q
        if p.torque_model == 1:
            return report_torque(A_BN, w_B, B_N, st.r, Q, p.d, p.h, self.B0, p.omega_earth)
        offset = (p.cx, p.cy, p.cz)
        return charge_moment_torque(A_BN, w_B, st.r_N, st.v_N, B_N, Q, p.d, p.h, p.omega_earth, offset)

    def attitude_outputs(
        self, q_unit: Quat, w_B: Vec3, st: OrbitState, B_N: Vec3, Q: float | None = None
    ) -> tuple[float, ...]:
        """The ATTITUDE_OUTPUTS [N.m, T] for a unit quaternion q (scalar last) and the charge
        Q [C] (default: the parameter Q)."""
        A_BN = dcm(q_unit)
        M_B = self.torque_B(A_BN, w_B, st, B_N, Q)
        return (*M_B, *tmatvec(A_BN, M_B), *matvec(A_BN, B_N))

    def charge_outputs(self, q_unit: Quat, w_B: Vec3, st: OrbitState, B_N: Vec3) -> tuple[float, ...]:
        """The CHARGE_OUTPUTS [N.m/C]: the torque of a charge of 1 C, in N then in B (both
        models are linear in Q, so M = Q M_q)."""
        return self._per_coulomb(dcm(q_unit), w_B, st, B_N)

    def attitude_and_charge_outputs(
        self, q_unit: Quat, w_B: Vec3, st: OrbitState, B_N: Vec3, Q: float | None = None
    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """[N.m, T], [N.m/C] :meth:`attitude_outputs` and :meth:`charge_outputs` together, with
        one attitude matrix (the slave evaluates both at every exchange)."""
        A_BN = dcm(q_unit)
        M_B = self.torque_B(A_BN, w_B, st, B_N, Q)
        return (*M_B, *tmatvec(A_BN, M_B), *matvec(A_BN, B_N)), self._per_coulomb(A_BN, w_B, st, B_N)

    def _per_coulomb(self, A_BN, w_B: Vec3, st: OrbitState, B_N: Vec3) -> tuple[float, ...]:
        Mq_B = self.torque_B(A_BN, w_B, st, B_N, 1.0)
        return (*tmatvec(A_BN, Mq_B), *Mq_B)

    def outputs(self, t: float, q: Quat, w_B: Vec3, Q: float | None = None) -> dict[str, float]:
        """Every output at t [s] for the inputs q (any non-zero norm) and w_B [rad/s], and the
        charge Q [C] (default: the parameter Q)."""
        st, B_N = self.orbit(t)
        n = math.sqrt(sum(x * x for x in q))
        q_unit = (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
        att, per_coulomb = self.attitude_and_charge_outputs(q_unit, w_B, st, B_N, Q)
        values = dict(zip(ATTITUDE_OUTPUTS, att, strict=True))
        values.update(zip(ORBIT_OUTPUTS, self.orbit_outputs(st, B_N), strict=True))
        values.update(zip(CHARGE_OUTPUTS, per_coulomb, strict=True))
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
