/* FMI 2.0 co-simulation export library for pythonfmu slaves (Fmi2Slave subclasses).
 *
 * It takes the place of pythonfmu 0.7's C++ library in the three acrobike FMUs (docs/fmus.md,
 * "The export library", says why). The Python side is unchanged: the FMU's resources hold the
 * slave script named in slavemodule.txt, whose Fmi2Slave subclass carries the model
 * identifier's name; this library calls its methods (do_step, get_real, set_real, ...,
 * _get_fmu_state, _fmu_state_to_bytes, ...) and forwards its log queue.
 *
 * What it guarantees to any host that calls only standard FMI functions:
 *  - a Python exception never escapes as fmi2Fatal: the call returns fmi2Error, logs the reason,
 *    and the instance stays usable;
 *  - each instance logs to the callbacks it was instantiated with (no library-global logger);
 *  - nothing runs at process exit: no static destructors, no interpreter shutdown; the library
 *    stays loaded (-z nodelete) so that no pointer into it can dangle;
 *  - the interpreter is started only if the host has none (Py_InitializeEx(0): no signal
 *    handlers), once per process even when several threads or FMUs make their first call at
 *    the same moment, and never finalised; calls made while the host's interpreter shuts down
 *    do no Python work;
 *  - the slave script is executed once per process under a per-module lock, so a second thread
 *    never sees it half-loaded;
 *  - a KeyboardInterrupt raised inside the slave (SIGINT arriving during a call) is handed back
 *    to the host's interpreter (PyErr_SetInterrupt) and the call returns fmi2Error;
 *  - FMU states are byte strings owned by this library (no Python object crosses the API);
 *  - the FMI 2.0 calling sequence is enforced (instantiated -> initialisation -> stepping ->
 *    terminated).
 *
 * Build (fmus/library.py): cc -shared -fPIC -O2 -I<Python include> -I<fmpy c-code> -Wl,-z,nodelete
 * Python symbols are resolved in the host process (a Python host, or LD_PRELOAD=libpython).
 */
#define _GNU_SOURCE
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define INSTANCE_MAGIC 0x41435242u /* "ACRB" */
#define STATE_MAGIC 0x41435354u    /* "ACST" */
#define MESSAGE_MAX 4096

/* the slave methods called at every step, bound once per instance */
enum { M_DO_STEP, M_GET_REAL, M_SET_REAL, M_GET_INTEGER, M_SET_INTEGER, M_GET_BOOLEAN, M_SET_BOOLEAN,
       M_GET_STRING, M_SET_STRING, N_METHODS };
static const char *METHOD_NAMES[N_METHODS] = {"do_step", "get_real", "set_real", "get_integer", "set_integer",
                                             "get_boolean", "set_boolean", "get_string", "set_string"};

typedef enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_STEP, PHASE_TERMINATED } Phase;

static const char *PHASE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated"};

typedef struct {
    unsigned magic;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    char **categories; /* enabled debug categories; NULL: all */
    size_t n_categories;
    Phase phase;
    int stop_time_defined;
    double stop_time; /* from fmi2SetupExperiment: doStep past it is an error */
    char *guid;
    char *resources;
    int visible;
    PyObject *slave;     /* the Fmi2Slave instance */
    PyObject *log_queue; /* its log list (Fmi2Slave._get_log_queue()) */
    PyObject *methods[N_METHODS]; /* the slave's bound methods of the frequent calls */
    PyObject *strings;   /* bytes objects behind the last fmi2GetString */
} Instance;

/* self: the state's own address, which tells the state from a pointer to one (see fmi2FreeFMUstate) */
typedef struct State {
    struct State *self;
    unsigned magic;
    size_t size;
    char data[];
} State;

static char g_model_identifier[256] = "";
static pthread_mutex_t g_identifier_lock = PTHREAD_MUTEX_INITIALIZER;

/* Two instants closer than this are the same one (plant/tolerances.py TIME_TOL) [s] */
#define TIME_TOL 1e-9

/* ----- logging ------------------------------------------------------------------------ */
static int category_enabled(const Instance *in, const char *category) {
    if (in->categories == NULL) return 1;
    for (size_t i = 0; i < in->n_categories; i++)
        if (strcmp(in->categories[i], category) == 0) return 1;
    return 0;
}

/* Warnings, discards and errors always reach the logger; other messages only with logging on.
 * The message goes as the format string with every '%' doubled: a logger that formats it
 * prints the text, one that does not (a ctypes callback cannot read variadic arguments) still
 * gets the text, never a bare "%s". */
static void emit(const Instance *in, fmi2Status status, const char *category, const char *message) {
    if (in->logger == NULL) return;
    if (status == fmi2OK || status == fmi2Pending)
        if (!in->logging_on || !category_enabled(in, category)) return;
    char buf[2 * MESSAGE_MAX];
    size_t n = 0;
    for (const char *p = message; *p && n < sizeof buf - 2; p++) {
        if (*p == '%') buf[n++] = '%';
        buf[n++] = *p;
    }
    buf[n] = '\0';
    in->logger(in->env, in->name, status, category, buf);
}

