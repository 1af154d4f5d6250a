"""The environment torques (issue 13) against independent forms: closed forms, hand
computations, energy balances, a published almanac value and the density table itself."""

import itertools
import math

import numpy as np
import pytest
from lorentz_fmu.physics import environment as env
from lorentz_fmu.physics.atmosphere import EXPONENTIAL_BANDS, exponential_density
from lorentz_fmu.physics.attitude import dcm, euler_rate, quat_rate
from lorentz_fmu.physics.constants import AU, MU_EARTH, R_EARTH
from lorentz_fmu.physics.environment_unit import EnvironmentUnitModel, environment_parameters
from lorentz_fmu.physics.reference import ENVIRONMENT
from lorentz_fmu.physics.sun import sun_position_N
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

rng = np.random.default_rng(13)
INERTIA = (ENVIRONMENT.Ix, ENVIRONMENT.Iy, ENVIRONMENT.Iz)
R_ORBIT = ENVIRONMENT.a  # m
GG_SCALE = 3.0 * MU_EARTH / R_ORBIT**3 * max(INERTIA)  # N.m, the size of the gravity-gradient torque
ROUND_OFF = 1e-13  # 1, relative: what double precision leaves of an exact cancellation


def quat_of(rotation: Rotation) -> tuple[float, float, float, float]:
    """The project's q (scalar last, A(q) maps N to B) of a body whose axes in N are the
    columns of rotation.as_matrix(): A = Rᵀ, and scipy's quaternion of R is that of Aᵀ."""
    x, y, z, w = rotation.as_quat()
    return (x, y, z, w)  # scipy's active rotation R has A(q) = Rᵀ for the same (x, y, z, w)


def test_quat_of_matches_the_project_convention():
    r = Rotation.from_rotvec(rng.normal(size=3))
    assert np.allclose(np.array(dcm(quat_of(r))), r.as_matrix().T, atol=1e-15)


def random_unit(n=3):
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


# --- gravity gradient -----------------------------------------------------------------------------
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_gravity_gradient_vanishes_along_each_principal_axis(axis):
    # nadir along a principal axis: an equilibrium, stable or not (zero torque either way)
    direction = random_unit()
    r_N = tuple(R_ORBIT * direction)
    # a body whose principal axis `axis` points along r_N: A r_N = |r| e_axis
    target = np.zeros(3)
    target[axis] = 1.0
    rot, _ = Rotation.align_vectors([direction], [target])  # rot maps e_axis to r_N
    A = dcm(quat_of(rot))
    M = env.gravity_gradient_torque(MU_EARTH, tuple(np.array(A) @ r_N), INERTIA)
    assert np.linalg.norm(M) < ROUND_OFF * GG_SCALE


@pytest.mark.parametrize(("about", "pair"), [(0, (2, 1)), (1, (2, 0))])
def test_gravity_gradient_at_45_degrees_is_the_textbook_maximum(about, pair):
    # from nadir along body z, turn by θ about body x (or y): |M| = (3μ/2r³)|Iz − Iy| sin 2θ
    # (Wertz 1978, sec. 17.2.1); at 45° the maximum 3μ|Iz − Ix|/(2r³) of issue 13
    a, b = pair
    expected_max = 1.5 * MU_EARTH / R_ORBIT**3 * abs(INERTIA[a] - INERTIA[b])
    thetas = np.radians(np.arange(0.0, 181.0, 5.0))
    mags = []
    for theta in thetas:
        axis = np.zeros(3)
        axis[about] = 1.0
        # r in B: nadir (z) rotated by -θ about the axis as seen from the body
        r_B = Rotation.from_rotvec(-theta * axis).apply([0.0, 0.0, R_ORBIT])
        M = np.array(env.gravity_gradient_torque(MU_EARTH, tuple(r_B), INERTIA))
        # the torque is about the rotation axis only
        others = [i for i in range(3) if i != about]
        assert np.all(np.abs(M[others]) < ROUND_OFF * GG_SCALE)
        mags.append(np.linalg.norm(M))
    mags = np.array(mags)
    assert mags == pytest.approx(
        expected_max * np.abs(np.sin(2 * thetas)), rel=1e-12, abs=ROUND_OFF * GG_SCALE
    )
    assert thetas[np.argmax(mags)] in (np.radians(45.0), np.radians(135.0))
    # the reference drum's maxima, issue 13's "up to about 6e-6 N.m": 5.4e-6 (x), 6.4e-6 (y) N.m
    assert 5e-6 < mags.max() < 7e-6


