"""Quaternion attitude: Shuster's matrix A(q), kinematics (6) and Euler's equations (5).

Convention (kept everywhere): q = (q1, q2, q3, q4), scalar q4 LAST, unit norm; A(q) maps
N components to B components, v_B = A(q) v_N.

Standard library only: this module ships inside the FMUs.
"""

import math

from .vec import Mat3, Vec3, tmatvec

Quat = tuple[float, float, float, float]
STATE_NAMES = ("q1", "q2", "q3", "q4", "wx", "wy", "wz")  # the attitude state, in this order everywhere


def dcm(q: Quat) -> Mat3:
    """1: A(q), the rotation from N to B (Shuster 1993, J. Astronaut. Sci. 41(4), eq. 161).

    Erratum: the report's (4) and (53) print A23 = 2(q1q3 + q4q2) and A32 = 2(q1q3 - q4q2);
    they must be 2(q2q3 + q1q4) and 2(q2q3 - q1q4), or A is not orthogonal.
    """
    q1, q2, q3, q4 = q
    s1, s2, s3, s4 = q1 * q1, q2 * q2, q3 * q3, q4 * q4
    return (
        (s1 - s2 - s3 + s4, 2.0 * (q1 * q2 + q3 * q4), 2.0 * (q1 * q3 - q2 * q4)),
        (2.0 * (q1 * q2 - q3 * q4), -s1 + s2 - s3 + s4, 2.0 * (q2 * q3 + q1 * q4)),
        (2.0 * (q1 * q3 + q2 * q4), 2.0 * (q2 * q3 - q1 * q4), -s1 - s2 + s3 + s4),
    )


def quat_norm(q: Quat) -> float:
    """1: Euclidean norm of q."""
    return math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def normalize(q: Quat) -> Quat:
    """1: q / |q| (|q| must be finite and non-zero)."""
    n = quat_norm(q)
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quat_rate(q: Quat, w_B: Vec3) -> Quat:
    """1/s: q̇ of (6) for body rate w_B = (p, q, r) [rad/s]; consistent with dA/dt = -[W×]A."""
    q1, q2, q3, q4 = q
    p, qq, r = w_B
    return (
        0.5 * (p * q4 - qq * q3 + r * q2),
        0.5 * (qq * q4 - r * q1 + p * q3),
        0.5 * (r * q4 - p * q2 + qq * q1),
        -0.5 * (p * q1 + qq * q2 + r * q3),
    )


def euler_rate(w_B: Vec3, M_B: Vec3, inertia: Vec3) -> Vec3:
    """rad/s2: ω̇ of Euler's equations (5) about principal axes, Ix ṗ = Mx + (Iy - Iz) q r, cyclic."""
    p, q, r = w_B
    Ix, Iy, Iz = inertia
    return (
        (M_B[0] + (Iy - Iz) * q * r) / Ix,
        (M_B[1] + (Iz - Ix) * r * p) / Iy,
        (M_B[2] + (Ix - Iy) * p * q) / Iz,
    )


def angular_momentum_N(q: Quat, w_B: Vec3, inertia: Vec3) -> Vec3:
    """N.m.s: H in N, Aᵀ(q) I ω."""
    return tmatvec(dcm(q), (inertia[0] * w_B[0], inertia[1] * w_B[1], inertia[2] * w_B[2]))


def kinetic_energy(w_B: Vec3, inertia: Vec3) -> float:
    """J: ½ (Ix p² + Iy q² + Iz r²)."""
    return 0.5 * (inertia[0] * w_B[0] ** 2 + inertia[1] * w_B[1] ** 2 + inertia[2] * w_B[2] ** 2)


