"""J2 secular drift against a numerical integration of the two-body plus J2 acceleration."""

import math

import numpy as np
import pytest
from lorentz_fmu.physics.constants import DEG, MU_EARTH, R_EARTH
from lorentz_fmu.physics.orbit import Elements, initial_mean_anomaly, period, propagate
from lorentz_fmu.physics.orbit_j2 import J2_EARTH, j2_rates, mean_elements, propagate_j2
from scipy.integrate import solve_ivp

DAY = 86400.0  # s
KM = 1e3  # m

REFERENCE = Elements(7128137.0, 0.001, 25 * DEG, 30 * DEG, 40 * DEG, 10 * DEG)  # MODEL.md's orbit
ECCENTRIC = Elements(7500e3, 0.05, 25 * DEG, 30 * DEG, 40 * DEG, 10 * DEG)  # ω well defined
SUN_SYNCHRONOUS = Elements(7128137.0, 0.001, 98.4 * DEG, 30 * DEG, 40 * DEG, 10 * DEG)


def _acceleration(t, y):
    """m/s²: two-body plus J2 (Vallado, 4th ed., eq. 8-30), the Z axis being the Earth's."""
    r = y[:3]
    rn = math.sqrt(r @ r)
    z2 = (r[2] / rn) ** 2
    k = -1.5 * J2_EARTH * MU_EARTH * R_EARTH**2 / rn**5
    a = -MU_EARTH * r / rn**3 + k * np.array([r[0] * (1 - 5 * z2), r[1] * (1 - 5 * z2), r[2] * (3 - 5 * z2)])
    return np.concatenate([y[3:], a])


def _osculating(r, v):
    """(a, e, I, Ω, ω) rows of position and velocity rows (numpy), Vallado's RV2COE."""
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=1)
    rn = np.linalg.norm(r, axis=1)
    v2 = np.sum(v * v, axis=1)
    node = np.cross(np.array([0.0, 0.0, 1.0]), h)
    ev = ((v2 - MU_EARTH / rn)[:, None] * r - np.sum(r * v, axis=1)[:, None] * v) / MU_EARTH
    a = 1.0 / (2.0 / rn - v2 / MU_EARTH)
    e = np.linalg.norm(ev, axis=1)
    inc = np.arccos(h[:, 2] / hn)
    raan = np.unwrap(np.arctan2(node[:, 1], node[:, 0]))
    argp = np.unwrap(np.arctan2(np.sum(np.cross(node, ev) * h, axis=1) / hn, np.sum(node * ev, axis=1)))
    return a, e, inc, raan, argp


def _integrate(el, duration, samples):
    s0 = propagate(el, 0.0)
    t = np.linspace(0.0, duration, samples)
    sol = solve_ivp(
        _acceleration, (0.0, duration), np.array(s0.r_N + s0.v_N), method="DOP853",
        rtol=1e-12, atol=1e-6, t_eval=t,
    )  # fmt: skip
    assert sol.success
    return t, sol.y[:3].T, sol.y[3:].T


def _mean_rate(t, x, P):
    """rad/s: the drift of x between its averages over the first and the last orbital period
    (averaging over a period removes the short-period terms of J2)."""
    first, last = t <= t[0] + P, t >= t[-1] - P
    return (x[last].mean() - x[first].mean()) / (t[last].mean() - t[first].mean())


@pytest.mark.parametrize(
    "el, check_argp",
    [(REFERENCE, False), (ECCENTRIC, True), (SUN_SYNCHRONOUS, False)],
    ids=["reference", "eccentric", "sun-synchronous"],
)
def test_secular_rates_match_a_numerical_integration_over_a_day(el, check_argp):
    # For e = 0.001 the osculating ω swings by ~J2 (R_E/a)²/e ~ 1 rad within an orbit and has
    # no useful mean; its rate is checked on the e = 0.05 orbit. The rates hold for mean
    # elements, and differ from those of the osculating ones by O(J2) relative (≤ 0.3% here).
    t, r, v = _integrate(el, DAY, 20001)
    _, _, _, raan, argp = _osculating(r, v)
    P = period(el.a)
    rates = j2_rates(el.a, el.e, el.inc, el.mu)
    assert rates.raan_dot == pytest.approx(_mean_rate(t, raan, P), rel=0.01)
    if check_argp:
        assert rates.argp_dot == pytest.approx(_mean_rate(t, argp, P), rel=0.01)


def test_sun_synchronous_node_turns_with_the_sun():
    # A sun-synchronous node turns 360° in a tropical year, 0.9856°/day; the design tables of
    # sun-synchronous orbits give 98.4° for 750 km circular.
    rate = j2_rates(SUN_SYNCHRONOUS.a, 0.0, SUN_SYNCHRONOUS.inc, MU_EARTH).raan_dot
    assert rate * DAY / DEG == pytest.approx(360.0 / 365.2422, rel=0.01)