def test_gravity_gradient_restores_the_stable_and_pushes_off_the_unstable_equilibrium():
    # the drum's least axis (x, Ix = 8.5) to nadir is stable, its greatest (z, Iz = 12.4) is not
    # (Wertz 1978, sec. 18.3): turn the body by a small +θ and look at the torque's sign
    theta = 0.01
    x_nadir = Rotation.from_rotvec([0.0, 0.0, -theta]).apply([R_ORBIT, 0.0, 0.0])  # turned about z
    z_nadir = Rotation.from_rotvec([-theta, 0.0, 0.0]).apply([0.0, 0.0, R_ORBIT])  # turned about x
    assert env.gravity_gradient_torque(MU_EARTH, tuple(x_nadir), INERTIA)[2] < 0.0  # back
    assert env.gravity_gradient_torque(MU_EARTH, tuple(z_nadir), INERTIA)[0] > 0.0  # further off


# --- residual dipole ------------------------------------------------------------------------------
def test_residual_dipole_torque_is_minus_the_gradient_of_the_dipole_energy():
    # U(θ) = −m_N(θ)·B_N for the body turned by θ about body axis e: M·e = −dU/dθ
    m_B = np.array([0.03, -0.02, 0.1])  # A.m2
    B_N = np.array([1.2e-5, -2.3e-5, 1.7e-5])  # T
    rot = Rotation.from_rotvec(rng.normal(size=3))
    A = rot.as_matrix().T
    M_B = np.array(env.residual_dipole_torque(tuple(m_B), tuple(A @ B_N)))
    h = 1e-6  # rad: the central difference errs by h²/6 of the curvature, 1e-13 relative
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1.0

        def U(theta, e=e):
            turned = rot * Rotation.from_rotvec(theta * e)  # body axes turned about body e
            return -(turned.as_matrix() @ m_B) @ B_N

        dU = (U(h) - U(-h)) / (2 * h)
        assert M_B[i] == pytest.approx(-dU, rel=1e-8, abs=1e-8 * np.linalg.norm(m_B) * np.linalg.norm(B_N))
    assert M_B == pytest.approx(np.cross(m_B, A @ B_N), rel=1e-14)


# --- eddy currents --------------------------------------------------------------------------------
def test_eddy_coefficient_of_the_reference_shell():
    # (2π/3) σ δ R⁴ with σ = 3.5e7 S/m, δ = 2 mm, R = 0.6 m, written out by hand
    assert ENVIRONMENT.k_eddy == pytest.approx(2.0 * math.pi / 3.0 * 3.5e7 * 0.002 * 0.6**4, rel=1e-15)
    assert ENVIRONMENT.k_eddy == pytest.approx(1.9000e4, rel=1e-4)


def sphere_quadrature(R, n_theta=24, n_phi=48):
    """Points ρ [m] and area weights [m2] on the sphere of radius R (Gauss-Legendre in cos θ,
    uniform in φ: exact for the degree-2 and -4 integrands used here)."""
    x, w = np.polynomial.legendre.leggauss(n_theta)
    phi = np.arange(n_phi) * 2 * np.pi / n_phi
    ct, ph = np.meshgrid(x, phi, indexing="ij")
    st = np.sqrt(1 - ct**2)
    n = np.stack([st * np.cos(ph), st * np.sin(ph), ct], axis=-1).reshape(-1, 3)
    weights = (np.outer(w, np.full(n_phi, 2 * np.pi / n_phi)) * R * R).reshape(-1)
    return R * n, weights