def rigid_body_rhs(
    inertia: Vec3,
    M_B: Vec3,
    M_N: Vec3,
    dM_B: Vec3 = (0.0, 0.0, 0.0),
    dM_N: Vec3 = (0.0, 0.0, 0.0),
    t0: float = 0.0,
):
    """The right-hand side f(t, y) of (5) and (6) for y = [q1, q2, q3, q4, wx, wy, wz].

    The torque is M_B (in B) plus M_N (in N) rotated into B with the attitude of each
    evaluation; f returns [1/s] x4 and [rad/s2] x3. Each torque varies linearly from its
    value at t0 with the rates dM_B, dM_N [N.m/s] (zero: held constant).
    """
    if any(dM_B) or any(dM_N):
        return _ramped_rhs(inertia, M_B, M_N, dM_B, dM_N, t0)
    Ix, Iy, Iz = inertia
    kx, ky, kz = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    bx, by, bz = M_B
    NX, NY, NZ = M_N
    if NX == 0.0 and NY == 0.0 and NZ == 0.0:
        ax, ay, az = bx / Ix, by / Iy, bz / Iz

        def f(t: float, y: list[float]) -> list[float]:
            q1, q2, q3, q4, p, q, r = y
            return [
                0.5 * (p * q4 - q * q3 + r * q2),
                0.5 * (q * q4 - r * q1 + p * q3),
                0.5 * (r * q4 - p * q2 + q * q1),
                -0.5 * (p * q1 + q * q2 + r * q3),
                ax + kx * q * r,
                ay + ky * r * p,
                az + kz * p * q,
            ]

        return f

    # An N-frame torque, rotated into B at every evaluation (with zero rates: held).
    return _ramped_rhs(inertia, M_B, M_N, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)


def _ramped_rhs(inertia: Vec3, M_B: Vec3, M_N: Vec3, dM_B: Vec3, dM_N: Vec3, t0: float):
    """f(t, y) with M_B + s dM_B + A(q) (M_N + s dM_N), s = t - t0, rows of Shuster's matrix."""
    Ix, Iy, Iz = inertia
    kx, ky, kz = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    bx, by, bz = M_B
    NX, NY, NZ = M_N
    dbx, dby, dbz = dM_B
    dNX, dNY, dNZ = dM_N

    def f(t: float, y: list[float]) -> list[float]:
        q1, q2, q3, q4, p, q, r = y
        s = t - t0
        nx, ny, nz = NX + dNX * s, NY + dNY * s, NZ + dNZ * s
        s1, s2, s3, s4 = q1 * q1, q2 * q2, q3 * q3, q4 * q4
        mx = (
            bx
            + dbx * s
            + (s1 - s2 - s3 + s4) * nx
            + 2.0 * ((q1 * q2 + q3 * q4) * ny + (q1 * q3 - q2 * q4) * nz)
        )
        my = (
            by
            + dby * s
            + 2.0 * ((q1 * q2 - q3 * q4) * nx + (q2 * q3 + q1 * q4) * nz)
            + (-s1 + s2 - s3 + s4) * ny
        )
        mz = (
            bz
            + dbz * s
            + 2.0 * ((q1 * q3 + q2 * q4) * nx + (q2 * q3 - q1 * q4) * ny)
            + (-s1 - s2 + s3 + s4) * nz
        )
        return [
            0.5 * (p * q4 - q * q3 + r * q2),
            0.5 * (q * q4 - r * q1 + p * q3),
            0.5 * (r * q4 - p * q2 + q * q1),
            -0.5 * (p * q1 + q * q2 + r * q3),
            mx / Ix + kx * q * r,
            my / Iy + ky * r * p,
            mz / Iz + kz * p * q,
        ]

    return f


def project_unit_quaternion(y: list[float]) -> None:
    """Renormalize y[0:4] in place: the quaternion's norm is a first integral of (6), and
    projecting onto it after each step keeps the method's order (Hairer, Lubich & Wanner,
    Geometric Numerical Integration, 2nd ed., IV.4) and the norm at round-off."""
    n = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3])
    y[0] /= n
    y[1] /= n
    y[2] /= n
    y[3] /= n