@pytest.mark.parametrize("el", [REFERENCE, ECCENTRIC, SUN_SYNCHRONOUS], ids=["reference", "eccentric", "sso"])
def test_position_stays_within_the_short_period_amplitude_over_a_day(el):
    # What the secular model leaves out is of order J2 R_E²/a in position (6.2 km at 7128 km):
    # J2's short-period terms proper (Hill's equations with J2's 2n forcing give radial
    # (1/4) sin² i and along-track (1/8) sin² i times J2 R_E²/a, small), and mainly what comes
    # of taking osculating elements at t = 0 as mean ones: the osculating e of a near-circular
    # orbit carries J2's forced eccentricity δe ~ J2 (R_E/a)², which the Kepler ellipse turns
    # into a free oscillation of a δe radially and 2 a δe along-track, plus the constant offset
    # of the mean radius from a (~ J2 R_E²/a). Bound: 4 J2 R_E²/a (measured for the reference
    # orbit: radial 13.6 km, along-track 14.5 km, cross-track 2.9 km, whole 16.4 km =
    # 2.65 J2 R_E²/a). It must not grow: the last orbit's largest difference within 10% of the
    # first's (a 1e-5 error in dM/dt would add 6 km a day). Without mean_elements' correction of
    # a the along-track error grows by 33 km a day here (190 km sun-synchronous); without J2 at
    # all the difference reaches 1,000-1,200 km.
    t, r, v = _integrate(el, DAY, 4001)
    mean = mean_elements(el)
    M0 = initial_mean_anomaly(mean)
    states = [propagate_j2(mean, tk, M0) for tk in t]
    d = np.array([np.linalg.norm(np.array(s.r_N) - r[k]) for k, s in enumerate(states)])
    scale = J2_EARTH * R_EARTH**2 / el.a
    assert d.max() < 4.0 * scale, f"{d.max() / KM:.2f} km"
    # the velocity likewise, within n times that bound (measured 14 m/s for the reference orbit)
    dv = max(np.linalg.norm(np.array(s.v_N) - v[k]) for k, s in enumerate(states))
    assert dv < 4.0 * scale * math.sqrt(MU_EARTH / el.a**3), f"{dv:.2f} m/s"
    P = period(el.a)
    first, last = d[t <= P].max(), d[t >= t[-1] - P].max()
    assert last < 1.1 * first + 0.1 * scale, f"first orbit {first / KM:.2f} km, last {last / KM:.2f} km"
    kepler = max(np.linalg.norm(np.array(propagate(el, tk).r_N) - r[k]) for k, tk in enumerate(t))
    assert kepler > 25.0 * scale  # J2's drift is far larger than the bound: the test can tell


@pytest.mark.slow
def test_position_over_ten_days():
    # Over ten days the first-order mean a leaves a residual of ~13 m (the orbit average of the
    # integrated a differs from mean_elements' by that much: second order in J2), a mean-motion
    # error of (3/2) 13 m / a = 2.7e-6, i.e. ~1.8 km a day along-track. Bound: the one-day bound
    # plus 3 km a day (measured: 36 km after ten days, 16 km in the first).
    t, r, _ = _integrate(REFERENCE, 10 * DAY, 20001)
    mean = mean_elements(REFERENCE)
    d = np.array([np.linalg.norm(np.array(propagate_j2(mean, tk).r_N) - r[k]) for k, tk in enumerate(t)])
    assert d.max() < 4.0 * J2_EARTH * R_EARTH**2 / REFERENCE.a + 10 * 3 * KM, f"{d.max() / KM:.2f} km"


def test_without_j2_it_is_kepler():
    for tk in (0.0, 1234.5, DAY):
        a = propagate_j2(REFERENCE, tk, j2=0.0)
        b = propagate(REFERENCE, tk)
        assert a.r_N == pytest.approx(b.r_N, abs=1e-6) and a.v_N == pytest.approx(b.v_N, abs=1e-9)
        assert a.f == pytest.approx(b.f, abs=1e-12)


def test_rates_formulas_at_the_critical_and_polar_inclinations():
    # dω/dt vanishes at the critical inclination 63.43° (sin² i = 4/5), dΩ/dt at 90°,
    # and the J2 part of dM/dt at 54.74° (sin² i = 2/3): properties of eq. 9-41, not its text.
    a, e = 7.5e6, 0.01
    n = math.sqrt(MU_EARTH / a**3)
    assert abs(j2_rates(a, e, math.asin(math.sqrt(0.8)), MU_EARTH).argp_dot) < 1e-20
    assert abs(j2_rates(a, e, math.pi / 2, MU_EARTH).raan_dot) < 1e-20
    assert j2_rates(a, e, math.asin(math.sqrt(2 / 3)), MU_EARTH).mean_anomaly_dot == pytest.approx(
        n, rel=1e-15
    )
