"""The calendar date of t = 0 and the Earth's rotation: Julian date, Greenwich mean sidereal
time (IAU 1982), the rotation from N to the Earth-fixed frame, the decimal year for IGRF.

Standard library only: this module ships inside the FMUs.

N is the mean equator and equinox of the epoch jd0; Earth-fixed = R3(θ(t)) · N with θ the
Greenwich mean sidereal time. Neglected, with their sizes:

- precession of the equinox during a run: 50.3″ per year (0.14″ per day);
- nutation: up to 17.2″ in longitude and 9.2″ in obliquity (18.6-year period), so the
  equation of the equinoxes (apparent minus mean sidereal time) is at most 1.2 s of time
  (17″ of Earth rotation);
- polar motion: at most about 0.5″ (15 m on the ground);
- UT1 − UTC: at most 0.9 s by the leap-second rule, 13.7″ of Earth rotation;
- leap seconds inside a run: t is counted in SI seconds from jd0 and θ(t) uses jd0 + t/86400.

All of these turn the field pattern by at most about 30″ (1.5e-4 rad) about Z, far below
the accuracy of IGRF itself.
"""

import datetime as _dt
import math
import re

from .vec import Mat3, Vec3

SECONDS_PER_DAY = 86400.0
JD_J2000 = 2451545.0  # d, Julian date of 2000-01-01T12:00:00 (J2000.0)
DAYS_PER_CENTURY = 36525.0  # d, one Julian century
_JD_ORDINAL_OFFSET = 1721424.5  # d, JD of proleptic Gregorian ordinal 0 at 00:00 (ordinal 1 = 0001-01-01)

# IAU 1982 GMST in seconds of time (Vallado, 4th ed., eq. 3-47; Aoki et al. 1982).
_GMST_C0 = 67310.54841  # s
_GMST_C1 = 876600.0 * 3600.0 + 8640184.812866  # s per Julian century
_GMST_C2 = 0.093104  # s per century²
_GMST_C3 = -6.2e-6  # s per century³

TWO_PI = 2.0 * math.pi


def _datetime_to_jd(when: _dt.datetime) -> float:
    """d: Julian date of a naive datetime read as UTC."""
    day_seconds = when.hour * 3600.0 + when.minute * 60.0 + when.second + when.microsecond * 1e-6
    return when.toordinal() + _JD_ORDINAL_OFFSET + day_seconds / SECONDS_PER_DAY


# ISO 8601 extended format, parsed here rather than by datetime.fromisoformat, whose accepted
# forms differ between Python 3.10 and 3.11 (3.10 takes no 'Z' and only 3 or 6 decimals).
_ISO = re.compile(
    r"(\d{4})-(\d{2})-(\d{2})"
    r"(?:[Tt ](\d{2}):(\d{2})(?::(\d{2})(?:[.,](\d+))?)?)?"
    r"(Z|z|[+-]\d{2}(?::?\d{2})?)?"
)


def jd_from_iso(text: str) -> float:
    """d: Julian date (UTC) of an ISO 8601 date-time, e.g. ``"2026-12-13T00:00:00Z"``.

    Accepted (extended format): a date (``2026-12-13``, midnight), a date and time with or
    without seconds and decimals, with ``Z``, an offset (``+02:00``, converted to UTC) or none
    (read as UTC). A leap second ``23:59:60`` is read as the next minute's start: a Julian date
    in UTC cannot tell them apart. Raises ValueError naming jd0 and the text otherwise.
    """
    raw = text.strip()
    match = _ISO.fullmatch(raw)
    error = ValueError(f"jd0: {raw!r} is not an ISO 8601 UTC date-time; expected e.g. '2026-12-13T00:00:00Z'")
    if match is None:
        raise error
    year, month, day, hh, mm, ss, frac, zone = match.groups()
    second = int(ss or 0)
    if second > 60 or (second == 60 and frac):
        raise error
    try:
        when = _dt.datetime(int(year), int(month), int(day), int(hh or 0), int(mm or 0), min(second, 59))
    except ValueError:
        raise error from None
    seconds = (second - min(second, 59)) + (float("0." + frac) if frac else 0.0)
    if zone and zone not in ("Z", "z"):
        sign = 1 if zone[0] == "+" else -1
        digits = zone[1:].replace(":", "")
        offset_min = int(digits[:2]) * 60 + int(digits[2:] or 0)
        if offset_min >= 24 * 60:
            raise error
        seconds -= sign * offset_min * 60.0
    return _datetime_to_jd(when) + seconds / SECONDS_PER_DAY


