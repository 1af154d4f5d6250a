"""Two-body (Keplerian) orbit from classical elements, report section 2.1, (21)-(33).

Standard library only: this module ships inside the FMUs.
"""

import math
from typing import NamedTuple

from .constants import MU_EARTH
from .vec import Mat3, Vec3

TWO_PI = 2.0 * math.pi


class Elements(NamedTuple):
    """Classical orbital elements at t = 0 (SI)."""

    a: float  # m, semi-major axis
    e: float  # 1, eccentricity, 0 <= e < 1
    inc: float  # rad, inclination I
    raan: float  # rad, right ascension of the ascending node Ω
    argp: float  # rad, argument of perigee ω
    f0: float  # rad, true anomaly at t = 0
    mu: float = MU_EARTH  # m3/s2


class OrbitState(NamedTuple):
    """Position and velocity in N at one time."""

    r_N: Vec3  # m, position r' in N
    v_N: Vec3  # m/s, velocity V in N
    f: float  # rad, true anomaly, continuous (not wrapped) from f0
    r: float  # m, geocentric distance |r'|
    i_o: Vec3  # 1, unit vector along r' in N (first row of R, (31))


def _wrap_pi(angle: float) -> float:
    """rad: the angle reduced to [-π, π)."""
    return (angle + math.pi) % TWO_PI - math.pi


def solve_kepler(M: float, e: float) -> float:
    """rad: eccentric anomaly E solving E - e sin E = M (Kepler's equation), for 0 <= e < 1.

    Newton's method from Danby's start E0 = M + 0.85 e sign(sin M), which converges for
    every M and 0 <= e < 1 (Danby, Fundamentals of Celestial Mechanics, 2nd ed., §6.6).
    M is reduced to [-π, π) first and E is returned in the same branch.
    """
    M = _wrap_pi(M)
    E = M + 0.85 * e * math.copysign(1.0, math.sin(M)) if e > 0.0 else M
    for _ in range(60):
        delta = (E - e * math.sin(E) - M) / (1.0 - e * math.cos(E))
        E -= delta
        if abs(delta) <= 4e-16 * max(1.0, abs(E)):
            break
    return E


def eccentric_from_true(f: float, e: float) -> float:
    """rad: eccentric anomaly E of the true anomaly f, in the same branch (-π, π]."""
    return 2.0 * math.atan2(math.sqrt(1.0 - e) * math.sin(0.5 * f), math.sqrt(1.0 + e) * math.cos(0.5 * f))


def mean_motion(a: float, mu: float = MU_EARTH) -> float:
    """rad/s: n = sqrt(μ / a³)."""
    return math.sqrt(mu / (a * a * a))


def period(a: float, mu: float = MU_EARTH) -> float:
    """s: orbital period 2π / n."""
    return TWO_PI / mean_motion(a, mu)


def rotation_N_to_orbit(inc: float, raan: float, u: float) -> Mat3:
    """1: R(I, Ω, u) of (21)-(29), Z-X-Z rotation with argument of latitude u = ω + f.

    Its rows are the orbital-frame unit vectors i_o (radial), j_o (along-track), k_o
    (orbit normal) written in N, (31)-(33).
    """
    cO, sO = math.cos(raan), math.sin(raan)
    ci, si = math.cos(inc), math.sin(inc)
    cu, su = math.cos(u), math.sin(u)
    return (
        (cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si),
        (-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si),
        (sO * si, -cO * si, ci),
    )


def initial_mean_anomaly(el: Elements) -> float:
    """rad: mean anomaly M0 at t = 0, keeping the whole turns of f0 so that f(0) = f0."""
    f0_red = _wrap_pi(el.f0)
    E0 = eccentric_from_true(f0_red, el.e)
    return E0 - el.e * math.sin(E0) + (el.f0 - f0_red)


def propagate(el: Elements, t: float, M0: float | None = None) -> OrbitState:
    """Position and velocity in N at time t [s] for elements that hold at t = 0.

    M(t) = M0 + n t; Kepler's equation for E; f from E; r = a(1 - e cos E);
    r' = r i_o; V = sqrt(μ/p) (e sin f i_o + (1 + e cos f) j_o), p = a(1 - e²).
    Pass ``M0`` (from :func:`initial_mean_anomaly`) to skip recomputing it.
    """
    a, e = el.a, el.e
    if M0 is None:
        M0 = initial_mean_anomaly(el)
    M = M0 + mean_motion(a, el.mu) * t
    M_red = _wrap_pi(M)
    E = solve_kepler(M_red, e)
    cE, sE = math.cos(E), math.sin(E)
    one_m_ecE = 1.0 - e * cE
    root = math.sqrt(1.0 - e * e)
    cf = (cE - e) / one_m_ecE
    sf = root * sE / one_m_ecE
    # M and f agree at every multiple of π, so the turns of M are the turns of f.
    f = math.atan2(sf, cf) + (M - M_red)
    r = a * one_m_ecE
    cw, sw = math.cos(el.argp), math.sin(el.argp)
    u_cos = cw * cf - sw * sf  # cos(ω + f)
    u_sin = sw * cf + cw * sf  # sin(ω + f)
    u = math.atan2(u_sin, u_cos)
    i_o, j_o, _ = rotation_N_to_orbit(el.inc, el.raan, u)
    vscale = math.sqrt(el.mu / (a * (1.0 - e * e)))
    vr = vscale * e * sf
    vt = vscale * (1.0 + e * cf)
    r_N = (r * i_o[0], r * i_o[1], r * i_o[2])
    v_N = (
        vr * i_o[0] + vt * j_o[0],
        vr * i_o[1] + vt * j_o[1],
        vr * i_o[2] + vt * j_o[2],
    )
    return OrbitState(r_N, v_N, f, r, i_o)
