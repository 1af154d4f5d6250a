/* A short FMI 2.0 session of one native unit, for valgrind: good calls, bad calls and FMU
 * states (fresh and reused pointers, serialize, deserialize, refused bytes).
 *
 *   session LIBRARY GUID STEP N_STEPS OUT_VR[,OUT_VR...] INPUT_VR|-1
 *
 * Exit code 0 if every call answered the status expected, 1 otherwise (with the call). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SESSION_NAME "session"
#include "session_common.h"

int main(int argc, char **argv)
{
    if (argc != 7) {
        fprintf(stderr, "usage: session LIBRARY GUID STEP N_STEPS OUT_VR[,OUT_VR...] INPUT_VR|-1\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "session: %s\n", dlerror());
        return 1;
    }
    F(fmi2Instantiate); F(fmi2FreeInstance); F(fmi2SetupExperiment); F(fmi2EnterInitializationMode);
    F(fmi2ExitInitializationMode); F(fmi2DoStep); F(fmi2GetReal); F(fmi2SetReal); F(fmi2Terminate);
    F(fmi2GetFMUstate); F(fmi2SetFMUstate); F(fmi2FreeFMUstate); F(fmi2SerializedFMUstateSize);
    F(fmi2SerializeFMUstate); F(fmi2DeSerializeFMUstate);
    double step = atof(argv[3]);
    int n = atoi(argv[4]);
    fmi2ValueReference out[64];
    size_t nout = 0;
    for (char *tok = strtok(argv[5], ","); tok && nout < 64; tok = strtok(NULL, ",")) out[nout++] = (unsigned)atoi(tok);
    int input = atoi(argv[6]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};

    if (fmi2Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", "", &cb, fmi2False, fmi2True) != NULL) return 1;
    fmi2Component c = fmi2Instantiate("s", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2True);
    if (!c) return 1;
    double values[64];
    fmi2ValueReference unknown = 99999;
    EXPECT(fmi2DoStep(c, 0.0, step, fmi2True), fmi2Error);
    EXPECT(fmi2GetReal(c, out, nout, values), fmi2Error); /* not before Initialization Mode */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c), fmi2Error);
    EXPECT(fmi2GetReal(c, &unknown, 1, values), fmi2Error);
    EXPECT(fmi2SetReal(c, out, 1, values), fmi2Error); /* an output */
    EXPECT(fmi2ExitInitializationMode(c), fmi2OK);
    fmi2FMUstate reused = NULL;
    for (int k = 0; k < n; ++k) {
        if (input >= 0) {
            fmi2ValueReference vr = (unsigned)input;
            double v = 1e-3 * (k % 7);
            EXPECT(fmi2SetReal(c, &vr, 1, &v), fmi2OK);
        }
        EXPECT(fmi2GetFMUstate(c, &reused), fmi2OK); /* a fresh pointer once, then reused */
        EXPECT(fmi2DoStep(c, k * step, step, fmi2True), fmi2OK);
        EXPECT(fmi2SetFMUstate(c, reused), fmi2OK); /* roll back and redo */
        EXPECT(fmi2DoStep(c, k * step, step, fmi2True), fmi2OK);
        EXPECT(fmi2GetReal(c, out, nout, values), fmi2OK);
    }
    size_t size = 0;
    EXPECT(fmi2SerializedFMUstateSize(c, reused, &size), fmi2OK);
    fmi2Byte *bytes = malloc(size);
    EXPECT(fmi2SerializeFMUstate(c, reused, bytes, size), fmi2OK);
    fmi2FMUstate copy = NULL;
    EXPECT(fmi2DeSerializeFMUstate(c, bytes, size - 1, &copy), fmi2Error);
    bytes[size / 2] ^= 0x5a;
    EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &copy), fmi2Error);
    bytes[size / 2] ^= 0x5a;
    EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &copy), fmi2OK);
    EXPECT(fmi2SetFMUstate(c, copy), fmi2OK);
    EXPECT(fmi2FreeFMUstate(c, &copy), fmi2OK);
    EXPECT(fmi2FreeFMUstate(c, &reused), fmi2OK);
    EXPECT(fmi2FreeFMUstate(c, &reused), fmi2OK); /* NULL now: nothing to do */
    free(bytes);
    EXPECT(fmi2DoStep(c, n * step + 5.0, step, fmi2True), fmi2OK); /* right after setFMUstate: any time */
    EXPECT(fmi2DoStep(c, 0.0, step, fmi2True), fmi2Error);
    EXPECT(fmi2Terminate(c), fmi2OK);
    EXPECT(fmi2DoStep(c, 0.0, step, fmi2True), fmi2Error);
    EXPECT(fmi2GetReal(c, out, nout, values), fmi2OK);
    for (size_t k = 0; k < nout; ++k) printf("%s%.17g", k ? "," : "", values[k]);
    printf("\n");
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
