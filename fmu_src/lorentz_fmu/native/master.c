/* The co-simulation loop of lorentz_fmu.cosim.master.Master.run and the schemes in
 * lorentz_fmu.cosim.schemes, in C; see master.h. Every expression mirrors the Python one
 * (compiled with -ffp-contract=off), so that the results are the same bits. */
#define _POSIX_C_SOURCE 200809L
#include "master.h"

#include <signal.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

/* status worse than fmi2Warning: record who failed and stop */
#define FAIL_IF(r, status, unit_index, function)      \
    do {                                              \
        int s_ = (status);                            \
        if (s_ > 1) {                                 \
            (r)->fail_unit = (unit_index);            \
            (r)->fail_function = (function);          \
            (r)->fail_status = s_;                    \
            return 0;                                 \
        }                                             \
    } while (0)

static int fetch(lfm_run_t *r, const lfm_group *g)
{
    const lfm_unit *u = &r->units[g->source];
    FAIL_IF(r, u->get_real(u->component, g->vr_out, g->n, g->values), g->source, LFM_GET_REAL);
    return 1;
}

static int deliver(lfm_run_t *r, const lfm_group *g)
{
    const lfm_unit *u = &r->units[g->target];
    FAIL_IF(r, u->set_real(u->component, g->vr_in, g->n, g->values), g->target, LFM_SET_REAL);
    return 1;
}

static int transfer_into(lfm_run_t *r, int target)
{
    for (int j = 0; j < r->n_groups; j++)
        if (r->groups[j].target == target && !(fetch(r, &r->groups[j]) && deliver(r, &r->groups[j])))
            return 0;
    return 1;
}

static int read_inputs(lfm_run_t *r, const lfm_ramp *p, double *into)
{
    const lfm_unit *u = &r->units[p->unit];
    FAIL_IF(r, u->get_real(u->component, p->vr_in, p->n, into), p->unit, LFM_GET_REAL);
    return 1;
}

/* Ramp.set_rates; has_previous and step_previous live in the per-ramp arrays below */
static int set_rates(lfm_run_t *r, int k, double step, int corrector, int *has_previous, double *step_previous)
{
    const lfm_ramp *p = &r->ramps[k];
    size_t n = p->n;
    double *now = p->work, *previous = now + n, *predicted = previous + n, *rate = predicted + n;
    if (!read_inputs(r, p, now)) return 0;
    for (size_t i = 0; i < n; i++) {
        if (corrector)
            rate[i] = (predicted[i] - now[i]) / step;
        else if (!has_previous[k])
            rate[i] = 0.0;
        else
            rate[i] = (now[i] - previous[i]) / step_previous[k];
    }
    if (!corrector) {
        memcpy(previous, now, n * sizeof *now);
        has_previous[k] = 1;
        step_previous[k] = step;
    }
    const lfm_unit *u = &r->units[p->unit];
    FAIL_IF(r, u->set_real(u->component, p->vr_rate, n, rate), p->unit, LFM_SET_REAL);
    return 1;
}

/* Master.step: one pass of every unit from t by step */
static int pass(lfm_run_t *r, double t, double step, int corrector, int *has_previous, double *step_previous)
{
    if (!r->gauss_seidel) {
        for (int j = 0; j < r->n_groups; j++)
            if (!fetch(r, &r->groups[j])) return 0;
        for (int j = 0; j < r->n_groups; j++)
            if (!deliver(r, &r->groups[j])) return 0;
    }
    for (int i = 0; i < r->n_units; i++) {
        if (r->gauss_seidel && !transfer_into(r, i)) return 0;
        for (int k = 0; k < r->n_ramps; k++)
            if (r->ramps[k].unit == i && !set_rates(r, k, step, corrector, has_previous, step_previous))
                return 0;
        const lfm_unit *u = &r->units[i];
        FAIL_IF(r, u->do_step(u->component, t, step, 1), i, LFM_DO_STEP);
    }
    return 1;
}