static void logf_(const Instance *in, fmi2Status status, const char *fmt, ...) {
    char buf[MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    const char *category = status == fmi2OK       ? "logAll"
                           : status == fmi2Warning ? "logStatusWarning"
                           : status == fmi2Discard ? "logStatusDiscard"
                           : status == fmi2Error   ? "logStatusError"
                                                   : "logStatusFatal";
    emit(in, status, category, buf);
}

/* ----- Python availability ------------------------------------------------------------ */
static int python_alive(void) {
    if (!Py_IsInitialized()) return 0;
#if PY_VERSION_HEX >= 0x030D0000
    return !Py_IsFinalizing();
#else
    return !_Py_IsFinalizing();
#endif
}

/* Start the interpreter if the process has none, once per process. Every FMU of this project
 * has its own copy of this library (its own statics), so a static mutex serialises only the
 * threads of one FMU; the lock that spans them all is an flock on the file that holds
 * Py_InitializeEx (libpython, or the executable it is linked into), which every copy in the
 * process resolves to the same file. */
static pthread_mutex_t g_start_lock = PTHREAD_MUTEX_INITIALIZER;

static int ensure_python(void) {
    if (!Py_IsInitialized()) {
        pthread_mutex_lock(&g_start_lock);
        int fd = -1;
        Dl_info info;
        if (dladdr((void *)&Py_InitializeEx, &info) && info.dli_fname && info.dli_fname[0])
            fd = open(info.dli_fname, O_RDONLY | O_CLOEXEC);
        if (fd >= 0)
            while (flock(fd, LOCK_EX) != 0 && errno == EINTR) {
            }
        if (!Py_IsInitialized()) {
            Py_InitializeEx(0); /* no signal handlers: SIGINT stays the host's */
            if (Py_IsInitialized())
                PyEval_SaveThread(); /* release the GIL; every call takes it with PyGILState_Ensure */
        }
        if (fd >= 0) close(fd); /* also releases the flock */
        pthread_mutex_unlock(&g_start_lock);
        if (!Py_IsInitialized()) return -1;
    }
    return python_alive() ? 0 : -1;
}

/* Log the pending Python exception (and any queued slave messages); return fmi2Error. */
static void drain_log(Instance *in);

static fmi2Status python_error(Instance *in, const char *function) {
    if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
        PyErr_Clear();
        drain_log(in);
        logf_(in, fmi2Error, "%s: interrupted (SIGINT) inside the FMU; the call had no effect", function);
        PyErr_SetInterrupt(); /* the host's interpreter sees the interrupt after this call */
        return fmi2Error;
    }
    PyObject *type = NULL, *value = NULL, *tb = NULL;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    const char *text = NULL;
    PyObject *str = value ? PyObject_Str(value) : NULL;
    if (str) text = PyUnicode_AsUTF8(str);
    if (text == NULL) {
        PyErr_Clear();
        text = "(no message)";
    }
    /* FmiError is the slave's deliberate refusal: its message says it all */
    const char *tname = type ? ((PyTypeObject *)type)->tp_name : "error";
    int plain = type && strcmp(tname, "FmiError") == 0;
    drain_log(in);
    if (plain)
        logf_(in, fmi2Error, "%s: %s", function, text);
    else
        logf_(in, fmi2Error, "%s: %s: %s", function, tname, text);
    Py_XDECREF(str);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
    return fmi2Error;
}

/* Forward the slave's queued LogMsg objects (status, category, msg) to this instance's logger. */
static void drain_log(Instance *in) {
    if (in->log_queue == NULL || !PyList_Check(in->log_queue)) return;
    Py_ssize_t n = PyList_GET_SIZE(in->log_queue);
    if (n == 0) return;
    PyObject *exc_type, *exc_value, *exc_tb;
    PyErr_Fetch(&exc_type, &exc_value, &exc_tb); /* keep a pending exception across the drain */
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyList_GET_ITEM(in->log_queue, i);
        PyObject *status = PyObject_GetAttrString(item, "status");
        PyObject *category = PyObject_GetAttrString(item, "category");
        PyObject *msg = PyObject_GetAttrString(item, "msg");
        long s = status ? PyLong_AsLong(status) : (long)fmi2OK;
        if (s < fmi2OK || s > fmi2Pending) s = fmi2OK;
        const char *cat = category && PyUnicode_Check(category) ? PyUnicode_AsUTF8(category) : NULL;
        PyObject *msg_str = msg ? PyObject_Str(msg) : NULL;
        const char *text = msg_str ? PyUnicode_AsUTF8(msg_str) : NULL;
        PyErr_Clear();
        emit(in, (fmi2Status)s, cat ? cat : "logAll", text ? text : "(unprintable message)");
        Py_XDECREF(status);
        Py_XDECREF(category);
        Py_XDECREF(msg);
        Py_XDECREF(msg_str);
    }
    PyList_SetSlice(in->log_queue, 0, n, NULL);
    PyErr_Clear();
    PyErr_Restore(exc_type, exc_value, exc_tb);
}

/* ----- the slave class ------------------------------------------------------------------ */
/* load(name, path, cls): the class cls of the slave script at path, executed once per process as
 * the module name. One lock per module name, shared by every library copy in the process (kept
 * in the module _acrobike_fmu_locks), so a thread that arrives while another executes the script
 * waits for it instead of taking the half-loaded module. A script loaded before from another
 * unzipped copy of the FMU is told the new resources folder (_use_resources), so that its lazy
 * imports still find their files once the first copy is deleted. */
static const char BOOTSTRAP[] =
    "def load(name, path, cls):\n"
    "    import importlib.util, os, sys, threading, types\n"
    "    registry = sys.modules.get('_acrobike_fmu_locks')\n"
    "    if registry is None:\n"
    "        registry = sys.modules.setdefault('_acrobike_fmu_locks', types.ModuleType('_acrobike_fmu_locks'))\n"
    "    lock = registry.__dict__.setdefault(name, threading.RLock())\n"
    "    with lock:\n"
    "        mod = sys.modules.get(name)\n"
    "        if mod is None:\n"
    "            spec = importlib.util.spec_from_file_location(name, path)\n"
    "            mod = importlib.util.module_from_spec(spec)\n"
    "            sys.modules[name] = mod\n"
    "            try:\n"
    "                spec.loader.exec_module(mod)\n"
    "            except BaseException:\n"
    "                del sys.modules[name]\n"
    "                raise\n"
    "        else:\n"
    "            use = getattr(mod, '_use_resources', None)\n"
    "            if use is not None:\n"
    "                use(os.path.dirname(path))\n"
    "    return getattr(mod, cls)\n";

