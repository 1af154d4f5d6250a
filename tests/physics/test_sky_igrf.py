"""IGRF-14: against the independent ppigrf package, the centred dipole, Maxwell's equations,
the Legendre functions, the poles, and the errors."""

import datetime as dt
import math
import random

import numpy as np
import pytest
from lorentz_fmu.physics import epoch, field, igrf
from lorentz_fmu.physics.constants import OMEGA_EARTH

ppigrf = pytest.importorskip("ppigrf")  # in the test extra; MIT, its own parser and evaluator

NT = 1e-9  # T
JD_2026 = 2461387.5  # d, 2026-12-13T00:00:00Z


def _spherical_to_cartesian(r, theta, phi, b_r, b_t, b_p):
    """Earth-fixed x, y, z of (B_r, B_θ, B_φ) at colatitude θ, longitude φ (numpy, for ppigrf)."""
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    return np.stack(
        [
            b_r * st * cp + b_t * ct * cp - b_p * sp,
            b_r * st * sp + b_t * ct * sp + b_p * cp,
            b_r * ct - b_t * st,
        ],
        axis=-1,
    )


def _random_cases(seed: int, n_dates: int, per_date: int):
    """Positions uniform in direction, radius uniform 6,500-42,000 km; dates uniform 1950-2030."""
    rng = random.Random(seed)
    start = dt.datetime(1950, 1, 1)
    span = (dt.datetime(2030, 1, 1) - start).total_seconds()
    for _ in range(n_dates):
        when = start + dt.timedelta(seconds=round(rng.uniform(0.0, span)))
        r = np.array([rng.uniform(6500e3, 42000e3) for _ in range(per_date)])
        theta = np.arccos([rng.uniform(-1.0, 1.0) for _ in range(per_date)])
        phi = np.array([rng.uniform(-math.pi, math.pi) for _ in range(per_date)])
        yield when, r, theta, phi


def _ppigrf_field(when, r, theta, phi):
    """T: ppigrf's IGRF-14 at geocentric radius r [m], colatitude θ and east longitude φ [rad]."""
    b_r, b_t, b_p = (np.ravel(b) for b in ppigrf.igrf_gc(r / 1e3, np.degrees(theta), np.degrees(phi), when))
    return _spherical_to_cartesian(r, theta, phi, b_r, b_t, b_p) * NT


def _compare(seed, n_dates, per_date):
    worst = 0.0
    for when, r, theta, phi in _random_cases(seed, n_dates, per_date):
        jd = epoch.jd_from_iso(when.isoformat() + "Z")
        ref = _ppigrf_field(when, r, theta, phi)
        for k in range(len(r)):
            pos = (
                r[k] * math.sin(theta[k]) * math.cos(phi[k]),
                r[k] * math.sin(theta[k]) * math.sin(phi[k]),
                r[k] * math.cos(theta[k]),
            )
            B = igrf.field_earth_fixed(pos, jd)
            worst = max(worst, float(np.max(np.abs(np.array(B) - ref[k]))))
    return worst


def test_against_ppigrf_1000_random_positions_and_dates():
    # 50 dates x 20 positions; both interpolate linearly in time between the epochs' 1 January.
    worst = _compare(seed=2024, n_dates=50, per_date=20)
    assert worst < 0.1 * NT, f"largest component difference {worst / NT:.4f} nT"


@pytest.mark.slow
def test_against_ppigrf_10000_random_positions_and_dates():
    worst = _compare(seed=7, n_dates=500, per_date=20)
    assert worst < 0.1 * NT, f"largest component difference {worst / NT:.4f} nT"


def test_centred_dipole_of_2020_and_2025():
    # IGRF-14's published dipole: the geomagnetic north pole 80.59°N 72.68°W (2020.0) and
    # 80.79°N 72.76°W (2025.0), dipole moment x μ0/4π 7.708e15 / 7.690e15 T·m³ (MODEL.md; BGS pole list).
    for year, lat, lon, B0 in [(2020.0, 80.59, -72.68, 7.708e15), (2025.0, 80.79, -72.76, 7.690e15)]:
        d = igrf.centred_dipole(epoch.jd_from_decimal_year(year))
        assert 90.0 - math.degrees(d.beta_m) == pytest.approx(lat, abs=0.005)
        assert math.degrees(d.lon_pole) == pytest.approx(lon, abs=0.005)
        assert d.B0 == pytest.approx(B0, rel=1e-4)


