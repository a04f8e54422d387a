/* FMI 2.0 co-simulation interface of the BMW-5-like two-track model (bmw5_model.c).
 *
 * State machine: instantiated -> (setupExperiment) -> initialization mode -> step mode ->
 * terminated; fmi2Reset returns to instantiated with the default parameters; any error
 * moves the instance to the error state, from which only fmi2Reset / fmi2FreeInstance help.
 * One fmi2DoStep advances in fixed 1 ms substeps (a shorter last one when the communication
 * step is not a multiple of 1 ms) and returns fmi2Error if a state becomes non-finite.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "bmw5_model.h"

#define SUBSTEP 1e-3
#define GUID "{6f1c2b7e-5a3d-4c1e-9b0a-3e5d7c2a9f41}"

/* value references, as in modelDescription.xml */
enum {
    VR_STEERING_WHEEL_ANGLE = 0, VR_ACCEL_PEDAL = 1, VR_BRAKE_PEDAL = 2,
    VR_X = 10, VR_Y = 11, VR_YAW = 12, VR_VX = 13, VR_VY = 14, VR_YAW_RATE = 15,
    VR_AX = 16, VR_AY = 17, VR_ROAD_WHEEL_ANGLE = 18,
    VR_X0 = 100, VR_Y0 = 101, VR_YAW0 = 102, VR_VX0 = 103,
    VR_MASS = 110, VR_STEERING_RATIO = 111, VR_MU = 112, VR_ABS = 113, VR_TCS = 114
};

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } Phase;

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Boolean logging;
    Phase phase;
    Bmw5Params params;
    Bmw5State state;
    double x0, y0, yaw0, vx0;
    double inputs[3];
    double time;
} Instance;

static void log_msg(Instance *c, fmi2Status status, const char *category, const char *fmt,
                    ...) {
    char buf[512];
    va_list ap;
    if (c == NULL || c->cb.logger == NULL) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", buf);
}

static fmi2Status fail(Instance *c, const char *fmt, const char *what) {
    log_msg(c, fmi2Error, "logStatusError", fmt, what);
    c->phase = ST_ERROR;
    return fmi2Error;
}

static fmi2Status unsupported(fmi2Component comp, const char *fn) {
    Instance *c = (Instance *)comp;
    log_msg(c, fmi2Error, "logStatusError", "%s is not supported by this FMU", fn);
    return fmi2Error;
}

static void set_defaults(Instance *c) {
    c->params = bmw5_default_params();
    c->x0 = c->y0 = c->yaw0 = c->vx0 = 0.0;
    c->inputs[0] = c->inputs[1] = c->inputs[2] = 0.0;
    c->time = 0.0;
    bmw5_reset(&c->state, &c->params, 0.0, 0.0, 0.0, 0.0);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    Instance *c = (Instance *)comp;
    (void)n;
    (void)categories;
    if (c == NULL) return fmi2Error;
    c->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String resourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Instance *c;
    (void)resourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL) return NULL;
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, GUID) != 0) {
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError",
                              fmuType != fmi2CoSimulation
                                  ? "only co-simulation is supported"
                                  : "GUID does not match this FMU's modelDescription.xml");
        }
        return NULL;
    }
    c = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (c == NULL) return NULL;
    c->cb = *functions;
    snprintf(c->name, sizeof c->name, "%s", instanceName != NULL ? instanceName : "bmw5");
    c->logging = loggingOn;
    c->phase = ST_INSTANTIATED;
    set_defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c != NULL && c->cb.freeMemory != NULL) c->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (c == NULL) return fmi2Error;
    if (c->phase != ST_INSTANTIATED) return fail(c, "%s: call before initialization", "fmi2SetupExperiment");
    c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL) return fmi2Error;
    if (c->phase != ST_INSTANTIATED) return fail(c, "%s: instance is not in the instantiated state", "fmi2EnterInitializationMode");
    c->phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL) return fmi2Error;
    if (c->phase != ST_INIT) return fail(c, "%s: instance is not in initialization mode", "fmi2ExitInitializationMode");
    bmw5_reset(&c->state, &c->params, c->x0, c->y0, c->yaw0, c->vx0);
    c->phase = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL) return fmi2Error;
    if (c->phase != ST_STEP && c->phase != ST_INIT) return fail(c, "%s: instance is not initialized", "fmi2Terminate");
    c->phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = (Instance *)comp;
    if (c == NULL) return fmi2Error;
    set_defaults(c);
    c->phase = ST_INSTANTIATED;
    return fmi2OK;
}

