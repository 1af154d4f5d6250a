/* The real sky in C: a port of physics/epoch.py (GMST), igrf.py (coefficients at a date,
 * Schmidt P_n^m, B in Earth-fixed and in N, the centred dipole) and orbit_j2.py (rates, mean
 * elements). See those modules for the derivations and references; each expression keeps the
 * Python operand order, and Python's ** is libm's pow, as CPython computes it. */
#include "sky.h"

#include <math.h>
#include <stdio.h>

#include "igrf14_table.h"
#include "pyfmt.h"

#define PI 3.141592653589793
#define TWO_PI (2.0 * PI)
#define SECONDS_PER_DAY 86400.0
#define JD_J2000 2451545.0
#define DAYS_PER_CENTURY 36525.0
#define JD_ORDINAL_OFFSET 1721424.5 /* d, JD of proleptic Gregorian ordinal 0 at 00:00 */
#define NANOTESLA 1e-9

/* IAU 1982 GMST in seconds of time (Vallado, 4th ed., eq. 3-47), as epoch.py. */
static const double GMST_C0 = 67310.54841;
static const double GMST_C1 = 876600.0 * 3600.0 + 8640184.812866;
static const double GMST_C2 = 0.093104;
static const double GMST_C3 = -6.2e-6;

double py_hypot(double x, double y)
{
    /* sqrt(x^2 + y^2) with the sum kept exactly as a double-double (fma gives each square's
     * rounding error) and one Newton correction of the square root: within a hair of the
     * correctly rounded result, as CPython's. The scaling by a power of 2 avoids overflow. */
    x = fabs(x), y = fabs(y);
    if (isinf(x) || isinf(y)) return INFINITY;
    if (isnan(x) || isnan(y)) return NAN;
    double big = x > y ? x : y, small = x > y ? y : x;
    if (small == 0.0) return big;
    int e;
    frexp(big, &e);
    double a = ldexp(big, -e), b = ldexp(small, -e);
    double aa = a * a, ea = fma(a, a, -aa);
    double bb = b * b, eb = fma(b, b, -bb);
    double s = aa + bb;
    double es = bb - (s - aa); /* s + es = aa + bb exactly (Fast2Sum, aa >= bb) */
    double lo = es + ea + eb;
    double r = sqrt(s);
    double rr = r * r, er = fma(r, r, -rr);
    double resid = ((s - rr) - er) + lo;
    r += resid / (2.0 * r);
    return ldexp(r, e);
}

double sky_gmst(double jd)
{
    double days = jd - JD_J2000;
    double T = days / DAYS_PER_CENTURY;
    /* whole days of the 86400 s-per-day part vanish modulo one day: keep the day's fraction */
    double frac_day = py_fmod(days, 1.0);
    double seconds = GMST_C0 + frac_day * SECONDS_PER_DAY + (GMST_C1 - DAYS_PER_CENTURY * SECONDS_PER_DAY) * T +
                     (GMST_C2 + GMST_C3 * T) * T * T;
    return py_fmod(seconds, SECONDS_PER_DAY) * (TWO_PI / SECONDS_PER_DAY);
}

/* Year, month, day of a proleptic Gregorian ordinal (1 = 0001-01-01), as datetime.fromordinal. */
static void civil_from_ordinal(long ordinal, int *year, int *month, int *day)
{
    long z = ordinal - 1 + 306;               /* days since 0000-03-01 */
    long era = z / 146097;                    /* 400-year cycles (z >= 0 here) */
    long doe = z - era * 146097;              /* day of the cycle, 0..146096 */
    long yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365; /* year of the cycle */
    long doy = doe - (365 * yoe + yoe / 4 - yoe / 100);              /* day of the March year */
    long mp = (5 * doy + 2) / 153;            /* month from March = 0 */
    *day = (int)(doy - (153 * mp + 2) / 5 + 1);
    *month = (int)(mp < 10 ? mp + 3 : mp - 9);
    *year = (int)(yoe + era * 400 + (*month <= 2));
}