def test_eddy_coefficient_against_a_quadrature_of_the_induced_surface_current():
    # The shell's surface current K = ½ σ δ (W × B) × ρ: check by quadrature that it obeys Ohm's
    # law up to a surface gradient (zero circulation of E − K/σδ round any loop on the sphere),
    # carries no net current out of a cap (divergence-free), and that its torque ∫ ρ × (K × B) dA
    # and its Joule heating ∫ |K|²/(σδ) dA = −M·W equal k_e (W × B) × B and k_e |W × B|².
    sigma, wall, R = 3.5e7, 0.002, 0.6
    k_e = env.eddy_coefficient_sphere(sigma, wall, R)
    W = np.array([0.3, -0.2, 3.56])
    B = np.array([1.1e-5, 2.0e-5, -1.4e-5])
    c = np.cross(W, B)

    def current(rho):
        return 0.5 * sigma * wall * np.cross(c, rho)

    for _ in range(5):  # loops: circles on the sphere about random axes at random polar angles
        axis, alpha = random_unit(), rng.uniform(0.2, 2.9)
        u = np.cross(axis, random_unit())
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        phi = np.arange(720) * 2 * np.pi / 720
        rho = R * (
            np.cos(alpha) * axis + np.sin(alpha) * (np.outer(np.cos(phi), u) + np.outer(np.sin(phi), v))
        )
        tangent = R * np.sin(alpha) * (np.outer(-np.sin(phi), u) + np.outer(np.cos(phi), v))
        normal_in_surface = np.cross(rho / R, tangent)  # in the surface, across the loop
        E = np.cross(np.cross(W, rho), B)  # motional field (W × ρ) × B in the shell's frame
        K = current(rho)
        dphi = 2 * np.pi / 720
        emf = np.sum(np.einsum("ij,ij->i", E, tangent)) * dphi
        scale = np.linalg.norm(W) * np.linalg.norm(B) * R * R * 2 * np.pi
        assert abs(emf - np.sum(np.einsum("ij,ij->i", K / (sigma * wall), tangent)) * dphi) < 1e-12 * scale
        assert abs(np.sum(np.einsum("ij,ij->i", K, normal_in_surface)) * dphi) < 1e-12 * sigma * wall * scale

    rho, dA = sphere_quadrature(R)
    K = current(rho)
    assert np.max(np.abs(np.einsum("ij,ij->i", K, rho))) < 1e-12 * sigma * wall * np.linalg.norm(c) * R * R
    torque = np.sum(np.cross(rho, np.cross(K, B)) * dA[:, None], axis=0)
    expected = np.array(env.eddy_torque(k_e, tuple(W), tuple(B)))
    assert torque == pytest.approx(expected, rel=1e-12, abs=1e-12 * np.linalg.norm(expected))
    heating = np.sum(np.einsum("ij,ij->i", K, K) / (sigma * wall) * dA)
    assert heating == pytest.approx(-expected @ W, rel=1e-12)
    assert heating == pytest.approx(k_e * (c @ c), rel=1e-12)


def test_eddy_spin_decay_matches_the_closed_form_for_an_isotropic_body():
    # Only the eddy torque, a fixed field in N, I = diag(I, I, I): H = I W, dH/dt = −k B² W_⊥,
    # so W_⊥ (in N) decays as exp(−k B² t / I) and W_∥ stays (MODEL.md, "Other torques").
    inertia_1, k = 10.0, 4.0e9  # kg.m2, N.m.s/T2: k raised so that the time constant is 10 s
    B_N = np.array([1.0e-5, -2.0e-5, 4.0e-5])  # T, fixed in N
    b2 = B_N @ B_N
    tau = inertia_1 / (k * b2)  # s
    inertia = (inertia_1,) * 3

    def rhs(t, y):
        q, w = tuple(y[:4]), tuple(y[4:])
        B_B = tuple(np.array(dcm(q)) @ B_N)
        M = env.eddy_torque(k, w, B_B)
        return [*quat_rate(q, w), *euler_rate(w, M, inertia)]

    q0 = tuple(Rotation.from_rotvec([0.3, -0.5, 0.2]).as_quat())
    w0 = (0.4, -0.3, 3.56)
    times = np.array([0.5, 1.0, 2.0, 3.0]) * tau
    sol = solve_ivp(rhs, (0, times[-1]), [*q0, *w0], method="DOP853", rtol=1e-11, atol=1e-12, t_eval=times)
    assert sol.success
    b = B_N / np.sqrt(b2)
    W0_N = np.array(dcm(q0)).T @ w0
    par0, perp0 = (W0_N @ b) * b, W0_N - (W0_N @ b) * b
    for t, y in zip(sol.t, sol.y.T, strict=True):
        W_N = np.array(dcm(tuple(y[:4]))).T @ y[4:]
        expected = par0 + perp0 * math.exp(-t / tau)
        # the integration's own error at rtol 1e-11: 1e-9 rad/s of a 3.6 rad/s spin is ample
        assert np.linalg.norm(W_N - expected) < 1e-9, (t, W_N, expected)