def iso_from_jd(jd: float) -> str:
    """ISO 8601 UTC text of a Julian date [d], to the millisecond, ending in ``Z``; for a date
    outside the years 1-9999 (or not finite), a phrase saying so, for error messages."""
    try:
        days = jd - _JD_ORDINAL_OFFSET
        ordinal = math.floor(days)
        ms = round((days - ordinal) * SECONDS_PER_DAY * 1000.0)
        when = _dt.datetime.fromordinal(ordinal) + _dt.timedelta(milliseconds=ms)
    except (ValueError, OverflowError):
        return "not a date of the years 1-9999"
    return when.isoformat(timespec="milliseconds") + "Z"


def gmst(jd_ut1: float) -> float:
    """rad: Greenwich mean sidereal time θ in [0, 2π) at Julian date jd_ut1 (UT1; pass UTC).

    IAU 1982 (Vallado, Fundamentals of Astrodynamics and Applications, 4th ed., eq. 3-47):
    θ = 67310.54841 s + (876600 h + 8640184.812866 s) T + 0.093104 s T² − 6.2e-6 s T³,
    T = (JD_UT1 − 2451545.0) / 36525, seconds of time × 2π / 86400. Taking UT1 = UTC
    errs by at most 0.9 s of time (13.7″). The two parts of T are summed separately so that
    the large linear term keeps its digits.
    """
    days = jd_ut1 - JD_J2000
    T = days / DAYS_PER_CENTURY
    # 876600 h per century is 36525 days of 86400 s: that part of the linear term is
    # 86400 s per day, whole days of which vanish modulo one day. Keep only the day's fraction.
    frac_day = days % 1.0
    seconds = (
        _GMST_C0
        + frac_day * SECONDS_PER_DAY
        + (_GMST_C1 - DAYS_PER_CENTURY * SECONDS_PER_DAY) * T
        + (_GMST_C2 + _GMST_C3 * T) * T * T
    )
    return (seconds % SECONDS_PER_DAY) * (TWO_PI / SECONDS_PER_DAY)


def gmst_rate(jd_ut1: float) -> float:
    """rad/s: dθ/dt of :func:`gmst`, about 7.2921158e-5 rad/s (the IAU 1982 mean rate)."""
    T = (jd_ut1 - JD_J2000) / DAYS_PER_CENTURY
    seconds_per_century = _GMST_C1 + 2.0 * _GMST_C2 * T + 3.0 * _GMST_C3 * T * T
    return seconds_per_century / (DAYS_PER_CENTURY * SECONDS_PER_DAY) * (TWO_PI / SECONDS_PER_DAY)


def gmst_at(jd0: float, t: float) -> float:
    """rad: θ at t [s] after the epoch jd0 [d] (UTC), in [0, 2π)."""
    return gmst(jd0 + t / SECONDS_PER_DAY)


def rotation_N_to_earth_fixed(theta: float) -> Mat3:
    """1: R3(θ), mapping N components to Earth-fixed components (rotation about Z by θ)."""
    c, s = math.cos(theta), math.sin(theta)
    return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))


def N_to_earth_fixed(v_N: Vec3, theta: float) -> Vec3:
    """Same unit as v_N: R3(θ) v_N, the vector's Earth-fixed components."""
    c, s = math.cos(theta), math.sin(theta)
    return (c * v_N[0] + s * v_N[1], -s * v_N[0] + c * v_N[1], v_N[2])


def earth_fixed_to_N(v_E: Vec3, theta: float) -> Vec3:
    """Same unit as v_E: R3(θ)ᵀ v_E, the vector's components in N."""
    c, s = math.cos(theta), math.sin(theta)
    return (c * v_E[0] - s * v_E[1], s * v_E[0] + c * v_E[1], v_E[2])


def decimal_year(jd: float) -> float:
    """yr: the calendar year plus the elapsed fraction of that year (UTC), as IGRF dates are
    given: 2025-01-01T00:00Z is 2025.0, 2024-07-02T00:00Z is 2024.5 (a leap year of 366 days).
    """
    days = jd - _JD_ORDINAL_OFFSET
    ordinal = math.floor(days)
    year = _dt.date.fromordinal(ordinal).year
    start = _dt.date(year, 1, 1).toordinal()
    length = _dt.date(year + 1, 1, 1).toordinal() - start
    return year + (days - start) / length


def jd_from_decimal_year(year: float) -> float:
    """d: the Julian date (UTC) of a decimal year, the inverse of :func:`decimal_year`
    (2025.0 is 2025-01-01T00:00:00Z)."""
    whole = math.floor(year)
    start = _dt.date(whole, 1, 1).toordinal()
    length = _dt.date(whole + 1, 1, 1).toordinal() - start
    return start + _JD_ORDINAL_OFFSET + (year - whole) * length
