/* A C host whose first FMI calls are made by several threads at once.
 *
 * usage: threads <threads> <unzipped FMU dir> <modelIdentifier> <guid> [<dir> <modelIdentifier> <guid> ...]
 * Loads each FMU's library, then the threads pass a barrier together and each (thread i takes FMU
 * i modulo the number of FMUs) instantiates, initialises and takes ten steps of 1 ms. Prints
 * "ok <n>" with the number of threads that got through; exit 0 if all did. Run with the lines of
 * `acrobike host-env` in the environment.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void log_message(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    if (status < fmi2Warning) return;
    fprintf(stderr, "[%s|%d|%s] %s\n", name, (int)status, category ? category : "", message);
}

typedef struct {
    const char *guid;
    char resources[4096];
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
} Fmu;

#define MAX_FMUS 8
static Fmu fmus[MAX_FMUS];
static int n_fmus;
static pthread_barrier_t barrier;

static void *run(void *arg) {
    long i = (long)(size_t)arg;
    Fmu *f = &fmus[i % n_fmus];
    char name[32];
    snprintf(name, sizeof name, "thread%ld", i);
    fmi2CallbackFunctions cb = {log_message, calloc, free, NULL, NULL};
    pthread_barrier_wait(&barrier);
    fmi2Component c = f->instantiate(name, fmi2CoSimulation, f->guid, f->resources, &cb, fmi2False, fmi2False);
    if (!c) return (void *)0;
    int ok = f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && f->enter_init(c) == fmi2OK &&
             f->exit_init(c) == fmi2OK;
    for (int k = 0; ok && k < 10; k++) ok = f->do_step(c, k * 1e-3, 1e-3, fmi2True) == fmi2OK;
    ok = ok && f->terminate(c) == fmi2OK;
    f->free_instance(c);
    return (void *)(size_t)ok;
}

#define LOAD(field, name) f->field = (void *)dlsym(lib, #name); \
    if (!f->field) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc < 5 || (argc - 2) % 3 != 0 || (argc - 2) / 3 > MAX_FMUS) {
        fprintf(stderr, "usage: %s threads dir modelIdentifier guid [dir modelIdentifier guid ...]\n", argv[0]);
        return 1;
    }
    int n = atoi(argv[1]);
    if (n < 1 || n > 64) return 1;
    n_fmus = (argc - 2) / 3;
    for (int k = 0; k < n_fmus; k++) {
        Fmu *f = &fmus[k];
        const char *dir = argv[2 + 3 * k], *mid = argv[3 + 3 * k];
        f->guid = argv[4 + 3 * k];
        char path[4096];
        snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, mid);
        snprintf(f->resources, sizeof f->resources, "file://%s/resources", dir);
        void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 2; }
        LOAD(instantiate, fmi2Instantiate)
        LOAD(setup, fmi2SetupExperiment)
        LOAD(enter_init, fmi2EnterInitializationMode)
        LOAD(exit_init, fmi2ExitInitializationMode)
        LOAD(do_step, fmi2DoStep)
        LOAD(terminate, fmi2Terminate)
        LOAD(free_instance, fmi2FreeInstance)
    }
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
