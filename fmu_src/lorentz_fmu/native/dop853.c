/* DOP853 with error control: a port of integrate.py. Hairer, Norsett & Wanner, Solving
 * ODEs I, 2nd ed., II.10 (error norm, p. 254), II.4 (step control (4.13); initial step,
 * p. 169). The tableau is generated from dop853_coefficients.py into dop853_tableau.h. */
#include "dop853.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dop853_tableau.h"
#include "pyfmt.h"

#define SAFETY 0.9      /* step-size safety factor (Hairer I, II.4) */
#define MIN_FACTOR 0.2  /* smallest step-size ratio after a rejection */
#define MAX_FACTOR 6.0  /* largest step-size ratio (dop853.f: fac2 = 6) */
#define EPS 2.220446049250313e-16
#define ORDER_EXPONENT (-1.0 / 8.0)

static double py_min(double a, double b) { return b < a ? b : a; } /* Python's min(a, b) */
static double py_max(double a, double b) { return b > a ? b : a; }

static double rms_scaled(const double *v, const double *y, int n, double rtol, double atol)
{
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
        double e = v[i] / (atol + rtol * fabs(y[i]));
        s += e * e;
    }
    return sqrt(s / n);
}

static double initial_step(dop853_rhs_t f, void *ctx, int n, double t, const double *y, const double *f0,
                           double rtol, double atol, double max_step)
{
    /* From the derivative's scale (Hairer I, II.4, p. 169). */
    double y1[DOP853_NMAX], f1[DOP853_NMAX], df[DOP853_NMAX];
    double d0 = rms_scaled(y, y, n, rtol, atol);
    double d1 = rms_scaled(f0, y, n, rtol, atol);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (!(0.0 < h0 && h0 < INFINITY)) h0 = 1e-6; /* over- or underflow of the scaled norms */
    h0 = py_min(h0, max_step);
    for (int i = 0; i < n; ++i) y1[i] = y[i] + h0 * f0[i];
    f(ctx, t + h0, y1, f1);
    for (int i = 0; i < n; ++i) df[i] = f1[i] - f0[i];
    double d2 = rms_scaled(df, y, n, rtol, atol) / h0;
    double dmax = py_max(d1, d2);
    double h1 = !(dmax > 1e-15) ? py_max(1e-6, h0 * 1e-3) : pow(0.01 / dmax, 1.0 / 8.0);
    return py_min(py_min(100.0 * h0, h1), max_step);
}

/* acc[i] = sum over the row's terms c * k[j][i], added in the row's order (as Python's
 * left-to-right sum), term by term over all components so that the loops vectorize. */
static void combine(const dop853_term_t *row, int m, double k[DOP853_STAGES][DOP853_NMAX], int n, double *acc)
{
    const double c0 = row[0].c, *k0 = k[row[0].j];
    for (int i = 0; i < n; ++i) acc[i] = c0 * k0[i];
    for (int j = 1; j < m; ++j) {
        const double c = row[j].c, *kj = k[row[j].j];
        for (int i = 0; i < n; ++i) acc[i] = acc[i] + c * kj[i];
    }
}

/* One step from (t, y) with k[0] = f(t, y): y_new, and the error combinations e5, e3 without h. */
static void step(dop853_rhs_t f, void *ctx, int n, double t, const double *y, double h,
                 double k[DOP853_STAGES][DOP853_NMAX], double *y_new, double *e5, double *e3)
{
    double ys[DOP853_NMAX], acc[DOP853_NMAX];
    for (int s = 1; s < DOP853_STAGES; ++s) {
        combine(DOP853_A[s], DOP853_A_LEN[s], k, n, acc);
        for (int i = 0; i < n; ++i) ys[i] = y[i] + h * acc[i];
        f(ctx, t + DOP853_C[s] * h, ys, k[s]);
    }
    combine(DOP853_B, DOP853_B_LEN, k, n, acc);
    for (int i = 0; i < n; ++i) y_new[i] = y[i] + h * acc[i];
    combine(DOP853_E5, DOP853_E5_LEN, k, n, e5);
    combine(DOP853_E3, DOP853_E3_LEN, k, n, e3);
}

void dop853_advance(dop853_rhs_t f, void *ctx, int n, double t, double *y, double t_end, double h, double rtol,
                    double atol, double max_step, dop853_project_t project, long max_steps,
                    dop853_result_t *res)
{
    double k[DOP853_STAGES][DOP853_NMAX];
    double y_new[DOP853_NMAX], e5[DOP853_NMAX], e3[DOP853_NMAX];
    char a[40], b[40];
    long steps = 0, rejected = 0;
    memset(res, 0, sizeof *res);
    f(ctx, t, y, k[0]);
    for (int i = 0; i < n; ++i) {
        if (!isfinite(k[0][i])) {
            res->ok = 0, res->t = t, res->h = h;
            snprintf(res->message, sizeof res->message, "non-finite derivative at t = %s s", py_repr(t, a));
            return;
        }
    }
    if (h <= 0.0) h = initial_step(f, ctx, n, t, y, k[0], rtol, atol, max_step);
    h = py_min(h, max_step);
    double min_step = 64.0 * EPS * py_max(py_max(fabs(t), fabs(t_end)), t_end - t);
    while (t < t_end) {
        double remaining = t_end - t;
        /* Stretch onto t_end rather than leave a sliver of a step behind. */
        int clipped = h >= remaining * 0.999;
        double h_try = clipped ? remaining : h;
        if (h_try < min_step || steps + rejected >= max_steps) {
            char why[160];
            if (h_try < min_step)
                snprintf(why, sizeof why, "step size underflow (h = %.3e s)", h_try);
            else
                snprintf(why, sizeof why, "%ld internal steps without reaching t = %s s", max_steps,
                         py_repr(t_end, a));
            snprintf(res->message, sizeof res->message,
                     "%s at t = %s s: the integrator cannot meet rtol = %g, atol = %g", why, py_repr(t, b), rtol,
                     atol);
            res->ok = 0, res->t = t, res->h = h, res->steps = steps, res->rejected = rejected;
            return;
        }
        step(f, ctx, n, t, y, h_try, k, y_new, e5, e3);
        double s5 = 0.0, s3 = 0.0;
        for (int i = 0; i < n; ++i) {
            double sk = atol + rtol * py_max(fabs(y[i]), fabs(y_new[i]));
            double a5 = e5[i] / sk, a3 = e3[i] / sk;
            s5 += a5 * a5;
            s3 += a3 * a3;
        }
        double denom = s5 + 0.01 * s3;
        double err = denom == 0.0 ? 0.0 : h_try * s5 / sqrt(denom * n); /* Hairer I, p. 254 */
        if (!isfinite(err)) {
            rejected++;
            h = h_try * MIN_FACTOR;
            continue;
        }
        double factor = err == 0.0 ? MAX_FACTOR : SAFETY * pow(err, ORDER_EXPONENT); /* (4.13) */
        if (err <= 1.0) {
            steps++;
            t = clipped ? t_end : t + h_try;
            if (project) project(y_new);
            memcpy(y, y_new, (size_t)n * sizeof *y);
            if (t < t_end) f(ctx, t, y, k[0]); /* the first stage of the next step */
            if (!clipped) h = h_try * py_min(MAX_FACTOR, py_max(MIN_FACTOR, factor));
            h = py_min(h, max_step);
        } else {
            rejected++;
            h = h_try * py_min(1.0, py_max(MIN_FACTOR, factor));
        }
    }
    res->ok = 1, res->t = t, res->h = h, res->steps = steps, res->rejected = rejected;
}