def test_dipole_points_as_earths_field_does():
    # The field points down (B_r < 0) near the boreal geomagnetic pole and northward (along +k_m)
    # on the magnetic equator: MODEL.md's convention for k_m.
    jd = epoch.jd_from_iso("2025-01-01")
    d = igrf.centred_dipole(jd)
    k_E = (
        math.sin(d.beta_m) * math.cos(d.lon_pole),
        math.sin(d.beta_m) * math.sin(d.lon_pole),
        math.cos(d.beta_m),
    )
    r = 7e6
    B_pole = igrf.field_earth_fixed(tuple(r * c for c in k_E), jd, nmax=1)
    assert sum(b * c for b, c in zip(B_pole, k_E, strict=True)) < 0.0
    eq = (-math.sin(d.lon_pole), math.cos(d.lon_pole), 0.0)  # on the magnetic equator: ⊥ k_E
    B_eq = igrf.field_earth_fixed(tuple(r * c for c in eq), jd, nmax=1)
    along = sum(b * c for b, c in zip(B_eq, k_E, strict=True))
    assert along == pytest.approx(d.B0 / r**3, rel=1e-12)


def test_degree_one_is_the_centred_dipole_to_round_off():
    rng = random.Random(3)
    for year in (1900.0, 1957.3, 2000.0, 2024.99, 2029.5):
        jd = epoch.jd_from_decimal_year(year)
        d = igrf.centred_dipole(jd)
        k_E = (
            math.sin(d.beta_m) * math.cos(d.lon_pole),
            math.sin(d.beta_m) * math.sin(d.lon_pole),
            math.cos(d.beta_m),
        )
        for _ in range(20):
            r = rng.uniform(6.5e6, 4.2e7)
            u = [rng.gauss(0.0, 1.0) for _ in range(3)]
            nu = math.sqrt(sum(c * c for c in u))
            i_o = tuple(c / nu for c in u)
            expected = field.dipole_field(i_o, r, k_E, d.B0)
            got = igrf.field_earth_fixed(tuple(r * c for c in i_o), jd, nmax=1)
            scale = d.B0 / r**3
            assert max(abs(a - b) for a, b in zip(got, expected, strict=True)) < 1e-13 * scale


def test_dipole_parameters_drive_the_projects_tilted_dipole_in_N():
    # B0, βm, ηm0 from dipole_parameters in the project's own dipole (field.py) give IGRF's
    # degree 1 in N at t = 0 to round-off, and after 10 minutes within what the rate difference
    # ω_E - dθ/dt (1e-12 rad/s) and the secular variation held at jd0 allow (< 1e-6 nT here).
    jd0 = epoch.jd_from_iso("2026-12-13T07:30:00Z")
    B0, beta_m, eta_m0 = igrf.dipole_parameters(jd0)
    rng = random.Random(5)
    for t in (0.0, 600.0):
        k_m = field.dipole_axis(beta_m, field.eta_m_at(eta_m0, OMEGA_EARTH, t))
        for _ in range(20):
            r = rng.uniform(6.5e6, 4.2e7)
            u = [rng.gauss(0.0, 1.0) for _ in range(3)]
            nu = math.sqrt(sum(c * c for c in u))
            i_o = tuple(c / nu for c in u)
            expected = field.dipole_field(i_o, r, k_m, B0)
            got = igrf.field_N(tuple(r * c for c in i_o), jd0, t, nmax=1)
            tol = (1e-13 if t == 0.0 else 1e-7) * B0 / r**3
            assert max(abs(a - b) for a, b in zip(got, expected, strict=True)) < tol


def _divergence_and_curl(pos, jd, step):
    J = [[0.0] * 3 for _ in range(3)]  # J[i][j] = ∂B_i/∂x_j
    for j in range(3):
        p = list(pos)
        m = list(pos)
        p[j] += step
        m[j] -= step
        bp = igrf.field_earth_fixed(tuple(p), jd)
        bm = igrf.field_earth_fixed(tuple(m), jd)
        for i in range(3):
            J[i][j] = (bp[i] - bm[i]) / (2 * step)
    div = J[0][0] + J[1][1] + J[2][2]
    curl = (J[2][1] - J[1][2], J[0][2] - J[2][0], J[1][0] - J[0][1])
    scale = max(abs(J[i][j]) for i in range(3) for j in range(3))
    return div, curl, scale


def test_divergence_and_curl_vanish():
    # Central differences of step 20 m: truncation ~ (20 m / r)² ~ 1e-11 and round-off
    # ~ 1e-16 |B| / 20 m, both far below 1e-7 of the largest gradient component.
    rng = random.Random(11)
    for _ in range(20):
        r = rng.uniform(6.5e6, 4.2e7)
        ct = rng.uniform(-1, 1)
        st = math.sqrt(1 - ct * ct)
        ph = rng.uniform(-math.pi, math.pi)
        pos = (r * st * math.cos(ph), r * st * math.sin(ph), r * ct)
        div, curl, scale = _divergence_and_curl(pos, JD_2026, 20.0)
        assert abs(div) < 1e-7 * scale
        assert max(abs(c) for c in curl) < 1e-7 * scale
    # and across the axis, where φ is undefined
    div, curl, scale = _divergence_and_curl((0.0, 0.0, 7e6), JD_2026, 20.0)
    assert abs(div) < 1e-7 * scale and max(abs(c) for c in curl) < 1e-7 * scale


