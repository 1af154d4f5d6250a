"""The epoch: ISO 8601 -> Julian date, Greenwich mean sidereal time (IAU 1982), R3(θ), decimal year."""

import math
import random

import pytest
from lorentz_fmu.physics import epoch

ARCSEC = math.pi / (180.0 * 3600.0)  # rad


def _jd_fliegel_van_flandern(year: int, month: int, day: int) -> int:
    """d: Julian day number at noon, by the integer formula of Fliegel & Van Flandern
    (Comm. ACM 11, 657, 1968), an independent route to the calendar."""
    a = int((month - 14) / 12)  # Fortran integer division truncates toward zero
    return (
        day
        - 32075
        + int(1461 * (year + 4800 + a) / 4)
        + int(367 * (month - 2 - 12 * a) / 12)
        - int(3 * int((year + 4900 + a) / 100) / 4)
    )


@pytest.mark.parametrize(
    "text, jd",
    [
        ("2000-01-01T12:00:00Z", 2451545.0),  # J2000.0, by definition
        ("1970-01-01T00:00:00Z", 2440587.5),  # the Unix epoch
        ("1996-10-26T14:20:00Z", 2450383.09722222),  # Vallado, 4th ed., Example 3-4
    ],
)
def test_julian_date_of_known_dates(text, jd):
    assert epoch.jd_from_iso(text) == pytest.approx(jd, abs=1e-8)  # 1 ms


def test_julian_date_against_fliegel_van_flandern_at_random_dates():
    rng = random.Random(12)
    for _ in range(200):
        y, mo, d = rng.randint(1900, 2100), rng.randint(1, 12), rng.randint(1, 28)
        hh, mm, ss = rng.randint(0, 23), rng.randint(0, 59), rng.randint(0, 59)
        jd = epoch.jd_from_iso(f"{y:04d}-{mo:02d}-{d:02d}T{hh:02d}:{mm:02d}:{ss:02d}Z")
        expected = _jd_fliegel_van_flandern(y, mo, d) - 0.5 + (hh * 3600 + mm * 60 + ss) / 86400.0
        assert jd == pytest.approx(expected, abs=1e-8)  # 1 ms


def test_iso_forms_offsets_and_leap_second():
    z = epoch.jd_from_iso("2026-12-13T00:00:00Z")
    assert epoch.jd_from_iso("2026-12-13") == z
    assert epoch.jd_from_iso("2026-12-13T00:00") == z
    assert epoch.jd_from_iso("2026-12-13T02:00:00+02:00") == pytest.approx(z, abs=1e-9)
    assert epoch.jd_from_iso("2026-12-12T23:59:60Z") == pytest.approx(z, abs=1e-9)
    assert epoch.jd_from_iso("2026-12-12T19:00:00-05:00") == pytest.approx(z, abs=1e-9)
    assert epoch.jd_from_iso("2026-12-13 00:00:00.5") == pytest.approx(z + 0.5 / 86400, abs=1e-10)
    assert epoch.jd_from_iso(" 2026-12-13T00:00:00.000000001z ") == pytest.approx(z, abs=1e-10)
    assert epoch.iso_from_jd(epoch.jd_from_iso("2026-12-13T05:06:07.25Z")) == "2026-12-13T05:06:07.250Z"


@pytest.mark.parametrize(
    "bad",
    ["tomorrow", "2026-13-01T00:00:00Z", "", "2026-12-13T25:00:00Z", "2026-02-30", "2026-12-13T00:00:61Z",
     "2026-12-13T00:00:00+25:00", "2026-12-13T00:00:00Q"],
)  # fmt: skip
def test_bad_date_text_names_jd0_and_the_text(bad):
    with pytest.raises(ValueError, match=r"jd0: .* is not an ISO 8601") as info:
        epoch.jd_from_iso(bad)
    assert repr(bad.strip()) in str(info.value)


def test_gmst_vallado_example_3_5():
    # Vallado, Fundamentals of Astrodynamics and Applications, 4th ed., Example 3-5:
    # 1992 August 20, 12:14 UT1 -> θ_GMST = 152.578787810°.
    theta = epoch.gmst(epoch.jd_from_iso("1992-08-20T12:14:00Z"))
    assert theta == pytest.approx(math.radians(152.578787810), abs=0.001 * ARCSEC)


def test_gmst_at_j2000():
    # GMST at 2000-01-01 12:00 UT1 is 18h 41m 50.54841s = 280.46061837° (Aoki et al. 1982;
    # Astronomical Almanac, the constant term of the IAU 1982 expression).
    assert epoch.gmst(2451545.0) == pytest.approx(math.radians(280.46061837), abs=0.001 * ARCSEC)


def test_gmst_turns_once_a_sidereal_day_and_its_rate():
    jd = epoch.jd_from_iso("2026-12-13T00:00:00Z")
    sidereal_day = 86164.0905  # s (Astronomical Almanac)
    d = (epoch.gmst_at(jd, sidereal_day) - epoch.gmst(jd) + math.pi) % (2 * math.pi) - math.pi
    assert abs(d) < 0.01 * ARCSEC * 15  # 0.01 s of time
    assert epoch.gmst_rate(jd) == pytest.approx(2 * math.pi / sidereal_day, rel=1e-9)
    h = 60.0
    fd = (epoch.gmst_at(jd, h) - epoch.gmst_at(jd, -h)) / (2 * h)
    assert fd == pytest.approx(epoch.gmst_rate(jd), rel=1e-7)


def test_rotation_to_earth_fixed():
    theta = 1.234
    R = epoch.rotation_N_to_earth_fixed(theta)
    for i in range(3):
        for j in range(3):
            dot = sum(R[i][k] * R[j][k] for k in range(3))
            assert dot == pytest.approx(1.0 if i == j else 0.0, abs=1e-15)
    # Greenwich's meridian lies at right ascension θ: it is Earth-fixed x.
    g = epoch.N_to_earth_fixed((math.cos(theta), math.sin(theta), 0.0), theta)
    assert g == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
    v = (0.3, -2.0, 5.0)
    assert epoch.earth_fixed_to_N(epoch.N_to_earth_fixed(v, theta), theta) == pytest.approx(v, abs=1e-15)
    Rv = tuple(sum(R[i][k] * v[k] for k in range(3)) for i in range(3))
    assert Rv == pytest.approx(epoch.N_to_earth_fixed(v, theta), abs=1e-15)


@pytest.mark.parametrize(
    "text, year",
    [
        ("2025-01-01T00:00:00Z", 2025.0),
        ("2024-07-02T00:00:00Z", 2024.5),  # day 183 of the 366 of a leap year
        ("2025-07-02T12:00:00Z", 2025.5),  # 182.5 of 365 days
        ("1900-12-31T12:00:00Z", 1900 + 364.5 / 365),  # 1900 is not a leap year
    ],
)
def test_decimal_year(text, year):
    assert epoch.decimal_year(epoch.jd_from_iso(text)) == pytest.approx(year, abs=1e-10)
