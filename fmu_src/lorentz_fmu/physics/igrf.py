"""The International Geomagnetic Reference Field, 14th generation (IGRF-14), and its centred dipole.

Standard library only: this module ships inside the FMUs, and the coefficients with it
(``data/IGRF14.shc``, IAGA's SHC file, https://doi.org/10.5281/zenodo.14012302).

The main field is the gradient of the potential (Alken et al., IGRF-13, Earth Planets Space
73:49, 2021, eq. 1; the same for IGRF-14)

    V = a Σ_{n=1}^{N} (a/r)^{n+1} Σ_{m=0}^{n} (g_n^m cos mφ + h_n^m sin mφ) P_n^m(cos θ),

B = −∇V, with a = 6371.2 km, geocentric radius r, colatitude θ, east longitude φ, and
P_n^m the Schmidt semi-normalized associated Legendre functions. The Gauss coefficients
[nT] are given every 5 years 1900-2025 (definitive to 2020) and interpolated linearly in
time (UTC days) between the epochs' 1 January 00:00; from 2025 to 2030 the file's 2030 column
is 2025 plus five years of the predicted secular variation, so the same interpolation is that
extrapolation. (IAGA's Fortran interpolates linearly in the decimal year instead; the two
weights part by at most half a day in five years, which moves the field by up to 0.15 nT at
6,500 km, far inside IGRF's own uncertainty of several nT.) Dates outside 1900-2030 are refused
(ValueError), not extrapolated.
"""

import math
import os
from functools import lru_cache
from itertools import pairwise
from typing import NamedTuple

from .epoch import N_to_earth_fixed, earth_fixed_to_N, gmst, iso_from_jd, jd_from_decimal_year
from .vec import Vec3

A_REF = 6371200.0  # m, IGRF reference radius a
NANOTESLA = 1e-9  # T/nT
NMAX = 13  # highest degree of IGRF-14
DEFAULT_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "IGRF14.shc")


def _index(n: int, m: int) -> int:
    """Position of (n, m), 0 <= m <= n, in the flat coefficient tuples."""
    return n * (n + 1) // 2 + m


class IGRFModel(NamedTuple):
    """Gauss coefficients of a spherical-harmonic main-field model, per epoch."""

    years: tuple[float, ...]  # yr, the epochs (decimal years), increasing
    jds: tuple[float, ...]  # d, the epochs as Julian dates (UTC)
    nmax: int  # highest degree in the file
    g: tuple[tuple[float, ...], ...]  # nT, g[epoch][_index(n, m)]
    h: tuple[tuple[float, ...], ...]  # nT, h[epoch][_index(n, m)] (0 for m = 0)


def parse_shc(text: str, source: str = "SHC text") -> IGRFModel:
    """The coefficients of an SHC file's text (IAGA's format: '#' comments; a line
    N_min N_max N_times ...; a line of the N_times epochs; then one line per coefficient,
    ``n m value...``, negative m meaning h_n^|m|). Raises ValueError naming the source and line.
    """
    rows = [(i + 1, line.split()) for i, line in enumerate(text.splitlines())]
    rows = [(i, w) for i, w in rows if w and not w[0].startswith("#")]
    if len(rows) < 3:
        raise ValueError(f"{source}: too short for an SHC file ({len(rows)} data lines)")
    try:
        (_, head), (_, times) = rows[0], rows[1]
        nmax, ntimes = int(head[1]), int(head[2])
        years = tuple(float(w) for w in times)
    except (IndexError, ValueError):
        raise ValueError(f"{source}: unreadable SHC header (lines {rows[0][0]}-{rows[1][0]})") from None
    if len(years) != ntimes or any(b <= a for a, b in pairwise(years)):
        raise ValueError(f"{source}: expected {ntimes} increasing epochs, got {times}")
    size = _index(nmax, nmax) + 1
    g = [[0.0] * size for _ in years]
    h = [[0.0] * size for _ in years]
    for lineno, words in rows[2:]:
        try:
            n, m = int(words[0]), int(words[1])
            values = [float(w) for w in words[2:]]
        except (IndexError, ValueError):
            raise ValueError(f"{source}, line {lineno}: not 'n m value...'") from None
        if not (1 <= n <= nmax and abs(m) <= n) or len(values) != ntimes:
            raise ValueError(
                f"{source}, line {lineno}: n = {n}, m = {m} with {len(values)} values; "
                f"expected 1 <= n <= {nmax}, |m| <= n and {ntimes} values"
            )
        target = g if m >= 0 else h
        k = _index(n, abs(m))
        for j, v in enumerate(values):
            target[j][k] = v
    jds = tuple(jd_from_decimal_year(y) for y in years)
    return IGRFModel(years, jds, nmax, tuple(map(tuple, g)), tuple(map(tuple, h)))


