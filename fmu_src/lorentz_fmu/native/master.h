/* The fixed-step co-simulation loop of lorentz_fmu.cosim.Master, in C (host side: not part
 * of any FMU). The Python side opens and initializes the instances, then hands their FMI
 * functions, components, connection groups, ramps and recorders to lfm_run, which steps to
 * the stop time exactly as Master.run and the schemes do (the same calls in the same order,
 * the same arithmetic), so that the result is bit-identical. */
#ifndef LORENTZ_MASTER_H
#define LORENTZ_MASTER_H

#include <stddef.h>

typedef int (*lfm_get_real)(void *c, const unsigned *vr, size_t n, double *v);
typedef int (*lfm_set_real)(void *c, const unsigned *vr, size_t n, const double *v);
typedef int (*lfm_do_step)(void *c, double t, double h, int no_set_prior);
typedef int (*lfm_get_state)(void *c, void **state);
typedef int (*lfm_set_state)(void *c, void *state);
typedef int (*lfm_free_state)(void *c, void **state);

typedef struct {
    void *component;
    lfm_get_real get_real;
    lfm_set_real set_real;
    lfm_do_step do_step;
    lfm_get_state get_state;
    lfm_set_state set_state;
    lfm_free_state free_state;
} lfm_unit;

/* The Real connections from one source unit into one target unit, through one array. */
typedef struct {
    int source, target;
    size_t n;
    const unsigned *vr_out, *vr_in;
    double *values; /* n, owned by the caller */
} lfm_group;

/* The inputs of one unit that have a rate input d<x>dt (schemes.Ramp). */
typedef struct {
    int unit;
    size_t n;
    const unsigned *vr_in, *vr_rate;
    double *work; /* 4 n, owned by the caller: now, previous, predicted, rate */
} lfm_ramp;

/* Outputs of one unit copied into result columns at each sample. */
typedef struct {
    int unit;
    size_t n;
    const unsigned *vr;
    const long long *columns;
    double *values; /* n, owned by the caller */
} lfm_recorder;

enum { LFM_HOLD = 0, LFM_EXTRAPOLATE = 1, LFM_PREDICTOR_CORRECTOR = 2 };
enum { LFM_DONE = 0, LFM_FAILED = 1, LFM_INTERRUPTED = 2 };
/* the failing call, as Master names it */
enum { LFM_GET_REAL = 0, LFM_SET_REAL, LFM_DO_STEP, LFM_GET_STATE, LFM_SET_STATE, LFM_FREE_STATE };

typedef struct {
    int n_units, n_groups, n_ramps, n_recorders;
    lfm_unit *units;       /* in Gauss-Seidel order */
    lfm_group *groups;     /* in Master.groups order */
    lfm_ramp *ramps;       /* in scheme.ramps order */
    lfm_recorder *recorders;
    void **states;         /* n_units FMU states, NULL or reused across steps */
    int scheme, gauss_seidel;
    double start, stop, step;
    long long n_steps;
    double *data;          /* 1 + ceil(n_steps / output_every) rows of n_cols */
    long long n_cols;
    long long rows;        /* in: rows recorded (1 after initialization); out: rows recorded */
    volatile int *interrupt; /* non-zero: stop at the next step boundary */
    void (*progress)(long long k, long long n); /* NULL or called after step k of n */
    /* out */
    int fail_unit, fail_function, fail_status;
    double time; /* the start of the step under way */
    /* in: a row every output_every steps (and the last step, and the one an interruption
     * stops after): a long run holds only the rows it keeps */
    long long output_every;
} lfm_run_t;

/* LFM_DONE, LFM_FAILED (fail_* say who and what) or LFM_INTERRUPTED. */
int lfm_run(lfm_run_t *r);
/* Catch SIGINT and/or SIGTERM into *flag (the first one wins) until lfm_release_signals. */
int lfm_catch_signals(volatile int *flag, int sigint, int sigterm);
void lfm_release_signals(void);

#endif
