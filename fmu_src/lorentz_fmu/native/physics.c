/* Physics of the charged satellite in C: a faithful port of orbit.py, field.py, torque.py
 * and attitude.py (see those modules for the derivations; equation numbers are the
 * report's, MODEL.md). Every expression keeps the Python operand order, so the native
 * units agree with the Python ones to round-off. Standard C99 and libm only. */
#include "physics.h"

#include <math.h>

#include "sky.h"

#define PI 3.141592653589793
#define TWO_PI (2.0 * PI)

double py_fmod(double x, double y)
{
    /* CPython's float_rem: fmod, then moved to the sign of the divisor. */
    double mod = fmod(x, y);
    if (mod != 0.0) {
        if ((y < 0.0) != (mod < 0.0)) mod += y;
    } else {
        mod = copysign(0.0, y);
    }
    return mod;
}

static double wrap_pi(double angle) { return py_fmod(angle + PI, TWO_PI) - PI; }

static double py_max(double a, double b) { return b > a ? b : a; } /* Python's max(a, b) */

double solve_kepler(double M, double e)
{
    /* Newton from Danby's start E0 = M + 0.85 e sign(sin M) (Danby, 2nd ed., 6.6). */
    M = wrap_pi(M);
    double E = e > 0.0 ? M + 0.85 * e * copysign(1.0, sin(M)) : M;
    for (int k = 0; k < 60; ++k) {
        double delta = (E - e * sin(E) - M) / (1.0 - e * cos(E));
        E -= delta;
        if (fabs(delta) <= 4e-16 * py_max(1.0, fabs(E))) break;
    }
    return E;
}

static double eccentric_from_true(double f, double e)
{
    return 2.0 * atan2(sqrt(1.0 - e) * sin(0.5 * f), sqrt(1.0 + e) * cos(0.5 * f));
}

double initial_mean_anomaly(const elements_t *el)
{
    /* Keep the whole turns of f0, so that f(0) = f0. */
    double f0_red = wrap_pi(el->f0);
    double E0 = eccentric_from_true(f0_red, el->e);
    return E0 - el->e * sin(E0) + (el->f0 - f0_red);
}

void torque_params_prepare(torque_params_t *p)
{
    /* Everything of propagate() and field_at() that depends on the parameters only, written
     * as orbit.py computes it (the same values, once). */
    const elements_t *el = &p->el;
    double a = el->a, e = el->e;
    p->M0 = initial_mean_anomaly(el);
    p->n = sqrt(el->mu / (a * a * a));
    p->root = sqrt(1.0 - e * e);
    p->vscale = sqrt(el->mu / (a * (1.0 - e * e)));
    p->cO = cos(el->raan), p->sO = sin(el->raan);
    p->ci = cos(el->inc), p->si = sin(el->inc);
    p->cw = cos(el->argp), p->sw = sin(el->argp);
    p->sb = sin(p->beta_m), p->cb = cos(p->beta_m);
    p->raan_dot = p->argp_dot = p->mdot = 0.0;
    if (p->orbit_model == 2) j2_rates(el, &p->raan_dot, &p->argp_dot, &p->mdot);
}

void torque_params_sky(torque_params_t *p)
{
    /* orbit_model 2 takes the given elements as osculating at t = 0 (orbit_j2.mean_elements) */
    if (p->orbit_model == 2) j2_mean_elements(&p->el);
    if (p->field_model != 1) {
        double B0, beta_m, eta_m0;
        igrf_dipole_parameters(p->jd0, &B0, &beta_m, &eta_m0);
        p->B0 = B0; /* under IGRF the report torque's D = Q B0 / (4 r^3) takes the epoch's dipole */
        if (p->field_model == 3) p->beta_m = beta_m, p->eta_m0 = eta_m0;
    }
}

/* exact: as orbit.py (u from atan2, then its cosine and sine; f); else the cosine and sine
 * of u straight from those of omega and f (equal to round-off), and no f: for the
 * right-hand side of ChargedSpacecraft, which needs neither Python's bits nor f. */