def test_gradient_of_the_potential_by_finite_differences():
    # B = −∇V, with V evaluated independently (numpy + scipy's Legendre functions, Schmidt-normalized).
    from scipy.special import lpmv

    jd, nmax = epoch.jd_from_iso("2015-04-01T06:00:00Z"), 13
    g, h = igrf.coefficients_at(jd, nmax)

    def potential(x, y, z):
        r = math.sqrt(x * x + y * y + z * z)
        theta, phi = math.acos(z / r), math.atan2(y, x)
        V = 0.0
        for n in range(1, nmax + 1):
            for m in range(n + 1):
                k = n * (n + 1) // 2 + m
                norm = math.sqrt((2.0 if m else 1.0) * math.factorial(n - m) / math.factorial(n + m))
                P = (-1) ** m * norm * lpmv(m, n, math.cos(theta))  # undo scipy's Condon-Shortley phase
                V += (igrf.A_REF / r) ** (n + 1) * (g[k] * math.cos(m * phi) + h[k] * math.sin(m * phi)) * P
        return igrf.A_REF * V * NT  # T·m

    pos = (4.1e6, -3.3e6, 4.4e6)
    step = 50.0
    B = igrf.field_earth_fixed(pos, jd, nmax)
    for i in range(3):
        p, m = list(pos), list(pos)
        p[i] += step
        m[i] -= step
        grad = (potential(*p) - potential(*m)) / (2 * step)
        assert -grad == pytest.approx(B[i], abs=1e-4 * NT)


def test_legendre_against_scipy_and_closed_forms():
    from scipy.special import lpmv

    for theta in (0.0, 0.3, 1.2, math.pi / 2, 2.9, math.pi):
        ct, st = math.cos(theta), math.sin(theta)
        P, dP, Q = igrf.schmidt_legendre(13, ct, st)
        for n in range(14):
            for m in range(n + 1):
                k = n * (n + 1) // 2 + m
                norm = math.sqrt((2.0 if m else 1.0) * math.factorial(n - m) / math.factorial(n + m))
                ref = (-1) ** m * norm * lpmv(m, n, ct)
                assert P[k] == pytest.approx(ref, abs=1e-13)
                if m and st > 1e-3:
                    assert Q[k] == pytest.approx(P[k] / st, rel=1e-12, abs=1e-13)
        if 0.01 < theta < math.pi - 0.01:  # the derivative against central differences
            e = 1e-6
            Pp, _, _ = igrf.schmidt_legendre(13, math.cos(theta + e), math.sin(theta + e))
            Pm, _, _ = igrf.schmidt_legendre(13, math.cos(theta - e), math.sin(theta - e))
            for k in range(len(P)):
                assert dP[k] == pytest.approx((Pp[k] - Pm[k]) / (2 * e), abs=1e-7)
    P, _, _ = igrf.schmidt_legendre(2, math.cos(0.7), math.sin(0.7))
    assert P[5] == pytest.approx(math.sqrt(3) / 2 * math.sin(0.7) ** 2, rel=1e-14)  # P_2^2
    # next to the pole (where scipy, given cos θ = 1.0 only, cannot tell): P_1^1 = sin θ,
    # P_2^1 = sqrt(3) cos θ sin θ, and P/sin θ finite
    P, dP, Q = igrf.schmidt_legendre(2, math.cos(1e-9), math.sin(1e-9))
    assert P[2] == pytest.approx(1e-9, rel=1e-12) and P[4] == pytest.approx(math.sqrt(3) * 1e-9, rel=1e-12)
    assert Q[2] == pytest.approx(1.0) and Q[4] == pytest.approx(math.sqrt(3)) and dP[2] == pytest.approx(1.0)


def test_poles_are_finite_and_continuous():
    for z in (7e6, -7e6, 42e6):
        on_axis = igrf.field_earth_fixed((0.0, 0.0, z), JD_2026)
        assert all(math.isfinite(b) for b in on_axis)
        for off in ((1e-3, 0.0, z), (0.0, -1e-3, z), (-7e-4, 7e-4, z)):
            near = igrf.field_earth_fixed(off, JD_2026)
            # over 1 mm the field changes by about 3 |B| (1 mm / r); allow 10 |B| (1 mm / r)
            size = math.sqrt(sum(b * b for b in on_axis))
            assert near == pytest.approx(on_axis, rel=0.0, abs=10.0 * size * 1e-3 / abs(z))