static int find_model_identifier(void) {
    pthread_mutex_lock(&g_identifier_lock);
    int rc = 0;
    if (!g_model_identifier[0]) {
        Dl_info info;
        rc = -1;
        if (dladdr((void *)&find_model_identifier, &info) && info.dli_fname != NULL) {
            const char *base = strrchr(info.dli_fname, '/');
            base = base ? base + 1 : info.dli_fname;
            size_t len = strlen(base);
            if (len > 3 && strcmp(base + len - 3, ".so") == 0) len -= 3;
            if (len > 0 && len < sizeof g_model_identifier) {
                memcpy(g_model_identifier, base, len);
                g_model_identifier[len] = '\0';
                rc = 0;
            }
        }
    }
    pthread_mutex_unlock(&g_identifier_lock);
    return rc;
}

static char *read_first_line(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) return NULL;
    char buf[512];
    char *line = fgets(buf, sizeof buf, f);
    fclose(f);
    if (!line) return NULL;
    size_t n = strcspn(buf, "\r\n \t");
    buf[n] = '\0';
    return n ? strdup(buf) : NULL;
}

/* The slave class (GIL held, a new reference); NULL with a Python exception or a logged message.
 * The bootstrap runs on every instantiation: the script itself is executed once per process. */
static PyObject *slave_class(Instance *in) {
    char path[4096];
    snprintf(path, sizeof path, "%s/slavemodule.txt", in->resources);
    char *module = read_first_line(path);
    if (module == NULL) {
        logf_(in, fmi2Error, "fmi2Instantiate: cannot read %s", path);
        return NULL;
    }
    snprintf(path, sizeof path, "%s/%s.py", in->resources, module);
    PyObject *globals = PyDict_New();
    PyObject *result = NULL;
    if (globals && PyDict_SetItemString(globals, "__builtins__", PyEval_GetBuiltins()) == 0) {
        PyObject *r = PyRun_String(BOOTSTRAP, Py_file_input, globals, globals);
        Py_XDECREF(r);
        PyObject *load = r ? PyDict_GetItemString(globals, "load") : NULL; /* borrowed */
        if (load) result = PyObject_CallFunction(load, "sss", module, path, g_model_identifier);
    }
    Py_XDECREF(globals);
    free(module);
    return result;
}

/* A new slave instance and its log queue (GIL held); 0 on success. */
static int create_slave(Instance *in) {
    PyObject *cls = slave_class(in);
    if (cls == NULL) return -1;
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O,s:s}", "instance_name", in->name, "resources", in->resources,
                                     "visible", in->visible ? Py_True : Py_False, "guid", in->guid);
    PyObject *slave = args && kwargs ? PyObject_Call(cls, args, kwargs) : NULL;
    Py_DECREF(cls);
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (slave == NULL) return -1;
    PyObject *queue = PyObject_CallMethod(slave, "_get_log_queue", NULL);
    if (queue == NULL || !PyList_Check(queue)) {
        Py_XDECREF(queue);
        Py_DECREF(slave);
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "_get_log_queue() must return a list");
        return -1;
    }
    PyObject *methods[N_METHODS];
    for (int i = 0; i < N_METHODS; i++) {
        methods[i] = PyObject_GetAttrString(slave, METHOD_NAMES[i]);
        if (methods[i] == NULL) {
            for (int j = 0; j < i; j++) Py_DECREF(methods[j]);
            Py_DECREF(queue);
            Py_DECREF(slave);
            return -1;
        }
    }
    in->slave = slave;
    in->log_queue = queue;
    memcpy(in->methods, methods, sizeof methods);
    return 0;
}

static void release_slave(Instance *in) {
    for (int i = 0; i < N_METHODS; i++) Py_CLEAR(in->methods[i]);
    Py_CLEAR(in->slave);
    Py_CLEAR(in->log_queue);
    Py_CLEAR(in->strings);
}

/* ----- instance checks ---------------------------------------------------------------- */
static Instance *instance(fmi2Component c) {
    Instance *in = (Instance *)c;
    return in != NULL && in->magic == INSTANCE_MAGIC ? in : NULL;
}

/* ----- the FMI 2.0 state machine: the states each call is allowed in ------------------------
 * One bit mask per call, as the Reference-FMUs' fmi2Functions.c has them (MASK_fmi2GetReal ...),
 * for the co-simulation states an instance can be in here: stepFailed and stepCanceled are never
 * entered (a discarded doStep leaves the instance in step mode, so the host may retry with another
 * step), stepInProgress neither (doStep is synchronous), and fmi2Error's state is not tracked. */
#define IN(p) (1u << (p))
#define P_I IN(PHASE_INSTANTIATED)
#define P_INIT IN(PHASE_INITIALIZATION)
#define P_STEP IN(PHASE_STEP)
#define P_TERM IN(PHASE_TERMINATED)
#define P_ANY (P_I | P_INIT | P_STEP | P_TERM)

typedef enum {
    F_FreeInstance, F_SetDebugLogging, F_SetupExperiment, F_EnterInitializationMode, F_ExitInitializationMode,
    F_Terminate, F_Reset, F_GetReal, F_GetInteger, F_GetBoolean, F_GetString, F_SetReal, F_SetInteger,
    F_SetBoolean, F_SetString, F_GetFMUstate, F_SetFMUstate, F_FreeFMUstate, F_SerializedFMUstateSize,
    F_SerializeFMUstate, F_DeSerializeFMUstate, F_GetDirectionalDerivative, F_SetRealInputDerivatives,
    F_GetRealOutputDerivatives, F_DoStep, F_CancelStep, F_GetStatus, F_GetRealStatus, F_GetIntegerStatus,
    F_GetBooleanStatus, F_GetStringStatus, N_CALLS
} Call;

