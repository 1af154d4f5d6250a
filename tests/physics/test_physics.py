"""Physics modules against independent oracles (MODEL.md, "Independent checks worth having")."""

import math

import numpy as np
import pytest
from lorentz_fmu.physics import reference as ref
from lorentz_fmu.physics.attitude import dcm, quat_rate
from lorentz_fmu.physics.constants import B0_DIPOLE, MU_EARTH, OMEGA_EARTH, R_EARTH
from lorentz_fmu.physics.field import dipole_axis, dipole_field
from lorentz_fmu.physics.orbit import Elements, propagate, solve_kepler
from lorentz_fmu.physics.torque import charge_moment_torque, report_torque
from scipy.integrate import solve_ivp

rng = np.random.default_rng(20090101)


def random_quaternion() -> tuple[float, float, float, float]:
    q = rng.normal(size=4)
    return tuple(q / np.linalg.norm(q))


def test_dcm_orthogonal_with_det_plus_one():
    for _ in range(200):
        A = np.array(dcm(random_quaternion()))
        assert np.abs(A @ A.T - np.eye(3)).max() < 1e-15 * 10
        assert np.linalg.det(A) == pytest.approx(1.0, abs=1e-14)


def test_dcm_of_rotation_about_z_against_textbook():
    # Rotating B by θ about Z: v_B = R3(θ) v_N (Shuster 1993, eq. 161 with q = (0, 0, sin θ/2, cos θ/2)).
    th = 0.7
    A = np.array(dcm((0.0, 0.0, math.sin(th / 2), math.cos(th / 2))))
    R3 = np.array([[math.cos(th), math.sin(th), 0], [-math.sin(th), math.cos(th), 0], [0, 0, 1]])
    assert np.abs(A - R3).max() < 1e-15


def test_dcm_rate_against_kinematics_eq6():
    # dA/dt = -[W×] A, with q̇ from (6), by central differences.
    q = np.array(random_quaternion())
    w = rng.normal(size=3)
    dt = 1e-6
    qd = np.array(quat_rate(tuple(q), tuple(w)))
    dA = (np.array(dcm(tuple(q + qd * dt))) - np.array(dcm(tuple(q - qd * dt)))) / (2 * dt)
    wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    assert np.abs(dA + wx @ np.array(dcm(tuple(q)))).max() < 1e-8


FIELD_TOL_T = 0.05e-6  # T: the textbook value is given to 0.1 µT


def test_field_magnitude_on_magnetic_equator_and_pole():
    # 30.6 µT on the magnetic equator at the Earth's radius, twice that over a pole (Wertz, App. H).
    k_m = dipole_axis(ref.BETA_M, 0.3)
    i_eq = np.cross(k_m, [1.0, 0.0, 0.0])
    i_eq /= np.linalg.norm(i_eq)
    B_eq = dipole_field(tuple(i_eq), R_EARTH, k_m, B0_DIPOLE)
    B_pole = dipole_field(k_m, R_EARTH, k_m, B0_DIPOLE)
    assert np.linalg.norm(B_eq) == pytest.approx(30.6e-6, abs=FIELD_TOL_T)
    assert np.linalg.norm(B_pole) == pytest.approx(61.2e-6, abs=2 * FIELD_TOL_T)
    assert np.dot(B_eq, k_m) > 0  # northward on the magnetic equator (MODEL.md sign note)


def test_field_is_gradient_of_dipole_potential():
    # B = ∇(B0 k_m·r / r³) for a dipole (Jackson, Classical Electrodynamics, 3rd ed., eq. 5.56),
    # by central differences of the scalar potential: shares nothing with (20).
    k_m = np.array(dipole_axis(0.4, 1.1))
    r = np.array([4.1e6, -5.0e6, 2.2e6])

    def potential(x):
        return B0_DIPOLE * k_m @ x / np.linalg.norm(x) ** 3

    step = 1.0
    grad = np.array([(potential(r + step * e) - potential(r - step * e)) / (2 * step) for e in np.eye(3)])
    rn = np.linalg.norm(r)
    B = np.array(dipole_field(tuple(r / rn), rn, tuple(k_m), B0_DIPOLE))
    assert np.abs(B - grad).max() < 1e-9 * np.linalg.norm(B)


def test_kepler_equation_residual_over_eccentricities():
    for e in [0.0, 1e-3, 0.3, 0.7, 0.95, 0.999]:
        for M in np.linspace(-7, 7, 57):
            E = solve_kepler(M, e)
            resid = E - e * math.sin(E) - (M + math.pi) % (2 * math.pi) + math.pi
            assert abs(resid) < 1e-14


KEPLER_POS_TOL_M = 1.0  # m over a day


@pytest.mark.parametrize("e", [0.001, 0.3])
def test_kepler_position_against_two_body_integration(e):
    el = Elements(ref.A / (1 - e) * (1 - ref.E), e, ref.INC, ref.RAAN, ref.ARGP, ref.F0, MU_EARTH)
    s0 = propagate(el, 0.0)

    def two_body(t, y):
        r = y[:3]
        return np.concatenate([y[3:], -MU_EARTH * r / np.linalg.norm(r) ** 3])

    times = np.linspace(0.0, 86400.0, 25)
    sol = solve_ivp(
        two_body,
        (0, 86400.0),
        np.concatenate([s0.r_N, s0.v_N]),
        method="DOP853",
        rtol=1e-13,
        atol=1e-6,
        t_eval=times,
    )
    ours = np.array([propagate(el, t).r_N for t in times])
    assert np.abs(sol.y[:3].T - ours).max() < KEPLER_POS_TOL_M


