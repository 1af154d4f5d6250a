/* The FMI 2.0 co-simulation entry points of a native unit, written once for all units
 * (FMI 2.0.4 standard, section 4: the state machine of figure 10 and its table).
 * A call in the wrong state, an unknown value reference or a wrong type is refused with
 * fmi2Error and a logged reason; nothing is applied from a refused call. */
#include "fmi2_common.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pyfmt.h"
#include "sky.h"
#include "vars_LorentzTorque.h"
#include "vars_RigidBodyAttitude.h"

static const char *const KIND_NAMES[KIND_COUNT] = {
    "?", "LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft", "no-op", "EnvironmentTorques", "ChargeController"};

static const char *mode_name(fmu_mode_t m)
{
    switch (m) {
    case MODE_INSTANTIATED: return "Instantiated";
    case MODE_INITIALIZATION: return "Initialization Mode";
    case MODE_STEP_COMPLETE: return "Step Complete";
    case MODE_TERMINATED: return "Terminated";
    }
    return "?";
}

/* ---- logging ------------------------------------------------------------------------- */

void fmu_log(fmu_t *c, fmi2Status status, const char *fmt, ...)
{
    if (!c || !c->cb.logger) return;
    if (status == fmi2OK && !c->logging_on) return;
    char msg[2048], esc[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* The logger's message is a printf format: a literal '%' is written "%%". */
    size_t o = 0;
    for (const char *p = msg; *p && o + 2 < sizeof esc; ++p) {
        if (*p == '%') esc[o++] = '%';
        esc[o++] = *p;
    }
    esc[o] = '\0';
    static const char *const cats[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                       "logStatusFatal", "logAll"};
    c->cb.logger(c->cb.componentEnvironment, c->instance_name, status, cats[status <= 5 ? status : 0], esc);
}

/* ---- parameter checks (fmi/variables.py check_range, each unit's parameter_errors) ---- */

int fmu_check_range(fmu_t *c, const fmu_var_t *vars, int vr, double value, int is_integer)
{
    const fmu_var_t *v = &vars[vr];
    int finite = isfinite(value);
    int below = v->has_min && (v->open_min ? value <= v->min : value < v->min);
    int above = v->has_max && (v->open_max ? value >= v->max : value > v->max);
    if (finite && !below && !above) return 0;
    if (c) { /* formatting costs microseconds: only for a message */
        char rv[PY_REPR_SIZE];
        if (is_integer)
            snprintf(rv, sizeof rv, "%.0f", value);
        else
            py_repr(value, rv);
        fmu_log(c, fmi2Error, "parameter %s = %s%s is %s (valid: %s%s)", v->name, rv, v->unit_suffix,
                finite ? "out of range" : "not finite", v->range_text, v->unit_suffix);
    }
    return 1;
}

int fmu_check_table_range(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base, int n)
{
    int errors = 0;
    for (int k = base; k < base + n; ++k) {
        if (vars[k].type == FMU_BOOLEAN) continue; /* no range: 0 or 1, kept so by fmi2SetBoolean */
        int integer = vars[k].type == FMU_INTEGER;
        errors += fmu_check_range(c, vars, k, integer ? (double)s->i[k] : s->r[k], integer);
    }
    return errors;
}

/* Offsets of the sky parameters from jd0 (they follow each other in every table). */
#define SKY_JD0 0
#define SKY_FIELD_MODEL (LT_field_model - LT_jd0)
#define SKY_NMAX (LT_nmax - LT_jd0)
#define SKY_ORBIT_MODEL (LT_orbit_model - LT_jd0)
#define SKY_N (LT_orbit_model - LT_jd0 + 1)
#define LT_N_FIRST (LT_cz + 1) /* the parameters before the inputs */
/* compile-time check: the parameters are a..cz, then jd0..orbit_model, then the Boolean
 * charge_from_input (issue 14; no range) (a negative size if not) */
typedef char lt_parameter_layout_check[(LT_N_FIRST + SKY_N + 1 == LT_N_PARAMETERS && SKY_N == 4) ? 1 : -1];

/* sky.check_sky_parameters: the same checks and messages, after "parameter " as the Python
 * unit's parameter_errors() writes them. */
static int sky_parameter_errors(fmu_t *c, const fmu_state_t *s, int sky)
{
    static const char *const FIELD_MODELS = "{1: 'tilted dipole (report)', 2: 'IGRF-14', 3: 'IGRF-14 centred dipole "
                                            "of jd0'}";
    static const char *const ORBIT_MODELS = "{1: 'Kepler', 2: 'Kepler with J2 secular drift'}";
    int fm = s->i[sky + SKY_FIELD_MODEL], om = s->i[sky + SKY_ORBIT_MODEL], nmax = s->i[sky + SKY_NMAX];
    if (fm < 1 || fm > 3) {
        fmu_log(c, fmi2Error, "parameter field_model = %d is outside the valid range 1-3 (%s)", fm, FIELD_MODELS);
        return 1;
    }
    if (om < 1 || om > 2) {
        fmu_log(c, fmi2Error, "parameter orbit_model = %d is outside the valid range 1-2 (%s)", om, ORBIT_MODELS);
        return 1;
    }
    if (nmax < 1 || nmax > IGRF_NMAX) {
        fmu_log(c, fmi2Error, "parameter nmax = %d is outside the valid range 1-%d", nmax, IGRF_NMAX);
        return 1;
    }
    char why[300];
    if (fm != 1 && !sky_jd_ok(s->r[sky + SKY_JD0], "jd0", why, sizeof why)) {
        fmu_log(c, fmi2Error, "parameter %s", why);
        return 1;
    }
    return 0;
}

int lorentz_torque_parameter_errors(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base, int sky)
{
    int errors = fmu_check_table_range(c, vars, s, base, LT_N_FIRST) + fmu_check_table_range(c, vars, s, sky, SKY_N);
    return errors ? errors : orbit_sky_parameter_errors(c, s, base + LT_a, base + LT_e, sky);
}

int orbit_sky_parameter_errors(fmu_t *c, const fmu_state_t *s, int a_vr, int e_vr, int sky)
{
    int errors = 0;
    double a = s->r[a_vr], e = s->r[e_vr];
    if (a * (1.0 - e) < R_EARTH) {
        char ra[PY_REPR_SIZE], re[PY_REPR_SIZE];
        fmu_log(c, fmi2Error,
                "parameters a = %s m and e = %s put the perigee a(1 - e) = %.1f m below the Earth's equatorial "
                "radius (valid: a(1 - e) >= %.0f m)",
                py_repr(a, ra), py_repr(e, re), a * (1.0 - e), R_EARTH);
        errors++;
    }
    if (!errors) errors += sky_parameter_errors(c, s, sky);
    return errors;
}

int rigid_body_parameter_errors(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base)
{
    int errors = fmu_check_table_range(c, vars, s, base, RBA_N_PARAMETERS);
    const double *I = &s->r[base + RBA_Ix];
    static const char *const names[3] = {"Ix", "Iy", "Iz"};
    if (!errors) {
        for (int k = 0; k < 3; ++k) {
            int a = k, b = (k + 1) % 3, cc = (k + 2) % 3;
            if (I[a] + I[b] < I[cc]) {
                char r1[PY_REPR_SIZE], r2[PY_REPR_SIZE], r3[PY_REPR_SIZE];
                fmu_log(c, fmi2Error,
                        "parameters %s = %s, %s = %s, %s = %s kg.m2 violate the triangle inequality of a rigid body "
                        "(valid: %s + %s >= %s, and cyclic)",
                        names[a], py_repr(I[a], r1), names[b], py_repr(I[b], r2), names[cc], py_repr(I[cc], r3),
                        names[a], names[b], names[cc]);
                errors++;
            }
        }
    }
    const double *q0 = &s->r[base + RBA_q1_0];
    double ss = 0.0;
    for (int k = 0; k < 4; ++k) ss += pow(q0[k], 2.0);
    return errors + fmu_check_norm(c, "q1_0, q2_0, q3_0, q4_0", q0, 4, sqrt(ss), "quaternion");
}

int fmu_check_norm(fmu_t *c, const char *names, const double *x, int n, double norm, const char *what)
{
    if (isfinite(norm) && norm > 0.0) return 0;
    char tup[4 * (PY_REPR_SIZE + 2) + 3], rn[PY_REPR_SIZE];
    fmu_log(c, fmi2Error, "parameters (%s) = %s have norm %s (valid: finite and non-zero; the %s is normalized)",
            names, py_tuple(x, n, tup), py_repr(norm, rn), what);
    return 1;
}

void torque_params_from(const fmu_state_t *s, int base, int sky, torque_params_t *p)
{
    const double *r = s->r + base;
    elements_t el = {r[LT_a], r[LT_e], r[LT_inc], r[LT_raan], r[LT_argp], r[LT_f0], r[LT_mu]};
    p->el = el;
    p->Q = r[LT_Q], p->d = r[LT_d], p->h = r[LT_h];
    p->beta_m = r[LT_beta_m], p->eta_m0 = r[LT_eta_m0], p->B0 = r[LT_B0], p->omega_earth = r[LT_omega_earth];
    p->torque_model = s->i[base + LT_torque_model];
    p->c_B[0] = r[LT_cx], p->c_B[1] = r[LT_cy], p->c_B[2] = r[LT_cz];
    p->jd0 = s->r[sky + SKY_JD0];
    p->field_model = s->i[sky + SKY_FIELD_MODEL], p->nmax = s->i[sky + SKY_NMAX];
    p->orbit_model = s->i[sky + SKY_ORBIT_MODEL];
    torque_params_sky(p);
    torque_params_prepare(p);
}

int torque_date_ok(const torque_params_t *p, double t, char *why, size_t n)
{
    /* only IGRF-14 itself needs the date beyond jd0; the message is formatted only when needed */
    double jd = p->jd0 + t / 86400.0;
    if (p->field_model != 2 || sky_jd_ok(jd, "", NULL, 0)) return 1;
    char rt[PY_REPR_SIZE], what[80];
    snprintf(what, sizeof what, "jd0 + t (t = %s s)", py_repr(t, rt));
    return sky_jd_ok(jd, what, why, n);
}

int torque_experiment_errors(fmu_t *c, int sky)
{
    /* the dates of the experiment's start and (if given) stop time, as doStep would meet them */
    if (c->s.i[sky + SKY_FIELD_MODEL] != 2) return 0;
    double times[2] = {c->s.t, c->stop_time};
    static const char *const names[2] = {"startTime", "stopTime"};
    for (int k = 0; k < 1 + c->stop_time_defined; ++k) {
        char rt[PY_REPR_SIZE], what[80], why[400];
        snprintf(what, sizeof what, "jd0 + %s (%s = %s s)", names[k], names[k], py_repr(times[k], rt));
        if (!sky_jd_ok(c->s.r[sky + SKY_JD0] + times[k] / 86400.0, what, why, sizeof why)) {
            fmu_log(c, fmi2Error, "%s", why);
            return 1;
        }
    }
    return 0;
}

/* ---- direct-feedthrough units (fmi/feedthrough.py) ---------------------------------- */

#define QUAT_NORM_TOL 1e-6 /* input quaternions farther than this from unit norm are logged */

int feedthrough_input_problem(const fmu_state_t *s, int q_vr, int w_vr, char *why, size_t n)
{
    const double *q = &s->r[q_vr], *w = &s->r[w_vr];
    double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    char tup[4 * (PY_REPR_SIZE + 2) + 3], rq[PY_REPR_SIZE];
    if (!(isfinite(qn) && qn > 0.0)) {
        snprintf(why, n, "input quaternion (q1, q2, q3, q4) = %s has norm %s; it must be finite and non-zero",
                 py_tuple(q, 4, tup), py_repr(qn, rq));
        return 1;
    }
    if (!(isfinite(w[0]) && isfinite(w[1]) && isfinite(w[2]))) {
        snprintf(why, n, "input body rates (wx, wy, wz) = %s rad/s must be finite", py_tuple(w, 3, tup));
        return 1;
    }
    why[0] = '\0';
    return 0;
}

void feedthrough_reject(fmu_t *c, const char *why)
{
    if (strcmp(why, c->input_error) != 0) fmu_log(c, fmi2Warning, "%s; outputs keep their last valid values", why);
    snprintf(c->input_error, sizeof c->input_error, "%s", why);
}

void feedthrough_warn_norm(fmu_t *c, const double q[4])
{
    double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (fabs(qn - 1.0) > QUAT_NORM_TOL && !c->s.warned_norm) {
        char rq[PY_REPR_SIZE];
        c->s.warned_norm = 1;
        fmu_log(c, fmi2Warning, "input quaternion norm %s is off 1 by more than %g; it is normalized (logged once)",
                py_repr(qn, rq), QUAT_NORM_TOL);
    }
}

fmi2Status feedthrough_do_step(fmu_t *c, int q_vr, int w_vr, double t, double h)
{
    /* the outputs at the step's start for the inputs given must exist; so must IGRF-14 at t + h,
     * where the outputs will belong */
    char why[sizeof c->input_error], rt[PY_REPR_SIZE], rh[PY_REPR_SIZE];
    if (feedthrough_input_problem(&c->s, q_vr, w_vr, why, sizeof why) || c->input_error[0]) {
        if (!why[0]) snprintf(why, sizeof why, "%s", c->input_error);
        fmu_log(c, fmi2Discard, "doStep at t = %s s discarded: %s", py_repr(t, rt), why);
        return fmi2Discard;
    }
    if (c->params_valid && !torque_date_ok(&c->tp, t + h, why, sizeof why)) {
        fmu_log(c, fmi2Discard, "doStep at t = %s s, h = %s s discarded: %s", py_repr(t, rt), py_repr(h, rh), why);
        return fmi2Discard;
    }
    return fmi2OK;
}

static double start_norm(const double *q0)
{
    double ss = 0.0;
    for (int k = 0; k < 4; ++k) ss += q0[k] * q0[k];
    return sqrt(ss);
}

void rigid_body_outputs(const fmu_state_t *s, int base, double out[11])
{
    const double *I = &s->r[base + RBA_Ix];
    double y[7];
    if (s->initialized) {
        memcpy(y, s->y, sizeof y);
    } else { /* before initialization ends: the normalized start values (InitialUnknowns) */
        const double *q0 = &s->r[base + RBA_q1_0];
        double qn = start_norm(q0);
        int ok = isfinite(qn) && qn > 0.0;
        for (int k = 0; k < 4; ++k) y[k] = ok ? q0[k] / qn : (k == 3 ? 1.0 : 0.0);
        for (int k = 0; k < 3; ++k) y[4 + k] = s->r[base + RBA_wx_0 + k];
    }
    memcpy(out, y, sizeof y);
    angular_momentum_N(y, y + 4, I, out + 7);
    out[10] = kinetic_energy(y + 4, I);
}

fmi2Status rigid_body_advance(fmu_t *c, dop853_rhs_t rhs, void *ctx, int base, double t, double h)
{
    fmu_state_t *s = &c->s;
    double y[8];
    memcpy(y, s->y, sizeof y);
    dop853_result_t res;
    dop853_advance(rhs, ctx, 7, t, y, t + h, s->h, s->r[base + RBA_rtol], s->r[base + RBA_atol],
                   s->r[base + RBA_max_step], project_unit_quaternion, s->i[base + RBA_max_steps], &res);
    int ok = res.ok;
    for (int k = 0; k < 7; ++k) ok = ok && isfinite(y[k]);
    if (!ok) {
        char rt[PY_REPR_SIZE];
        fmu_log(c, fmi2Discard, "doStep at t = %s s discarded: %s; the state is unchanged", py_repr(t, rt),
                res.ok ? "non-finite state" : res.message);
        return fmi2Discard;
    }
    memcpy(s->y, y, sizeof y);
    s->h = res.h;
    s->steps += res.steps;
    return fmi2OK;
}

void rigid_body_initial_state(fmu_t *c, int base)
{
    fmu_state_t *s = &c->s;
    const double *q0 = &s->r[base + RBA_q1_0];
    double qn = start_norm(q0);
    if (fabs(qn - 1.0) > 1e-6) {
        char rq[PY_REPR_SIZE];
        fmu_log(c, fmi2Warning, "initial quaternion norm %s is not 1; it is normalized", py_repr(qn, rq));
    }
    for (int k = 0; k < 4; ++k) s->y[k] = q0[k] / qn;
    for (int k = 0; k < 3; ++k) s->y[4 + k] = s->r[base + RBA_wx_0 + k];
    s->h = 0.0;
    s->steps = 0;
}

/* ---- instance life cycle ------------------------------------------------------------- */

#define UNIT (&FMU_UNIT)

static void load_start_values(fmu_t *c)
{
    memset(&c->s, 0, sizeof c->s);
    for (int k = 0; k < UNIT->nvars; ++k) {
        if (UNIT->vars[k].type == FMU_REAL)
            c->s.r[k] = UNIT->vars[k].start;
        else
            c->s.i[k] = (int32_t)UNIT->vars[k].start;
    }
    c->dirty = c->params_changed = 1;
    c->params_valid = 0;
    c->orbit_valid = 0;
    c->input_error[0] = '\0';
    c->time_free = 0;
    c->last_step = 0.0;
    c->stop_time_defined = 0;
    if (UNIT->restored) UNIT->restored(c);
}

static int allowed(fmu_t *c, const char *fn, int modes)
{
    if (c->mode & modes) return 1;
    fmu_log(c, fmi2Error, "%s must not be called in state %s", fn, mode_name(c->mode));
    return 0;
}

#define CHECK_INSTANCE(c)                                                                                  \
    do {                                                                                                   \
        if (!(c)) return fmi2Error;                                                                        \
    } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation; /* the native units need no resources */
    (void)visible;
    if (!functions || !functions->logger) return NULL; /* nowhere to say why */
    fmu_t tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.instance_name = (char *)(instanceName ? instanceName : "");
    tmp.logging_on = loggingOn;
    if (!instanceName || !instanceName[0]) {
        fmu_log(&tmp, fmi2Error, "fmi2Instantiate: the instance name must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fmu_log(&tmp, fmi2Error, "fmi2Instantiate: %s supports co-simulation only (fmuType = %d)",
                UNIT->model_identifier, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, UNIT->guid) != 0) {
        fmu_log(&tmp, fmi2Error, "fmi2Instantiate: GUID %s does not match %s's %s (modelDescription.xml from "
                "another build?)", fmuGUID ? fmuGUID : "(null)", UNIT->model_identifier, UNIT->guid);
        return NULL;
    }
    if (!functions->allocateMemory || !functions->freeMemory) {
        fmu_log(&tmp, fmi2Error, "fmi2Instantiate: allocateMemory and freeMemory callbacks are required");
        return NULL;
    }
    fmu_t *c = functions->allocateMemory(1, sizeof *c);
    size_t len = strlen(instanceName) + 1;
    char *name = functions->allocateMemory(len, 1);
    if (!c || !name) {
        if (c) functions->freeMemory(c);
        if (name) functions->freeMemory(name);
        fmu_log(&tmp, fmi2Error, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(c, 0, sizeof *c);
    memcpy(name, instanceName, len);
    c->cb = *functions;
    c->instance_name = name;
    c->logging_on = loggingOn;
    c->unit = UNIT;
    c->mode = MODE_INSTANTIATED;
    load_start_values(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    fmu_t *c = comp;
    if (!c) return;
    fmi2CallbackFreeMemory release = c->cb.freeMemory;
    release(c->instance_name);
    memset(c, 0, sizeof *c);
    release(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    static const char *const known[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
                                        "logAll"};
    for (size_t k = 0; k < nCategories; ++k) {
        int ok = 0;
        for (size_t j = 0; j < sizeof known / sizeof *known; ++j)
            if (categories && categories[k] && strcmp(categories[k], known[j]) == 0) ok = 1;
        if (!ok) {
            fmu_log(c, fmi2Error, "fmi2SetDebugLogging: unknown log category %s",
                    categories && categories[k] ? categories[k] : "(null)");
            return fmi2Error;
        }
    }
    c->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    fmu_t *c = comp;
    (void)toleranceDefined, (void)tolerance;
    CHECK_INSTANCE(c);
    if (!allowed(c, "fmi2SetupExperiment", MODE_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) {
        char r[PY_REPR_SIZE];
        fmu_log(c, fmi2Error, "fmi2SetupExperiment: startTime = %s s must be finite", py_repr(startTime, r));
        return fmi2Error;
    }
    c->s.t = startTime;
    c->stop_time_defined = stopTimeDefined && isfinite(stopTime);
    c->stop_time = stopTime;
    c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!allowed(c, "fmi2EnterInitializationMode", MODE_INSTANTIATED)) return fmi2Error;
    c->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!allowed(c, "fmi2ExitInitializationMode", MODE_INITIALIZATION)) return fmi2Error;
    if (UNIT->check_parameters(c, &c->s) > 0) return fmi2Error; /* stays in Initialization Mode */
    if (UNIT->check_experiment && UNIT->check_experiment(c) > 0) return fmi2Error;
    c->mode = MODE_STEP_COMPLETE;
    c->s.initialized = 1;
    if (UNIT->start) UNIT->start(c);
    c->dirty = c->params_changed = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!allowed(c, "fmi2Terminate", MODE_STEP_COMPLETE)) return fmi2Error;
    c->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    c->mode = MODE_INSTANTIATED;
    load_start_values(c);
    return fmi2OK;
}

/* ---- variables ------------------------------------------------------------------------ */

static const char *type_name(int t) { return t == FMU_REAL ? "Real" : t == FMU_INTEGER ? "Integer" : "Boolean"; }

/* All value references valid and of type `type`? Logs the first bad one. */
static int check_vrs(fmu_t *c, const char *fn, const fmi2ValueReference vr[], size_t nvr, int type)
{
    if (nvr > 0 && !vr) {
        fmu_log(c, fmi2Error, "%s: the value reference array is NULL", fn);
        return 0;
    }
    for (size_t k = 0; k < nvr; ++k) {
        if (vr[k] >= (fmi2ValueReference)UNIT->nvars) {
            fmu_log(c, fmi2Error, "%s: unknown value reference %u (%s has 0 to %d)", fn, vr[k],
                    UNIT->model_identifier, UNIT->nvars - 1);
            return 0;
        }
        const fmu_var_t *v = &UNIT->vars[vr[k]];
        if (v->type != type) {
            fmu_log(c, fmi2Error, "%s: value reference %u (%s) is a%s %s variable, not %s", fn, vr[k], v->name,
                    v->type == FMU_INTEGER ? "n" : "", type_name(v->type), type_name(type));
            return 0;
        }
    }
    return 1;
}

static int getter_ok(fmu_t *c, const char *fn, const fmi2ValueReference vr[], size_t nvr, const void *value,
                     int type)
{
    if (!allowed(c, fn, MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED)) return 0;
    if (!check_vrs(c, fn, vr, nvr, type)) return 0;
    if (nvr > 0 && !value) {
        fmu_log(c, fmi2Error, "%s: the value array is NULL", fn);
        return 0;
    }
    for (size_t k = 0; k < nvr; ++k) {
        int cz = UNIT->vars[vr[k]].causality;
        if (cz == FMU_OUTPUT || cz == FMU_LOCAL) {
            UNIT->refresh(c);
            break;
        }
    }
    return 1;
}

static int setter_ok(fmu_t *c, const char *fn, const fmi2ValueReference vr[], size_t nvr, const void *value,
                     int type)
{
    if (!allowed(c, fn, MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE)) return 0;
    if (!check_vrs(c, fn, vr, nvr, type)) return 0;
    if (nvr > 0 && !value) {
        fmu_log(c, fmi2Error, "%s: the value array is NULL", fn);
        return 0;
    }
    for (size_t k = 0; k < nvr; ++k) {
        const fmu_var_t *v = &UNIT->vars[vr[k]];
        if (v->causality == FMU_OUTPUT || v->causality == FMU_LOCAL) {
            fmu_log(c, fmi2Error, "%s: %s (value reference %u) is an %s; only parameters and inputs can be set",
                    fn, v->name, vr[k], v->causality == FMU_OUTPUT ? "output" : "internal (local) variable");
            return 0;
        }
        if (v->causality == FMU_PARAMETER && c->mode == MODE_STEP_COMPLETE) {
            fmu_log(c, fmi2Error,
                    "%s: parameter %s (value reference %u) is fixed: it can be set only before "
                    "fmi2ExitInitializationMode",
                    fn, v->name, vr[k]);
            return 0;
        }
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!getter_ok(c, "fmi2GetReal", vr, nvr, value, FMU_REAL)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) value[k] = c->s.r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!getter_ok(c, "fmi2GetInteger", vr, nvr, value, FMU_INTEGER)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) value[k] = c->s.i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!setter_ok(c, "fmi2SetReal", vr, nvr, value, FMU_REAL)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        c->s.r[vr[k]] = value[k];
        UNIT->changed(c, (int)vr[k]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!setter_ok(c, "fmi2SetInteger", vr, nvr, value, FMU_INTEGER)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        c->s.i[vr[k]] = value[k];
        UNIT->changed(c, (int)vr[k]);
    }
    return fmi2OK;
}

static fmi2Status no_such_type(fmu_t *c, const char *fn, size_t nvr, const fmi2ValueReference vr[])
{
    if (nvr == 0) return fmi2OK;
    fmu_log(c, fmi2Error, "%s: %s has no variables of this type (value reference %u)", fn, UNIT->model_identifier,
            vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!getter_ok(c, "fmi2GetBoolean", vr, nvr, value, FMU_BOOLEAN)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) value[k] = c->s.i[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE(comp);
    return no_such_type(comp, "fmi2GetString", nvr, vr);
}
fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!setter_ok(c, "fmi2SetBoolean", vr, nvr, value, FMU_BOOLEAN)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        /* any non-zero fmi2Boolean is true, as in C (and pythonfmu's bool()): stored as 1 */
        c->s.i[vr[k]] = value[k] != fmi2False;
        UNIT->changed(c, (int)vr[k]);
    }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE(comp);
    return no_such_type(comp, "fmi2SetString", nvr, vr);
}