def test_dates_outside_1900_2030_are_refused_with_the_date_and_range():
    with pytest.raises(
        ValueError, match=r"jd0 \+ t \(t = 0.0 s\): 2415019.5 \(1899-12-31.*1900-01-01 to 2030-01-01"
    ):
        igrf.field_N((7e6, 0.0, 0.0), epoch.jd_from_iso("1899-12-31T00:00:00Z"), 0.0)
    jd = epoch.jd_from_iso("2029-12-31T00:00:00Z")
    igrf.field_N((7e6, 0.0, 0.0), jd, 0.0)  # inside
    with pytest.raises(ValueError, match=r"t = 129600.0 s\): .*2030-01-01T12:00:00.000Z.*valid range"):
        igrf.field_N((7e6, 0.0, 0.0), jd, 1.5 * 86400.0)  # the run leaves the range
    with pytest.raises(ValueError, match=r"date: .*2031-01-01T00:00:00.000Z.*1900-01-01 to 2030-01-01"):
        igrf.field_earth_fixed((7e6, 0.0, 0.0), epoch.jd_from_iso("2031-01-01"))
    with pytest.raises(ValueError, match=r"jd0: .*valid range"):
        igrf.dipole_parameters(epoch.jd_from_iso("2040-01-01"))


@pytest.mark.parametrize("nmax", [0, 14, 2.5])
def test_nmax_outside_1_13_is_refused(nmax):
    with pytest.raises(ValueError, match=r"nmax = .* outside the valid range 1-13"):
        igrf.field_earth_fixed((7e6, 0.0, 0.0), JD_2026, nmax)


def test_truncation_converges():
    # The field at 750 km altitude from degree 13 against lower degrees: the part above degree n
    # falls roughly as (a/r)^(n+2) times the spectrum; degree 10 is within 10 nT, a dipole is
    # not within 1000 nT.
    pos = (0.0, -7.128e6, 0.0)
    full = igrf.field_earth_fixed(pos, JD_2026, 13)

    def diff(n):
        return max(abs(a - b) for a, b in zip(igrf.field_earth_fixed(pos, JD_2026, n), full, strict=True))

    assert diff(10) < 10 * NT
    assert diff(1) > 1000 * NT
    assert diff(12) < diff(8) < diff(4) < diff(1)


def test_the_shipped_file_is_iagas_as_ppigrf_ships_it():
    from pathlib import Path

    ours = Path(igrf.DEFAULT_FILE).read_bytes()
    theirs = (Path(ppigrf.__file__).parent / "IGRF14.shc").read_bytes()
    assert ours == theirs
    model = igrf.load_coefficients()
    assert model.nmax == 13 and model.years[0] == 1900.0 and model.years[-1] == 2030.0
    assert len(model.years) == 27


def test_parser_names_the_bad_line():
    text = "# c\n1 2 2 2 1\n 2000.0 2005.0\n1 0 -29600 -29500\n1 1 -1700\n"
    with pytest.raises(ValueError, match=r"line 5: n = 1, m = 1 with 1 values"):
        igrf.parse_shc(text, "test.shc")
    model = igrf.parse_shc(text.replace("1 1 -1700", "1 1 -1700 -1600"), "test.shc")
    g, _ = igrf.coefficients_at(epoch.jd_from_decimal_year(2001.0), 1, model)
    w = 366.0 / 1827.0  # 2001-01-01 is 366 of the 1827 days from 2000-01-01 to 2005-01-01
    assert g[1] == pytest.approx(-29600.0 + 100.0 * w, abs=1e-9)
    assert g[2] == pytest.approx(-1700.0 + 100.0 * w, abs=1e-9)


@pytest.mark.parametrize("pos", [(0.0, 0.0, 0.0), (math.nan, 7e6, 0.0), (math.inf, 0.0, 0.0)])
def test_the_centre_and_non_finite_positions_are_refused(pos):
    with pytest.raises(ValueError, match=r"position r_E = .* finite position off the centre"):
        igrf.field_earth_fixed(pos, JD_2026)


def test_igrf_runs_on_the_standard_library_alone():
    # What the FMU runs: reading the shipped file and evaluating, with host libraries blocked.
    import subprocess
    import sys
    import textwrap

    code = """
        import importlib.abc, sys

        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("numpy", "scipy", "fmpy", "pandas", "ppigrf", "matplotlib"):
                    raise ImportError(f"host library {name} imported")

        sys.meta_path.insert(0, Block())
        from lorentz_fmu.physics import igrf, sky
        B = igrf.field_N((7e6, 1e6, 2e6), 2461387.5, 60.0)
        print(sum(b * b for b in B) ** 0.5)
    """
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    size = math.sqrt(sum(b * b for b in igrf.field_N((7e6, 1e6, 2e6), 2461387.5, 60.0)))
    assert float(proc.stdout) == pytest.approx(size, rel=1e-15)
