/* LorentzTorque, native: orbit (Kepler, optionally with J2's drift), geomagnetic field (tilted
 * dipole, IGRF-14 or its centred dipole at jd0) and the electric torque, as fmi/lorentz_torque.py.
 * Direct feedthrough: the outputs are evaluated when read, from the unit's time, parameters and
 * inputs; after doStep(t, h) they belong to t + h. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#define LT_TABLE
#include "vars_LorentzTorque.h"

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    return lorentz_torque_parameter_errors(c, LT_VARIABLES, s, 0, LT_jd0);
}

static int check_experiment(fmu_t *c) { return torque_experiment_errors(c, LT_jd0); }

static void changed(fmu_t *c, int vr)
{
    c->dirty = 1;
    if (LT_VARIABLES[vr].causality == FMU_PARAMETER) c->params_changed = 1;
}

static void restored(fmu_t *c) { c->dirty = c->params_changed = 1; }

/* The Boolean parameter charge_from_input (issue 14): the torque of the input Q_in, not of Q. */
static int charge_from_input(const fmu_state_t *s) { return s->i[LT_charge_from_input] != 0; }

/* Why the charge input cannot give a torque (when the torque uses it), into why. */
static int charge_problem(const fmu_state_t *s, char *why, size_t n)
{
    if (charge_from_input(s) && !isfinite(s->r[LT_Q_in])) {
        char rq[PY_REPR_SIZE];
        snprintf(why, n, "input charge Q_in = %s C must be finite (charge_from_input is true)",
                 py_repr(s->r[LT_Q_in], rq));
        return 1;
    }
    return 0;
}

static void refresh(fmu_t *c)
{
    fmu_state_t *s = &c->s;
    if (c->params_changed) {
        c->params_valid = check_parameters(NULL, s) == 0;
        if (c->params_valid) torque_params_from(s, 0, LT_jd0, &c->tp);
        c->params_changed = 0;
        c->orbit_valid = 0;
    }
    if (!c->dirty) return;
    c->dirty = 0;
    if (!c->params_valid) return;
    double t = s->t;
    char why[sizeof c->input_error], rt[PY_REPR_SIZE];
    if (!torque_date_ok(&c->tp, t, why, sizeof why)) { /* IGRF-14 has no field then */
        feedthrough_reject(c, why);
        return;
    }
    if (!c->orbit_valid || c->orbit_t != t) {
        field_at(&c->tp, t, &c->orbit, c->B_N);
        c->orbit_t = t;
        c->orbit_valid = 1;
    }
    const orbit_state_t *st = &c->orbit;
    double orbit[12] = {c->B_N[0],  c->B_N[1],  c->B_N[2],  norm3(c->B_N), st->r_N[0], st->r_N[1],
                        st->r_N[2], st->v_N[0], st->v_N[1], st->v_N[2],    st->f,      st->r};
    for (int k = 0; k < 12; ++k) {
        if (!isfinite(orbit[k])) { /* e.g. |B| overflows for a huge B0: never an inf or NaN output */
            snprintf(why, sizeof why, "non-finite orbit or field at t = %s s (check a, e, mu, B0)", py_repr(t, rt));
            feedthrough_reject(c, why);
            return;
        }
    }
    static const int ORBIT_VR[12] = {LT_BX, LT_BY, LT_BZ, LT_B, LT_X, LT_Y, LT_Z, LT_VX, LT_VY, LT_VZ, LT_f, LT_r};
    for (int k = 0; k < 12; ++k) s->r[ORBIT_VR[k]] = orbit[k];
    if (feedthrough_input_problem(s, LT_q1, LT_wx, why, sizeof why) || charge_problem(s, why, sizeof why)) {
        feedthrough_reject(c, why);
        return;
    }
    const double *q = &s->r[LT_q1], *w = &s->r[LT_wx];
    feedthrough_warn_norm(c, q);
    double A[3][3], M_B[3], M_N[3], B_B[3], Mq_B[3], Mq_N[3];
    int from_input = charge_from_input(s);
    torque_B_charge(&c->tp, st, c->B_N, q, w, from_input ? s->r[LT_Q_in] : c->tp.Q, A, M_B);
    tmatvec(A, M_B, M_N);
    matvec(A, c->B_N, B_B);
    torque_B_charge(&c->tp, st, c->B_N, q, w, 1.0, A, Mq_B); /* per coulomb: both models are linear in Q */
    tmatvec(A, Mq_B, Mq_N);
    double values[15] = {M_B[0],  M_B[1],  M_B[2],  M_N[0],  M_N[1],  M_N[2],  B_B[0], B_B[1],
                         B_B[2],  Mq_N[0], Mq_N[1], Mq_N[2], Mq_B[0], Mq_B[1], Mq_B[2]};
    for (int k = 0; k < 15; ++k) {
        if (!isfinite(values[k])) {
            snprintf(why, sizeof why, "non-finite torque at t = %s s (check %s, d, h)", py_repr(t, rt),
                     from_input ? "Q_in" : "Q");
            feedthrough_reject(c, why);
            return;
        }
    }
    c->input_error[0] = '\0';
    for (int k = 0; k < 6; ++k) s->r[LT_Mx + k] = values[k];
    for (int k = 0; k < 3; ++k) s->r[LT_Bx + k] = values[6 + k];
    for (int k = 0; k < 3; ++k) s->r[LT_MqX + k] = values[9 + k];
    for (int k = 0; k < 3; ++k) s->r[LT_Mqx + k] = values[12 + k];
}

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    refresh(c); /* the torque at the step's start, for the inputs given */
    return feedthrough_do_step(c, LT_q1, LT_wx, t, h);
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_LORENTZ_TORQUE, LT_NVARS, LT_VARIABLES, 0, check_parameters, NULL, changed,
    refresh,          do_step,    restored,         check_experiment,
};
