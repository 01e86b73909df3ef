/* An FMI 2.0 co-simulation FMU written by hand in C, as a tool other than acrobike would deliver a controller:
   full-state feedback tau_ref = -(K_1 theta_b + K_2 theta_p + K_3 omega_b + K_4 omega_p), computed at each
   fmi2DoStep from the inputs set before it and held over the step (0 before the first step: no direct
   feedthrough, as the Supervisor's). No Python, only the standard FMI 2.0 headers.

   The gains' start values are compiled in: -DLQR_K_1=... to -DLQR_K_4=... (0 by default); they are tunable
   parameters, so a host can also set them. Every value of an instance is in its struct: instances share nothing.

   Value references (modelDescription.xml): Real 0-3 theta_b, theta_p, omega_b, omega_p (inputs), 4 tau_ref
   (output), 5-8 K_1..K_4 (parameters); Integer 0 mode (output, always 1). */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef LQR_K_1
#define LQR_K_1 0.0
#endif
#ifndef LQR_K_2
#define LQR_K_2 0.0
#endif
#ifndef LQR_K_3
#define LQR_K_3 0.0
#endif
#ifndef LQR_K_4
#define LQR_K_4 0.0
#endif

#define GUID "{5b0c2f1e-8a43-4d6e-9c1a-7f3e2d9b6a10}"

enum { VR_THETA_B, VR_THETA_P, VR_OMEGA_B, VR_OMEGA_P, VR_TAU_REF, VR_K_1, VR_K_2, VR_K_3, VR_K_4, N_REALS };
enum { VR_MODE, N_INTEGERS };

typedef enum { INSTANTIATED, INITIALIZATION_MODE, STEP_COMPLETE, TERMINATED, FAILED } State;

typedef struct {
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    fmi2Boolean logging_on;
    State state;
    fmi2Real time;
    fmi2Real r[N_REALS];
    fmi2Integer mode;
} Instance;

static void set_defaults(Instance *inst) {
    memset(inst->r, 0, sizeof inst->r);
    inst->r[VR_K_1] = LQR_K_1;
    inst->r[VR_K_2] = LQR_K_2;
    inst->r[VR_K_3] = LQR_K_3;
    inst->r[VR_K_4] = LQR_K_4;
    inst->mode = 1;
    inst->time = 0.0;
    inst->state = INSTANTIATED;
}

/* The message formatted here, every '%' doubled, so that a host's logger that formats it prints it unchanged. */
static void log_message(const Instance *inst, fmi2Status status, const char *category, const char *format, ...) {
    char text[512], escaped[1024];
    size_t i, j = 0;
    va_list args;
    if (inst == NULL || inst->logger == NULL || (status == fmi2OK && !inst->logging_on))
        return;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        escaped[j++] = text[i];
        if (text[i] == '%')
            escaped[j++] = '%';
    }
    escaped[j] = '\0';
    inst->logger(inst->environment, inst->name, status, category, escaped);
}

static fmi2Status fail(Instance *inst, const char *function, const char *reason) {
    log_message(inst, fmi2Error, "logStatusError", "%s: %s", function, reason);
    return fmi2Error;
}

/* fmi2Error unless the instance is in one of the states of mask (1 << State). */
static int allowed(Instance *inst, const char *function, unsigned mask) {
    if (inst == NULL)
        return 0;
    if (mask & (1u << inst->state))
        return 1;
    fail(inst, function, "not allowed in this state");
    return 0;
}

#define ANY_BUT_FAILED ((1u << INSTANTIATED) | (1u << INITIALIZATION_MODE) | (1u << STEP_COMPLETE) | (1u << TERMINATED))

static void compute(Instance *inst) {
    const fmi2Real *r = inst->r;
    inst->r[VR_TAU_REF] = -(r[VR_K_1] * r[VR_THETA_B] + r[VR_K_2] * r[VR_THETA_P] + r[VR_K_3] * r[VR_OMEGA_B]
                            + r[VR_K_4] * r[VR_OMEGA_P]);
}

/* ----- common functions ------------------------------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    (void)nCategories;
    (void)categories;
    if (inst == NULL)
        return fmi2Error;
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    Instance caller;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->logger == NULL)
        return NULL;
    caller.name = (char *)(instanceName != NULL ? instanceName : "");
    caller.logger = functions->logger;
    caller.environment = functions->componentEnvironment;
    caller.logging_on = loggingOn;
    if (instanceName == NULL || instanceName[0] == '\0') {
        fail(&caller, "fmi2Instantiate", "no instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&caller, "fmi2Instantiate", "this FMU is for co-simulation only");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, GUID) != 0) {
        fail(&caller, "fmi2Instantiate", "the GUID is not this FMU's");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL)
        return NULL;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (inst->name == NULL) {
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->logger = functions->logger;
    inst->environment = functions->componentEnvironment;
    inst->logging_on = loggingOn;
    set_defaults(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL)
        return;
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    if (!allowed(inst, "fmi2SetupExperiment", 1u << INSTANTIATED))
        return fmi2Error;
    if (stopTimeDefined && stopTime < startTime)
        return fail(inst, "fmi2SetupExperiment", "the stop time is before the start time");
    inst->time = startTime;
    return fmi2OK;
}

/* From a state of mask to state to, or fmi2Error. */
static fmi2Status transition(fmi2Component c, const char *function, unsigned mask, State to) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, function, mask))
        return fmi2Error;
    inst->state = to;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return transition(c, "fmi2EnterInitializationMode", 1u << INSTANTIATED, INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return transition(c, "fmi2ExitInitializationMode", 1u << INITIALIZATION_MODE, STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) { return transition(c, "fmi2Terminate", 1u << STEP_COMPLETE, TERMINATED); }

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL)
        return fmi2Error;
    set_defaults(inst);
    return fmi2OK;
}

