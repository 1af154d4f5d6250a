/* EnvironmentTorques, native: gravity gradient, residual dipole, eddy currents, aerodynamic and
 * solar radiation pressure torques with LorentzTorque's orbit, field and epoch, as
 * fmi/environment_torques.py. Direct feedthrough: the outputs are evaluated when read, from the
 * unit's time, parameters and inputs; after doStep(t, h) they belong to t + h. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "environment_physics.h"
#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#define ET_TABLE
#include "vars_EnvironmentTorques.h"

#define N_ATTITUDE_OUT 21  /* MggX..MsrpZ, MX..MZ, Mx..Mz */
#define N_ORBIT_OUT 5      /* rho, sunX, sunY, sunZ, illumination */

/* compile-time checks of the table's layout (a negative array size if it moved) */
typedef char et_layout_check[(ET_MggX + N_ATTITUDE_OUT == ET_rho && ET_rho + N_ORBIT_OUT == ET_NVARS &&
                              ET_Mx == ET_MggX + 18 && ET_orbit_model == ET_jd0 + 3 &&
                              ET_solar_pressure == ET_gravity_gradient + 4 && ET_q1 == ET_N_PARAMETERS &&
                              ET_wx == ET_q1 + 4)
                                 ? 1
                                 : -1];

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    /* environment_torques.parameter_errors: every range, then feedthrough.sky_errors */
    int errors = fmu_check_table_range(c, ET_VARIABLES, s, 0, ET_N_PARAMETERS);
    return errors ? errors : orbit_sky_parameter_errors(c, s, ET_a, ET_e, ET_jd0);
}

/* The orbit's and the field's parameters (LorentzTorque's by the same names) into c->tp. */
static void sky_params_from(const fmu_state_t *s, torque_params_t *p)
{
    const double *r = s->r;
    elements_t el = {r[ET_a], r[ET_e], r[ET_inc], r[ET_raan], r[ET_argp], r[ET_f0], r[ET_mu]};
    memset(p, 0, sizeof *p);
    p->el = el;
    p->d = r[ET_d], p->h = r[ET_h];
    p->beta_m = r[ET_beta_m], p->eta_m0 = r[ET_eta_m0], p->B0 = r[ET_B0], p->omega_earth = r[ET_omega_earth];
    p->torque_model = 1; /* unused: this unit has no electric torque */
    p->jd0 = r[ET_jd0];
    p->field_model = s->i[ET_field_model], p->nmax = s->i[ET_nmax], p->orbit_model = s->i[ET_orbit_model];
    torque_params_sky(p);
    torque_params_prepare(p);
}

static void environment_params_from(const fmu_state_t *s, environment_params_t *p)
{
    const double *r = s->r;
    p->mu = r[ET_mu], p->omega_earth = r[ET_omega_earth], p->jd0 = r[ET_jd0], p->d = r[ET_d], p->h = r[ET_h];
    for (int k = 0; k < 3; ++k) {
        p->inertia[k] = r[ET_Ix + k];
        p->m_B[k] = r[ET_m_res_x + k];
        p->cp_B[k] = r[ET_cp_x + k];
    }
    p->k_eddy = r[ET_k_eddy], p->CD = r[ET_CD], p->CR = r[ET_CR];
    for (int k = 0; k < 5; ++k) p->on[k] = s->i[ET_gravity_gradient + k] != 0;
}

static void changed(fmu_t *c, int vr)
{
    c->dirty = 1;
    if (ET_VARIABLES[vr].causality == FMU_PARAMETER) c->params_changed = 1;
}

static void restored(fmu_t *c) { c->dirty = c->params_changed = 1; }

static void update_params(fmu_t *c)
{
    if (!c->params_changed) return;
    c->params_valid = check_parameters(NULL, &c->s) == 0;
    if (c->params_valid) sky_params_from(&c->s, &c->tp);
    c->params_changed = 0;
    c->orbit_valid = 0;
}

/* The attitude-free outputs at the unit's time into orbit_out (rho, the Sun, illumination) and
 * the environment; 0 with the reason into why if there is no field at that date. *bad: 1 (and
 * the reason into bad_why) if one of orbit_out is not finite. */
