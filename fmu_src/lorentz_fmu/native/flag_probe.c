/* FlagProbe, for the tests of Boolean variables (not built by build_native()): the table of
 * fmi/flag_probe.py as vars_NOOP.h, and the Python unit's outputs: y = gain u, negated when
 * the parameter invert differs from the input flip, 0 unless the parameter enabled. Booleans
 * are 0 or 1 in the state's Integer array (fmi2SetBoolean keeps them so). */
#include <math.h>
#include <stdio.h>

#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#define NOOP_TABLE
#include "vars_NOOP.h"

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    if (isfinite(s->r[NOOP_gain])) return 0;
    char rg[PY_REPR_SIZE];
    if (c) fmu_log(c, fmi2Error, "fmi2ExitInitializationMode: parameter gain = %s is not finite",
                   py_repr(s->r[NOOP_gain], rg));
    return 1;
}

static void changed(fmu_t *c, int vr) { (void)vr, c->dirty = 1; }

static void refresh(fmu_t *c)
{
    fmu_state_t *s = &c->s;
    int negative = s->i[NOOP_invert] != s->i[NOOP_flip];
    /* (gain u) sign, as the Python unit rounds it */
    s->r[NOOP_y] = s->i[NOOP_enabled] ? s->r[NOOP_gain] * s->r[NOOP_u] * (negative ? -1.0 : 1.0) : 0.0;
    s->i[NOOP_sign_negative] = negative;
}

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    (void)t, (void)h;
    c->dirty = 1;
    return fmi2OK;
}

/* KIND_NOOP: a test unit, like the no-op ones (no kind of its own to collide with real units') */
const fmu_unit_t FMU_UNIT = {
    .model_identifier = MODEL_IDENTIFIER,
    .guid = MODEL_GUID,
    .kind = KIND_NOOP,
    .nvars = NOOP_NVARS,
    .vars = NOOP_VARIABLES,
    .check_parameters = check_parameters,
    .changed = changed,
    .refresh = refresh,
    .do_step = do_step, /* nothing to integrate: the outputs follow the variables */
};