static const struct {
    const char *name;
    unsigned phases;
} CALLS[N_CALLS] = {
    [F_FreeInstance] = {"fmi2FreeInstance", P_ANY},
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", P_ANY},
    [F_SetupExperiment] = {"fmi2SetupExperiment", P_I},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", P_I},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", P_INIT},
    [F_Terminate] = {"fmi2Terminate", P_STEP},
    [F_Reset] = {"fmi2Reset", P_ANY},
    [F_GetReal] = {"fmi2GetReal", P_INIT | P_STEP | P_TERM},
    [F_GetInteger] = {"fmi2GetInteger", P_INIT | P_STEP | P_TERM},
    [F_GetBoolean] = {"fmi2GetBoolean", P_INIT | P_STEP | P_TERM},
    [F_GetString] = {"fmi2GetString", P_INIT | P_STEP | P_TERM},
    [F_SetReal] = {"fmi2SetReal", P_I | P_INIT | P_STEP},
    [F_SetInteger] = {"fmi2SetInteger", P_I | P_INIT | P_STEP},
    [F_SetBoolean] = {"fmi2SetBoolean", P_I | P_INIT | P_STEP},
    [F_SetString] = {"fmi2SetString", P_I | P_INIT | P_STEP},
    [F_GetFMUstate] = {"fmi2GetFMUstate", P_ANY},
    [F_SetFMUstate] = {"fmi2SetFMUstate", P_ANY},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", P_ANY},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", P_ANY},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", P_ANY},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", P_ANY},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", P_INIT | P_STEP | P_TERM},
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", P_I | P_INIT | P_STEP},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", P_STEP | P_TERM},
    [F_DoStep] = {"fmi2DoStep", P_STEP},
    [F_CancelStep] = {"fmi2CancelStep", 0}, /* stepInProgress only: never here */
    [F_GetStatus] = {"fmi2GetStatus", P_STEP | P_TERM},
    [F_GetRealStatus] = {"fmi2GetRealStatus", P_STEP | P_TERM},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", P_STEP | P_TERM},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", P_STEP | P_TERM},
    [F_GetStringStatus] = {"fmi2GetStringStatus", P_STEP | P_TERM},
};

/* The instance of c if it is one and the call is allowed in its state; else NULL, the reason logged. */
static Instance *begin(fmi2Component c, Call f) {
    Instance *in = instance(c);
    if (in == NULL || (CALLS[f].phases & IN(in->phase))) return in;
    logf_(in, fmi2Error, "%s is not allowed in %s (FMI 2.0 state machine)", CALLS[f].name, PHASE_NAMES[in->phase]);
    return NULL;
}

/* Enter Python for an instance: GIL taken; 0 if Python is gone (nothing may be done). */
static int enter(Instance *in, const char *function, PyGILState_STATE *gil) {
    if (!python_alive()) {
        logf_(in, fmi2Error, "%s: the host's Python interpreter is shutting down", function);
        return 0;
    }
    *gil = PyGILState_Ensure();
    return 1;
}

/* Call a bound method with nargs arguments (GIL held); a new reference, or NULL with the error logged. */
static PyObject *call_bound(Instance *in, const char *function, PyObject *m, PyObject *const *args, size_t nargs) {
    PyObject *r = PyObject_Vectorcall(m, args, nargs, NULL);
    if (r == NULL) python_error(in, function);
    else drain_log(in);
    return r;
}

/* Call slave.method(*args) (GIL held); returns a new reference or NULL with the error logged. */
static PyObject *call(Instance *in, const char *function, const char *method, PyObject *args) {
    PyObject *m = PyObject_GetAttrString(in->slave, method);
    PyObject *r = m ? PyObject_CallObject(m, args) : NULL;
    Py_XDECREF(m);
    if (r == NULL) python_error(in, function);
    else drain_log(in);
    return r;
}

/* A call without a result: the status of slave.method(*args). */
static fmi2Status call_status(Instance *in, const char *function, const char *method, PyObject *args) {
    PyObject *r = call(in, function, method, args);
    if (r == NULL) return fmi2Error;
    Py_DECREF(r);
    return fmi2OK;
}

/* ----- inquiry ---------------------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* ----- creation and destruction ------------------------------------------------------- */
static char *resources_path(const char *uri) {
    /* file:///a/b, file://localhost/a/b, file:/a/b -> /a/b, with %XX decoded */
    const char *p = uri;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file:/", 6) == 0) p += 5;
    char *out = malloc(strlen(p) + 1), *q = out;
    if (!out) return NULL;
    while (*p) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            char *end;
            long v = strtol(hex, &end, 16);
            if (*end == '\0') {
                *q++ = (char)v;
                p += 3;
                continue;
            }
        }
        *q++ = *p++;
    }
    *q = '\0';
    size_t n = strlen(out);
    while (n > 1 && out[n - 1] == '/') out[--n] = '\0';
    return out;
}

