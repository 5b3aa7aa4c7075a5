/* FMI 2.0 co-simulation entry points of OffshoreCrane.fmu, calling the Python slave.
 *
 * Written for this project from the FMI 2.0 standard (section 2.1 types and
 * functions, section 4 co-simulation and its calling-sequence state machine).
 * It replaces pythonfmu's linux64 library: the FMI state machine is enforced
 * here, before Python is called, and a refused call returns fmi2Error with a
 * message and changes nothing.  The Python side (``fmu/bridge.py``,
 * ``Fmi2Bridge``) answers every call with (status, payload, messages) and
 * never raises; fmi2Fatal comes only from Python saying the instance is lost,
 * or from a call into Python that failed in a way it could not report.
 *
 * The FMI state machine (the states, which states each call is allowed in,
 * the refusals) and the instantiation checks are fmi_machine.h's, shared with
 * the native FMU's libraries; what this library shares with the FMI 3.0 one
 * (the embedded Python, the bridge calls, the FMU states and their serialized
 * bytes) is in fmi_python.h, which includes it; here are FMI 2.0's types, its
 * logger and its entry points.
 *
 * Built by fmu/build.py with -DFMU_GUID="..." (the model description's guid).
 */
#include "fmi_python.h"

#ifndef FMU_GUID
#error "compile with -DFMU_GUID=\"<guid of modelDescription.xml>\""
#endif

#if defined(_WIN32)
#define FMI2_EXPORT __declspec(dllexport)
#else
#define FMI2_EXPORT __attribute__((visibility("default")))
#endif

/* --- FMI 2.0 types: the standard's own header, as FMPy ships it (the build's -I) */
#include "fmi2FunctionTypes.h"

/* FMI 2.0's logger takes a printf format: the message as one that shows as it is (fmi2_format_of) */
static void emit(const Instance *inst, int status, const char *category, const char *text)
{
    char format[2048];
    fmi2_format_of(text, format, sizeof format);
    ((fmi2CallbackLogger)inst->logger)(inst->env, inst->name, (fmi2Status)status, category, format);
}

/* --- FMI 2.0 functions */

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance probe = {0};
    probe.name = (char *)(instanceName ? instanceName : "?");
    probe.emit = emit;
    probe.fmi = 2;
    probe.logging_on = loggingOn != fmi2False;
    if (functions != NULL) {
        probe.logger = (void (*)(void))functions->logger;
        probe.env = functions->componentEnvironment;
    }
    if (!fmi2_instantiation_ok(&probe, instanceName, fmuType == fmi2CoSimulation, (int)fmuType, fmuGUID, FMU_GUID,
                               fmuResourceLocation))
        return NULL;
    return new_instance(&probe, "fmi2Instantiate", fmuResourceLocation, "fmi2_instantiate", visible != fmi2False);
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) { free_instance((Instance *)c, "fmi2FreeInstance"); }

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[])
{
    CHECK(c, "fmi2SetDebugLogging", SET_DEBUG_LOGGING_STATES);
    (void)nCategories;
    (void)categories;  /* every category: the messages carry pythonfmu's logStatus* names */
    inst->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK(c, "fmi2SetupExperiment", SETUP_EXPERIMENT_STATES);
    return call_bridge_locked(inst, "setup_experiment", "(idd id)", toleranceDefined != fmi2False, tolerance,
                              startTime, stopTimeDefined != fmi2False, stopTime);
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return transition(c, "fmi2EnterInitializationMode", ENTER_INITIALIZATION_STATES, "enter_initialization_mode",
                      INIT_MODE);
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return transition(c, "fmi2ExitInitializationMode", EXIT_INITIALIZATION_STATES, "exit_initialization_mode",
                      STEP_MODE);
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    return transition(c, "fmi2Terminate", TERMINATE_STATES, "terminate", TERMINATED);
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    return transition(c, "fmi2Reset", RESET_STATES, "reset", INSTANTIATED);
}

/* --- getting and setting values */

/* Integer values: only the vessel's FMU has Integer variables (its library is built with -DFMU_INTEGERS,
 * fmu/vessel_build.py), and asks its bridge for them.  The crane has none: its library answers here,
 * without calling Python, that every value reference is unknown as an Integer. */
#ifdef FMU_INTEGERS
static void store_integer(void *values, size_t i, PyObject *item)
{
    ((fmi2Integer *)values)[i] = (int)PyLong_AsLong(item);
}
static PyObject *integer_item(const void *values, size_t i) { return PyLong_FromLong(((const fmi2Integer *)values)[i]); }
#else
static fmi2Status no_integers(Instance *inst, const char *call, const fmi2ValueReference vr[], size_t nvr)
{
    if (nvr == 0) return fmi2OK;
    logf_error(inst, "%s refused: unknown value reference %u: this FMU has no Integer variables", call, vr[0]);
    return fmi2Error;
}
#endif

