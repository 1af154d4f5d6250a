"""Kepler orbit with the secular drift of J2: the node, the perigee and the mean anomaly move
at constant rates, the orbit is a Kepler ellipse at every instant.

Standard library only: this module ships inside the FMUs.

Rates (Vallado, Fundamentals of Astrodynamics and Applications, 4th ed., eq. 9-41; Kozai
1959), with n = sqrt(μ/a³), p = a(1 − e²), k = J2 (R_E/p)²:

    dΩ/dt = −(3/2) n k cos i
    dω/dt =  (3/4) n k (4 − 5 sin² i)
    dM/dt =  n [1 + (3/4) k sqrt(1 − e²) (3 cos² i − 1)]      (3 cos² i − 1 = 2 − 3 sin² i)

These hold for mean elements. What is left out: J2's short-period terms (order
J2 R_E²/a = 6.2 km in position at a = 7128 km), the long-period terms and J2² (relative 1e-3
of the rates), higher zonals, drag. Elements given as osculating values at t = 0 differ from
the mean ones by the short-period terms: in e, i, Ω, ω, M that gives a bounded error of the
same order (measured 16 km over a day at 750 km, 25°, against a numerical J2 integration); in
a it changes the mean motion by (3/2) δa/a and so grows along-track, by up to 1.5 δa n t
(up to 230 km a day at 750 km, 25°): :func:`mean_elements` removes it to first order.
"""

import math
from typing import NamedTuple

from .constants import R_EARTH
from .orbit import Elements, OrbitState, initial_mean_anomaly, propagate

J2_EARTH = (
    1.08262668e-3  # 1, Earth's second zonal harmonic, −√5 C̄20 of EGM-96 (the value of Vallado and issue 12)
)


class J2Rates(NamedTuple):
    """Secular rates of the mean elements under J2."""

    raan_dot: float  # rad/s, dΩ/dt
    argp_dot: float  # rad/s, dω/dt
    mean_anomaly_dot: float  # rad/s, dM/dt (the mean motion with its J2 correction)


def j2_rates(
    a: float, e: float, inc: float, mu: float, j2: float = J2_EARTH, r_eq: float = R_EARTH
) -> J2Rates:
    """rad/s: the secular rates of Ω, ω and M of a mean orbit (a [m], e, inc [rad], μ [m³/s²])."""
    n = math.sqrt(mu / (a * a * a))
    p = a * (1.0 - e * e)
    k = j2 * (r_eq / p) ** 2
    ci = math.cos(inc)
    s2 = 1.0 - ci * ci
    return J2Rates(
        -1.5 * n * k * ci,
        0.75 * n * k * (4.0 - 5.0 * s2),
        n * (1.0 + 0.75 * k * math.sqrt(1.0 - e * e) * (2.0 - 3.0 * s2)),
    )


def elements_at(
    el: Elements, t: float, j2: float = J2_EARTH, r_eq: float = R_EARTH
) -> tuple[Elements, float]:
    """(elements with Ω and ω advanced to t [s], M(t) [rad]): the secular drift from the mean
    elements ``el`` that hold at t = 0 (f0 then still the true anomaly at t = 0)."""
    rates = j2_rates(el.a, el.e, el.inc, el.mu, j2, r_eq)
    drifted = el._replace(raan=el.raan + rates.raan_dot * t, argp=el.argp + rates.argp_dot * t)
    return drifted, initial_mean_anomaly(el) + rates.mean_anomaly_dot * t


def propagate_j2(
    el: Elements, t: float, M0: float | None = None, j2: float = J2_EARTH, r_eq: float = R_EARTH
) -> OrbitState:
    """Position and velocity in N at t [s] for mean elements ``el`` at t = 0, under J2's secular
    drift: Ω, ω and M advance linearly (:func:`j2_rates`), then Kepler (:func:`orbit.propagate`).

    The result is :class:`orbit.OrbitState`; its velocity is the Kepler velocity of the drifting
    ellipse, which differs from dr/dt of the drifting position by ω̇, Ω̇ and the J2 part of Ṁ
    times r (15 m/s at 750 km); both are within J2's short-period velocity terms (measured 14 and
    18 m/s from a numerical J2 integration at 25° and 98.4°, 0.2% of 7.5 km/s). f is the true
    anomaly from the drifted perigee, continuous from f0.
    Pass ``M0`` (from :func:`orbit.initial_mean_anomaly`) to skip recomputing it.
    """
    rates = j2_rates(el.a, el.e, el.inc, el.mu, j2, r_eq)
    if M0 is None:
        M0 = initial_mean_anomaly(el)
    drifted = el._replace(raan=el.raan + rates.raan_dot * t, argp=el.argp + rates.argp_dot * t)
    # propagate() at its t = 0 takes M = M0 as given: hand it the J2-drifted mean anomaly.
    return propagate(drifted, 0.0, M0 + rates.mean_anomaly_dot * t)


def mean_elements(el: Elements, j2: float = J2_EARTH, r_eq: float = R_EARTH) -> Elements:
    """Elements with the semi-major axis made mean to first order in J2 (Kozai 1959, the
    short-period part of a), the others kept: the osculating values at t = 0 in ``el``.

    a_mean = a − (J2 R_E²/a) [(1 − (3/2) sin² i)((a/r)³ − (1 − e²)^(−3/2))
                              + (3/2) sin² i (a/r)³ cos 2(ω + f)].
    The other elements' short-period parts stay bounded (≤ J2 R_E²/a in position); that of a,
    left in, changes the mean motion by (3/2) δa/a and so grows along-track.
    """
    e, f = el.e, el.f0
    r_over_a = (1.0 - e * e) / (1.0 + e * math.cos(f))
    ar3 = r_over_a**-3
    s2 = math.sin(el.inc) ** 2
    da = (j2 * r_eq * r_eq / el.a) * (
        (1.0 - 1.5 * s2) * (ar3 - (1.0 - e * e) ** -1.5) + 1.5 * s2 * ar3 * math.cos(2.0 * (el.argp + f))
    )
    return el._replace(a=el.a - da)