static void propagate_impl(const torque_params_t *p, double t, orbit_state_t *out, int exact)
{
    /* M(t) = M0 + n t, Kepler's equation, f from E, r = a(1 - e cos E); (21)-(33). */
    double a = p->el.a, e = p->el.e;
    double M = p->M0 + p->n * t;
    double cO = p->cO, sO = p->sO, cw = p->cw, sw = p->sw;
    if (p->orbit_model == 2) {
        /* orbit_j2.propagate_j2: Omega, omega and M drift; orbit.propagate at its t = 0 */
        M = p->M0 + p->mdot * t + p->n * 0.0;
        double raan = p->el.raan + p->raan_dot * t, argp = p->el.argp + p->argp_dot * t;
        cO = cos(raan), sO = sin(raan), cw = cos(argp), sw = sin(argp);
    }
    double M_red = wrap_pi(M);
    double E = solve_kepler(M_red, e);
    double cE = cos(E), sE = sin(E);
    double one_m_ecE = 1.0 - e * cE;
    double cf = (cE - e) / one_m_ecE;
    double sf = p->root * sE / one_m_ecE;
    double r = a * one_m_ecE;
    double u_sin = sw * cf + cw * sf, u_cos = cw * cf - sw * sf; /* u = omega + f */
    double cu = u_cos, su = u_sin;
    if (exact) {
        /* M and f agree at every multiple of pi, so the turns of M are the turns of f. */
        out->f = atan2(sf, cf) + (M - M_red);
        double u = atan2(u_sin, u_cos);
        cu = cos(u), su = sin(u);
    }
    /* Rows i_o, j_o of R(I, Omega, u), (21)-(29), (31)-(32). */
    double ci = p->ci, si = p->si;
    double i_o[3] = {cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si};
    double j_o[3] = {-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si};
    double vr = p->vscale * e * sf;
    double vt = p->vscale * (1.0 + e * cf);
    for (int k = 0; k < 3; ++k) {
        out->r_N[k] = r * i_o[k];
        out->v_N[k] = vr * i_o[k] + vt * j_o[k];
        out->i_o[k] = i_o[k];
    }
    out->r = r;
}

void propagate(const torque_params_t *p, double t, orbit_state_t *out) { propagate_impl(p, t, out, 1); }

void dipole_field(const double i_o[3], double r, const double k_m[3], double B0, double B_N[3])
{
    /* B = (B0 / r^3) [k_m - 3 (i_o . k_m) i_o], (20), (42)-(44). */
    double scale = B0 / (r * r * r);
    double c = 3.0 * (i_o[0] * k_m[0] + i_o[1] * k_m[1] + i_o[2] * k_m[2]); /* (40) */
    for (int k = 0; k < 3; ++k) B_N[k] = scale * (k_m[k] - c * i_o[k]);
}

static void field_impl(const torque_params_t *p, double t, orbit_state_t *st, double B_N[3], int exact)
{
    propagate_impl(p, t, st, exact);
    if (p->field_model == 2) {
        igrf_field_N(st->r_N, p->jd0, t, p->nmax, B_N);
        return;
    }
    double eta_m = p->eta_m0 + p->omega_earth * t; /* the dipole turns with the Earth */
    double sb = p->sb;
    double k_m[3] = {sb * sin(eta_m), -sb * cos(eta_m), p->cb}; /* third row of L, (35), (39) */
    dipole_field(st->i_o, st->r, k_m, p->B0, B_N);
}

void field_at(const torque_params_t *p, double t, orbit_state_t *st, double B_N[3]) { field_impl(p, t, st, B_N, 1); }

void field_at_fast(const torque_params_t *p, double t, orbit_state_t *st, double B_N[3])
{
    field_impl(p, t, st, B_N, 0);
    st->f = NAN;
}

void dcm(const double q[4], double A[3][3])
{
    /* Shuster's A(q); the report's (4) and (53) misprint A23 and A32 (MODEL.md, erratum 1). */
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double s1 = q1 * q1, s2 = q2 * q2, s3 = q3 * q3, s4 = q4 * q4;
    A[0][0] = s1 - s2 - s3 + s4;
    A[0][1] = 2.0 * (q1 * q2 + q3 * q4);
    A[0][2] = 2.0 * (q1 * q3 - q2 * q4);
    A[1][0] = 2.0 * (q1 * q2 - q3 * q4);
    A[1][1] = -s1 + s2 - s3 + s4;
    A[1][2] = 2.0 * (q2 * q3 + q1 * q4);
    A[2][0] = 2.0 * (q1 * q3 + q2 * q4);
    A[2][1] = 2.0 * (q2 * q3 - q1 * q4);
    A[2][2] = -s1 - s2 + s3 + s4;
}