# --- aerodynamic ----------------------------------------------------------------------------------
def aero_only(**overrides):
    off = {
        "gravity_gradient": False,
        "residual_dipole": False,
        "eddy_current": False,
        "solar_pressure": False,
    }
    return EnvironmentUnitModel(environment_parameters({**off, **overrides}))


def rotation_taking_z_to(direction_N, angle):
    """A body whose z axis makes ``angle`` with direction_N (turned about a perpendicular)."""
    d = np.asarray(direction_N) / np.linalg.norm(direction_N)
    perp = np.cross(d, random_unit())
    perp /= np.linalg.norm(perp)
    z_N = math.cos(angle) * d + math.sin(angle) * perp
    rot, _ = Rotation.align_vectors([z_N], [[0.0, 0.0, 1.0]])
    return rot * Rotation.from_rotvec([0.0, 0.0, rng.uniform(0, 2 * np.pi)])  # any spin about z


@pytest.mark.parametrize("angle_deg", [0.0, 90.0, 45.0])
def test_aerodynamic_torque_by_hand_at_three_attitudes(angle_deg):
    cp = (0.02, -0.01, 0.05)
    model = aero_only(cp_x=cp[0], cp_y=cp[1], cp_z=cp[2])
    t = 1234.0
    e = model.environment(t)
    r, v = np.array(e.st.r_N), np.array(e.st.v_N)
    # by hand: wind relative to the co-rotating atmosphere, drum area, the drag and its moment
    v_r = v - np.cross([0.0, 0.0, ENVIRONMENT.omega_earth], r)
    altitude_km = (np.linalg.norm(r) - 6378137.0) / 1000.0
    rho = 3.614e-14 * math.exp(-(altitude_km - 700.0) / 88.667)  # Vallado Table 8-4, 700-800 km
    phi = math.radians(angle_deg)
    d, h = ENVIRONMENT.d, ENVIRONMENT.h
    area = math.pi * d * d / 4 * abs(math.cos(phi)) + d * h * math.sin(phi)
    F_N = -0.5 * rho * ENVIRONMENT.CD * area * np.linalg.norm(v_r) * v_r
    rot = rotation_taking_z_to(v_r, phi)
    M_N = np.cross(rot.apply(cp), F_N)  # c_p in N is R c_p (the body axes are R's columns)
    out = model.outputs(t, quat_of(rot), (0.0, 0.0, 3.56))
    got = np.array([out["MaeroX"], out["MaeroY"], out["MaeroZ"]])
    assert out["rho"] == pytest.approx(rho, rel=1e-12)
    assert got == pytest.approx(M_N, rel=1e-9, abs=1e-9 * np.linalg.norm(M_N))
    assert np.linalg.norm(M_N) > 1e-9  # not a trivial zero: 8e-8 N.m broadside, issue 13's 1e-7
    assert [out["MX"], out["MY"], out["MZ"]] == pytest.approx(got, rel=1e-15)  # the only torque on


def test_aerodynamic_torque_is_perpendicular_to_cp_and_zero_without_offset():
    cp = np.array([0.03, 0.01, -0.04])
    model = aero_only(cp_x=cp[0], cp_y=cp[1], cp_z=cp[2])
    centred = aero_only(cp_x=0.0, cp_y=0.0, cp_z=0.0)
    for t in (0.0, 1500.0, 4000.0):
        q = tuple(random_unit(4))
        M_B = np.array([model.outputs(t, q, (0.0, 0.0, 1.0))[k] for k in ("Mx", "My", "Mz")])
        assert abs(M_B @ cp) < 1e-12 * np.linalg.norm(M_B) * np.linalg.norm(cp)
        assert np.linalg.norm(M_B) > 0.0
        assert all(centred.outputs(t, q, (0.0, 0.0, 1.0))[k] == 0.0 for k in ("MaeroX", "MaeroY", "MaeroZ"))


