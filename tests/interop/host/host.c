/* A minimal non-Python FMI 2.0 co-simulation host: loads one FMU's shared library with
 * dlopen, instantiates it, sets inputs, initializes, takes N steps and prints outputs.
 *
 *   host UNZIPDIR MODEL_IDENTIFIER GUID STEP N_STEPS VR[,VR...] [VR=VALUE ...]
 *
 * Prints one line per communication point: time and the outputs, %.17g, comma-separated.
 * Exit code 0 on success, 1 on an FMI error (the FMU's log goes to stderr).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%d] %s %s: ", (int)status, instance ? instance : "", category ? category : "");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void* sym(void* lib, const char* name)
{
    void* f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "host: missing symbol %s\n", name);
        exit(1);
    }
    return f;
}

#define CHECK(call)                                                      \
    do {                                                                 \
        fmi2Status s_ = (call);                                          \
        if (s_ > fmi2Warning) {                                          \
            fprintf(stderr, "host: %s returned status %d\n", #call, s_); \
            return 1;                                                    \
        }                                                                \
    } while (0)

int main(int argc, char** argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: host UNZIPDIR MODEL_IDENTIFIER GUID STEP N_STEPS VR[,VR...] [VR=VALUE ...]\n");
        return 2;
    }
    const char* dir = argv[1];
    const char* model = argv[2];
    const char* guid = argv[3];
    double step = atof(argv[4]);
    int n_steps = atoi(argv[5]);

    fmi2ValueReference vrs[64];
    size_t n_out = 0;
    for (char* tok = strtok(argv[6], ","); tok && n_out < 64; tok = strtok(NULL, ",")) {
        vrs[n_out++] = (fmi2ValueReference)strtoul(tok, NULL, 10);
    }

    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: dlopen %s: %s\n", path, dlerror());
        return 1;
    }
    fmi2InstantiateTYPE* instantiate = (fmi2InstantiateTYPE*)sym(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE* setup = (fmi2SetupExperimentTYPE*)sym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE* enter = (fmi2EnterInitializationModeTYPE*)sym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE* leave = (fmi2ExitInitializationModeTYPE*)sym(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE* set_real = (fmi2SetRealTYPE*)sym(lib, "fmi2SetReal");
    fmi2GetRealTYPE* get_real = (fmi2GetRealTYPE*)sym(lib, "fmi2GetReal");
    fmi2DoStepTYPE* do_step = (fmi2DoStepTYPE*)sym(lib, "fmi2DoStep");
    fmi2TerminateTYPE* terminate = (fmi2TerminateTYPE*)sym(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE* free_instance = (fmi2FreeInstanceTYPE*)sym(lib, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 1;
    }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    for (int i = 7; i < argc; i++) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        const char* eq = strchr(argv[i], '=');
        fmi2Real value = eq ? atof(eq + 1) : 0.0;
        CHECK(set_real(c, &vr, 1, &value));
    }
    CHECK(enter(c));
    CHECK(leave(c));
    fmi2Real values[64];
    for (int k = 0; k <= n_steps; k++) {
        double t = k * step;
        if (k > 0) {
            CHECK(do_step(c, (k - 1) * step, step, fmi2True));
        }
        CHECK(get_real(c, vrs, n_out, values));
        printf("%.17g", t);
        for (size_t i = 0; i < n_out; i++) {
            printf(",%.17g", values[i]);
        }
        printf("\n");
    }
    CHECK(terminate(c));
    free_instance(c);
    /* pythonfmu 0.7.0 (it started Python here) resets its interpreter guard from an unload hook
     * that, at exit(), runs after the C++ runtime has destroyed the guard: a write into freed
     * heap, now and then a glibc abort. Resetting it here, after the last instance, finalizes
     * Python in order and leaves the hook nothing to do. Other FMUs do not export this. */
    void (*finalize_python)(void) = (void (*)(void))dlsym(lib, "finalizePythonInterpreter");
    if (finalize_python) {
        finalize_python();
    }
    fflush(stdout);
    return 0;
}
