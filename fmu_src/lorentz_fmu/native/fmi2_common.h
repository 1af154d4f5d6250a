/* A small FMI 2.0 co-simulation layer shared by the native units: the state machine,
 * logging, value reference and type checks, parameter range checks with the Python
 * units' messages, and FMU state get/set/serialize. Each unit supplies an fmu_unit_t. */
#ifndef LORENTZ_FMI2_COMMON_H
#define LORENTZ_FMI2_COMMON_H

#include <stdint.h>

#include "fmi2Functions.h"
#include "dop853.h"
#include "physics.h"

#define FMU_MAX_VARS 80
#define FMU_STATE_MAGIC 0x534e5a4cu /* "LZNS" */
#define FMU_STATE_VERSION 2u /* 2: the torque units' sky parameters (issue 12) */

enum { FMU_REAL = 0, FMU_INTEGER = 1, FMU_BOOLEAN = 2 };
enum { FMU_PARAMETER = 0, FMU_INPUT = 1, FMU_OUTPUT = 2, FMU_LOCAL = 3 };
/* Unit kinds, tagged into every FMU state. */
enum {
    KIND_LORENTZ_TORQUE = 1,
    KIND_RIGID_BODY_ATTITUDE = 2,
    KIND_CHARGED_SPACECRAFT = 3,
    KIND_NOOP = 4,
    KIND_ENVIRONMENT_TORQUES = 5,
    KIND_CHARGE_CONTROLLER = 6,
    KIND_COUNT
};

/* One variable of a unit's table (generated from the Python tables by native_build.py). */
typedef struct {
    const char *name;
    int type;      /* FMU_REAL, FMU_INTEGER or FMU_BOOLEAN */
    int causality; /* FMU_PARAMETER ... FMU_LOCAL */
    double start;
    int has_min, open_min;
    double min;
    int has_max, open_max;
    double max;
    const char *unit_suffix; /* " m" as the Python messages write it, "" for unitless */
    const char *range_text;  /* range_text() of fmi/variables.py */
} fmu_var_t;

/* Everything an FMU state holds: plain data, so that a state is a copy and serializing
 * is writing its bytes. */
typedef struct {
    uint32_t magic, kind, version, size;
    uint64_t checksum; /* FNV-1a of the bytes with this field zero (serialized states) */
    double r[FMU_MAX_VARS];  /* Real variables by value reference (outputs: last valid values) */
    int32_t i[FMU_MAX_VARS]; /* Integer and Boolean (0 or 1) variables by value reference */
    double t;                /* s, the unit's time */
    double y[8];             /* integrator state q1..q4, wx, wy, wz */
    double h;                /* s, carried integrator step (0: let the integrator choose) */
    int64_t steps;           /* accepted internal steps so far */
    int32_t initialized;     /* 1 once fmi2ExitInitializationMode succeeded */
    int32_t warned_norm;     /* 1 once the input quaternion's norm was logged */
} fmu_state_t;

typedef enum {
    MODE_INSTANTIATED = 1,
    MODE_INITIALIZATION = 2,
    MODE_STEP_COMPLETE = 4,
    MODE_TERMINATED = 8
} fmu_mode_t;

struct fmu_unit;

typedef struct {
    fmu_state_t s;
    fmu_mode_t mode;
    fmi2CallbackFunctions cb;
    char *instance_name;
    int logging_on;
    int time_free; /* right after fmi2SetFMUstate: the next doStep may start anywhere */
    double last_step;
    int stop_time_defined; /* fmi2SetupExperiment's stopTime, for the unit's date check */
    double stop_time;
    /* unit caches, rebuilt from s at any time */
    int dirty;          /* outputs must be re-evaluated */
    int params_changed; /* parameters must be re-checked */
    int params_valid;
    torque_params_t tp;
    double orbit_t;
    int orbit_valid;
    orbit_state_t orbit;
    double B_N[3];
    char input_error[600];
    const struct fmu_unit *unit;
} fmu_t;

