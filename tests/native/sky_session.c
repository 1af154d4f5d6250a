/* A short FMI 2.0 session of a native torque unit (LorentzTorque or ChargedSpacecraft) under
 * IGRF-14 and J2, for valgrind: a date outside IGRF-14 refused at fmi2ExitInitializationMode
 * (jd0, then the stop time), steps up to 2030-01-01 and the Discard of the step beyond it.
 *
 *   sky_session LIBRARY GUID VR_JD0 VR_FIELD_MODEL VR_NMAX VR_ORBIT_MODEL VR_OUT JD_END
 *
 * JD_END is IGRF-14's last date [d]. Prints the output after the last good step; exit code 0 if
 * every call answered the status expected, 1 otherwise (with the call). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#define SESSION_NAME "sky_session"
#include "session_common.h"

int main(int argc, char **argv)
{
    if (argc != 9) {
        fprintf(stderr, "usage: sky_session LIBRARY GUID VR_JD0 VR_FIELD_MODEL VR_NMAX VR_ORBIT_MODEL VR_OUT JD_END\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "sky_session: %s\n", dlerror());
        return 1;
    }
    F(fmi2Instantiate); F(fmi2FreeInstance); F(fmi2SetupExperiment); F(fmi2EnterInitializationMode);
    F(fmi2ExitInitializationMode); F(fmi2DoStep); F(fmi2GetReal); F(fmi2SetReal); F(fmi2SetInteger);
    F(fmi2Terminate); F(fmi2Reset); F(fmi2GetFMUstate); F(fmi2SetFMUstate); F(fmi2FreeFMUstate);
    fmi2ValueReference jd0 = (unsigned)atoi(argv[3]), ints[3] = {(unsigned)atoi(argv[4]), (unsigned)atoi(argv[5]),
                                                                  (unsigned)atoi(argv[6])};
    fmi2ValueReference out = (unsigned)atoi(argv[7]);
    double jd_end = atof(argv[8]);
    fmi2Integer models[3] = {2, 13, 2}; /* IGRF-14 to degree 13, J2 */
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("s", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2True);
    if (!c) return 1;
    double bad = 1e12, value = 0.0, step = 10.0;
    /* jd0 far outside (no calendar date at all), then the stop time past the end */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
    EXPECT(fmi2SetInteger(c, ints, 3, models), fmi2OK);
    EXPECT(fmi2SetReal(c, &jd0, 1, &bad), fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c), fmi2Error);
    EXPECT(fmi2Reset(c), fmi2OK);
    double start = jd_end - 25.0 / 86400.0; /* 25 s before IGRF-14's end */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 100.0), fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
    EXPECT(fmi2SetInteger(c, ints, 3, models), fmi2OK);
    EXPECT(fmi2SetReal(c, &jd0, 1, &start), fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c), fmi2Error);
    EXPECT(fmi2Reset(c), fmi2OK);
    /* no stop time: two steps of 10 s, then the one past 2030-01-01 is a Discard */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
    EXPECT(fmi2SetInteger(c, ints, 3, models), fmi2OK);
    EXPECT(fmi2SetReal(c, &jd0, 1, &start), fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c), fmi2OK);
    fmi2FMUstate st = NULL;
    for (int k = 0; k < 2; ++k) {
        EXPECT(fmi2GetFMUstate(c, &st), fmi2OK);
        EXPECT(fmi2DoStep(c, k * step, step, fmi2True), fmi2OK);
        EXPECT(fmi2SetFMUstate(c, st), fmi2OK);
        EXPECT(fmi2DoStep(c, k * step, step, fmi2True), fmi2OK);
        EXPECT(fmi2GetReal(c, &out, 1, &value), fmi2OK);
    }
    EXPECT(fmi2DoStep(c, 2 * step, step, fmi2True), fmi2Discard);
    EXPECT(fmi2GetReal(c, &out, 1, &value), fmi2OK);
    EXPECT(fmi2FreeFMUstate(c, &st), fmi2OK);
    EXPECT(fmi2Terminate(c), fmi2OK);
    printf("%.17g\n", value);
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
