/* ChargeController, native: the saturated Lyapunov charge law of physics/charge_control.py and
 * fmi/charge_controller.py, operation for operation. The charge is the unit's state, kept in
 * s.y[0] (the unit integrates nothing: the first-order charging is advanced exactly); with
 * tau = 0 it is the command itself. The other outputs are evaluated when read. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#define CC_TABLE
#include "vars_ChargeController.h"

#define CHARGE y[0] /* C, the charge state in fmu_state_t */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    int errors = fmu_check_table_range(c, CC_VARIABLES, s, 0, CC_N_PARAMETERS);
    const double *target = &s->r[CC_target_X];
    errors += fmu_check_norm(c, "target_X, target_Y, target_Z", target, 3, norm3(target), "target");
    double q0 = s->r[CC_Q0], q_max = s->r[CC_Q_max];
    if (!errors && fabs(q0) > q_max) {
        char r0[PY_REPR_SIZE], rm[PY_REPR_SIZE];
        fmu_log(c, fmi2Error, "parameter Q0 = %s C is out of range (valid: -Q_max <= Q0 <= Q_max, Q_max = %s C)",
                py_repr(q0, r0), py_repr(q_max, rm));
        errors++;
    }
    if (!errors && s->initialized && !(isfinite(s->CHARGE) && fabs(s->CHARGE) <= q_max)) {
        char rq[PY_REPR_SIZE], rm[PY_REPR_SIZE]; /* a restored state's charge */
        fmu_log(c, fmi2Error, "charge = %s C is beyond Q_max = %s C", py_repr(s->CHARGE, rq), py_repr(q_max, rm));
        errors++;
    }
    return errors;
}

static void changed(fmu_t *c, int vr)
{
    (void)vr;
    c->dirty = 1;
}

static void restored(fmu_t *c) { c->dirty = 1; }

static void start(fmu_t *c) { c->s.CHARGE = c->s.r[CC_Q0]; }

static void reject(fmu_t *c, const char *why)
{
    if (strcmp(why, c->input_error) != 0) fmu_log(c, fmi2Warning, "%s; outputs keep their last valid values", why);
    snprintf(c->input_error, sizeof c->input_error, "%s", why);
}

/* The charge now: the command for tau = 0, else the state (Q0 before initialization ends). */
static double charge_now(const fmu_state_t *s, double q_cmd)
{
    if (s->r[CC_tau] == 0.0) return q_cmd;
    return s->initialized ? s->CHARGE : s->r[CC_Q0];
}

static double saturate(double x, double width)
{
    if (width > 0.0) {
        double y = x / width;
        return y > 1.0 ? 1.0 : y < -1.0 ? -1.0 : y;
    }
    return x > 0.0 ? 1.0 : x < 0.0 ? -1.0 : 0.0;
}

static void refresh(fmu_t *c)
{
    fmu_state_t *s = &c->s;
    if (!c->dirty) return;
    c->dirty = 0;
    if (check_parameters(NULL, s) > 0) return;
    const double *H = &s->r[CC_HX], *Mq = &s->r[CC_MqX];
    char why[sizeof c->input_error], th[3 * (PY_REPR_SIZE + 2) + 3], tm[3 * (PY_REPR_SIZE + 2) + 3];
    int finite = 1;
    for (int k = 0; k < 3; ++k) finite = finite && isfinite(H[k]) && isfinite(Mq[k]);
    if (!finite) {
        snprintf(why, sizeof why, "inputs (HX, HY, HZ) = %s N.m.s and (MqX, MqY, MqZ) = %s N.m/C must be finite",
                 py_tuple(H, 3, th), py_tuple(Mq, 3, tm));
        reject(c, why);
        return;
    }
    double h = norm3(H);
    if (!(h > 0.0)) {
        snprintf(why, sizeof why, "input angular momentum (HX, HY, HZ) = %s N.m.s has no direction (norm 0)",
                 py_tuple(H, 3, th));
        reject(c, why);
        return;
    }
    const double *target = &s->r[CC_target_X];
    double tn = norm3(target), q_max = s->r[CC_Q_max];
    double t_hat[3] = {target[0] / tn, target[1] / tn, target[2] / tn};
    /* control() */
    double H_hat[3] = {H[0] / h, H[1] / h, H[2] / h}, x[3];
    double cth = dot3(H_hat, t_hat);
    cross3(H_hat, t_hat, x);
    double angle = atan2(norm3(x), cth);
    double e_perp[3] = {t_hat[0] - cth * H_hat[0], t_hat[1] - cth * H_hat[1], t_hat[2] - cth * H_hat[2]};
    double sigma = dot3(e_perp, Mq), mq = norm3(Mq);
    double sw = mq > 0.0 ? sigma / mq : 0.0;
    double e_len = norm3(e_perp);
    double bound = e_len > 0.0 ? q_max * fabs(sigma) / (e_len * h) : 0.0;
    double q_cmd = q_max * saturate(sw, s->r[CC_width]);
    double q = charge_now(s, q_cmd);
    /* fall_rate(): the same H_hat, e_perp as above, computed in the same order */
    double rate = e_len > 0.0 ? q * dot3(e_perp, Mq) / (e_len * h) : 0.0;
    double v[5] = {q, angle, q_cmd, rate, bound};
    for (int k = 0; k < 5; ++k) {
        if (!isfinite(v[k])) {
            snprintf(why, sizeof why, "inputs (HX, HY, HZ) = %s N.m.s, (MqX, MqY, MqZ) = %s N.m/C overflow the law",
                     py_tuple(H, 3, th), py_tuple(Mq, 3, tm));
            reject(c, why);
            return;
        }
    }
    static const int OUT[5] = {CC_Q, CC_angle, CC_Q_cmd, CC_fall_rate, CC_fall_rate_max};
    for (int k = 0; k < 5; ++k) s->r[OUT[k]] = v[k];
    c->input_error[0] = '\0';
}

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    fmu_state_t *s = &c->s;
    refresh(c);
    if (c->input_error[0]) {
        char rt[PY_REPR_SIZE];
        fmu_log(c, fmi2Discard, "doStep at t = %s s discarded: %s", py_repr(t, rt), c->input_error);
        return fmi2Discard;
    }
    /* the command of the inputs at the step's start, held over the step (charge_after()) */
    double q = charge_now(s, s->r[CC_Q_cmd]), q_cmd = s->r[CC_Q_cmd], tau = s->r[CC_tau];
    s->CHARGE = tau == 0.0 ? q_cmd : q_cmd + (q - q_cmd) * exp(-h / tau);
    return fmi2OK;
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_CHARGE_CONTROLLER, CC_NVARS, CC_VARIABLES, 0, check_parameters, start,
    changed,          refresh,    do_step,                restored,  NULL,
};
