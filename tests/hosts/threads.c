/* A C host whose first FMI call is made by several threads at once.
 *
 * usage: threads <unzipped FMU dir> <modelIdentifier> <guid> <threads>
 * Loads the library, then <threads> threads pass a barrier together and each instantiates, initialises
 * and takes ten steps of 1 ms. Prints "ok <n>" with the number of threads that got through; exit 0
 * if all did. Run with the lines of `acrobike host-env` in the environment.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void log_message(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    if (status < fmi2Warning) return;
    fprintf(stderr, "[%s|%d|%s] %s\n", name, (int)status, category ? category : "", message);
}

static pthread_barrier_t barrier;
static const char *guid;
static char resources[4096];
static fmi2InstantiateTYPE *instantiate;
static fmi2SetupExperimentTYPE *setup;
static fmi2EnterInitializationModeTYPE *enter_init;
static fmi2ExitInitializationModeTYPE *exit_init;
static fmi2DoStepTYPE *do_step;
static fmi2TerminateTYPE *terminate;
static fmi2FreeInstanceTYPE *free_instance;

static void *run(void *arg) {
    char name[32];
    snprintf(name, sizeof name, "thread%ld", (long)(size_t)arg);
    fmi2CallbackFunctions cb = {log_message, calloc, free, NULL, NULL};
    pthread_barrier_wait(&barrier);
    fmi2Component c = instantiate(name, fmi2CoSimulation, guid, resources, &cb, fmi2False, fmi2False);
    if (!c) return (void *)0;
    int ok = setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && enter_init(c) == fmi2OK &&
             exit_init(c) == fmi2OK;
    for (int k = 0; ok && k < 10; k++) ok = do_step(c, k * 1e-3, 1e-3, fmi2True) == fmi2OK;
    ok = ok && terminate(c) == fmi2OK;
    free_instance(c);
    return (void *)(size_t)ok;
}

#define LOAD(var, name) var = (void *)dlsym(lib, #name); \
    if (!var) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s dir modelIdentifier guid threads\n", argv[0]);
        return 1;
    }
    guid = argv[3];
    int n = atoi(argv[4]);
    if (n < 1 || n > 64) return 1;
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(resources, sizeof resources, "file://%s/resources", argv[1]);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 2; }
    LOAD(instantiate, fmi2Instantiate)
    LOAD(setup, fmi2SetupExperiment)
    LOAD(enter_init, fmi2EnterInitializationMode)
    LOAD(exit_init, fmi2ExitInitializationMode)
    LOAD(do_step, fmi2DoStep)
    LOAD(terminate, fmi2Terminate)
    LOAD(free_instance, fmi2FreeInstance)
    pthread_t threads[64];
    pthread_barrier_init(&barrier, NULL, (unsigned)n);
    for (long i = 0; i < n; i++) pthread_create(&threads[i], NULL, run, (void *)(size_t)i);
    int good = 0;
    for (int i = 0; i < n; i++) {
        void *r;
        pthread_join(threads[i], &r);
        good += r != NULL;
    }
    printf("ok %d\n", good);
    return good == n ? 0 : 3;
}