/* ---- FMU state -------------------------------------------------------------------------- */

static uint64_t fnv1a(const void *data, size_t n)
{
    const unsigned char *p = data;
    uint64_t h = 1469598103934665603ull;
    for (size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
    return h;
}

static void seal(fmu_state_t *s)
{
    s->magic = FMU_STATE_MAGIC;
    s->kind = UNIT->kind;
    s->version = FMU_STATE_VERSION;
    s->size = (uint32_t)sizeof *s;
    s->checksum = 0;
    s->checksum = fnv1a(s, sizeof *s);
}

/* Is s a whole, valid state of this unit? Logs the reason if not (nothing is applied). */
static int state_valid(fmu_t *c, const char *fn, const fmu_state_t *s, int check_sum)
{
    if (s->magic != FMU_STATE_MAGIC) {
        fmu_log(c, fmi2Error, "%s: not an FMU state of a lorentz-fmu native unit", fn);
        return 0;
    }
    if (s->kind != UNIT->kind) {
        fmu_log(c, fmi2Error, "%s: the state belongs to a %s unit, not to %s; nothing was applied", fn,
                s->kind < KIND_COUNT ? KIND_NAMES[s->kind] : "unknown", UNIT->model_identifier);
        return 0;
    }
    if (s->version != FMU_STATE_VERSION || s->size != sizeof *s) {
        fmu_log(c, fmi2Error, "%s: state version %u, size %u (expected %u, %u)", fn, s->version, s->size,
                FMU_STATE_VERSION, (unsigned)sizeof *s);
        return 0;
    }
    if (check_sum) {
        fmu_state_t copy = *s;
        copy.checksum = 0;
        if (fnv1a(&copy, sizeof copy) != s->checksum) {
            fmu_log(c, fmi2Error, "%s: the state's checksum does not match its contents (damaged bytes)", fn);
            return 0;
        }
    }
    int ok = isfinite(s->t) && isfinite(s->h) && s->h >= 0.0 && s->steps >= 0 &&
             (s->initialized == 0 || s->initialized == 1) && (s->warned_norm == 0 || s->warned_norm == 1);
    for (int k = UNIT->nvars; k < FMU_MAX_VARS; ++k) ok = ok && s->r[k] == 0.0 && s->i[k] == 0;
    for (int k = 0; k < UNIT->nvars; ++k)
        if (UNIT->vars[k].type == FMU_BOOLEAN) ok = ok && (s->i[k] == 0 || s->i[k] == 1);
    for (int k = 0; k < UNIT->nvars; ++k)
        if (UNIT->vars[k].causality == FMU_OUTPUT) ok = ok && isfinite(s->r[k]);
    if (s->initialized && UNIT->integrates) {
        for (int k = 0; k < 7; ++k) ok = ok && isfinite(s->y[k]);
        ok = ok && (s->y[0] != 0.0 || s->y[1] != 0.0 || s->y[2] != 0.0 || s->y[3] != 0.0);
    }
    if (!ok) {
        fmu_log(c, fmi2Error, "%s: the state holds non-finite or out-of-range values; nothing was applied", fn);
        return 0;
    }
    if (s->initialized && UNIT->check_parameters(NULL, s) > 0) {
        fmu_log(c, fmi2Error, "%s: the state's parameters are invalid; nothing was applied", fn);
        return 0;
    }
    if (!s->initialized && c->mode == MODE_STEP_COMPLETE) {
        fmu_log(c, fmi2Error, "%s: the state was taken before initialization ended and this instance is "
                "stepping; nothing was applied", fn);
        return 0;
    }
    return 1;
}

static fmu_state_t *own_state(fmu_t *c, const char *fn, fmi2FMUstate st)
{
    fmu_state_t *s = st;
    if (s->magic != FMU_STATE_MAGIC || s->kind != UNIT->kind) {
        fmu_log(c, fmi2Error, "%s: the given FMUstate pointer is not a state of %s", fn, UNIT->model_identifier);
        return NULL;
    }
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate) {
        fmu_log(c, fmi2Error, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    fmu_state_t *s;
    if (*FMUstate) { /* reuse the caller's state */
        if (!(s = own_state(c, "fmi2GetFMUstate", *FMUstate))) return fmi2Error;
    } else if (!(s = c->cb.allocateMemory(1, sizeof *s))) {
        fmu_log(c, fmi2Error, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    *s = c->s;
    seal(s);
    *FMUstate = s;
    return fmi2OK;
}

static void apply_state(fmu_t *c, const fmu_state_t *s)
{
    c->s = *s;
    c->dirty = c->params_changed = 1;
    c->orbit_valid = 0;
    c->time_free = 1;
    if (UNIT->restored) UNIT->restored(c);
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate) {
        fmu_log(c, fmi2Error, "fmi2SetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (!allowed(c, "fmi2SetFMUstate", MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED))
        return fmi2Error;
    if (!state_valid(c, "fmi2SetFMUstate", FMUstate, 1)) return fmi2Error;
    apply_state(c, FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate || !*FMUstate) return fmi2OK;
    fmu_state_t *s = own_state(c, "fmi2FreeFMUstate", *FMUstate);
    if (!s) return fmi2Error;
    s->magic = 0; /* a second free of the same pointer is refused, not a double free */
    c->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate || !size || !own_state(c, "fmi2SerializedFMUstateSize", FMUstate)) return fmi2Error;
    *size = sizeof(fmu_state_t);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate || !serializedState || !own_state(c, "fmi2SerializeFMUstate", FMUstate)) return fmi2Error;
    if (size < sizeof(fmu_state_t)) {
        fmu_log(c, fmi2Error, "fmi2SerializeFMUstate: buffer of %zu bytes, %zu needed", size, sizeof(fmu_state_t));
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(fmu_state_t));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (!FMUstate || (!serializedState && size > 0)) {
        fmu_log(c, fmi2Error, "fmi2DeSerializeFMUstate: NULL argument");
        return fmi2Error;
    }
    if (size != sizeof(fmu_state_t)) {
        fmu_log(c, fmi2Error, "fmi2DeSerializeFMUstate: %zu bytes given, a %s state has %zu", size,
                UNIT->model_identifier, sizeof(fmu_state_t));
        return fmi2Error;
    }
    fmu_state_t tmp;
    memcpy(&tmp, serializedState, sizeof tmp); /* the bytes may be unaligned */
    if (!state_valid(c, "fmi2DeSerializeFMUstate", &tmp, 1)) return fmi2Error;
    fmu_state_t *s;
    if (*FMUstate) {
        if (!(s = own_state(c, "fmi2DeSerializeFMUstate", *FMUstate))) return fmi2Error;
    } else if (!(s = c->cb.allocateMemory(1, sizeof *s))) {
        fmu_log(c, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    *s = tmp;
    *FMUstate = s;
    return fmi2OK;
}

/* ---- stepping ---------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmu_t *c = comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE(c);
    if (!allowed(c, "fmi2DoStep", MODE_STEP_COMPLETE)) return fmi2Error;
    char rt[PY_REPR_SIZE], rh[PY_REPR_SIZE], ru[PY_REPR_SIZE];
    double t = currentCommunicationPoint, h = communicationStepSize;
    if (!isfinite(t) || !(isfinite(h) && h >= 0.0)) {
        fmu_log(c, fmi2Error, "doStep at t = %s s refused: the communication point and a step size h = %s s "
                "must be finite, h >= 0", py_repr(t, rt), py_repr(h, rh));
        return fmi2Error;
    }
    /* The master's time may differ from the unit's by the round-off of t + h. */
    double tol = 1e-9 * fmax(fmax(fabs(t), fabs(c->s.t)), c->last_step);
    if (!c->time_free && fabs(t - c->s.t) > tol) {
        fmu_log(c, fmi2Error, "doStep at t = %s s refused: the unit is at t = %s s (a step starts at the unit's "
                "time, except right after fmi2SetFMUstate)", py_repr(t, rt), py_repr(c->s.t, ru));
        return fmi2Error;
    }
    fmi2Status st = UNIT->do_step(c, t, h);
    if (st > fmi2Warning) return st; /* the unit keeps its state and time */
    c->s.t = t + h;
    c->last_step = h;
    c->time_free = 0;
    c->dirty = 1;
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2CancelStep: doStep never runs asynchronously here");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetStatus: no asynchronous step to report on");
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    fmu_t *c = comp;
    CHECK_INSTANCE(c);
    if (s == fmi2LastSuccessfulTime && value) {
        *value = c->s.t;
        return fmi2OK;
    }
    fmu_log(c, fmi2Error, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
    return fmi2Error;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetIntegerStatus: not available");
    return fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetBooleanStatus: not available");
    return fmi2Error;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetStringStatus: not available");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2SetRealInputDerivatives: canInterpolateInputs is false (use the dM..dt inputs)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    CHECK_INSTANCE(comp);
    fmu_log(comp, fmi2Error, "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false");
    return fmi2Error;
}