typedef struct fmu_unit {
    const char *model_identifier;
    const char *guid;
    uint32_t kind;
    int nvars;
    const fmu_var_t *vars;
    int integrates; /* 1: s.y, s.h, s.steps hold an integrator's state */
    /* number of invalid parameters in s; logs each reason with fmi2Error if c is not NULL */
    int (*check_parameters)(fmu_t *c, const fmu_state_t *s);
    void (*start)(fmu_t *c);           /* initialization ends with valid parameters */
    void (*changed)(fmu_t *c, int vr); /* a parameter or input was set */
    void (*refresh)(fmu_t *c);         /* bring the outputs in s.r up to date */
    fmi2Status (*do_step)(fmu_t *c, double t, double h);
    void (*restored)(fmu_t *c); /* s was replaced (setFMUstate, reset) */
    /* optional: number of problems of the experiment (start and stop time) with the valid
     * parameters, logged with fmi2Error; checked at fmi2ExitInitializationMode */
    int (*check_experiment)(fmu_t *c);
} fmu_unit_t;

extern const fmu_unit_t FMU_UNIT; /* defined by each unit */

void fmu_log(fmu_t *c, fmi2Status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* check_range() of fmi/variables.py for variable vr of table vars; logs the message. */
int fmu_check_range(fmu_t *c, const fmu_var_t *vars, int vr, double value, int is_integer);
/* check_range() of each of the n variables from value reference base on, logged (Booleans
 * have no range); the count. */
int fmu_check_table_range(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base, int n);
/* After valid ranges: the perigee a(1 - e) (a, e at a_vr, e_vr) above the Earth and the sky
 * parameters jd0, field_model, nmax, orbit_model (from sky on) consistent; logged, the count. */
int orbit_sky_parameter_errors(fmu_t *c, const fmu_state_t *s, int a_vr, int e_vr, int sky);
/* 0 if a parameter vector x of n <= 4 components (named "a, b, c") has a finite non-zero norm;
 * else 1 with the Python units' message ("the <what> is normalized"). */
int fmu_check_norm(fmu_t *c, const char *names, const double *x, int n, double norm, const char *what);
/* Parameter checks of the Python units' parameter_errors(), on s at a value-reference base;
 * the torque unit's jd0, field_model, nmax, orbit_model (appended to its table) at sky. */
int lorentz_torque_parameter_errors(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base, int sky);
int rigid_body_parameter_errors(fmu_t *c, const fmu_var_t *vars, const fmu_state_t *s, int base);
/* The torque unit's parameters from s at base and sky (valid ones), the sky models applied. */
void torque_params_from(const fmu_state_t *s, int base, int sky, torque_params_t *p);
/* 1 if the date jd0 + t/86400 is inside IGRF-14 or the field model needs no date (field_model 1
 * or 3); else 0 with the reason into why (if not NULL): "jd0 + t (t = <t> s): ..." and the range. */
int torque_date_ok(const torque_params_t *p, double t, char *why, size_t n);
/* For check_experiment: the dates of the start and stop time (field_model 2), sky parameters at
 * sky in c->s; logged with fmi2Error. */
int torque_experiment_errors(fmu_t *c, int sky);
/* Direct-feedthrough units on the attitude inputs q1..q4 (value references from q_vr on) and wx..wz
 * (from w_vr on), as fmi/feedthrough.py: LorentzTorque and EnvironmentTorques. */
/* 1 with the reason into why if the inputs cannot give a torque (feedthrough.input_problem), else 0
 * and why "". */
int feedthrough_input_problem(const fmu_state_t *s, int q_vr, int w_vr, char *why, size_t n);
/* The outputs keep their last valid values: why is logged (Warning) when it is a new reason, and kept
 * in c->input_error for the next doStep. */
void feedthrough_reject(fmu_t *c, const char *why);
/* Logs once per instance (Warning) that the input quaternion q is off unit norm; it is normalized. */
void feedthrough_warn_norm(fmu_t *c, const double q[4]);
/* doStep after the unit's refresh(): Discard for bad inputs or the reason the outputs could not be
 * had, or for a step ending at a date IGRF-14 does not cover; else OK. */
fmi2Status feedthrough_do_step(fmu_t *c, int q_vr, int w_vr, double t, double h);
/* Outputs q1..T_rot (11 values) of the rigid body from s, parameters at base. */
void rigid_body_outputs(const fmu_state_t *s, int base, double out[11]);
/* Initial state y from the parameters at base; logs if q0 is not normalized. */
void rigid_body_initial_state(fmu_t *c, int base);
/* One communication step [t, t + h] of the rigid body's state by DOP853 with the integrator
 * parameters at base: the state, carried step size and step count change only if the step
 * succeeds with a finite state; else fmi2Discard with the reason logged. */
fmi2Status rigid_body_advance(fmu_t *c, dop853_rhs_t rhs, void *ctx, int base, double t, double h);

#endif