void matvec(double A[3][3], const double v[3], double out[3])
{
    double o[3];
    for (int i = 0; i < 3; ++i) o[i] = A[i][0] * v[0] + A[i][1] * v[1] + A[i][2] * v[2];
    for (int i = 0; i < 3; ++i) out[i] = o[i];
}

void tmatvec(double A[3][3], const double v[3], double out[3])
{
    double o[3];
    for (int i = 0; i < 3; ++i) o[i] = A[0][i] * v[0] + A[1][i] * v[1] + A[2][i] * v[2];
    for (int i = 0; i < 3; ++i) out[i] = o[i];
}

double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static void cross(const double a[3], const double b[3], double out[3])
{
    double o[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    for (int i = 0; i < 3; ++i) out[i] = o[i];
}

void report_torque(double A[3][3], const double w_B[3], const double B_N[3], double r, double Q,
                   double d, double h, double B0, double omega_earth, double M[3])
{
    /* M_L = (W + w_g) x (S beta_B), (50), (58); S = diag(4Dd^2, 4Dd^2, 4Dh^2) (52), 4D = Q B0 / r^3
     * (reading 3); beta_B = A beta (53)-(57); w_g = omega_E beta_B. */
    double B = norm3(B_N);
    double beta[3] = {B_N[0] / B, B_N[1] / B, B_N[2] / B}; /* (46)-(48) */
    double beta_B[3];
    matvec(A, beta, beta_B);
    double four_D = Q * B0 / (r * r * r);
    double s_beta[3] = {four_D * d * d * beta_B[0], four_D * d * d * beta_B[1], four_D * h * h * beta_B[2]};
    double rate[3] = {w_B[0] + omega_earth * beta_B[0], w_B[1] + omega_earth * beta_B[1],
                      w_B[2] + omega_earth * beta_B[2]};
    cross(rate, s_beta, M);
}

void charge_moment_torque(double A[3][3], const double w_B[3], const double r_N[3],
                          const double v_N[3], const double B_N[3], double Q, double d, double h,
                          double omega_earth, const double c_B[3], double M[3])
{
    /* M = Q rho_q x ((V - omega_E x r') x B) + (W - omega_E) x (J B) (MODEL.md); thin shell:
     * J = Q diag(d^2/8, d^2/8, h^2/12) + Q c c^T. */
    double cx = c_B[0], cy = c_B[1], cz = c_B[2];
    double jt = Q * d * d / 8.0, ja = Q * h * h / 12.0;
    double J[3][3] = {{jt + Q * cx * cx, Q * cx * cy, Q * cx * cz},
                      {Q * cy * cx, jt + Q * cy * cy, Q * cy * cz},
                      {Q * cz * cx, Q * cz * cy, ja + Q * cz * cz}};
    double q_rho[3] = {Q * cx, Q * cy, Q * cz};
    double B_B[3], JB[3];
    matvec(A, B_N, B_B);
    double rel[3] = {w_B[0] - A[0][2] * omega_earth, w_B[1] - A[1][2] * omega_earth,
                     w_B[2] - A[2][2] * omega_earth};
    matvec(J, B_B, JB);
    cross(rel, JB, M);
    if (q_rho[0] != 0.0 || q_rho[1] != 0.0 || q_rho[2] != 0.0) {
        double omega_N[3] = {0.0, 0.0, omega_earth};
        double corot[3], v_rel[3], vxB[3], vxB_B[3], m1[3];
        cross(omega_N, r_N, corot);
        for (int k = 0; k < 3; ++k) v_rel[k] = v_N[k] - corot[k];
        cross(v_rel, B_N, vxB);
        matvec(A, vxB, vxB_B);
        cross(q_rho, vxB_B, m1);
        for (int k = 0; k < 3; ++k) M[k] = M[k] + m1[k];
    }
}

void torque_B_charge(const torque_params_t *p, const orbit_state_t *st, const double B_N[3], const double q[4],
                     const double w_B[3], double Q, double A[3][3], double M_B[3])
{
    double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double qu[4] = {q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn};
    dcm(qu, A);
    if (p->torque_model == 1)
        report_torque(A, w_B, B_N, st->r, Q, p->d, p->h, p->B0, p->omega_earth, M_B);
    else
        charge_moment_torque(A, w_B, st->r_N, st->v_N, B_N, Q, p->d, p->h, p->omega_earth, p->c_B, M_B);
}

void torque_B(const torque_params_t *p, const orbit_state_t *st, const double B_N[3], const double q[4],
              const double w_B[3], double A[3][3], double M_B[3])
{
    torque_B_charge(p, st, B_N, q, w_B, p->Q, A, M_B);
}

static void kinematics(const double *y, double *dy)
{
    /* quaternion kinematics (6), scalar last */
    double q1 = y[0], q2 = y[1], q3 = y[2], q4 = y[3], p = y[4], q = y[5], r = y[6];
    dy[0] = 0.5 * (p * q4 - q * q3 + r * q2);
    dy[1] = 0.5 * (q * q4 - r * q1 + p * q3);
    dy[2] = 0.5 * (r * q4 - p * q2 + q * q1);
    dy[3] = -0.5 * (p * q1 + q * q2 + r * q3);
}

void rigid_body_rhs_torque(const double inertia[3], const double *y, const double M_B[3], double *dy)
{
    /* Euler (5): Ix p' = Mx + (Iy - Iz) q r, cyclic. */
    double Ix = inertia[0], Iy = inertia[1], Iz = inertia[2];
    double kx = (Iy - Iz) / Ix, ky = (Iz - Ix) / Iy, kz = (Ix - Iy) / Iz;
    double p = y[4], q = y[5], r = y[6];
    kinematics(y, dy);
    dy[4] = M_B[0] / Ix + kx * q * r;
    dy[5] = M_B[1] / Iy + ky * r * p;
    dy[6] = M_B[2] / Iz + kz * p * q;
}

void rigid_body_rhs(const rigid_body_t *rb, double t, const double *y, double *dy)
{
    /* The N-frame torque rotated into B with the rows of A(q) at every evaluation. */
    double q1 = y[0], q2 = y[1], q3 = y[2], q4 = y[3];
    double s = t - rb->t0;
    double nx = rb->M_N[0] + rb->dM_N[0] * s, ny = rb->M_N[1] + rb->dM_N[1] * s,
           nz = rb->M_N[2] + rb->dM_N[2] * s;
    double s1 = q1 * q1, s2 = q2 * q2, s3 = q3 * q3, s4 = q4 * q4;
    double M[3];
    M[0] = rb->M_B[0] + rb->dM_B[0] * s + (s1 - s2 - s3 + s4) * nx +
           2.0 * ((q1 * q2 + q3 * q4) * ny + (q1 * q3 - q2 * q4) * nz);
    M[1] = rb->M_B[1] + rb->dM_B[1] * s + 2.0 * ((q1 * q2 - q3 * q4) * nx + (q2 * q3 + q1 * q4) * nz) +
           (-s1 + s2 - s3 + s4) * ny;
    M[2] = rb->M_B[2] + rb->dM_B[2] * s + 2.0 * ((q1 * q3 + q2 * q4) * nx + (q2 * q3 - q1 * q4) * ny) +
           (-s1 - s2 + s3 + s4) * nz;
    rigid_body_rhs_torque(rb->inertia, y, M, dy);
}

void project_unit_quaternion(double *y)
{
    /* |q| is a first integral of (6); projecting after each step keeps the order
     * (Hairer, Lubich & Wanner, Geometric Numerical Integration, IV.4). */
    double n = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3]);
    for (int k = 0; k < 4; ++k) y[k] /= n;
}

void angular_momentum_N(const double q[4], const double w_B[3], const double inertia[3], double H[3])
{
    double A[3][3];
    double Iw[3] = {inertia[0] * w_B[0], inertia[1] * w_B[1], inertia[2] * w_B[2]};
    dcm(q, A);
    tmatvec(A, Iw, H); /* H_N = A^T I w */
}

double kinetic_energy(const double w_B[3], const double inertia[3])
{
    return 0.5 * (inertia[0] * pow(w_B[0], 2.0) + inertia[1] * pow(w_B[1], 2.0) + inertia[2] * pow(w_B[2], 2.0));
}