/* ----- getting and setting values --------------------------------------------------------------------------- */
#define READABLE ((1u << INITIALIZATION_MODE) | (1u << STEP_COMPLETE) | (1u << TERMINATED) | (1u << FAILED))

/* A type it has no variables of (or none to set): nothing to do for no value references, else fmi2Error. */
static fmi2Status none_to_get_or_set(Instance *inst, const char *function, unsigned mask, size_t nvr,
                                     const char *reason) {
    if (!allowed(inst, function, mask))
        return fmi2Error;
    return nvr == 0 ? fmi2OK : fail(inst, function, reason);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetReal", READABLE))
        return fmi2Error;
    if (nvr > 0 && (vr == NULL || value == NULL))
        return fail(inst, "fmi2GetReal", "no value references or no values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= N_REALS)
            return fail(inst, "fmi2GetReal", "a value reference that is not a Real of this FMU");
        value[i] = inst->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2GetInteger", READABLE))
        return fmi2Error;
    if (nvr > 0 && (vr == NULL || value == NULL))
        return fail(inst, "fmi2GetInteger", "no value references or no values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_MODE)
            return fail(inst, "fmi2GetInteger", "a value reference that is not an Integer of this FMU");
        value[i] = inst->mode;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return none_to_get_or_set((Instance *)c, "fmi2GetBoolean", READABLE, nvr, "this FMU has no Boolean variables");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return none_to_get_or_set((Instance *)c, "fmi2GetString", READABLE, nvr, "this FMU has no String variables");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2SetReal", (1u << INSTANTIATED) | (1u << INITIALIZATION_MODE) | (1u << STEP_COMPLETE)))
        return fmi2Error;
    if (nvr > 0 && (vr == NULL || value == NULL))
        return fail(inst, "fmi2SetReal", "no value references or no values");
    for (i = 0; i < nvr; i++) {   /* check them all before setting any */
        if (vr[i] >= N_REALS)
            return fail(inst, "fmi2SetReal", "a value reference that is not a Real of this FMU");
        if (vr[i] == VR_TAU_REF)
            return fail(inst, "fmi2SetReal", "tau_ref is an output, it cannot be set");
    }
    for (i = 0; i < nvr; i++)
        inst->r[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return none_to_get_or_set((Instance *)c, "fmi2SetInteger", ANY_BUT_FAILED, nvr,
                              "mode is an output, this FMU has no Integer to set");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return none_to_get_or_set((Instance *)c, "fmi2SetBoolean", ANY_BUT_FAILED, nvr,
                              "this FMU has no Boolean variables");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return none_to_get_or_set((Instance *)c, "fmi2SetString", ANY_BUT_FAILED, nvr, "this FMU has no String variables");
}

/* ----- co-simulation ---------------------------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi2DoStep", 1u << STEP_COMPLETE))
        return fmi2Error;
    if (!(communicationStepSize > 0.0))
        return fail(inst, "fmi2DoStep", "the communication step size is not positive");
    compute(inst);
    inst->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2GetRealStatus", READABLE))
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime || value == NULL)
        return fail(inst, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime is supported");
    *value = inst->time;
    return fmi2OK;
}

/* ----- what this FMU does not support: fmi2Error, with a message ------------------------------------------ */
#define UNSUPPORTED(function) return fail((Instance *)c, #function, "not supported by this FMU")

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED(fmi2GetFMUstate); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; UNSUPPORTED(fmi2SetFMUstate); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED(fmi2FreeFMUstate); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s; (void)size; UNSUPPORTED(fmi2SerializedFMUstateSize);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size) {
    (void)s; (void)bytes; (void)size; UNSUPPORTED(fmi2SerializeFMUstate);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *s) {
    (void)bytes; (void)size; (void)s; UNSUPPORTED(fmi2DeSerializeFMUstate);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    UNSUPPORTED(fmi2GetDirectionalDerivative);
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value; UNSUPPORTED(fmi2SetRealInputDerivatives);
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value; UNSUPPORTED(fmi2GetRealOutputDerivatives);
}
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED(fmi2CancelStep); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; UNSUPPORTED(fmi2GetStatus);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; UNSUPPORTED(fmi2GetIntegerStatus);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value; UNSUPPORTED(fmi2GetBooleanStatus);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; UNSUPPORTED(fmi2GetStringStatus);
}

/* Model exchange: this FMU has none. */
fmi2Status fmi2EnterEventMode(fmi2Component c) { UNSUPPORTED(fmi2EnterEventMode); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)info; UNSUPPORTED(fmi2NewDiscreteStates);
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { UNSUPPORTED(fmi2EnterContinuousTimeMode); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    UNSUPPORTED(fmi2CompletedIntegratorStep);
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { (void)time; UNSUPPORTED(fmi2SetTime); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx; UNSUPPORTED(fmi2SetContinuousStates);
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives; (void)nx; UNSUPPORTED(fmi2GetDerivatives);
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators; (void)ni; UNSUPPORTED(fmi2GetEventIndicators);
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx; UNSUPPORTED(fmi2GetContinuousStates);
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; (void)nx; UNSUPPORTED(fmi2GetNominalsOfContinuousStates);
}