def test_true_anomaly_continuous_and_f0_at_epoch():
    el = Elements(ref.A, 0.2, ref.INC, ref.RAAN, ref.ARGP, 3.0, MU_EARTH)
    f = np.array([propagate(el, t).f for t in np.linspace(0, 3 * ref.PERIOD, 3000)])
    assert f[0] == pytest.approx(3.0, abs=1e-14)
    assert np.all(np.diff(f) > 0) and f[-1] > 3.0 + 5.9 * math.pi


def eq63_65(beta_B, w, r, Q, d, h, B0, omega_earth):
    """(63)-(65) as printed, with the factor 4 of (52) restored (erratum 2): 4D = Q B0 / r³."""
    b1, b2, b3 = beta_B
    p, q, rr = w
    D4 = Q * B0 / r**3
    wg = omega_earth
    return np.array(
        [
            D4 * h**2 * b3 * (q + wg * b2) - D4 * d**2 * b2 * (rr + wg * b3),
            D4 * d**2 * b1 * (rr + wg * b3) - D4 * h**2 * b3 * (p + wg * b1),
            D4 * d**2 * (p * b2 - q * b1),
        ]
    )


TORQUE_REL_TOL = 1e-12


def test_report_torque_against_eq63_65():
    for _ in range(50):
        q = random_quaternion()
        A = dcm(q)
        w = tuple(rng.normal(size=3))
        B_N = tuple(rng.normal(size=3) * 2e-5)
        r, Q, d, h = 7.1e6, rng.uniform(-2, 2), rng.uniform(0, 3), rng.uniform(0, 3)
        M = np.array(report_torque(A, w, B_N, r, Q, d, h, B0_DIPOLE, OMEGA_EARTH))
        beta_B = np.array(A) @ (np.array(B_N) / np.linalg.norm(B_N))
        expected = eq63_65(beta_B, w, r, Q, d, h, B0_DIPOLE, OMEGA_EARTH)
        assert np.abs(M - expected).max() <= TORQUE_REL_TOL * np.abs(expected).max()


def test_report_torque_perpendicular_to_W_when_earth_does_not_turn():
    for _ in range(50):
        A = dcm(random_quaternion())
        w = rng.normal(size=3)
        M = np.array(
            report_torque(A, tuple(w), tuple(rng.normal(size=3)), 7e6, 1.0, 1.0, 1.45, B0_DIPOLE, 0.0)
        )
        assert abs(M @ w) < 1e-13 * np.linalg.norm(M) * np.linalg.norm(w)


def shell_lorentz_torque(A, w, r_N, v_N, B_N, Q, d, h, omega_earth, c_B, n_phi=96, n_z=400):
    """N.m: the Lorentz force summed over a discretized uniformly charged cylindrical shell,
    in the co-rotating plasma's field, E = -(ω_E × r) × B (no moments, no closed form)."""
    A = np.array(A)
    phi = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    z = (np.arange(n_z) + 0.5) / n_z * h - h / 2
    P, Zg = np.meshgrid(phi, z)
    rho_B = np.stack([d / 2 * np.cos(P).ravel(), d / 2 * np.sin(P).ravel(), Zg.ravel()], axis=1) + c_B
    dq = Q / rho_B.shape[0]
    rho_N = rho_B @ A  # Aᵀ ρ for each row
    w_N = A.T @ w
    omega_N = np.array([0.0, 0.0, omega_earth])
    v_elem = v_N + np.cross(w_N, rho_N)
    v_plasma = np.cross(omega_N, r_N + rho_N)
    F_N = dq * np.cross(v_elem - v_plasma, B_N)
    return A @ np.cross(rho_N, F_N).sum(axis=0)


SHELL_REL_TOL = 1e-4  # the midpoint sum converges as 1/n_z²: ~1e-6 here


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.05, -0.02, 0.1)])
def test_charge_moment_torque_against_shell_sum(offset):
    el = Elements(ref.A, ref.E, ref.INC, ref.RAAN, ref.ARGP, ref.F0)
    st = propagate(el, 1234.0)
    B_N = np.array(dipole_field(st.i_o, st.r, dipole_axis(ref.BETA_M, 0.2), B0_DIPOLE))
    q = random_quaternion()
    w = np.array([0.3, -0.2, 3.56])
    A = dcm(q)
    ours = np.array(
        charge_moment_torque(
            A, tuple(w), st.r_N, st.v_N, tuple(B_N), 1.0, ref.D_SHELL, ref.H_SHELL, OMEGA_EARTH, offset
        )
    )
    summed = shell_lorentz_torque(
        A,
        w,
        np.array(st.r_N),
        np.array(st.v_N),
        B_N,
        1.0,
        ref.D_SHELL,
        ref.H_SHELL,
        OMEGA_EARTH,
        np.array(offset),
    )
    assert np.abs(ours - summed).max() <= SHELL_REL_TOL * np.abs(summed).max()