static void store_boolean(void *values, size_t i, PyObject *item)
{
    int truth = PyObject_IsTrue(item);
    ((fmi2Boolean *)values)[i] = truth > 0 ? fmi2True : fmi2False;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK(c, "fmi2GetReal", GET_STATES);
    if (!vr_ok(inst, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    return get_into_c(inst, "fmi2GetReal", "get_real", vr, nvr, value, store_double);
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[])
{
    CHECK(c, "fmi2GetInteger", GET_STATES);
    if (!vr_ok(inst, "fmi2GetInteger", vr, nvr, value)) return fmi2Error;
#ifdef FMU_INTEGERS
    return get_into_c(inst, "fmi2GetInteger", "get_integer", vr, nvr, value, store_integer);
#else
    return no_integers(inst, "fmi2GetInteger", vr, nvr);
#endif
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[])
{
    CHECK(c, "fmi2GetBoolean", GET_STATES);
    if (!vr_ok(inst, "fmi2GetBoolean", vr, nvr, value)) return fmi2Error;
    return get_into_c(inst, "fmi2GetBoolean", "get_boolean", vr, nvr, value, store_boolean);
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[])
{
    CHECK(c, "fmi2GetString", GET_STATES);
    if (!vr_ok(inst, "fmi2GetString", vr, nvr, value)) return fmi2Error;
    return get_strings(inst, "fmi2GetString", vr, nvr, value);
}

static PyObject *boolean_item(const void *values, size_t i) { return PyBool_FromLong(((const fmi2Boolean *)values)[i]); }

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[])
{
    CHECK(c, "fmi2SetReal", SET_STATES);
    if (!vr_ok(inst, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    return set_from_c(inst, "set_real", vr, nvr, value, double_item);
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[])
{
    CHECK(c, "fmi2SetInteger", SET_STATES);
    if (!vr_ok(inst, "fmi2SetInteger", vr, nvr, value)) return fmi2Error;
#ifdef FMU_INTEGERS
    return set_from_c(inst, "set_integer", vr, nvr, value, integer_item);
#else
    return no_integers(inst, "fmi2SetInteger", vr, nvr);
#endif
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[])
{
    CHECK(c, "fmi2SetBoolean", SET_STATES);
    if (!vr_ok(inst, "fmi2SetBoolean", vr, nvr, value)) return fmi2Error;
    return set_from_c(inst, "set_boolean", vr, nvr, value, boolean_item);
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[])
{
    CHECK(c, "fmi2SetString", SET_STATES);
    if (!vr_ok(inst, "fmi2SetString", vr, nvr, value)) return fmi2Error;
    if (!strings_not_null(inst, "fmi2SetString", value, nvr)) return fmi2Error;
    return set_from_c(inst, "set_string", vr, nvr, value, string_item);
}

/* --- stepping */

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CHECK(c, "fmi2DoStep", DO_STEP_STATES);
    (void)noSetFMUStatePriorToCurrentPoint;
    return call_bridge_locked(inst, "do_step", "(dd)", currentCommunicationPoint, communicationStepSize);
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c, "fmi2CancelStep", UNDECLARED_FMI2_STATES);
    logf_error(inst, "fmi2CancelStep refused: fmi2DoStep never returns fmi2Pending here");
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK(c, "fmi2GetStatus", GET_STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;  /* FMI 2.0: the status is only asked for after fmi2Pending, which never happens */
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK(c, "fmi2GetRealStatus", GET_STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK(c, "fmi2GetIntegerStatus", GET_STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c, "fmi2GetBooleanStatus", GET_STATUS_STATES);
    if (s != fmi2Terminated || value == NULL) return fmi2Discard;
    *value = fmi2False;  /* the crane never asks the master to stop */
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK(c, "fmi2GetStringStatus", GET_STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;
}

/* --- FMU states (fmi_python.h): the Python slave's state and the state machine's, restored together;
 * serialized as the bridge's bytes (offshore_crane.serialize_state: versioned, checksummed, refused
 * with fmi2Error and a message when they do not fit this FMU) */

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return get_state(c, "fmi2GetFMUstate", FMUstate);
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    return set_state(c, "fmi2SetFMUstate", FMUstate);
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return free_state(c, "fmi2FreeFMUstate", FMUstate);
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{
    return serialized(c, "fmi2SerializedFMUstateSize", s, size, NULL, 0);
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size)
{
    return serialized(c, "fmi2SerializeFMUstate", s, NULL, bytes, size);
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                               fmi2FMUstate *s)
{
    return deserialize(c, "fmi2DeSerializeFMUstate", bytes, size, s);
}

static fmi2Status unsupported(fmi2Component c, const char *call)
{
    CHECK(c, call, UNDECLARED_FMI2_STATES);
    logf_error(inst, "%s refused: not supported by this FMU (see its modelDescription.xml capabilities)", call);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                                    const fmi2ValueReference z[], size_t nz,
                                                    const fmi2Real dv[], fmi2Real dz[])
{
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
