/* The other torques in C: a port of physics/environment.py, sun.py, atmosphere.py and
 * environment_unit.py, expression by expression (Python's x**n is libm's pow, as CPython
 * computes it; Python 3.11's sum() of floats adds from 0.0 left to right). */
#include "environment_physics.h"

#include <math.h>

#include "atmosphere_table.h"

#define PI 3.141592653589793
#define DEG (PI / 180.0)
#define JD_J2000 2451545.0
#define DAYS_PER_CENTURY 36525.0
#define SECONDS_PER_DAY 86400.0

static void cross(const double a[3], const double b[3], double out[3])
{
    double o[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    for (int i = 0; i < 3; ++i) out[i] = o[i];
}

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Python's min(a, b) and max(a, b): the first argument unless the second compares lower
 * (higher), so a NaN second argument gives the first. */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

void gravity_gradient_torque(double mu, const double r_B[3], const double inertia[3], double M_B[3])
{
    double r = norm3(r_B);
    double scale = 3.0 * mu / pow(r, 5.0);
    double I_r[3] = {inertia[0] * r_B[0], inertia[1] * r_B[1], inertia[2] * r_B[2]};
    double c[3];
    cross(r_B, I_r, c);
    for (int i = 0; i < 3; ++i) M_B[i] = scale * c[i];
}

void eddy_torque(double k_eddy, const double w_B[3], const double B_B[3], double M_B[3])
{
    double wxB[3], c[3];
    cross(w_B, B_B, wxB);
    cross(wxB, B_B, c);
    for (int i = 0; i < 3; ++i) M_B[i] = k_eddy * c[i];
}

double drum_projected_area(double d, double h, const double flow_B[3])
{
    /* A_p = (pi d^2/4)|cos phi| + d h sin phi, phi between the axis (body z) and the flow */
    static const double AXIS_B[3] = {0.0, 0.0, 1.0};
    double c = dot(AXIS_B, flow_B) / (norm3(AXIS_B) * norm3(flow_B));
    c = py_max(-1.0, py_min(1.0, c));
    return 0.25 * PI * d * d * fabs(c) + d * h * sqrt(1.0 - c * c);
}

double density_at(double r)
{
    /* rho0 exp(-(h - h0)/H) in the band of Table 8-4 holding h (the first band below 0 km) */
    double km = (r - R_EARTH) / 1000.0;
    int k = 0;
    for (int j = 0; j < ATMOSPHERE_NBANDS; ++j) {
        if (km < ATMOSPHERE_BANDS[j][0]) break;
        k = j;
    }
    const double *band = ATMOSPHERE_BANDS[k];
    return band[1] * exp(-(km - band[0]) / band[2]);
}

void sun_position_N(double jd, double sun[3])
{
    /* the Astronomical Almanac's low-precision Sun (Vallado, Algorithm 29, eqs. 5-1 to 5-3) */
    double T = (jd - JD_J2000) / DAYS_PER_CENTURY;
    double lam_M = (280.460 + 36000.771 * T) * DEG;
    double M = (357.5291092 + 35999.05034 * T) * DEG;
    double lam = lam_M + (1.914666471 * sin(M) + 0.019994643 * sin(2.0 * M)) * DEG;
    double eps = (23.439291 - 0.0130042 * T) * DEG;
    double r = (1.000140612 - 0.016708617 * cos(M) - 0.000139589 * cos(2.0 * M)) * AU_M;
    double cl = cos(lam), sl = sin(lam);
    sun[0] = r * cl;
    sun[1] = r * cos(eps) * sl;
    sun[2] = r * sin(eps) * sl;
}

double illumination_cylindrical(const double r_N[3], const double sun_unit_N[3])
{
    double along = dot(r_N, sun_unit_N);
    if (along >= 0.0) return 1.0;
    double perp[3] = {r_N[0] - along * sun_unit_N[0], r_N[1] - along * sun_unit_N[1],
                      r_N[2] - along * sun_unit_N[2]};
    return norm3(perp) < R_EARTH ? 0.0 : 1.0;
}

void environment_at(const environment_params_t *p, double t, const orbit_state_t *st, const double B_N[3],
                    environment_t *env)
{
    const double *r_N = st->r_N, *v_N = st->v_N;
    for (int i = 0; i < 3; ++i) env->B_N[i] = B_N[i];
    env->rho = density_at(st->r);
    /* v_r = v_N - omega_E Z x r_N, the atmosphere turning with the Earth */
    env->wind_N[0] = v_N[0] + p->omega_earth * r_N[1];
    env->wind_N[1] = v_N[1] - p->omega_earth * r_N[0];
    env->wind_N[2] = v_N[2];
    /* sun.sun_from_satellite_N: the unit vectors from the satellite and from the Earth */
    double sun[3];
    sun_position_N(p->jd0 + t / SECONDS_PER_DAY, sun);
    double d_E = norm3(sun);
    double rel[3] = {sun[0] - r_N[0], sun[1] - r_N[1], sun[2] - r_N[2]};
    double d = norm3(rel);
    double sun_E[3] = {sun[0] / d_E, sun[1] / d_E, sun[2] / d_E};
    for (int i = 0; i < 3; ++i) env->sun_N[i] = rel[i] / d;
    env->sun_distance = d;
    env->illumination = illumination_cylindrical(r_N, sun_E);
}

/* N.m: c_p x F_B for the force -s_scale v_B / ... : M = cp x (s v_B) */
static void pressure_torque(const double cp_B[3], double s, const double v_B[3], double M_B[3])
{
    double F_B[3] = {s * v_B[0], s * v_B[1], s * v_B[2]};
    cross(cp_B, F_B, M_B);
}

void environment_torques_B(const environment_params_t *p, double A[3][3], const double w_B[3],
                           const orbit_state_t *st, const environment_t *env, double parts[5][3])
{
    for (int k = 0; k < 5; ++k) parts[k][0] = parts[k][1] = parts[k][2] = 0.0;
    double B_B[3] = {0.0, 0.0, 0.0};
    if (p->on[1] || p->on[2]) matvec(A, env->B_N, B_B);
    if (p->on[0]) {
        double r_B[3];
        matvec(A, st->r_N, r_B);
        gravity_gradient_torque(p->mu, r_B, p->inertia, parts[0]);
    }
    if (p->on[1]) cross(p->m_B, B_B, parts[1]);
    if (p->on[2]) eddy_torque(p->k_eddy, w_B, B_B, parts[2]);
    if (p->on[3]) {
        /* F = -1/2 rho C_D A_p |v_r| v_r (environment.aerodynamic_force) */
        double wind_B[3];
        matvec(A, env->wind_N, wind_B);
        double area = drum_projected_area(p->d, p->h, wind_B);
        double s = -0.5 * env->rho * p->CD * area * norm3(wind_B);
        pressure_torque(p->cp_B, s, wind_B, parts[3]);
    }
    if (p->on[4] && env->illumination > 0.0) {
        /* F = -P (1 AU / d_sun)^2 C_R A_p s_hat (environment.solar_pressure_force) */
        double sun_B[3];
        matvec(A, env->sun_N, sun_B);
        double area = drum_projected_area(p->d, p->h, sun_B);
        double s = -P_SUN_1AU * pow(AU_M / env->sun_distance, 2.0) * p->CR * area;
        pressure_torque(p->cp_B, s, sun_B, parts[4]);
    }
}

void environment_attitude_outputs(const environment_params_t *p, const double q_unit[4], const double w_B[3],
                                  const orbit_state_t *st, const environment_t *env, double out[21])
{
    double A[3][3], parts[5][3], each_N[5][3];
    dcm(q_unit, A);
    environment_torques_B(p, A, w_B, st, env, parts);
    for (int k = 0; k < 5; ++k) tmatvec(A, parts[k], each_N[k]);
    for (int i = 0; i < 3; ++i) {
        double total_N = 0.0, total_B = 0.0; /* sum(): from 0.0, in the torques' order */
        for (int k = 0; k < 5; ++k) {
            total_N += each_N[k][i];
            total_B += parts[k][i];
        }
        out[15 + i] = total_N;
        out[18 + i] = total_B;
    }
    for (int k = 0; k < 5; ++k)
        for (int i = 0; i < 3; ++i) out[3 * k + i] = each_N[k][i];
}
