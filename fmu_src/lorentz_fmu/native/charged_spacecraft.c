/* ChargedSpacecraft, native: the rigid body (5), (6) with the electric torque of the
 * LorentzTorque unit evaluated inside the right-hand side at every integrator stage, so
 * that there is no coupling error. Parameters of both units under their names (torque
 * ones first, then the attitude ones); outputs the attitude unit's, then the torque's. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dop853.h"
#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#include "vars_LorentzTorque.h"
#include "vars_RigidBodyAttitude.h"
#define CS_TABLE
#include "vars_ChargedSpacecraft.h"

#define T0 0            /* value-reference base of the torque parameters */
#define A0 CS_ATTITUDE_BASE /* value-reference base of the attitude parameters */

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    int n = lorentz_torque_parameter_errors(c, CS_VARIABLES, s, T0, CS_jd0);
    return n + rigid_body_parameter_errors(c, CS_VARIABLES, s, A0);
}

static int check_experiment(fmu_t *c) { return torque_experiment_errors(c, CS_jd0); }

static void changed(fmu_t *c, int vr)
{
    (void)vr;
    c->dirty = c->params_changed = 1;
}

static void restored(fmu_t *c) { c->dirty = c->params_changed = 1; }

static void update_params(fmu_t *c)
{
    if (!c->params_changed) return;
    c->params_valid = check_parameters(NULL, &c->s) == 0;
    if (c->params_valid) torque_params_from(&c->s, T0, CS_jd0, &c->tp);
    c->params_changed = 0;
}

static void start(fmu_t *c)
{
    rigid_body_initial_state(c, A0);
    c->params_changed = 1;
    update_params(c);
}

typedef struct {
    const torque_params_t *tp;
    const double *inertia;
} coupled_t;

static void rhs(void *ctx, double t, const double *y, double *dy)
{
    coupled_t *k = ctx;
    orbit_state_t st;
    double B_N[3], A[3][3], M_B[3];
    field_at_fast(k->tp, t, &st, B_N); /* at every stage: no coupling error */
    torque_B(k->tp, &st, B_N, y, y + 4, A, M_B);
    rigid_body_rhs_torque(k->inertia, y, M_B, dy);
}

static void refresh(fmu_t *c)
{
    fmu_state_t *s = &c->s;
    update_params(c);
    double att[11];
    rigid_body_outputs(s, A0, att);
    for (int k = 0; k < 11; ++k) s->r[CS_q1 + k] = att[k];
    s->i[CS_n_steps] = (int32_t)s->steps;
    if (!c->params_valid || !c->dirty || !torque_date_ok(&c->tp, s->t, NULL, 0)) return;
    c->dirty = 0;
    orbit_state_t st;
    double B_N[3], A[3][3], M_B[3], M_N[3], B_B[3];
    field_at(&c->tp, s->t, &st, B_N);
    double qn = sqrt(att[0] * att[0] + att[1] * att[1] + att[2] * att[2] + att[3] * att[3]);
    if (!(isfinite(qn) && qn > 0.0)) return;
    torque_B(&c->tp, &st, B_N, att, att + 4, A, M_B);
    tmatvec(A, M_B, M_N);
    matvec(A, B_N, B_B);
    double v[21] = {M_B[0], M_B[1], M_B[2], M_N[0], M_N[1], M_N[2], B_N[0], B_N[1], B_N[2], B_B[0], B_B[1],
                    B_B[2], norm3(B_N), st.r_N[0], st.r_N[1], st.r_N[2], st.v_N[0], st.v_N[1], st.v_N[2], st.f,
                    st.r};
    for (int k = 0; k < 21; ++k)
        if (!isfinite(v[k])) return; /* keep the last valid values */
    for (int k = 0; k < 21; ++k) s->r[CS_Mx + k] = v[k];
}

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    fmu_state_t *s = &c->s;
    char rt[PY_REPR_SIZE];
    update_params(c);
    char why[400];
    if (c->params_valid && !torque_date_ok(&c->tp, t + h, why, sizeof why)) { /* the stages reach t + h */
        char rh[PY_REPR_SIZE];
        fmu_log(c, fmi2Discard, "doStep at t = %s s, h = %s s discarded: %s; the state is unchanged", py_repr(t, rt),
                py_repr(h, rh), why);
        return fmi2Discard;
    }
    coupled_t k = {&c->tp, &s->r[A0 + RBA_Ix]};
    return rigid_body_advance(c, rhs, &k, A0, t, h);
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_CHARGED_SPACECRAFT, CS_NVARS, CS_VARIABLES, 1, check_parameters, start,
    changed,          refresh,    do_step,                 restored,  check_experiment,
};
