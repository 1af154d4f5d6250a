"""Electric (Lorentz) torque on a charged satellite, in B.

Two models:

- :func:`report_torque`, the report's model (50)-(52) (Beletskii & Khentov 1985 via
  Abdel-Aziz 2007), with the readings of MODEL.md: D = Q B0 / (4 r³) with B0 the dipole
  constant [T.m3] (reading 3), the factor 4 of (52) kept (erratum 2: (60)-(65) drop it),
  and w_g = ω_E β_B (w_g along β, magnitude the Earth's rate).
- :func:`charge_moment_torque`, the first-principles model: the Lorentz force summed
  over the charge, in the co-rotating plasma's electric field.

Standard library only: this module ships inside the FMUs.
"""

from .vec import Mat3, Vec3, cross, matvec, norm


def report_torque(
    A_BN: Mat3,
    w_B: Vec3,
    B_N: Vec3,
    r: float,
    Q: float,
    d: float,
    h: float,
    B0: float,
    omega_earth: float,
) -> Vec3:
    """N.m: M_L = (W + w_g) × (S β_B) of (50), (58), in B.

    A_BN: A(q); w_B [rad/s]: body rate W; B_N [T]: field in N (only its direction β (46)
    enters); r [m]; Q [C]; d, h [m]: diameter and length of the charged shell (axis on
    body z); B0 [T.m3]; omega_earth [rad/s].
    S = diag(4Dd², 4Dd², 4Dh²) (52), D = Q B0 / (4 r³); β_B = A β (53)-(57).
    """
    B = norm(B_N)
    beta_B = matvec(A_BN, (B_N[0] / B, B_N[1] / B, B_N[2] / B))
    four_D = Q * B0 / (r * r * r)  # 4D of (52), reading 3
    s_beta = (four_D * d * d * beta_B[0], four_D * d * d * beta_B[1], four_D * h * h * beta_B[2])
    rate = (
        w_B[0] + omega_earth * beta_B[0],
        w_B[1] + omega_earth * beta_B[1],
        w_B[2] + omega_earth * beta_B[2],
    )
    return cross(rate, s_beta)


def shell_charge_moments(Q: float, d: float, h: float, c_B: Vec3 = (0.0, 0.0, 0.0)) -> tuple[Vec3, Mat3]:
    """(C.m, C.m2): first moment Q ρ_q and second moment J = ∫ ρ ρᵀ dq of the charge, in B.

    A uniformly charged thin cylindrical shell, diameter d, length h, axis along body z,
    centred at c_B from the centre of mass: J = Q diag(d²/8, d²/8, h²/12) + Q c cᵀ
    (MODEL.md; the parallel-axis term because ρ = c + ρ' and ∫ ρ' dq = 0).
    """
    cx, cy, cz = c_B
    jt, ja = Q * d * d / 8.0, Q * h * h / 12.0
    J = (
        (jt + Q * cx * cx, Q * cx * cy, Q * cx * cz),
        (Q * cy * cx, jt + Q * cy * cy, Q * cy * cz),
        (Q * cz * cx, Q * cz * cy, ja + Q * cz * cz),
    )
    return (Q * cx, Q * cy, Q * cz), J


def charge_moment_torque(
    A_BN: Mat3,
    w_B: Vec3,
    r_N: Vec3,
    v_N: Vec3,
    B_N: Vec3,
    Q: float,
    d: float,
    h: float,
    omega_earth: float,
    c_B: Vec3 = (0.0, 0.0, 0.0),
) -> Vec3:
    """N.m: M = Q ρ_q × ((V - ω_E × r') × B) + (W - ω_E) × (J B), in B (MODEL.md).

    Each charge element dq at body position ρ moves at V + W × ρ through B, in the
    co-rotating plasma's field E = -(ω_E × r') × B, so
    dF = dq [(V - ω_E × r') + (W - ω_E) × ρ] × B (field uniform over the body).
    r_N [m], v_N [m/s], B_N [T] in N; w_B [rad/s]; c_B [m] the charge centre's offset in B.
    """
    q_rho, J = shell_charge_moments(Q, d, h, c_B)
    B_B = matvec(A_BN, B_N)
    omega_N = (0.0, 0.0, omega_earth)
    omega_B = (A_BN[0][2] * omega_earth, A_BN[1][2] * omega_earth, A_BN[2][2] * omega_earth)
    rel = (w_B[0] - omega_B[0], w_B[1] - omega_B[1], w_B[2] - omega_B[2])
    M = cross(rel, matvec(J, B_B))
    if q_rho != (0.0, 0.0, 0.0):
        corot = cross(omega_N, r_N)
        v_rel = (v_N[0] - corot[0], v_N[1] - corot[1], v_N[2] - corot[2])
        m1 = cross(q_rho, matvec(A_BN, cross(v_rel, B_N)))
        M = (M[0] + m1[0], M[1] + m1[1], M[2] + m1[2])
    return M
