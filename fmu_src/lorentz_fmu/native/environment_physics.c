/* The other torques in C (MODEL.md "Other torques"), a port of the Python physics of the
 * EnvironmentTorques unit; see those modules for the derivations and references. */
#include "environment_physics.h"

#include <math.h>

#include "atmosphere_table.h"
#include "physics.h"

#define PI 3.141592653589793
#define DEG (PI / 180.0)

static void cross(const double a[3], const double b[3], double out[3])
{
    double o[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    for (int i = 0; i < 3; ++i) out[i] = o[i];
}

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void gravity_gradient_torque(const double r_B[3], double mu, const double inertia[3], double M_B[3])
{
    double r = norm3(r_B);
    double k = 3.0 * mu / pow(r, 5.0);
    double Ir[3] = {inertia[0] * r_B[0], inertia[1] * r_B[1], inertia[2] * r_B[2]};
    double m[3];
    cross(r_B, Ir, m);
    for (int i = 0; i < 3; ++i) M_B[i] = k * m[i];
}

void dipole_torque(const double m_B[3], const double B_B[3], double M_B[3]) { cross(m_B, B_B, M_B); }

void eddy_torque(double k_eddy, const double w_B[3], const double B_B[3], double M_B[3])
{
    double wxB[3], m[3];
    cross(w_B, B_B, wxB);
    cross(wxB, B_B, m);
    for (int i = 0; i < 3; ++i) M_B[i] = k_eddy * m[i];
}

double drum_projected_area(double d, double h, const double u_B[3])
{
    double c = fabs(u_B[2]) / norm3(u_B);
    double s = sqrt(fmax(0.0, 1.0 - c * c));
    return PI * d * d / 4.0 * c + d * h * s;
}

double exponential_density(double r)
{
    double alt = r - R_EARTH;
    int k = 0;
    while (k + 1 < ATMOSPHERE_NBANDS && alt >= ATMOSPHERE_H0[k + 1]) k++;
    return ATMOSPHERE_RHO0[k] * exp(-(alt - ATMOSPHERE_H0[k]) / ATMOSPHERE_H[k]);
}

void sun_position(double jd, double r_sun_N[3])
{
    double T = (jd - 2451545.0) / 36525.0;
    double lam_M = 280.460 + 36000.771 * T;
    double M = (357.5291092 + 35999.05034 * T) * DEG;
    double lam = (lam_M + 1.914666471 * sin(M) + 0.019994643 * sin(2.0 * M)) * DEG;
    double r = 1.000140612 - 0.016708617 * cos(M) - 0.000139589 * cos(2.0 * M);
    double eps = (23.439291 - 0.0130042 * T) * DEG;
    double au = 149597870700.0;
    r_sun_N[0] = r * au * cos(lam);
    r_sun_N[1] = r * au * cos(eps) * sin(lam);
    r_sun_N[2] = r * au * sin(eps) * sin(lam);
}

double illumination(const double r_N[3], const double s_N[3])
{
    double rs = dot(r_N, s_N);
    if (rs >= 0.0) return 1.0;
    double perp[3] = {r_N[0] - rs * s_N[0], r_N[1] - rs * s_N[1], r_N[2] - rs * s_N[2]};
    return norm3(perp) < R_EARTH ? 0.0 : 1.0;
}
