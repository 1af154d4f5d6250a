/* RigidBodyAttitude, native: Euler's equations (5) and quaternion kinematics (6),
 * integrated inside doStep by DOP853 with error control, as fmi/rigid_body_attitude.py.
 * The carried step size is part of the FMU state, so a rolled-back step is redone
 * bit-identically. The torque inputs vary linearly over a step with the dM..dt inputs; the
 * two N-frame ports (MX.., MX2..) are summed. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dop853.h"
#include "fmi2_common.h"
#include "model.h"
#include "pyfmt.h"
#define RBA_TABLE
#include "vars_RigidBodyAttitude.h"

/* in the order of the Python unit's inputs (its discard message lists them so) */
#define N_INPUTS 18
static const int INPUTS[N_INPUTS] = {RBA_Mx,    RBA_My,     RBA_Mz,     RBA_MX,     RBA_MY,    RBA_MZ,
                                     RBA_dMxdt, RBA_dMydt,  RBA_dMzdt,  RBA_dMXdt,  RBA_dMYdt, RBA_dMZdt,
                                     RBA_MX2,   RBA_MY2,    RBA_MZ2,    RBA_dMX2dt, RBA_dMY2dt, RBA_dMZ2dt};

static int check_parameters(fmu_t *c, const fmu_state_t *s)
{
    return rigid_body_parameter_errors(c, RBA_VARIABLES, s, 0);
}

static void changed(fmu_t *c, int vr) { (void)c, (void)vr; }

static void start(fmu_t *c) { rigid_body_initial_state(c, 0); }

static void refresh(fmu_t *c)
{
    double out[11];
    rigid_body_outputs(&c->s, 0, out);
    for (int k = 0; k < 11; ++k) c->s.r[RBA_q1 + k] = out[k];
    c->s.i[RBA_n_steps] = (int32_t)c->s.steps;
}

static void rhs(void *ctx, double t, const double *y, double *dy) { rigid_body_rhs(ctx, t, y, dy); }

static fmi2Status do_step(fmu_t *c, double t, double h)
{
    fmu_state_t *s = &c->s;
    char rt[PY_REPR_SIZE];
    int finite = 1;
    for (int k = 0; k < N_INPUTS; ++k) finite = finite && isfinite(s->r[INPUTS[k]]);
    if (!finite) {
        /* as Python writes the dict of the inputs */
        char text[N_INPUTS * (PY_REPR_SIZE + 14) + 4], r[PY_REPR_SIZE];
        size_t o = 0;
        text[o++] = '{';
        for (int k = 0; k < N_INPUTS; ++k)
            o += (size_t)snprintf(text + o, sizeof text - o, "%s'%s': %s", k ? ", " : "", RBA_VARIABLES[INPUTS[k]].name,
                                  py_repr(s->r[INPUTS[k]], r));
        snprintf(text + o, sizeof text - o, "}");
        fmu_log(c, fmi2Discard, "doStep at t = %s s discarded: torque inputs %s N.m must be finite; the state is "
                "unchanged", py_repr(t, rt), text);
        return fmi2Discard;
    }
    rigid_body_t rb;
    for (int k = 0; k < 3; ++k) {
        rb.inertia[k] = s->r[RBA_Ix + k];
        rb.M_B[k] = s->r[INPUTS[k]];
        /* both N ports summed once per step, as the Python unit does */
        rb.M_N[k] = s->r[INPUTS[3 + k]] + s->r[INPUTS[12 + k]];
        rb.dM_B[k] = s->r[INPUTS[6 + k]];
        rb.dM_N[k] = s->r[INPUTS[9 + k]] + s->r[INPUTS[15 + k]];
    }
    rb.t0 = t;
    return rigid_body_advance(c, rhs, &rb, 0, t, h);
}

const fmu_unit_t FMU_UNIT = {
    MODEL_IDENTIFIER, MODEL_GUID, KIND_RIGID_BODY_ATTITUDE, RBA_NVARS, RBA_VARIABLES, 1, check_parameters, start,
    changed,          refresh,    do_step,                  NULL,  NULL,
};