static void free_instance_memory(Instance *in) {
    in->magic = 0;
    for (size_t i = 0; i < in->n_categories; i++) free(in->categories[i]);
    free(in->categories);
    free(in->name);
    free(in->guid);
    free(in->resources);
    free(in);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->magic = INSTANCE_MAGIC;
    in->name = strdup(instanceName ? instanceName : "");
    in->guid = strdup(fmuGUID ? fmuGUID : "");
    in->logger = functions ? functions->logger : NULL;
    in->env = functions ? functions->componentEnvironment : NULL;
    in->logging_on = loggingOn ? 1 : 0;
    in->visible = visible ? 1 : 0;
    in->phase = PHASE_INSTANTIATED;
    if (!in->name || !in->guid) goto fail;
    if (fmuType != fmi2CoSimulation) {
        logf_(in, fmi2Error, "fmi2Instantiate: this FMU supports co-simulation only");
        goto fail;
    }
    if (fmuResourceLocation == NULL || strncmp(fmuResourceLocation, "file:", 5) != 0) {
        logf_(in, fmi2Error, "fmi2Instantiate: fmuResourceLocation must be a file: URI, got %s",
              fmuResourceLocation ? fmuResourceLocation : "NULL");
        goto fail;
    }
    if (fmuGUID == NULL || fmuGUID[0] == '\0') {
        logf_(in, fmi2Error, "fmi2Instantiate: fmuGUID is %s; pass the guid of modelDescription.xml",
              fmuGUID ? "empty" : "NULL");
        goto fail;
    }
    in->resources = resources_path(fmuResourceLocation);
    if (!in->resources) goto fail;
    struct stat st;
    errno = 0;
    if (stat(in->resources, &st) != 0 || !S_ISDIR(st.st_mode)) {
        logf_(in, fmi2Error, "fmi2Instantiate: fmuResourceLocation %s is not a folder (%s)", fmuResourceLocation,
              errno ? strerror(errno) : "not a directory");
        goto fail;
    }
    if (find_model_identifier() != 0) {
        logf_(in, fmi2Error, "fmi2Instantiate: cannot tell this library's model identifier");
        goto fail;
    }
    if (ensure_python() != 0) {
        logf_(in, fmi2Error, "fmi2Instantiate: no usable Python interpreter");
        goto fail;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    int ok = create_slave(in) == 0;
    if (!ok && PyErr_Occurred()) python_error(in, "fmi2Instantiate");
    PyGILState_Release(gil);
    if (ok) return in;
fail:
    free_instance_memory(in);
    return NULL;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = begin(c, F_FreeInstance);
    if (!in) return;
    if (python_alive()) {
        PyGILState_STATE gil = PyGILState_Ensure();
        release_slave(in);
        PyGILState_Release(gil);
    } /* else the interpreter is gone or going: its objects are left to it */
    free_instance_memory(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *in = begin(c, F_SetDebugLogging);
    if (!in) return fmi2Error;
    for (size_t i = 0; i < in->n_categories; i++) free(in->categories[i]);
    free(in->categories);
    in->categories = NULL;
    in->n_categories = 0;
    in->logging_on = loggingOn ? 1 : 0;
    if (nCategories > 0 && categories != NULL) {
        in->categories = calloc(nCategories, sizeof(char *));
        if (!in->categories) return fmi2Error;
        for (size_t i = 0; i < nCategories; i++)
            if (categories[i]) in->categories[in->n_categories++] = strdup(categories[i]);
    }
    return fmi2OK;
}

/* ----- initialisation, termination, reset ------------------------------------------- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *in = begin(c, F_SetupExperiment);
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logf_(in, fmi2Error, "fmi2SetupExperiment: stopTime %.17g is before startTime %.17g", stopTime, startTime);
        return fmi2Error;
    }
    if (!enter(in, "fmi2SetupExperiment", &gil)) return fmi2Error;
    PyObject *args = Py_BuildValue("(dNN)", startTime,
                                   stopTimeDefined ? PyFloat_FromDouble(stopTime) : Py_NewRef(Py_None),
                                   toleranceDefined ? PyFloat_FromDouble(tolerance) : Py_NewRef(Py_None));
    fmi2Status s = args ? call_status(in, "fmi2SetupExperiment", "setup_experiment", args)
                        : python_error(in, "fmi2SetupExperiment");
    Py_XDECREF(args);
    PyGILState_Release(gil);
    if (s == fmi2OK) {
        in->stop_time_defined = stopTimeDefined ? 1 : 0;
        in->stop_time = stopTime;
    }
    return s;
}

static fmi2Status transition(fmi2Component c, Call f, const char *method, Phase to) {
    Instance *in = begin(c, f);
    const char *function = CALLS[f].name;
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (!enter(in, function, &gil)) return fmi2Error;
    fmi2Status s = call_status(in, function, method, NULL);
    PyGILState_Release(gil);
    if (s == fmi2OK) in->phase = to;
    return s;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return transition(c, F_EnterInitializationMode, "enter_initialization_mode", PHASE_INITIALIZATION);
}

/* On failure the instance stays in initialisation mode: the host may correct the parameters. */
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return transition(c, F_ExitInitializationMode, "exit_initialization_mode", PHASE_STEP);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *in = instance(c);
    if (in && !python_alive()) { /* a host ending its instances at exit: nothing to do in Python */
        in->phase = PHASE_TERMINATED;
        return fmi2OK;
    }
    return transition(c, F_Terminate, "terminate", PHASE_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = begin(c, F_Reset);
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (!enter(in, "fmi2Reset", &gil)) return fmi2Error;
    Instance old = *in;
    fmi2Status s = fmi2OK;
    if (create_slave(in) != 0) {
        *in = old; /* keep the old slave: the instance stays as it was */
        s = PyErr_Occurred() ? python_error(in, "fmi2Reset") : fmi2Error;
    } else {
        release_slave(&old); /* also the old strings, which in-> shares */
        in->strings = NULL;
        in->phase = PHASE_INSTANTIATED;
        in->stop_time_defined = 0;
    }
    PyGILState_Release(gil);
    return s;
}

/* ----- variables ---------------------------------------------------------------------- */
static PyObject *vr_tuple(const fmi2ValueReference vr[], size_t nvr) {
    PyObject *t = PyTuple_New((Py_ssize_t)nvr);
    if (!t) return NULL;
    for (size_t i = 0; i < nvr; i++) {
        PyObject *v = PyLong_FromUnsignedLong(vr[i]);
        if (!v) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, (Py_ssize_t)i, v);
    }
    return t;
}

typedef enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING } Kind;

/* getX: slave.get_x(vrs) must return a sequence of nvr values. */
/* What every get and set checks after the state. 1: go on, with the GIL taken; 0: return *status. */
static int begin_values(Instance *in, const char *function, const fmi2ValueReference vr[], size_t nvr,
                        const void *values, PyGILState_STATE *gil, fmi2Status *status) {
    *status = fmi2Error;
    if (!in) return 0;
    if (nvr == 0) {
        *status = fmi2OK;
        return 0;
    }
    if (vr == NULL || values == NULL) {
        logf_(in, fmi2Error, "%s: NULL value reference or value array", function);
        return 0;
    }
    return enter(in, function, gil);
}