def test_drum_projected_area_against_a_silhouette_count():
    # Monte Carlo-free: the silhouette area of the drum on a plane normal to the flow, counted on
    # a fine grid of that plane (a point is covered if the line through it meets the drum).
    d, h = 1.0, 1.45
    for angle in np.radians([0.0, 20.0, 45.0, 70.0, 90.0]):
        flow = np.array([math.sin(angle), 0.0, math.cos(angle)])
        e1 = np.array([math.cos(angle), 0.0, -math.sin(angle)])  # in the plane, with e2 = y
        s = np.linspace(-1.2, 1.2, 401)
        X, Y = np.meshgrid(s, s, indexing="ij")
        points = X[..., None] * e1 + Y[..., None] * np.array([0.0, 1.0, 0.0])
        # the line p + λ flow meets the solid cylinder |xy| <= d/2, |z| <= h/2 if the λ
        # intervals of the two conditions overlap
        px, py, pz = points[..., 0], points[..., 1], points[..., 2]
        fx, fz = flow[0], flow[2]
        lo, hi = np.full(px.shape, -np.inf), np.full(px.shape, np.inf)
        hit = np.ones(px.shape, dtype=bool)
        if abs(fz) > 1e-12:
            a, b = (-h / 2 - pz) / fz, (h / 2 - pz) / fz
            lo, hi = np.maximum(lo, np.minimum(a, b)), np.minimum(hi, np.maximum(a, b))
        else:
            hit &= np.abs(pz) <= h / 2
        if abs(fx) > 1e-12:  # (px + λ fx)² + py² <= d²/4
            disc = d * d / 4 - py**2
            root = np.sqrt(np.clip(disc, 0, None)) / abs(fx)
            hit &= disc >= 0
            lo, hi = np.maximum(lo, -px / fx - root), np.minimum(hi, -px / fx + root)
        else:
            hit &= px**2 + py**2 <= d * d / 4
        hit &= hi >= lo
        counted = np.count_nonzero(hit) * (s[1] - s[0]) ** 2
        area = env.drum_projected_area(d, h, (0.0, 0.0, 1.0), tuple(flow))
        assert counted == pytest.approx(area, rel=0.01), math.degrees(angle)  # the grid's edge error


# --- density --------------------------------------------------------------------------------------
# Vallado 2013, Table 8-4, transcribed again here for the test: base altitude [km], ρ0 [kg/m3], H [km]
VALLADO_8_4 = """
0 1.225 7.249 / 25 3.899e-2 6.349 / 30 1.774e-2 6.682 / 40 3.972e-3 7.554 / 50 1.057e-3 8.382 /
60 3.206e-4 7.714 / 70 8.770e-5 6.549 / 80 1.905e-5 5.799 / 90 3.396e-6 5.382 / 100 5.297e-7 5.877 /
110 9.661e-8 7.263 / 120 2.438e-8 9.473 / 130 8.484e-9 12.636 / 140 3.845e-9 16.149 /
150 2.070e-9 22.523 / 180 5.464e-10 29.740 / 200 2.789e-10 37.105 / 250 7.248e-11 45.546 /
300 2.418e-11 53.628 / 350 9.518e-12 53.298 / 400 3.725e-12 58.515 / 450 1.585e-12 60.828 /
500 6.967e-13 63.822 / 600 1.454e-13 71.835 / 700 3.614e-14 88.667 / 800 1.170e-14 124.64 /
900 5.245e-15 181.05 / 1000 3.019e-15 268.00"""
TABLE = [tuple(float(x) for x in row.split()) for row in VALLADO_8_4.split("/")]


