/* DOP853 (Dormand-Prince 8(5,3)) with error control, for short state vectors: the same
 * algorithm as integrate.py (tableau, error norm, step-size controller, first step,
 * carried step size, projection after each accepted step, max_steps, underflow rule). */
#ifndef LORENTZ_DOP853_H
#define LORENTZ_DOP853_H

#define DOP853_NMAX 8

typedef void (*dop853_rhs_t)(void *ctx, double t, const double *y, double *dy);
typedef void (*dop853_project_t)(double *y);

typedef struct {
    int ok;          /* 0: failed; y and t are the last accepted ones */
    double t;        /* s, time reached */
    double h;        /* s, step size to carry into the next call */
    long steps;      /* accepted internal steps */
    long rejected;   /* rejected internal steps */
    char message[256];
} dop853_result_t;

/* Integrates y' = f(t, y) from t to t_end in place (y has n <= DOP853_NMAX entries). */
void dop853_advance(dop853_rhs_t f, void *ctx, int n, double t, double *y, double t_end, double h, double rtol,
                    double atol, double max_step, dop853_project_t project, long max_steps,
                    dop853_result_t *res);

#endif