/* An Integer value into *out: 0 if it does not fit in fmi2Integer (the reason logged; GIL held). */
static int to_integer(Instance *in, const char *function, fmi2ValueReference vr, PyObject *v, fmi2Integer *out) {
    int overflow = 0;
    long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
    if (x == -1 && PyErr_Occurred()) return 0;
    if (overflow == 0 && x >= INT_MIN && x <= INT_MAX) {
        *out = (fmi2Integer)x;
        return 1;
    }
    PyObject *text = PyObject_Str(v);
    const char *t = text ? PyUnicode_AsUTF8(text) : NULL;
    logf_(in, fmi2Error, "%s: value reference %u = %s does not fit in fmi2Integer (%d..%d)", function, vr,
          t ? t : "?", INT_MIN, INT_MAX);
    Py_XDECREF(text);
    PyErr_Clear();
    return 0;
}

static fmi2Status get_values(fmi2Component c, Call f, int method, Kind kind, const fmi2ValueReference vr[],
                             size_t nvr, void *out) {
    Instance *in = begin(c, f);
    const char *function = CALLS[f].name;
    PyGILState_STATE gil;
    fmi2Status s;
    if (!begin_values(in, function, vr, nvr, out, &gil, &s)) return s;
    s = fmi2OK;
    PyObject *vrs = vr_tuple(vr, nvr);
    PyObject *r = vrs ? call_bound(in, function, in->methods[method], &vrs, 1) : NULL;
    if (!vrs) s = python_error(in, function);
    else if (!r) s = fmi2Error;
    PyObject *seq = r ? PySequence_Fast(r, "values must be a sequence") : NULL;
    if (r && !seq) s = python_error(in, function);
    if (seq && PySequence_Fast_GET_SIZE(seq) != (Py_ssize_t)nvr) {
        logf_(in, fmi2Error, "%s: the slave returned %zd values for %zu references", function,
              PySequence_Fast_GET_SIZE(seq), nvr);
        s = fmi2Error;
    } else if (seq) {
        PyObject **items = PySequence_Fast_ITEMS(seq);
        PyObject *strings = NULL;
        if (kind == T_STRING) strings = PyList_New(0);
        for (size_t i = 0; i < nvr && s == fmi2OK; i++) {
            PyObject *v = items[i];
            switch (kind) {
            case T_REAL:
                ((fmi2Real *)out)[i] = PyFloat_AsDouble(v);
                break;
            case T_INTEGER:
                if (!to_integer(in, function, vr[i], v, &((fmi2Integer *)out)[i]) && !PyErr_Occurred())
                    s = fmi2Error;
                break;
            case T_BOOLEAN: {
                int b = PyObject_IsTrue(v);
                ((fmi2Boolean *)out)[i] = b > 0 ? fmi2True : fmi2False;
                break;
            }
            case T_STRING: {
                PyObject *bytes = strings ? PyUnicode_AsUTF8String(v) : NULL;
                if (bytes && PyList_Append(strings, bytes) == 0)
                    ((fmi2String *)out)[i] = PyBytes_AS_STRING(bytes);
                Py_XDECREF(bytes);
                break;
            }
            }
            if (PyErr_Occurred()) s = python_error(in, function);
        }
        if (kind == T_STRING) {
            if (s == fmi2OK) Py_XSETREF(in->strings, strings);
            else Py_XDECREF(strings);
        }
    }
    Py_XDECREF(seq);
    Py_XDECREF(r);
    Py_XDECREF(vrs);
    PyGILState_Release(gil);
    return s;
}

static fmi2Status set_values(fmi2Component c, Call f, int method, Kind kind, const fmi2ValueReference vr[],
                             size_t nvr, const void *values) {
    Instance *in = begin(c, f);
    const char *function = CALLS[f].name;
    PyGILState_STATE gil;
    fmi2Status s;
    if (!begin_values(in, function, vr, nvr, values, &gil, &s)) return s;
    s = fmi2OK;
    PyObject *vrs = vr_tuple(vr, nvr);
    PyObject *vals = PyTuple_New((Py_ssize_t)nvr);
    for (size_t i = 0; vals && i < nvr; i++) {
        PyObject *v = NULL;
        switch (kind) {
        case T_REAL: v = PyFloat_FromDouble(((const fmi2Real *)values)[i]); break;
        case T_INTEGER: v = PyLong_FromLong(((const fmi2Integer *)values)[i]); break;
        case T_BOOLEAN: v = PyBool_FromLong(((const fmi2Boolean *)values)[i] != fmi2False); break;
        case T_STRING: {
            const char *text = ((const fmi2String *)values)[i];
            v = PyUnicode_DecodeUTF8(text ? text : "", (Py_ssize_t)strlen(text ? text : ""), "replace");
            break;
        }
        }
        if (!v) {
            Py_CLEAR(vals);
            break;
        }
        PyTuple_SET_ITEM(vals, (Py_ssize_t)i, v);
    }
    if (!vrs || !vals) {
        s = python_error(in, function);
    } else {
        PyObject *args[2] = {vrs, vals};
        PyObject *r = call_bound(in, function, in->methods[method], args, 2);
        s = r ? fmi2OK : fmi2Error;
        Py_XDECREF(r);
    }
    Py_XDECREF(vals);
    Py_XDECREF(vrs);
    PyGILState_Release(gil);
    return s;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, F_GetReal, M_GET_REAL, T_REAL, vr, nvr, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, F_GetInteger, M_GET_INTEGER, T_INTEGER, vr, nvr, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, F_GetBoolean, M_GET_BOOLEAN, T_BOOLEAN, vr, nvr, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values(c, F_GetString, M_GET_STRING, T_STRING, vr, nvr, (void *)value);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, F_SetReal, M_SET_REAL, T_REAL, vr, nvr, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, F_SetInteger, M_SET_INTEGER, T_INTEGER, vr, nvr, value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, F_SetBoolean, M_SET_BOOLEAN, T_BOOLEAN, vr, nvr, value);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return set_values(c, F_SetString, M_SET_STRING, T_STRING, vr, nvr, value);
}

