/* FMI 2.0 co-simulation interface of SBGMeshNative: each call maps onto sbg_core. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "sbg_core.h"

typedef struct {
    sbg *model;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
} fmi2_instance;

#define MODEL(c) (((fmi2_instance *)(c))->model)
#define CHECK_INSTANCE(c)                                                                                     \
    if (!(c)) return fmi2Error

/* The message is passed as the format (most hosts print it as it is, C hosts format it), with each '%'
 * doubled so that a formatting host prints it unchanged and reads no argument. */
static void forward_log(void *env, const char *instance, int status, const char *category, const char *message) {
    fmi2_instance *self = env;
    if (!self->logger) return;
    char text[4200];
    size_t n = 0;
    for (const char *p = message; *p && n + 2 < sizeof text; p++) {
        if (*p == '%') text[n++] = '%';
        text[n++] = *p;
    }
    text[n] = '\0';
    self->logger(self->env, instance, (fmi2Status)status, category, text);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions ? functions->componentEnvironment : NULL;
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2CoSimulation) {
        if (logger) logger(env, name, fmi2Error, "logStatusError", "fmi2Instantiate: fmuType ModelExchange refused:"
                           " this FMU is for co-simulation only");
        return NULL;
    }
    fmi2_instance *self = calloc(1, sizeof *self);
    if (!self) return NULL;
    self->logger = logger;
    self->env = env;
    char path[4096];
    if (!fmuResourceLocation || sbg_uri_to_path(fmuResourceLocation, path, sizeof path) != 0) {
        char text[4400];
        snprintf(text, sizeof text, "fmi2Instantiate: fmuResourceLocation '%s' is not a file URI (RFC 8089:"
                 " file:/path, file:///path, file://localhost/path)",
                 fmuResourceLocation ? fmuResourceLocation : "(null)");
        forward_log(self, name, fmi2Error, "logStatusError", text);
        free(self);
        return NULL;
    }
    self->model = sbg_new(name, fmuGUID, path, forward_log, self, loggingOn);
    if (!self->model) {
        free(self);
        return NULL;
    }
    return self;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    sbg_free(MODEL(c));
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)n;
    (void)categories;
    CHECK_INSTANCE(c);
    sbg_set_logging(MODEL(c), loggingOn);
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_setup(MODEL(c), startTime, stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_enter_initialization(MODEL(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_exit_initialization(MODEL(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_terminate(MODEL(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_reset(MODEL(c));
}

#define GET_SET(KIND, CTYPE, STORE, GETTER, SETTER)                                                          \
    fmi2Status fmi2Get##KIND(fmi2Component c, const fmi2ValueReference vr[], size_t n, CTYPE value[]) {     \
        CHECK_INSTANCE(c);                                                                                    \
        if (n && (!vr || !value)) return fmi2Error;                                                           \
        for (size_t i = 0; i < n; i++) {                                                                      \
            STORE v;                                                                                          \
            int status = GETTER(MODEL(c), vr[i], &v);                                                         \
            if (status != fmi2OK) return (fmi2Status)status;                                                  \
            value[i] = (CTYPE)v;                                                                              \
        }                                                                                                     \
        return fmi2OK;                                                                                        \
    }                                                                                                         \
    fmi2Status fmi2Set##KIND(fmi2Component c, const fmi2ValueReference vr[], size_t n, const CTYPE value[]) { \
        CHECK_INSTANCE(c);                                                                                    \
        if (n && (!vr || !value)) return fmi2Error;                                                           \
        for (size_t i = 0; i < n; i++) {                                                                      \
            int status = SETTER(MODEL(c), vr[i], (STORE)value[i]);                                            \
            if (status != fmi2OK) return (fmi2Status)status;                                                  \
        }                                                                                                     \
        return fmi2OK;                                                                                        \
    }

GET_SET(Real, fmi2Real, double, sbg_get_real, sbg_set_real)
GET_SET(Integer, fmi2Integer, int64_t, sbg_get_integer, sbg_set_integer)
GET_SET(String, fmi2String, const char *, sbg_get_string, sbg_set_string)

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    (void)value;
    CHECK_INSTANCE(c);
    if (n == 0) return fmi2OK;
    sbg_log(MODEL(c), fmi2Error, "logStatusError", "fmi2GetBoolean: value reference %u: this FMU has no Boolean"
            " variables", vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    (void)value;
    CHECK_INSTANCE(c);
    if (n == 0) return fmi2OK;
    sbg_log(MODEL(c), fmi2Error, "logStatusError", "fmi2SetBoolean: value reference %u: this FMU has no Boolean"
            " variables", vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_INSTANCE(c);
    if (!state) return fmi2Error;
    return (fmi2Status)sbg_get_state(MODEL(c), (sbg_state **)state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_set_state(MODEL(c), (const sbg_state *)state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_INSTANCE(c);
    if (state) {
        sbg_free_state((sbg_state *)*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    CHECK_INSTANCE(c);
    if (!state || !size) return fmi2Error;
    *size = sbg_state_size((const sbg_state *)state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_serialize_state(MODEL(c), (const sbg_state *)state, bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    CHECK_INSTANCE(c);
    if (!state) return fmi2Error;
    return (fmi2Status)sbg_deserialize_state(MODEL(c), bytes, size, (sbg_state **)state);
}

static fmi2Status unsupported(fmi2Component c, const char *call) {
    CHECK_INSTANCE(c);
    sbg_log(MODEL(c), fmi2Error, "logStatusError", "%s is not supported by this FMU", call);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE(c);
    return (fmi2Status)sbg_do_step(MODEL(c), currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (doStep never returns Pending)"); }

#define NO_STATUS(NAME, TYPE)                                                                                 \
    fmi2Status NAME(fmi2Component c, const fmi2StatusKind s, TYPE *value) {                                    \
        (void)s, (void)value;                                                                                 \
        return unsupported(c, #NAME);                                                                         \
    }
NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_INSTANCE(c);
    if (s != fmi2LastSuccessfulTime || !value) return unsupported(c, "fmi2GetRealStatus of this kind");
    *value = sbg_time(MODEL(c));
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK_INSTANCE(c);
    if (s != fmi2Terminated || !value) return unsupported(c, "fmi2GetBooleanStatus of this kind");
    *value = sbg_terminated(MODEL(c)) ? fmi2True : fmi2False;
    return fmi2OK;
}