/* PredictorCorrector.advance, with every unit's FMU state reused from step to step */
static int predict_correct(lfm_run_t *r, double t, double step, int *has_previous, double *step_previous)
{
    for (int i = 0; i < r->n_units; i++) {
        const lfm_unit *u = &r->units[i];
        FAIL_IF(r, u->get_state(u->component, &r->states[i]), i, LFM_GET_STATE);
    }
    if (!pass(r, t, step, 0, has_previous, step_previous)) return 0;
    for (int k = 0; k < r->n_ramps; k++) { /* Master.predict */
        const lfm_ramp *p = &r->ramps[k];
        if (!transfer_into(r, p->unit) || !read_inputs(r, p, p->work + 2 * p->n)) return 0;
    }
    for (int i = 0; i < r->n_units; i++) {
        const lfm_unit *u = &r->units[i];
        FAIL_IF(r, u->set_state(u->component, r->states[i]), i, LFM_SET_STATE);
    }
    return pass(r, t, step, 1, has_previous, step_previous);
}

static int record(lfm_run_t *r, double t)
{
    double *row = r->data + r->rows * r->n_cols;
    row[0] = t;
    for (int j = 0; j < r->n_recorders; j++) {
        const lfm_recorder *rec = &r->recorders[j];
        const lfm_unit *u = &r->units[rec->unit];
        FAIL_IF(r, u->get_real(u->component, rec->vr, rec->n, rec->values), rec->unit, LFM_GET_REAL);
        for (size_t i = 0; i < rec->n; i++) row[rec->columns[i]] = rec->values[i];
    }
    r->rows++;
    return 1;
}

#define MAX_RAMPS 64

EXPORT int lfm_run(lfm_run_t *r)
{
    int has_previous[MAX_RAMPS] = {0};
    double step_previous[MAX_RAMPS] = {0.0};
    if (r->n_ramps > MAX_RAMPS) {
        r->fail_unit = -1;
        return LFM_FAILED;
    }
    r->fail_unit = -1;
    const double start = r->start, stop = r->stop, step = r->step;
    const long long n_steps = r->n_steps;
    const long long every = r->output_every > 0 ? r->output_every : 1;
    for (long long k = 0; k < n_steps; k++) {
        const double t = start + (double)k * step;
        r->time = t;
        const int last = k == n_steps - 1;
        /* Python's min(step, stop - t): stop - t only when strictly smaller */
        const double this_step = last && stop - t < step ? stop - t : step;
        int ok;
        if (r->scheme == LFM_PREDICTOR_CORRECTOR)
            ok = predict_correct(r, t, this_step, has_previous, step_previous);
        else
            ok = pass(r, t, this_step, 0, has_previous, step_previous);
        if (!ok) return LFM_FAILED;
        const double end = last ? t + this_step : start + (double)(k + 1) * step;
        const int recorded = last || (k + 1) % every == 0;
        if (recorded && !record(r, end)) return LFM_FAILED;
        if (r->progress) r->progress(k + 1, n_steps);
        if (r->interrupt && *r->interrupt) /* the rows so far end where the run stopped */
            return recorded || record(r, end) ? LFM_INTERRUPTED : LFM_FAILED;
    }
    return LFM_DONE;
}

/* --- SIGINT/SIGTERM while the loop runs (Python's handlers cannot run inside a C call) --- */
static volatile int *caught;
static struct sigaction previous_int, previous_term;
static int catching_int, catching_term;

static void on_signal(int signum)
{
    if (caught && !*caught) *caught = signum;
}

EXPORT int lfm_catch_signals(volatile int *flag, int sigint, int sigterm)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    caught = flag;
    catching_int = sigint && sigaction(SIGINT, &sa, &previous_int) == 0;
    catching_term = sigterm && sigaction(SIGTERM, &sa, &previous_term) == 0;
    return (sigint && !catching_int) || (sigterm && !catching_term) ? -1 : 0;
}

EXPORT void lfm_release_signals(void)
{
    if (catching_int) sigaction(SIGINT, &previous_int, NULL);
    if (catching_term) sigaction(SIGTERM, &previous_term, NULL);
    catching_int = catching_term = 0;
    caught = NULL;
}