/* ----- FMU state: bytes from slave._fmu_state_to_bytes(slave._get_fmu_state()) ----------- */
static State *state_of(Instance *in, const char *function, fmi2FMUstate s) {
    State *st = (State *)s;
    if (st == NULL || st->self != st || st->magic != STATE_MAGIC) {
        logf_(in, fmi2Error, "%s: not an FMU state of this library", function);
        return NULL;
    }
    return st;
}

static void discard_state(State *st) {
    st->magic = 0;
    st->self = NULL;
    free(st);
}

static State *new_state(const char *data, size_t size) {
    State *st = malloc(sizeof(State) + size);
    if (!st) return NULL;
    st->self = st;
    st->magic = STATE_MAGIC;
    st->size = size;
    memcpy(st->data, data, size);
    return st;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *in = begin(c, F_GetFMUstate);
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (FMUstate == NULL) {
        logf_(in, fmi2Error, "fmi2GetFMUstate: NULL state pointer");
        return fmi2Error;
    }
    if (*FMUstate != NULL && !state_of(in, "fmi2GetFMUstate", *FMUstate)) return fmi2Error;
    if (!enter(in, "fmi2GetFMUstate", &gil)) return fmi2Error;
    fmi2Status s = fmi2Error;
    PyObject *state = call(in, "fmi2GetFMUstate", "_get_fmu_state", NULL);
    PyObject *args = state ? PyTuple_Pack(1, state) : NULL;
    PyObject *bytes = args ? call(in, "fmi2GetFMUstate", "_fmu_state_to_bytes", args) : NULL;
    if (bytes && !PyBytes_Check(bytes)) {
        logf_(in, fmi2Error, "fmi2GetFMUstate: _fmu_state_to_bytes must return bytes");
    } else if (bytes) {
        State *st = new_state(PyBytes_AS_STRING(bytes), (size_t)PyBytes_GET_SIZE(bytes));
        if (st) {
            if (*FMUstate) discard_state((State *)*FMUstate);
            *FMUstate = st;
            s = fmi2OK;
        }
    }
    Py_XDECREF(bytes);
    Py_XDECREF(args);
    Py_XDECREF(state);
    PyGILState_Release(gil);
    return s;
}

/* The FMI state the slave is in after a restored FMU state (slave._phase; GIL held). */
static fmi2Status read_phase(Instance *in, const char *function) {
    static const char *names[] = {"instantiated", "initialization", "step", "terminated"};
    PyObject *phase = PyObject_GetAttrString(in->slave, "_phase");
    const char *text = phase && PyUnicode_Check(phase) ? PyUnicode_AsUTF8(phase) : NULL;
    fmi2Status s = fmi2Error;
    for (int p = PHASE_INSTANTIATED; text && p <= PHASE_TERMINATED; p++)
        if (strcmp(text, names[p]) == 0) {
            in->phase = (Phase)p;
            s = fmi2OK;
        }
    Py_XDECREF(phase);
    if (PyErr_Occurred()) return python_error(in, function);
    if (s != fmi2OK) logf_(in, fmi2Error, "%s: the slave is in no known phase", function);
    return s;
}

/* slave._set_fmu_state(slave._fmu_state_from_bytes(data)); the slave checks the bytes. The
 * instance is then in the FMI state the FMU state was taken in (as in the Reference-FMUs). */
