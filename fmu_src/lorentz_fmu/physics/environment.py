"""The torques of the space environment beside the electric one (MODEL.md, "Other torques"):
gravity gradient, residual dipole, eddy currents, aerodynamic drag, solar radiation pressure,
and the projected area of the drum they need. Plain functions, SI.

Frames: N upper-case, B lower-case; A_BN = A(q) maps N components to B components.
Standard library only: this module ships inside the FMUs.
"""

import math

from .constants import AU, P_SUN_1AU, R_EARTH
from .vec import Vec3, cross, dot, norm


def gravity_gradient_torque(mu: float, r_B: Vec3, inertia: Vec3) -> Vec3:
    """N.m: the gravity-gradient torque in B on a body with principal moments ``inertia``
    [kg.m2] at position r_B [m] (the geocentric position in B components).

    M_B = (3 μ / |r|⁵) r_B × (I r_B)  (Wertz 1978, sec. 17.2.1, eq. 17-8; Markley & Crassidis
    2014, eq. 3.155), I = diag(Ix, Iy, Iz).
    """
    r = norm(r_B)
    scale = 3.0 * mu / (r**5)
    I_r = (inertia[0] * r_B[0], inertia[1] * r_B[1], inertia[2] * r_B[2])
    c = cross(r_B, I_r)
    return (scale * c[0], scale * c[1], scale * c[2])


def residual_dipole_torque(m_B: Vec3, B_B: Vec3) -> Vec3:
    """N.m: the torque m_B × B_B in B of a body-fixed magnetic dipole m_B [A.m2] in the field
    B_B [T] (Wertz 1978, sec. 17.2.3, eq. 17-15)."""
    return cross(m_B, B_B)


def eddy_coefficient_sphere(sigma: float, wall: float, radius: float) -> float:
    """N.m.s/T2: k_e = (2π/3) σ δ R⁴ of a thin spherical conducting shell (conductivity σ
    [S/m], wall δ [m], radius R [m]) spinning slowly in a uniform field.

    Derivation (MODEL.md): in the shell's frame the motional field (W × ρ) × B splits into
    ½ (W × B) × ρ, tangential and divergence-free, and a surface gradient, which the surface
    charge cancels. So K = ½ σ δ (W × B) × ρ, whose moment ½ ∫ ρ × K dA = (2π/3) σ δ R⁴ (W × B).
    Valid while the shell's own induction is small: ω τ ≪ 1 with τ = μ0 σ δ R / 3 (0.06 for the
    reference drum's shell at 3.56 rad/s, lowering the torque by about (ω τ)², 0.4%).
    """
    return (2.0 * math.pi / 3.0) * sigma * wall * radius**4


def eddy_torque(k_eddy: float, w_B: Vec3, B_B: Vec3) -> Vec3:
    """N.m: the eddy-current torque in B, M_B = k_e (W × B_B) × B_B = −k_e |B|² W_⊥, with W the
    body rate [rad/s], B_B the field [T] and k_e [N.m.s/T2] (:func:`eddy_coefficient_sphere`).
    It damps the rate component perpendicular to the field (Wertz 1978, sec. 17.2.3)."""
    c = cross(cross(w_B, B_B), B_B)
    return (k_eddy * c[0], k_eddy * c[1], k_eddy * c[2])


def drum_projected_area(d: float, h: float, axis_B: Vec3, flow_B: Vec3) -> float:
    """m2: the area of a drum (axis along ``axis_B``, diameter d [m], length h [m]) projected
    on a plane normal to ``flow_B`` (any non-zero length): A_p = (π d²/4)|cos φ| + d h sin φ,
    φ the angle between the axis and the flow (one end face plus the side's silhouette)."""
    c = dot(axis_B, flow_B) / (norm(axis_B) * norm(flow_B))
    c = max(-1.0, min(1.0, c))
    return 0.25 * math.pi * d * d * abs(c) + d * h * math.sqrt(1.0 - c * c)


def relative_wind_N(r_N: Vec3, v_N: Vec3, omega_earth: float) -> Vec3:
    """m/s: the velocity relative to an atmosphere turning with the Earth, v_r = v_N − ω_E Z × r_N
    (Vallado 2013, eq. 8-27)."""
    return (v_N[0] + omega_earth * r_N[1], v_N[1] - omega_earth * r_N[0], v_N[2])


def aerodynamic_force(rho: float, CD: float, area: float, v_rel: Vec3) -> Vec3:
    """N: the drag F = −½ ρ C_D A_p |v_r| v_r, in the frame of v_rel [m/s] (Vallado 2013,
    eq. 8-28), for density ρ [kg/m3] and projected area A_p [m2]."""
    s = -0.5 * rho * CD * area * norm(v_rel)
    return (s * v_rel[0], s * v_rel[1], s * v_rel[2])


def solar_pressure_force(CR: float, area: float, sun_unit: Vec3, sun_distance: float) -> Vec3:
    """N: F = −P (1 AU / d_sun)² C_R A_p ŝ, in the frame of the unit vector ŝ from the satellite
    to the Sun, with P = 4.56e-6 N/m2 at 1 AU, the distance d_sun [m] and the projected area
    A_p [m2] (Wertz 1978, sec. 17.2.3; Vallado 2013, eq. 8-44 with the cannonball C_R)."""
    s = -P_SUN_1AU * (AU / sun_distance) ** 2 * CR * area
    return (s * sun_unit[0], s * sun_unit[1], s * sun_unit[2])


def pressure_torque(cp_B: Vec3, F_B: Vec3) -> Vec3:
    """N.m: M_B = c_p × F_B, a force F_B [N] applied at the centre of pressure c_p [m] (from
    the centre of mass, body frame)."""
    return cross(cp_B, F_B)


def illumination_cylindrical(r_N: Vec3, sun_unit_N: Vec3, radius: float = R_EARTH) -> float:
    """1: 1.0 if the satellite at r_N [m] is lit, 0.0 inside the Earth's cylindrical shadow,
    the points behind the Earth (r·ŝ < 0) within ``radius`` [m] of the Earth-Sun line
    (Vallado 2013, sec. 5.3, the cylindrical model); ŝ the geocentric unit vector to the Sun."""
    along = dot(r_N, sun_unit_N)
    if along >= 0.0:
        return 1.0
    perp = (r_N[0] - along * sun_unit_N[0], r_N[1] - along * sun_unit_N[1], r_N[2] - along * sun_unit_N[2])
    return 0.0 if norm(perp) < radius else 1.0
