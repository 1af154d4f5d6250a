/* The other torques on the satellite (MODEL.md "Other torques"), ported from the Python physics
 * of the EnvironmentTorques unit: gravity gradient, residual dipole, eddy currents, aerodynamic
 * drag with the co-rotating atmosphere (Vallado's exponential density, Table 8-4), solar radiation
 * pressure with the Sun of the Astronomical Almanac's low-precision formula (Vallado, Algorithm 29)
 * and a cylindrical shadow. Every expression keeps the Python operand order, so the native unit
 * agrees with the Python one to round-off. The density bands come from the generated
 * atmosphere_table.h. Standard C99 and libm only. */
#ifndef LORENTZ_ENVIRONMENT_PHYSICS_H
#define LORENTZ_ENVIRONMENT_PHYSICS_H

/* N.m: gravity gradient in B, (3 mu / |r|^5) r_B x (I r_B) (Wertz 17.2.1). */
void gravity_gradient_torque(const double r_B[3], double mu, const double inertia[3], double M_B[3]);
/* N.m: a residual dipole m_B [A.m2] in the field B_B [T], m_B x B_B. */
void dipole_torque(const double m_B[3], const double B_B[3], double M_B[3]);
/* N.m: eddy currents, k_eddy (W x B_B) x B_B (k_eddy [N.m.s/T2], W [rad/s], B_B [T]). */
void eddy_torque(double k_eddy, const double w_B[3], const double B_B[3], double M_B[3]);
/* m2: the drum's projected area (axis z_B, diameter d, length h) seen along the body-frame
 * direction u_B (any non-zero length). */
double drum_projected_area(double d, double h, const double u_B[3]);
/* kg/m3: Vallado's exponential density at the geocentric distance r [m] (altitude over a sphere
 * of R_EARTH). */
double exponential_density(double r);
/* The Sun's position in N [m] at the Julian date jd (UT1 taken as UTC, TDB as UT1). */
void sun_position(double jd, double r_sun_N[3]);
/* 1: lit; 0: in the Earth's cylindrical shadow (r . s < 0 and |r - (r . s) s| < R_EARTH),
 * r_N [m], s_N the unit vector to the Sun. */
double illumination(const double r_N[3], const double s_N[3]);

#endif