static double output_value(Instance *c, fmi2ValueReference vr, int *ok) {
    const Bmw5State *s = &c->state;
    *ok = 1;
    switch (vr) {
    case VR_STEERING_WHEEL_ANGLE: return c->inputs[0];
    case VR_ACCEL_PEDAL: return c->inputs[1];
    case VR_BRAKE_PEDAL: return c->inputs[2];
    case VR_X: return s->x;
    case VR_Y: return s->y;
    case VR_YAW: return s->yaw;
    case VR_VX: return s->vx;
    case VR_VY: return s->vy;
    case VR_YAW_RATE: return s->r;
    case VR_AX: return s->ax;
    case VR_AY: return s->ay;
    case VR_ROAD_WHEEL_ANGLE: return bmw5_road_wheel_angle(s, &c->params);
    case VR_X0: return c->x0;
    case VR_Y0: return c->y0;
    case VR_YAW0: return c->yaw0;
    case VR_VX0: return c->vx0;
    case VR_MASS: return c->params.chassis.mass;
    case VR_STEERING_RATIO: return c->params.steering.ratio;
    case VR_MU: return c->params.front_tyre.mu_scale;
    case VR_ABS: return c->params.abs.enabled;
    case VR_TCS: return c->params.tcs.enabled;
    default: *ok = 0; return 0.0;
    }
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    int ok;
    if (c == NULL) return fmi2Error;
    if (c->phase == ST_ERROR) return fail(c, "%s: instance is in the error state", "fmi2GetReal");
    if (c->phase == ST_INIT) bmw5_reset(&c->state, &c->params, c->x0, c->y0, c->yaw0, c->vx0);
    for (i = 0; i < nvr; ++i) {
        value[i] = output_value(c, vr[i], &ok);
        if (!ok) {
            log_msg(c, fmi2Error, "logStatusError", "fmi2GetReal: unknown value reference %u",
                    (unsigned)vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

static fmi2Status set_one(Instance *c, fmi2ValueReference vr, double v) {
    const int before_step = c->phase == ST_INSTANTIATED || c->phase == ST_INIT;
    if (!isfinite(v)) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u set to a "
                "non-finite value; expected a finite number", (unsigned)vr);
        return fmi2Error;
    }
    switch (vr) {
    case VR_STEERING_WHEEL_ANGLE: c->inputs[0] = v; return fmi2OK;
    case VR_ACCEL_PEDAL: c->inputs[1] = v; return fmi2OK;
    case VR_BRAKE_PEDAL: c->inputs[2] = v; return fmi2OK;
    case VR_X0: case VR_Y0: case VR_YAW0: case VR_VX0:
        if (!before_step) {
            log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: fixed parameter %u can only "
                    "be set before fmi2ExitInitializationMode", (unsigned)vr);
            return fmi2Error;
        }
        if (vr == VR_X0) c->x0 = v;
        else if (vr == VR_Y0) c->y0 = v;
        else if (vr == VR_YAW0) c->yaw0 = v;
        else c->vx0 = v;
        return fmi2OK;
    case VR_MASS: case VR_STEERING_RATIO: case VR_MU:
        if (!(v > 0.0)) {
            log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: parameter %u is %g; expected "
                    "> 0", (unsigned)vr, v);
            return fmi2Error;
        }
        if (vr == VR_MASS) c->params.chassis.mass = v;
        else if (vr == VR_STEERING_RATIO) c->params.steering.ratio = v;
        else c->params.front_tyre.mu_scale = c->params.rear_tyre.mu_scale = v;
        return fmi2OK;
    case VR_ABS: case VR_TCS:
        if (v != 0.0 && v != 1.0) {
            log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: parameter %s is %g; expected "
                    "0 (off) or 1 (on)", vr == VR_ABS ? "abs" : "tcs", v);
            return fmi2Error;
        }
        if (vr == VR_ABS) c->params.abs.enabled = v;
        else c->params.tcs.enabled = v;
        return fmi2OK;
    default:
        log_msg(c, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u is not an "
                "input or parameter", (unsigned)vr);
        return fmi2Error;
    }
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *c = (Instance *)comp;
    size_t i;
    if (c == NULL) return fmi2Error;
    if (c->phase == ST_ERROR || c->phase == ST_TERMINATED) return fail(c, "%s: instance is terminated or in the error state", "fmi2SetReal");
    for (i = 0; i < nvr; ++i) {
        if (set_one(c, vr[i], value[i]) != fmi2OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = (Instance *)comp;
    double t_end, rest;
    long n_full, k;
    const char *bad;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL) return fmi2Error;
    if (c->phase != ST_STEP) return fail(c, "%s: instance is not in step mode", "fmi2DoStep");
    if (!(communicationStepSize >= 0.0) ||
        fabs(currentCommunicationPoint - c->time) > 1e-9 * (1.0 + fabs(c->time))) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: communication point %g s with "
                "step %g s; expected the point %g s and a step >= 0", currentCommunicationPoint,
                communicationStepSize, c->time);
        c->phase = ST_ERROR;
        return fmi2Error;
    }
    t_end = currentCommunicationPoint + communicationStepSize;
    n_full = (long)(communicationStepSize / SUBSTEP + 1e-9);
    for (k = 0; k < n_full; ++k) {
        bmw5_substep(&c->state, &c->params, SUBSTEP, c->inputs[0], c->inputs[1], c->inputs[2]);
    }
    rest = t_end - (c->time + (double)n_full * SUBSTEP);
    if (rest > 1e-9) {
        bmw5_substep(&c->state, &c->params, rest, c->inputs[0], c->inputs[1], c->inputs[2]);
    }
    c->time = t_end;
    bad = bmw5_first_non_finite(&c->state);
    if (bad != NULL) {
        log_msg(c, fmi2Error, "logStatusError", "fmi2DoStep: state %s became non-finite at "
                "t = %.3f s", bad, t_end);
        c->phase = ST_ERROR;
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (inst != NULL && s == fmi2LastSuccessfulTime) {
        *value = inst->time;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus (other than fmi2LastSuccessfulTime)");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

/* This FMU has no Integer, Boolean or String variables: any reference is an error, an empty
 * request is fine. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetInteger (no Integer variables)");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetBoolean (no Boolean variables)");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetString (no String variables)");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetInteger (no Integer variables)");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetBoolean (no Boolean variables)");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetString (no String variables)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s;
    (void)b;
    (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) {
    (void)b;
    (void)n;
    (void)s;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)dv;
    (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
