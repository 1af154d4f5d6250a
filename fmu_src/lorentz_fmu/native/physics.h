/* Physics of the charged satellite, ported from the Python reference modules orbit.py,
 * field.py, torque.py and attitude.py (MODEL.md; "(n)" is the report's equation n).
 * Operations are written in the Python modules' order, so that results agree to round-off. */
#ifndef LORENTZ_PHYSICS_H
#define LORENTZ_PHYSICS_H

#define MU_EARTH 3.986004418e14  /* m3/s2, IERS Conventions 2010 */
#define R_EARTH 6378137.0        /* m, WGS 84 equatorial radius */
#define OMEGA_EARTH 7.2921159e-5 /* rad/s, sidereal rotation rate (Vallado) */
#define B0_DIPOLE 7.943e15       /* T.m3, dipole constant l/(4 pi mu0) (Wertz) */

typedef struct {
    double a, e, inc, raan, argp, f0, mu; /* m, 1, rad x4, m3/s2 */
} elements_t;

typedef struct {
    double r_N[3]; /* m, position in N */
    double v_N[3]; /* m/s, velocity in N */
    double f;      /* rad, true anomaly, continuous from f0 */
    double r;      /* m, geocentric distance */
    double i_o[3]; /* 1, radial unit vector in N */
} orbit_state_t;

/* Parameters of the torque unit, by their FMU names. */
typedef struct {
    elements_t el;
    double M0; /* rad, mean anomaly at t = 0 */
    double Q, d, h, beta_m, eta_m0, B0, omega_earth;
    int torque_model; /* 1: the report's (50)-(52); 2: charge moment */
    double c_B[3];    /* m, charge centre offset in B */
    /* the real sky (issue 12); torque_params_sky() replaces el, B0, beta_m, eta_m0 as the models ask */
    double jd0;                    /* d, Julian date (UTC) of t = 0 */
    int field_model, nmax;         /* 1 tilted dipole, 2 IGRF-14 to degree nmax, 3 IGRF-14's dipole of jd0 */
    int orbit_model;               /* 1 Kepler, 2 Kepler with J2's secular drift (el then mean elements) */
    double raan_dot, argp_dot, mdot; /* rad/s, J2 rates of the mean elements (orbit_model 2) */
    /* constants of the orbit and the dipole, from torque_params_prepare() */
    double n, root, vscale;                 /* rad/s, 1, m/s */
    double cO, sO, ci, si, cw, sw, sb, cb; /* cos, sin of raan, inc, argp, beta_m */
} torque_params_t;

double py_fmod(double x, double y); /* Python's float %: the sign of y */
double solve_kepler(double M, double e);
double initial_mean_anomaly(const elements_t *el);
/* Fills M0 and the constants of p from p->el, p->beta_m (and the J2 rates for orbit_model 2). */
void torque_params_prepare(torque_params_t *p);
/* For valid sky parameters (jd0 inside IGRF-14 if field_model != 1): the mean elements for
 * orbit_model 2; for field_model 2 and 3 the epoch's centred-dipole B0 (the report torque's D),
 * for 3 also its beta_m, eta_m0 (sky.dipole_of). Call before torque_params_prepare(). */
void torque_params_sky(torque_params_t *p);
void propagate(const torque_params_t *p, double t, orbit_state_t *out);
void dipole_field(const double i_o[3], double r, const double k_m[3], double B0, double B_N[3]);
void field_at(const torque_params_t *p, double t, orbit_state_t *st, double B_N[3]);
/* The same to round-off with four libm calls fewer, and no f (st->f is NaN). */
void field_at_fast(const torque_params_t *p, double t, orbit_state_t *st, double B_N[3]);
void dcm(const double q[4], double A[3][3]);
void matvec(double A[3][3], const double v[3], double out[3]);
void tmatvec(double A[3][3], const double v[3], double out[3]);
double norm3(const double v[3]);
void report_torque(double A[3][3], const double w_B[3], const double B_N[3], double r, double Q,
                   double d, double h, double B0, double omega_earth, double M[3]);
void charge_moment_torque(double A[3][3], const double w_B[3], const double r_N[3],
                          const double v_N[3], const double B_N[3], double Q, double d, double h,
                          double omega_earth, const double c_B[3], double M[3]);
/* The torque in B for a (not necessarily unit) quaternion q: A(q / |q|), then model 1 or 2. */
void torque_B(const torque_params_t *p, const orbit_state_t *st, const double B_N[3], const double q[4],
              const double w_B[3], double A[3][3], double M_B[3]);
/* The same for the charge Q [C] instead of the parameter (the torque per coulomb with Q = 1). */
void torque_B_charge(const torque_params_t *p, const orbit_state_t *st, const double B_N[3], const double q[4],
                     const double w_B[3], double Q, double A[3][3], double M_B[3]);

/* Rigid body (5), (6): y = [q1..q4, wx, wy, wz]; torque M_B + s dM_B + A(q)(M_N + s dM_N), s = t - t0. */
typedef struct {
    double inertia[3];
    double M_B[3], M_N[3], dM_B[3], dM_N[3];
    double t0;
} rigid_body_t;

void rigid_body_rhs(const rigid_body_t *rb, double t, const double *y, double *dy);
/* dy for a given body-frame torque M_B (Euler (5) as in the rigid-body unit, kinematics (6)). */
void rigid_body_rhs_torque(const double inertia[3], const double *y, const double M_B[3], double *dy);
void project_unit_quaternion(double *y);
void angular_momentum_N(const double q[4], const double w_B[3], const double inertia[3], double H[3]);
double kinetic_energy(const double w_B[3], const double inertia[3]);

#endif
