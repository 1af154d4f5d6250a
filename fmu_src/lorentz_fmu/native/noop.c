/* A no-op unit with a real unit's variables (the table vars_NOOP.h is LorentzTorque's or
 * RigidBodyAttitude's): doStep does nothing, outputs hold 0. The floor of a native unit's
 * cost through a master, for benchmarks; not built by build_native(). */
#include "fmi2_common.h"
#include "model.h"
#define NOOP_TABLE
#include "vars_NOOP.h"

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    (void)c, (void)s;
    return 0;
}

static void changed(fmu_t *c, int vr) { (void)c, (void)vr; }

static void refresh(fmu_t *c) { (void)c; }

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    (void)c, (void)t, (void)h;
    return fmi2OK;
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_NOOP, NOOP_NVARS, NOOP_VARIABLES, 0, check_parameters, NULL,
    changed,          refresh,    do_step,   NULL,       NULL,
};