def test_density_model_reproduces_its_table():
    assert [tuple(b) for b in EXPONENTIAL_BANDS] == TABLE
    for (h0, rho0, H), nxt in zip(TABLE, [*TABLE[1:], (1100.0,)], strict=True):
        assert exponential_density(h0 * 1000.0) == pytest.approx(rho0, rel=1e-14)
        mid = 0.5 * (h0 + nxt[0])
        assert exponential_density(mid * 1000.0) == pytest.approx(rho0 * math.exp(-(mid - h0) / H), rel=1e-14)


def test_the_table_is_continuous_at_its_band_edges():
    # ρ0 and H are independent columns: the exponential of each band must land on the next
    # band's ρ0 (to Vallado's rounding: within 0.14% at every edge); a mistyped digit breaks it.
    for (h0, rho0, H), (h1, rho1, _) in itertools.pairwise(TABLE):
        below = rho0 * math.exp(-(h1 - h0) / H)
        assert below == pytest.approx(rho1, rel=0.005), h1
        assert exponential_density(h1 * 1000.0 - 1e-6) == pytest.approx(below, rel=1e-9)


# --- Sun and solar pressure -----------------------------------------------------------------------
def test_sun_direction_against_meeus_example_25a():
    # Meeus, Astronomical Algorithms (2nd ed., 1998), example 25.a: 1992 October 13.0 TD
    # (JD 2448908.5): apparent α = 13h13m31.4s = 198.38083°, δ = −7°47′06″ = −7.78507°,
    # R = 0.99766 AU. The Almanac's formula of Vallado's Algorithm 29 is stated to 0.01°; it
    # keeps the mean equinox: the example's nutation in longitude (+0.0048°, Meeus's
    # −0.00478° sin Ω) is most of the error measured here, −0.0053° in α, +0.0020° in δ,
    # 0.0056° between the directions, and 3e-6 AU in distance.
    s = np.array(sun_position_N(2448908.5))
    ra = math.degrees(math.atan2(s[1], s[0])) % 360.0
    dec = math.degrees(math.asin(s[2] / np.linalg.norm(s)))
    assert abs(ra - 198.38083) < 0.01
    assert abs(dec - -7.78507) < 0.01
    # the angle between the two directions, against the formula's stated 0.01°
    published = np.array(
        [
            math.cos(math.radians(-7.78507)) * math.cos(math.radians(198.38083)),
            math.cos(math.radians(-7.78507)) * math.sin(math.radians(198.38083)),
            math.sin(math.radians(-7.78507)),
        ]
    )
    assert math.degrees(math.acos(min(1.0, s @ published / np.linalg.norm(s)))) < 0.01
    assert np.linalg.norm(s) / AU == pytest.approx(0.99766, abs=2e-5)


def test_sun_at_the_june_solstice_is_at_the_obliquity():
    # 2024 June 20, 20:51 UTC (the solstice): declination +23.44° (the obliquity), RA 90°
    s = np.array(sun_position_N(2460482.369))
    assert math.degrees(math.asin(s[2] / np.linalg.norm(s))) == pytest.approx(23.436, abs=0.01)
    assert math.degrees(math.atan2(s[1], s[0])) == pytest.approx(90.0, abs=0.02)


def test_cylindrical_shadow_geometry():
    s = (0.6, -0.64, 0.48)  # a unit vector
    sn = np.array(s)
    perp = np.cross(sn, [0.0, 0.0, 1.0])
    perp /= np.linalg.norm(perp)
    behind = -7.0e6 * sn
    assert env.illumination_cylindrical(tuple(behind), s) == 0.0
    assert env.illumination_cylindrical(tuple(-behind), s) == 1.0
    assert env.illumination_cylindrical(tuple(behind + 0.999 * R_EARTH * perp), s) == 0.0
    assert env.illumination_cylindrical(tuple(behind + 1.001 * R_EARTH * perp), s) == 1.0
    assert env.illumination_cylindrical(tuple(0.5 * R_EARTH * perp), s) == 1.0  # beside the Earth, lit side


