/* Minimal FMI 2.0 co-simulation host in C for the acrobike FMUs.
 *
 * usage: chost <unzipped FMU dir> <modelIdentifier> <guid> <n> <h> <input vr> <output vrs, comma-separated>
 *              [<parameter vr>=<value> ...]
 * Sets the parameters during initialisation, then steps n times with the input at 40*sin(3t) and
 * prints the Real outputs after the last step (%.17g). Run it with the lines of `acrobike host-env`
 * in the environment (LD_PRELOAD=libpython..., PYTHONPATH=site-packages with numpy and scipy).
 * Build: cc -O2 -I<fmpy>/c-code -o chost chost.c -ldl -lm
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"


static void log_message(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s|%d|%s] ", name, (int)status, category ? category : "");
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

#define LOAD(T, name) T *name = (T *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define CHECK(call) do { fmi2Status s_ = (call); \
    if (s_ > fmi2Warning) { fprintf(stderr, "%s -> %d\n", #call, (int)s_); return 3; } } while (0)

int main(int argc, char **argv) {
    if (argc < 8) {
        fprintf(stderr, "usage: %s dir modelIdentifier guid n h input_vr out_vrs [vr=value ...]\n", argv[0]);
        return 1;
    }
    const char *dir = argv[1], *mid = argv[2], *guid = argv[3];
    int n = atoi(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference vr_in = (fmi2ValueReference)atoi(argv[6]);
    fmi2ValueReference vr_out[64];
    size_t n_out = 0;
    for (char *tok = strtok(argv[7], ","); tok && n_out < 64; tok = strtok(NULL, ","))
        vr_out[n_out++] = (fmi2ValueReference)atoi(tok);

    char path[4096], res[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, mid);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 2; }
    snprintf(res, sizeof res, "file://%s/resources", dir);

    LOAD(fmi2InstantiateTYPE, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode)
    LOAD(fmi2SetRealTYPE, fmi2SetReal)
    LOAD(fmi2GetRealTYPE, fmi2GetReal)
    LOAD(fmi2DoStepTYPE, fmi2DoStep)
    LOAD(fmi2TerminateTYPE, fmi2Terminate)
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance)

    fmi2CallbackFunctions cb = {log_message, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("chost", fmi2CoSimulation, guid, res, &cb, fmi2False, fmi2True);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    for (int a = 8; a < argc; a++) {
        fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[a]);
        const char *eq = strchr(argv[a], '=');
        if (!eq) { fprintf(stderr, "bad parameter %s\n", argv[a]); return 1; }
        double value = atof(eq + 1);
        CHECK(fmi2SetReal(c, &vr, 1, &value));
    }
    CHECK(fmi2ExitInitializationMode(c));
    double t = 0.0;
    for (int i = 0; i < n; i++) {
        double u = 40.0 * sin(3.0 * t);
        CHECK(fmi2SetReal(c, &vr_in, 1, &u));
        CHECK(fmi2DoStep(c, t, h, fmi2True));
        t = t + h;
    }
    double y[64];
    CHECK(fmi2GetReal(c, vr_out, n_out, y));
    for (size_t k = 0; k < n_out; k++) printf("%s%.17g", k ? " " : "", y[k]);
    printf("\n");
    fflush(stdout);
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    return 0;
}