static int environment_now(fmu_t *c, environment_t *env, double orbit_out[N_ORBIT_OUT], char *why, size_t n,
                           int *bad, char *bad_why)
{
    double t = c->s.t;
    if (!torque_date_ok(&c->tp, t, why, n)) return 0; /* IGRF-14 has no field then */
    if (!c->orbit_valid || c->orbit_t != t) {
        field_at(&c->tp, t, &c->orbit, c->B_N);
        c->orbit_t = t;
        c->orbit_valid = 1;
    }
    environment_params_t p;
    environment_params_from(&c->s, &p);
    environment_at(&p, t, &c->orbit, c->B_N, env);
    double values[N_ORBIT_OUT] = {env->rho, env->sun_N[0], env->sun_N[1], env->sun_N[2], env->illumination};
    char names[80] = "", rt[PY_REPR_SIZE];
    for (int k = 0; k < N_ORBIT_OUT; ++k) {
        orbit_out[k] = values[k];
        if (!isfinite(values[k])) { /* e.g. an orbit too large for doubles: never an inf or NaN output */
            if (names[0]) strcat(names, ", ");
            strcat(names, ET_VARIABLES[ET_rho + k].name);
        }
    }
    *bad = names[0] != '\0';
    if (*bad)
        snprintf(bad_why, n, "the parameters give a non-finite %s at t = %s s (check a, mu: they are too large "
                 "for double precision)", names, py_repr(t, rt));
    return 1;
}

static void refresh(fmu_t *c)
{
    fmu_state_t *s = &c->s;
    update_params(c);
    if (!c->dirty) return;
    c->dirty = 0;
    if (!c->params_valid) return;
    char why[sizeof c->input_error], bad_why[sizeof c->input_error], rt[PY_REPR_SIZE];
    environment_t env;
    double orbit_out[N_ORBIT_OUT];
    int bad;
    if (!environment_now(c, &env, orbit_out, why, sizeof why, &bad, bad_why)) {
        feedthrough_reject(c, why);
        return;
    }
    /* the Python unit's order: these outputs, the inputs, the torques; a non-finite value is
     * never an output (the last valid one stays) */
    for (int k = 0; k < N_ORBIT_OUT; ++k)
        if (isfinite(orbit_out[k])) s->r[ET_rho + k] = orbit_out[k];
    if (feedthrough_input_problem(s, ET_q1, ET_wx, why, sizeof why)) {
        feedthrough_reject(c, why);
        return;
    }
    const double *q = &s->r[ET_q1], *w = &s->r[ET_wx];
    feedthrough_warn_norm(c, q);
    double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double q_unit[4] = {q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn};
    environment_params_t p;
    environment_params_from(s, &p);
    double values[N_ATTITUDE_OUT];
    environment_attitude_outputs(&p, q_unit, w, &c->orbit, &env, values);
    for (int k = 0; k < N_ATTITUDE_OUT; ++k) {
        if (!isfinite(values[k])) {
            snprintf(why, sizeof why, "non-finite torque at t = %s s (check the inertia, m_res, k_eddy, cp)",
                     py_repr(s->t, rt));
            feedthrough_reject(c, why);
            return;
        }
    }
    if (bad) { /* the torques are finite, but not rho, the Sun or the shadow */
        feedthrough_reject(c, bad_why);
        return;
    }
    c->input_error[0] = '\0';
    for (int k = 0; k < N_ATTITUDE_OUT; ++k) s->r[ET_MggX + k] = values[k];
}

static int check_experiment(fmu_t *c)
{
    /* the dates of the start and stop time under IGRF, then the outputs that need no input */
    if (torque_experiment_errors(c, ET_jd0)) return 1;
    c->dirty = c->params_changed = 1;
    refresh(c); /* as the Python unit evaluates here: its warnings come first */
    environment_t env;
    double orbit_out[N_ORBIT_OUT];
    char why[sizeof c->input_error], bad_why[sizeof c->input_error];
    int bad = 0;
    if (environment_now(c, &env, orbit_out, why, sizeof why, &bad, bad_why) && bad) {
        fmu_log(c, fmi2Error, "%s", bad_why);
        return 1;
    }
    return 0;
}

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    refresh(c); /* the outputs at the step's start, for the inputs given */
    return feedthrough_do_step(c, ET_q1, ET_wx, t, h);
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_ENVIRONMENT_TORQUES, ET_NVARS, ET_VARIABLES, 0, check_parameters, NULL,
    changed,          refresh,    do_step,                  restored, check_experiment,
};