char *sky_iso_from_jd(double jd, char out[SKY_ISO_SIZE])
{
    static const char *const NOT_A_DATE = "not a date of the years 1-9999";
    double days = jd - JD_ORDINAL_OFFSET;
    double whole = floor(days);
    if (!(whole >= 1.0 && whole <= 3652059.0)) return snprintf(out, SKY_ISO_SIZE, "%s", NOT_A_DATE), out;
    long long ms = (long long)nearbyint((days - whole) * SECONDS_PER_DAY * 1000.0); /* round(): half to even */
    long ordinal = (long)whole + (long)(ms / 86400000);
    ms %= 86400000;
    if (ordinal > 3652059) return snprintf(out, SKY_ISO_SIZE, "%s", NOT_A_DATE), out;
    int y, mo, d;
    civil_from_ordinal(ordinal, &y, &mo, &d);
    int hh = (int)(ms / 3600000), mi = (int)(ms / 60000 % 60), ss = (int)(ms / 1000 % 60), mss = (int)(ms % 1000);
    snprintf(out, SKY_ISO_SIZE, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", y, mo, d, hh, mi, ss, mss);
    return out;
}

int sky_jd_ok(double jd, const char *what, char *why, size_t n)
{
    if (IGRF_JD[0] <= jd && jd <= IGRF_JD[IGRF_NEPOCHS - 1]) return 1;
    char rj[PY_REPR_SIZE], iso[SKY_ISO_SIZE];
    if (why)
        snprintf(why, n, "%s: %s (%s) is outside IGRF's valid range %s to %s", what, py_repr(jd, rj),
                 sky_iso_from_jd(jd, iso), IGRF_FIRST_DATE, IGRF_LAST_DATE);
    return 0;
}

static int idx(int n, int m) { return n * (n + 1) / 2 + m; }

void igrf_coefficients_at(double jd, int nmax, double g[IGRF_SIZE], double h[IGRF_SIZE])
{
    /* linear in time between the epochs' 1 January; the last interval is the secular variation */
    int j = 0;
    while (j < IGRF_NEPOCHS - 2 && jd >= IGRF_JD[j + 1]) j++;
    double w = (jd - IGRF_JD[j]) / (IGRF_JD[j + 1] - IGRF_JD[j]);
    const double *g0 = IGRF_G[j], *g1 = IGRF_G[j + 1], *h0 = IGRF_H[j], *h1 = IGRF_H[j + 1];
    int size = idx(nmax, nmax) + 1;
    for (int k = 0; k < size; ++k) {
        g[k] = g0[k] + w * (g1[k] - g0[k]);
        h[k] = h0[k] + w * (h1[k] - h0[k]);
    }
}

/* P, dP/dtheta and P / sin(theta) (m >= 1) of the Schmidt semi-normalized P_n^m(cos theta):
 * the sectoral terms, then the stable recursion in n (igrf.schmidt_legendre). */
static void schmidt_legendre(int nmax, double cos_t, double sin_t, double *P, double *dP, double *Q)
{
    P[0] = 1.0;
    double q_mm = 1.0, dp_mm = 0.0, p_mm = 1.0;
    for (int m = 0; m <= nmax; ++m) {
        if (m == 1) {
            q_mm = 1.0, p_mm = sin_t, dp_mm = cos_t;
        } else if (m >= 2) {
            double f = sqrt((2.0 * m - 1.0) / (2.0 * m));
            dp_mm = f * (cos_t * p_mm + sin_t * dp_mm);
            q_mm = f * p_mm;
            p_mm = f * sin_t * p_mm;
        }
        int k = idx(m, m);
        P[k] = p_mm, dP[k] = dp_mm, Q[k] = m >= 1 ? q_mm : 0.0;
        for (int n = m + 1; n <= nmax; ++n) {
            int k1 = idx(n - 1, m);
            double a = (2.0 * n - 1.0) / sqrt((double)(n * n - m * m));
            double b = 0.0, p2 = 0.0, dp2 = 0.0, q2 = 0.0;
            if (n - 2 >= m) {
                int k2 = idx(n - 2, m);
                b = sqrt((pow(n - 1.0, 2.0) - (double)(m * m)) / (double)(n * n - m * m));
                p2 = P[k2], dp2 = dP[k2], q2 = Q[k2];
            }
            int kn = idx(n, m);
            P[kn] = a * cos_t * P[k1] - b * p2;
            dP[kn] = a * (cos_t * dP[k1] - sin_t * P[k1]) - b * dp2;
            Q[kn] = a * cos_t * Q[k1] - b * q2;
        }
    }
}

void igrf_field_earth_fixed_from(const double r_E[3], const double *g, const double *h, int nmax, double B_E[3])
{
    double x = r_E[0], y = r_E[1], z = r_E[2];
    double rho = py_hypot(x, y);
    double r = py_hypot(rho, z);
    if (!(0.0 < r && r < INFINITY)) { /* the Python raises: the unit reports a non-finite field */
        B_E[0] = B_E[1] = B_E[2] = NAN;
        return;
    }
    double cos_t = z / r, sin_t = rho / r;
    double cos_p = 1.0, sin_p = 0.0;
    if (rho > 0.0) cos_p = x / rho, sin_p = y / rho;
    double P[IGRF_SIZE], dP[IGRF_SIZE], Q[IGRF_SIZE], cm[IGRF_NMAX + 1], sm[IGRF_NMAX + 1];
    schmidt_legendre(nmax, cos_t, sin_t, P, dP, Q);
    cm[0] = 1.0, sm[0] = 0.0;
    for (int m = 1; m <= nmax; ++m) { /* cos m phi, sin m phi by the angle-sum rule */
        cm[m] = cm[m - 1] * cos_p - sm[m - 1] * sin_p;
        sm[m] = sm[m - 1] * cos_p + cm[m - 1] * sin_p;
    }
    double ratio = IGRF_A_REF / r;
    double scale = ratio * ratio; /* (a/r)^(n+2) for n = 0 */
    double b_r = 0.0, b_t = 0.0, b_p = 0.0;
    for (int n = 1; n <= nmax; ++n) {
        scale *= ratio;
        double sr = 0.0, st = 0.0, sp = 0.0;
        for (int m = 0; m <= n; ++m) {
            int k = idx(n, m);
            double gk = g[k], hk = h[k];
            double c = gk * cm[m] + hk * sm[m];
            sr += c * P[k];
            st += c * dP[k];
            if (m) sp += m * (gk * sm[m] - hk * cm[m]) * Q[k];
        }
        b_r += (n + 1) * scale * sr;
        b_t -= scale * st;
        b_p += scale * sp;
    }
    b_r *= NANOTESLA;
    b_t *= NANOTESLA;
    b_p *= NANOTESLA;
    double b_rho = b_r * sin_t + b_t * cos_t;
    B_E[0] = b_rho * cos_p - b_p * sin_p;
    B_E[1] = b_rho * sin_p + b_p * cos_p;
    B_E[2] = b_r * cos_t - b_t * sin_t;
}

void igrf_field_N(const double r_N[3], double jd0, double t, int nmax, double B_N[3])
{
    /* rotate into Earth-fixed by theta(jd0 + t), evaluate, rotate back (R3(theta)) */
    double jd = jd0 + t / 86400.0;
    double theta = sky_gmst(jd);
    double c = cos(theta), s = sin(theta);
    double r_E[3] = {c * r_N[0] + s * r_N[1], -s * r_N[0] + c * r_N[1], r_N[2]};
    double g[IGRF_SIZE], h[IGRF_SIZE], B_E[3];
    igrf_coefficients_at(jd, nmax, g, h);
    igrf_field_earth_fixed_from(r_E, g, h, nmax, B_E);
    B_N[0] = c * B_E[0] - s * B_E[1];
    B_N[1] = s * B_E[0] + c * B_E[1];
    B_N[2] = B_E[2];
}

void igrf_dipole_parameters(double jd0, double *B0, double *beta_m, double *eta_m0)
{
    /* the boreal geomagnetic pole is -(g11, h11, g10)/|g| (igrf.centred_dipole) */
    double g[IGRF_SIZE], h[IGRF_SIZE];
    igrf_coefficients_at(jd0, 1, g, h);
    double g10 = g[idx(1, 0)], g11 = g[idx(1, 1)], h11 = h[idx(1, 1)];
    double norm = sqrt(g10 * g10 + g11 * g11 + h11 * h11);
    *B0 = pow(IGRF_A_REF, 3.0) * norm * NANOTESLA;
    *beta_m = atan2(py_hypot(g11, h11), -g10);
    double lon_pole = atan2(-h11, -g11);
    *eta_m0 = py_fmod(sky_gmst(jd0) + lon_pole + 0.5 * PI, 2.0 * PI);
}

void j2_rates(const elements_t *el, double *raan_dot, double *argp_dot, double *mean_anomaly_dot)
{
    double a = el->a, e = el->e;
    double n = sqrt(el->mu / (a * a * a));
    double p = a * (1.0 - e * e);
    double k = J2_EARTH * pow(R_EARTH / p, 2.0);
    double ci = cos(el->inc);
    double s2 = 1.0 - ci * ci;
    *raan_dot = -1.5 * n * k * ci;
    *argp_dot = 0.75 * n * k * (4.0 - 5.0 * s2);
    *mean_anomaly_dot = n * (1.0 + 0.75 * k * sqrt(1.0 - e * e) * (2.0 - 3.0 * s2));
}

void j2_mean_elements(elements_t *el)
{
    /* Kozai's short-period part of a, removed to first order in J2 */
    double e = el->e, f = el->f0;
    double r_over_a = (1.0 - e * e) / (1.0 + e * cos(f));
    double ar3 = pow(r_over_a, -3.0);
    double s2 = pow(sin(el->inc), 2.0);
    double da = (J2_EARTH * R_EARTH * R_EARTH / el->a) *
                ((1.0 - 1.5 * s2) * (ar3 - pow(1.0 - e * e, -1.5)) + 1.5 * s2 * ar3 * cos(2.0 * (el->argp + f)));
    el->a = el->a - da;
}