def test_shadow_fraction_of_a_circular_orbit_matches_the_cylinder_closed_form():
    # circular orbit of radius r, β the Sun's angle to the orbit plane: the cylinder hides the
    # arc cos²u > (1 − (R/r)²)/cos²β, a fraction acos(√(1 − (R/r)²)/cos β)/π of the orbit
    model = EnvironmentUnitModel(environment_parameters({"e": 0.0, "jd0": 2461387.5}))
    period = 2 * math.pi * math.sqrt(R_ORBIT**3 / MU_EARTH)
    times = np.linspace(0.0, period, 6001)[:-1]
    envs = [model.environment(t) for t in times]
    lit = np.array([e.illumination for e in envs])
    r0, r1 = np.array(envs[0].st.r_N), np.array(envs[len(envs) // 4].st.r_N)
    normal = np.cross(r0, r1)
    normal /= np.linalg.norm(normal)
    sun = np.array(sun_position_N(2461387.5 + period / 2 / 86400))
    beta = math.asin(sun @ normal / np.linalg.norm(sun))
    expected = math.acos(math.sqrt(1 - (R_EARTH / R_ORBIT) ** 2) / math.cos(beta)) / math.pi
    # the grid resolves 1/6000 of the orbit, the Sun moves 0.07° in an orbit
    assert 1 - lit.mean() == pytest.approx(expected, abs=0.002)
    assert 0.2 < expected < 0.5


def test_solar_pressure_is_zero_in_the_shadow_and_by_hand_in_the_sun():
    srp = EnvironmentUnitModel(
        environment_parameters(
            {"gravity_gradient": False, "residual_dipole": False, "eddy_current": False, "aerodynamic": False}
        )
    )
    seen = set()
    for t in np.linspace(0.0, 6000.0, 121):
        e = srp.environment(t)
        q = tuple(random_unit(4))
        out = srp.outputs(t, q, (0.0, 0.0, 3.56))
        M = np.array([out["MsrpX"], out["MsrpY"], out["MsrpZ"]])
        seen.add(e.illumination)
        if e.illumination == 0.0:
            assert np.all(M == 0.0)
            continue
        s_N = np.array(e.sun_N)
        A = np.array(dcm(q))
        z_N = A.T @ [0.0, 0.0, 1.0]
        c = abs(z_N @ s_N)
        area = math.pi / 4 * ENVIRONMENT.d**2 * c + ENVIRONMENT.d * ENVIRONMENT.h * math.sqrt(1 - c * c)
        F_N = -4.56e-6 * (AU / e.sun_distance) ** 2 * ENVIRONMENT.CR * area * s_N
        cp_N = A.T @ [ENVIRONMENT.cp_x, ENVIRONMENT.cp_y, ENVIRONMENT.cp_z]
        expected = np.cross(cp_N, F_N)
        assert M == pytest.approx(expected, rel=1e-9, abs=1e-9 * np.linalg.norm(expected))
    assert seen == {0.0, 1.0}  # the orbit crossed the shadow


# --- the pipeline ---------------------------------------------------------------------------------
def test_switches_remove_exactly_their_torque_and_the_sums_add_up():
    full = EnvironmentUnitModel(ENVIRONMENT)
    t, q, w = 2000.0, tuple(random_unit(4)), (0.02, -0.01, 3.56)
    out = full.outputs(t, q, w)
    keys = ("gg", "mag", "eddy", "aero", "srp")
    total = sum(np.array([out[f"M{k}{a}"] for a in "XYZ"]) for k in keys)
    assert np.array([out["MX"], out["MY"], out["MZ"]]) == pytest.approx(total, rel=1e-14, abs=1e-22)
    A = np.array(dcm(tuple(np.array(q) / np.linalg.norm(q))))
    assert np.array([out["Mx"], out["My"], out["Mz"]]) == pytest.approx(A @ total, rel=1e-12, abs=1e-20)
    for key, switch in zip(
        keys,
        ("gravity_gradient", "residual_dipole", "eddy_current", "aerodynamic", "solar_pressure"),
        strict=True,
    ):
        off = EnvironmentUnitModel(environment_parameters({switch: False})).outputs(t, q, w)
        assert all(off[f"M{key}{a}"] == 0.0 for a in "XYZ")
        for other in keys:
            if other != key:
                assert all(off[f"M{other}{a}"] == out[f"M{other}{a}"] for a in "XYZ")