@lru_cache(maxsize=4)
def load_coefficients(path: str = DEFAULT_FILE) -> IGRFModel:
    """The coefficients of an SHC file, by default IGRF-14 shipped beside this module."""
    with open(path, encoding="ascii") as f:
        return parse_shc(f.read(), os.path.basename(path))


def check_jd(jd: float, model: IGRFModel | None = None, what: str = "jd0") -> None:
    """Raise ValueError naming the date (``what``, its JD and ISO text) and the valid range if
    the model (IGRF-14: 1900-01-01 to 2030-01-01) does not cover the Julian date jd [d] (UTC)."""
    model = model or load_coefficients()
    if not (model.jds[0] <= jd <= model.jds[-1]):
        raise ValueError(
            f"{what}: {jd} ({iso_from_jd(jd)}) is outside IGRF's valid range "
            f"{iso_from_jd(model.jds[0])[:10]} to {iso_from_jd(model.jds[-1])[:10]}"
        )


def coefficients_at(
    jd: float, nmax: int = NMAX, model: IGRFModel | None = None
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """nT: (g, h) at the Julian date jd [d] (UTC), linear in time between the model's epochs,
    to degree nmax (flat tuples, index n(n+1)/2 + m). Raises ValueError for a date outside the
    epochs or a degree outside 1..model.nmax.
    """
    model = model or load_coefficients()
    check_jd(jd, model, "date")
    if not (isinstance(nmax, int) and 1 <= nmax <= model.nmax):
        raise ValueError(f"nmax = {nmax!r} is outside the valid range 1-{model.nmax}")
    ts = model.jds
    j = 0
    while j < len(ts) - 2 and jd >= ts[j + 1]:
        j += 1
    w = (jd - ts[j]) / (ts[j + 1] - ts[j])
    size = _index(nmax, nmax) + 1
    g0, g1, h0, h1 = model.g[j], model.g[j + 1], model.h[j], model.h[j + 1]
    g = tuple(g0[k] + w * (g1[k] - g0[k]) for k in range(size))
    h = tuple(h0[k] + w * (h1[k] - h0[k]) for k in range(size))
    return g, h


def schmidt_legendre(nmax: int, cos_t: float, sin_t: float) -> tuple[list[float], list[float], list[float]]:
    """1: (P, dP/dθ, P/sin θ) of the Schmidt semi-normalized P_n^m(cos θ), n <= nmax, flat
    index n(n+1)/2 + m; P/sin θ is given for m >= 1 (0 for m = 0).

    The sectoral terms P_m^m = sqrt((2m−1)/(2m)) sin θ P_{m−1}^{m−1} (P_1^1 = sin θ), then in n
    P_n^m = [(2n−1) cos θ P_{n−1}^m − sqrt((n−1)² − m²) P_{n−2}^m] / sqrt(n² − m²),
    which is stable (Langel, in Geomagnetism vol. 1, ed. Jacobs, 1987, ch. 4; Winch et al.,
    Geophys. J. Int. 160, 2005). The derivative follows by differentiating the same recursion,
    and P/sin θ by running it from P_m^m / sin θ, a polynomial in sin θ: both are regular at the
    poles, where sin θ = 0, so nothing divides by sin θ.
    """
    size = _index(nmax, nmax) + 1
    P = [0.0] * size
    dP = [0.0] * size
    Q = [0.0] * size  # P / sin θ for m >= 1
    P[0] = 1.0
    # sectoral: Q_m^m = P_m^m / sin θ = c_m sin^{m-1} θ
    q_mm, dp_mm, p_mm = 1.0, 0.0, 1.0  # for m = 0: Q unused, P = 1, dP = 0
    for m in range(0, nmax + 1):
        if m == 1:
            q_mm, p_mm, dp_mm = 1.0, sin_t, cos_t
        elif m >= 2:
            f = math.sqrt((2.0 * m - 1.0) / (2.0 * m))
            # P_m^m = f sin θ P_{m-1}^{m-1}; d/dθ = f (cos θ P + sin θ dP)
            dp_mm = f * (cos_t * p_mm + sin_t * dp_mm)
            q_mm = f * p_mm  # P_m^m / sin θ = f P_{m-1}^{m-1}
            p_mm = f * sin_t * p_mm
        k = _index(m, m)
        P[k], dP[k], Q[k] = p_mm, dp_mm, (q_mm if m >= 1 else 0.0)
        # n = m + 1, m + 2, ...
        for n in range(m + 1, nmax + 1):
            k1 = _index(n - 1, m)
            a = (2.0 * n - 1.0) / math.sqrt(n * n - m * m)
            if n - 2 >= m:
                k2 = _index(n - 2, m)
                b = math.sqrt(((n - 1.0) ** 2 - m * m) / (n * n - m * m))
                p2, dp2, q2 = P[k2], dP[k2], Q[k2]
            else:
                b, p2, dp2, q2 = 0.0, 0.0, 0.0, 0.0
            kn = _index(n, m)
            P[kn] = a * cos_t * P[k1] - b * p2
            dP[kn] = a * (cos_t * dP[k1] - sin_t * P[k1]) - b * dp2
            Q[kn] = a * cos_t * Q[k1] - b * q2
    return P, dP, Q


def field_earth_fixed_from(r_E: Vec3, g: tuple[float, ...], h: tuple[float, ...], nmax: int) -> Vec3:
    """T: B in Earth-fixed Cartesian components at the geocentric position r_E [m], from
    coefficients g, h [nT] (flat, as :func:`coefficients_at` gives) to degree nmax.

    B_r = Σ (n+1)(a/r)^{n+2} Σ (g cos mφ + h sin mφ) P, B_θ = −Σ (a/r)^{n+2} Σ (g cos mφ + h sin mφ) dP/dθ,
    B_φ = Σ (a/r)^{n+2} Σ m (g sin mφ − h cos mφ) P/sin θ; then to x, y, z. On the axis φ is
    taken as 0; the Cartesian result does not depend on it there.
    """
    x, y, z = r_E
    rho = math.hypot(x, y)
    r = math.hypot(rho, z)
    if not (0.0 < r < math.inf):
        raise ValueError(f"position r_E = {r_E} m: the field needs a finite position off the centre")
    cos_t, sin_t = z / r, rho / r
    cos_p, sin_p = (x / rho, y / rho) if rho > 0.0 else (1.0, 0.0)
    P, dP, Q = schmidt_legendre(nmax, cos_t, sin_t)
    cm = [1.0] * (nmax + 1)
    sm = [0.0] * (nmax + 1)
    for m in range(1, nmax + 1):  # cos mφ, sin mφ by the angle-sum rule
        cm[m] = cm[m - 1] * cos_p - sm[m - 1] * sin_p
        sm[m] = sm[m - 1] * cos_p + cm[m - 1] * sin_p
    ratio = A_REF / r
    scale = ratio * ratio  # (a/r)^{n+2} for n = 0
    b_r = b_t = b_p = 0.0
    for n in range(1, nmax + 1):
        scale *= ratio
        sr = st = sp = 0.0
        for m in range(0, n + 1):
            k = _index(n, m)
            gk, hk = g[k], h[k]
            c = gk * cm[m] + hk * sm[m]
            sr += c * P[k]
            st += c * dP[k]
            if m:
                sp += m * (gk * sm[m] - hk * cm[m]) * Q[k]
        b_r += (n + 1) * scale * sr
        b_t -= scale * st
        b_p += scale * sp
    b_r *= NANOTESLA
    b_t *= NANOTESLA
    b_p *= NANOTESLA
    # e_r = (sθ cφ, sθ sφ, cθ), e_θ = (cθ cφ, cθ sφ, −sθ), e_φ = (−sφ, cφ, 0)
    b_rho = b_r * sin_t + b_t * cos_t
    return (b_rho * cos_p - b_p * sin_p, b_rho * sin_p + b_p * cos_p, b_r * cos_t - b_t * sin_t)


def field_earth_fixed(r_E: Vec3, jd: float, nmax: int = NMAX, model: IGRFModel | None = None) -> Vec3:
    """T: IGRF's B in Earth-fixed components at r_E [m] (geocentric) at the Julian date jd [d]
    (UTC), to degree nmax."""
    g, h = coefficients_at(jd, nmax, model)
    return field_earth_fixed_from(r_E, g, h, nmax)


def field_N(r_N: Vec3, jd0: float, t: float, nmax: int = NMAX, model: IGRFModel | None = None) -> Vec3:
    """T: IGRF's B in N at r_N [m], t [s] after the epoch jd0 [d] (UTC): rotate into the
    Earth-fixed frame by θ(jd0 + t) (:func:`epoch.gmst`), evaluate, rotate back."""
    jd = jd0 + t / 86400.0
    check_jd(jd, model, f"jd0 + t (t = {t} s)")
    theta = gmst(jd)
    B_E = field_earth_fixed(N_to_earth_fixed(r_N, theta), jd, nmax, model)
    return earth_fixed_to_N(B_E, theta)


class CentredDipole(NamedTuple):
    """The degree-1 part of IGRF as the report's dipole."""

    B0: float  # T·m³, a³ sqrt(g10² + g11² + h11²)
    beta_m: float  # rad, colatitude of the boreal geomagnetic pole (the dipole's tilt from Z)
    lon_pole: float  # rad, east longitude of the boreal geomagnetic pole, (-π, π]


def centred_dipole(jd: float, model: IGRFModel | None = None) -> CentredDipole:
    """The centred dipole of IGRF at the Julian date jd [d] (UTC).

    V_1 = a³ (g·r̂) / r² with g = (g11, h11, g10) in Earth-fixed x, y, z is the potential of a
    dipole of moment μ0 m / 4π = a³ g, which points south because g10 < 0. The boreal
    geomagnetic pole k_m (MODEL.md: the field on the magnetic equator points along +k_m) is
    −g/|g|: colatitude acos(−g10/|g|), east longitude atan2(−h11, −g11). Then
    B = (B0/r³)[k_m − 3 (r̂·k_m) r̂] with B0 = a³ |g| is exactly degree 1 of IGRF.
    """
    g, h = coefficients_at(jd, 1, model)
    g10, g11, h11 = g[_index(1, 0)], g[_index(1, 1)], h[_index(1, 1)]
    norm = math.sqrt(g10 * g10 + g11 * g11 + h11 * h11)
    B0 = A_REF**3 * norm * NANOTESLA
    beta_m = math.atan2(math.hypot(g11, h11), -g10)  # = acos(−g10 / norm), accurate near 0
    return CentredDipole(B0, beta_m, math.atan2(-h11, -g11))


def dipole_parameters(jd0: float, model: IGRFModel | None = None) -> tuple[float, float, float]:
    """(B0 [T·m³], beta_m [rad], eta_m0 [rad] in [0, 2π)): the project's tilted-dipole parameters
    for IGRF's centred dipole at the epoch jd0 [d] (UTC).

    The dipole axis k_m = (sin βm sin ηm, −sin βm cos ηm, cos βm) in N has right ascension
    α = ηm − π/2; the pole's right ascension at t is θ(t) + λ_pole, so ηm0 = θ(jd0) + λ_pole + π/2.
    The project's dipole then turns at ω_E = 7.2921159e-5 rad/s, the GMST rate being
    7.2921158e-5 rad/s: they part by 1e-12 rad/s, 1e-7 rad a day. The coefficients are those
    of jd0, held over the run (their secular variation is ≤ 0.03% of B0 a year).
    """
    check_jd(jd0, model)
    dip = centred_dipole(jd0, model)
    eta_m0 = (gmst(jd0) + dip.lon_pole + 0.5 * math.pi) % (2.0 * math.pi)
    return dip.B0, dip.beta_m, eta_m0