static fmi2Status restore(Instance *in, const char *function, const char *data, size_t size, int apply) {
    PyGILState_STATE gil;
    if (!enter(in, function, &gil)) return fmi2Error;
    fmi2Status s = fmi2Error;
    PyObject *bytes = PyBytes_FromStringAndSize(data, (Py_ssize_t)size);
    PyObject *args = bytes ? PyTuple_Pack(1, bytes) : NULL;
    PyObject *state = args ? call(in, function, "_fmu_state_from_bytes", args) : NULL;
    if (state && apply) {
        PyObject *args2 = PyTuple_Pack(1, state);
        s = args2 ? call_status(in, function, "_set_fmu_state", args2) : python_error(in, function);
        Py_XDECREF(args2);
        if (s == fmi2OK) s = read_phase(in, function);
    } else if (state) {
        s = fmi2OK;
    }
    if (!args && PyErr_Occurred()) python_error(in, function);
    Py_XDECREF(state);
    Py_XDECREF(args);
    Py_XDECREF(bytes);
    PyGILState_Release(gil);
    return s;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *in = begin(c, F_SetFMUstate);
    if (!in) return fmi2Error;
    State *st = state_of(in, "fmi2SetFMUstate", FMUstate);
    if (!st) return fmi2Error;
    return restore(in, "fmi2SetFMUstate", st->data, st->size, 1);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *in = begin(c, F_FreeFMUstate);
    if (!in) return fmi2Error;
    if (FMUstate == NULL) return fmi2OK;
    if (*(void *const *)FMUstate == (void *)FMUstate && ((State *)FMUstate)->magic == STATE_MAGIC) {
        /* the state itself instead of its address (fmusim 0.0.39 does this): free it, and say so
         * in a warning to the logger; fmi2OK, since the call did what the host meant */
        discard_state((State *)FMUstate);
        logf_(in, fmi2Warning, "fmi2FreeFMUstate: got an FMU state instead of the address of one; freed it");
        return fmi2OK;
    }
    if (*FMUstate == NULL) return fmi2OK;
    State *st = state_of(in, "fmi2FreeFMUstate", *FMUstate);
    if (!st) return fmi2Error;
    discard_state(st);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *in = begin(c, F_SerializedFMUstateSize);
    if (!in) return fmi2Error;
    State *st = state_of(in, "fmi2SerializedFMUstateSize", FMUstate);
    if (!st) return fmi2Error;
    if (size == NULL) {
        logf_(in, fmi2Error, "fmi2SerializedFMUstateSize: NULL size pointer");
        return fmi2Error;
    }
    *size = st->size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *in = begin(c, F_SerializeFMUstate);
    if (!in) return fmi2Error;
    State *st = state_of(in, "fmi2SerializeFMUstate", FMUstate);
    if (!st) return fmi2Error;
    if (serializedState == NULL || size < st->size) {
        logf_(in, fmi2Error, "fmi2SerializeFMUstate: buffer of %zu bytes for a state of %zu bytes", size, st->size);
        return fmi2Error;
    }
    memcpy(serializedState, st->data, st->size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    Instance *in = begin(c, F_DeSerializeFMUstate);
    if (!in) return fmi2Error;
    if (FMUstate == NULL || (serializedState == NULL && size > 0)) {
        logf_(in, fmi2Error, "fmi2DeSerializeFMUstate: NULL pointer");
        return fmi2Error;
    }
    if (restore(in, "fmi2DeSerializeFMUstate", serializedState, size, 0) != fmi2OK) return fmi2Error;
    State *st = new_state(serializedState, size);
    if (!st) return fmi2Error;
    *FMUstate = st;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    Instance *in = begin(c, F_GetDirectionalDerivative);
    if (in) logf_(in, fmi2Error, "fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative=false)");
    return fmi2Error;
}

/* ----- co-simulation ---------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *in = begin(c, F_SetRealInputDerivatives);
    if (in) logf_(in, fmi2Error, "fmi2SetRealInputDerivatives is not supported (canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Instance *in = begin(c, F_GetRealOutputDerivatives);
    if (in) logf_(in, fmi2Error, "fmi2GetRealOutputDerivatives is not supported (maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *in = begin(c, F_DoStep);
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (in->stop_time_defined) {
        double end = currentCommunicationPoint + communicationStepSize;
        double tol = fmax(TIME_TOL, 64 * DBL_EPSILON * fabs(in->stop_time));
        if (!(end <= in->stop_time + tol)) {
            logf_(in, fmi2Error, "fmi2DoStep: the step from t = %.17g s by %.17g s ends past the stop time %.17g s "
                  "of fmi2SetupExperiment", currentCommunicationPoint, communicationStepSize, in->stop_time);
            return fmi2Error;
        }
    }
    if (!enter(in, "fmi2DoStep", &gil)) return fmi2Error;
    PyObject *args[2] = {PyFloat_FromDouble(currentCommunicationPoint), PyFloat_FromDouble(communicationStepSize)};
    PyObject *r = args[0] && args[1] ? call_bound(in, "fmi2DoStep", in->methods[M_DO_STEP], args, 2) : NULL;
    fmi2Status s = fmi2Error;
    if (!args[0] || !args[1]) python_error(in, "fmi2DoStep");
    if (r) {
        int ok = PyObject_IsTrue(r);
        s = ok > 0 ? fmi2OK : ok == 0 ? fmi2Discard : python_error(in, "fmi2DoStep");
    }
    Py_XDECREF(r);
    Py_XDECREF(args[0]);
    Py_XDECREF(args[1]);
    PyGILState_Release(gil);
    return s;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)begin(c, F_CancelStep); /* allowed in no state here: doStep never runs asynchronously */
    return fmi2Error;
}

/* The status inquiries, as the Reference-FMUs answer them: fmi2LastSuccessfulTime (the time the
 * FMU has reached) and fmi2Terminated (true once fmi2Terminate was called) have values; every
 * other kind concerns an asynchronous doStep (fmi2Pending), which never happens here, and gives
 * fmi2Discard with the reason logged. */
static const char *STATUS_KIND_NAMES[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime",
                                          "fmi2Terminated"};

static fmi2Status no_status(Instance *in, const char *function, fmi2StatusKind s) {
    if (s >= fmi2DoStepStatus && s <= fmi2Terminated)
        logf_(in, fmi2Discard, "%s(%s): no such status here (fmi2DoStep never returns fmi2Pending)", function,
              STATUS_KIND_NAMES[s]);
    else
        logf_(in, fmi2Discard, "%s: unknown status kind %d", function, (int)s);
    return fmi2Discard;
}

static Instance *status_instance(fmi2Component c, Call f, const void *value) {
    Instance *in = begin(c, f);
    const char *function = CALLS[f].name;
    if (in && value == NULL) {
        logf_(in, fmi2Error, "%s: NULL value pointer", function);
        return NULL;
    }
    return in;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Instance *in = status_instance(c, F_GetStatus, value);
    return in ? no_status(in, "fmi2GetStatus", s) : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *in = status_instance(c, F_GetRealStatus, value);
    PyGILState_STATE gil;
    if (!in) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return no_status(in, "fmi2GetRealStatus", s);
    if (!enter(in, "fmi2GetRealStatus", &gil)) return fmi2Error;
    PyObject *t = PyObject_GetAttrString(in->slave, "_time");
    double time = t ? PyFloat_AsDouble(t) : -1.0;
    Py_XDECREF(t);
    fmi2Status st = fmi2OK;
    if (PyErr_Occurred()) st = python_error(in, "fmi2GetRealStatus");
    else *value = time;
    PyGILState_Release(gil);
    return st;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    Instance *in = status_instance(c, F_GetIntegerStatus, value);
    return in ? no_status(in, "fmi2GetIntegerStatus", s) : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *in = status_instance(c, F_GetBooleanStatus, value);
    if (!in) return fmi2Error;
    if (s != fmi2Terminated) return no_status(in, "fmi2GetBooleanStatus", s);
    *value = in->phase == PHASE_TERMINATED ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    Instance *in = status_instance(c, F_GetStringStatus, value);
    return in ? no_status(in, "fmi2GetStringStatus", s) : fmi2Error;
}
