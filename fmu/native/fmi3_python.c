/* FMI 3.0 co-simulation entry points of OffshoreCrane.fmu (FMI 3.0), calling the Python slave.
 *
 * Written for this project from the FMI 3.0 standard (section 2.3 common functions, section 4
 * co-simulation and its state machine, here without event mode: instantiated, initialization mode,
 * step mode, terminated).  The function declarations are the standard's own headers
 * (fmi3Functions.h, as FMPy ships them), so the compiler checks every signature.  The state machine
 * (which states each call is allowed in) and the instantiation checks are fmi_machine.h's, shared
 * with the FMI 2.0 library and the native FMU; the Python slave, its bridge and everything the FMI
 * 2.0 library does alike are fmi_python.h's, which includes it.  This file adds FMI 3.0's logger, its
 * instantiation and initialization, its typed getters and setters and fmi3DoStep's outputs.  A
 * refused call returns fmi3Error with a message and changes nothing.
 *
 * The variables are the FMI 2.0 FMU's (Float64, Boolean, String, same value references) and the
 * independent variable `time`.  Functions of interface types or capabilities this FMU does not
 * declare (model exchange, scheduled execution, event mode, clocks, derivatives, configuration
 * mode) refuse with fmi3Error.
 *
 * Built by fmu/build.py with -DFMU_TOKEN="..." (the model description's instantiationToken).
 */
#include "fmi_python.h"

#include "fmi3Functions.h"

#ifndef FMU_TOKEN
#error "compile with -DFMU_TOKEN=\"<instantiationToken of modelDescription.xml>\""
#endif

static void emit(const Instance *inst, int status, const char *category, const char *text)
{
    ((fmi3LogMessageCallback)inst->logger)(inst->env, (fmi3Status)status, category, text);
}

#define REFUSE(c, call, ...)                        \
    do {                                            \
        CHECK(c, call, UNDECLARED_FMI3_STATES);     \
        logf_error(inst, __VA_ARGS__);              \
        return fmi3Error;                           \
    } while (0)

/* --- common functions */

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                                           const fmi3String categories[])
{
    CHECK(instance, "fmi3SetDebugLogging", SET_DEBUG_LOGGING_STATES);
    (void)nCategories;
    (void)categories;  /* every category: the messages carry pythonfmu's logStatus* names */
    inst->logging_on = loggingOn;
    return fmi3OK;
}

/* The instance to be of an instantiate call, with its name and logger (fmi_machine.h's `probe`). */
static Instance probe_of(fmi3String instanceName, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                         fmi3LogMessageCallback logMessage)
{
    Instance probe = {0};
    probe.name = (char *)(instanceName ? instanceName : "?");
    probe.emit = emit;
    probe.fmi = 3;
    probe.logging_on = loggingOn;
    probe.logger = (void (*)(void))logMessage;
    probe.env = instanceEnvironment;
    return probe;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                                      fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken, (void)resourcePath, (void)visible;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    refuse_interface(&probe, "fmi3InstantiateModelExchange", 3, 0);
    return NULL;
}

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
    fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken, (void)resourcePath, (void)visible;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    refuse_interface(&probe, "fmi3InstantiateScheduledExecution", 3, 0);
    return NULL;
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequiredIntermediateVariables,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3IntermediateUpdateCallback intermediateUpdate)
{
    /* the crane never returns early and has no intermediate variables: both are only allowed */
    (void)earlyReturnAllowed, (void)requiredIntermediateVariables, (void)intermediateUpdate;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    if (!fmi3_instantiation_ok(&probe, instanceName, instantiationToken, FMU_TOKEN, eventModeUsed,
                               nRequiredIntermediateVariables, resourcePath))
        return NULL;
    return new_instance(&probe, "fmi3InstantiateCoSimulation", resourcePath, "fmi3_instantiate", visible);
}

FMI3_Export void fmi3FreeInstance(fmi3Instance instance) { free_instance((Instance *)instance, "fmi3FreeInstance"); }

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                                   fmi3Float64 tolerance, fmi3Float64 startTime,
                                                   fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    /* FMI 2.0's fmi2SetupExperiment and fmi2EnterInitializationMode in one */
    CHECK(instance, "fmi3EnterInitializationMode", ENTER_INITIALIZATION_STATES);
    int status = call_bridge_locked(inst, "setup_experiment", "(idd id)", (int)toleranceDefined, tolerance,
                                    startTime, (int)stopTimeDefined, stopTime);
    if (status > ST_WARNING) return (fmi3Status)status;
    int entered = transition(instance, "fmi3EnterInitializationMode", ENTER_INITIALIZATION_STATES,
                             "enter_initialization_mode", INIT_MODE);
    return (fmi3Status)(entered > status ? entered : status);
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    /* without event mode, co-simulation goes on in step mode */
    return transition(instance, "fmi3ExitInitializationMode", EXIT_INITIALIZATION_STATES, "exit_initialization_mode",
                      STEP_MODE);
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    REFUSE(instance, "fmi3EnterEventMode", "fmi3EnterEventMode refused: this FMU has no event mode");
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance instance)
{
    return transition(instance, "fmi3Terminate", TERMINATE_STATES, "terminate", TERMINATED);
}

FMI3_Export fmi3Status fmi3Reset(fmi3Instance instance)
{
    return transition(instance, "fmi3Reset", RESET_STATES, "reset", INSTANTIATED);
}

/* --- getting and setting values: Float64, Boolean and String; this FMU has no variable of another type */

/* FMI 3.0 passes the number of values besides the number of references; the variables are scalars */
static int counts_ok(Instance *inst, const char *call, size_t nvr, size_t nValues)
{
    if (nvr == nValues) return 1;
    logf_error(inst, "%s refused: %zu values for %zu scalar variables", call, nValues, nvr);
    return 0;
}

static void store_boolean(void *values, size_t i, PyObject *item)
{
    ((fmi3Boolean *)values)[i] = PyObject_IsTrue(item) > 0;
}

static PyObject *boolean_item(const void *values, size_t i) { return PyBool_FromLong(((const fmi3Boolean *)values)[i]); }

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    CHECK(instance, "fmi3GetFloat64", GET_STATES);
    if (!vr_ok(inst, "fmi3GetFloat64", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3GetFloat64", nValueReferences, nValues)) return fmi3Error;
    return get_into_c(inst, "fmi3GetFloat64", "get_real", valueReferences, nValueReferences, values, store_double);
}

FMI3_Export fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    CHECK(instance, "fmi3GetBoolean", GET_STATES);
    if (!vr_ok(inst, "fmi3GetBoolean", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3GetBoolean", nValueReferences, nValues)) return fmi3Error;
    return get_into_c(inst, "fmi3GetBoolean", "get_boolean", valueReferences, nValueReferences, values,
                      store_boolean);
}

FMI3_Export fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, fmi3String values[], size_t nValues)
{
    CHECK(instance, "fmi3GetString", GET_STATES);
    if (!vr_ok(inst, "fmi3GetString", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3GetString", nValueReferences, nValues)) return fmi3Error;
    return get_strings(inst, "fmi3GetString", valueReferences, nValueReferences, values);
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    CHECK(instance, "fmi3SetFloat64", SET_STATES);
    if (!vr_ok(inst, "fmi3SetFloat64", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3SetFloat64", nValueReferences, nValues)) return fmi3Error;
    return set_from_c(inst, "set_real", valueReferences, nValueReferences, values, double_item);
}

FMI3_Export fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    CHECK(instance, "fmi3SetBoolean", SET_STATES);
    if (!vr_ok(inst, "fmi3SetBoolean", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3SetBoolean", nValueReferences, nValues)) return fmi3Error;
    return set_from_c(inst, "set_boolean", valueReferences, nValueReferences, values, boolean_item);
}

FMI3_Export fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const fmi3String values[], size_t nValues)
{
    CHECK(instance, "fmi3SetString", SET_STATES);
    if (!vr_ok(inst, "fmi3SetString", valueReferences, nValueReferences, values)) return fmi3Error;
    if (!counts_ok(inst, "fmi3SetString", nValueReferences, nValues)) return fmi3Error;
    if (!strings_not_null(inst, "fmi3SetString", values, nValueReferences)) return fmi3Error;
    return set_from_c(inst, "set_string", valueReferences, nValueReferences, values, string_item);
}

/* A type this FMU has no variable of (every integer type among them): nothing to get or set, answered
 * here without calling Python; any value reference is unknown, and the first is named. */
static fmi3Status no_such_type(fmi3Instance instance, const char *call, int states,
                               const fmi3ValueReference valueReferences[], size_t nValueReferences)
{
    CHECK(instance, call, states);
    if (nValueReferences == 0) return fmi3OK;
    if (valueReferences == NULL)
        logf_error(inst, "%s refused: NULL value references for %zu values", call, nValueReferences);
    else
        logf_error(inst, "%s refused: unknown value reference %u: this FMU has no variable of this type (only "
                   "Float64, Boolean and String)", call, valueReferences[0]);
    return fmi3Error;
}

#define NO_SUCH_TYPE(Type, CType)                                                                                \
    FMI3_Export fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],      \
                                         size_t nValueReferences, CType values[], size_t nValues)                \
    {                                                                                                            \
        (void)values, (void)nValues;                                                                             \
        return no_such_type(instance, "fmi3Get" #Type, GET_STATES, valueReferences, nValueReferences);          \
    }                                                                                                            \
    FMI3_Export fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],      \
                                         size_t nValueReferences, const CType values[], size_t nValues)          \
    {                                                                                                            \
        (void)values, (void)nValues;                                                                             \
        return no_such_type(instance, "fmi3Set" #Type, SET_STATES, valueReferences, nValueReferences);          \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(Int32, fmi3Int32)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)

FMI3_Export fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                                     size_t nValues)
{
    (void)valueSizes, (void)values, (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", GET_STATES, valueReferences, nValueReferences);
}

FMI3_Export fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[],
                                     size_t nValues)
{
    (void)valueSizes, (void)values, (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", SET_STATES, valueReferences, nValueReferences);
}

FMI3_Export fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, "fmi3GetClock", GET_STATES, valueReferences, nValueReferences);
}

FMI3_Export fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, "fmi3SetClock", SET_STATES, valueReferences, nValueReferences);
}

/* --- stepping */

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                                  fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                                  fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    CHECK(instance, "fmi3DoStep", DO_STEP_STATES);
    (void)noSetFMUStatePriorToCurrentPoint;
    int status = call_bridge_locked(inst, "do_step", "(dd)", currentCommunicationPoint, communicationStepSize);
    /* no events, never a request to stop, never early; a discarded step leaves the crane where it was */
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL)
        *lastSuccessfulTime = currentCommunicationPoint + (status <= ST_WARNING ? communicationStepSize : 0.0);
    return (fmi3Status)status;
}

FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    REFUSE(instance, "fmi3EnterStepMode", "fmi3EnterStepMode refused: this FMU has no event mode to leave");
}

/* --- FMU states (fmi_python.h), serialized as the bridge's bytes (offshore_crane.serialize_state) */

FMI3_Export fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return get_state(instance, "fmi3GetFMUState", FMUState);
}

FMI3_Export fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return set_state(instance, "fmi3SetFMUState", FMUState);
}

FMI3_Export fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return free_state(instance, "fmi3FreeFMUState", FMUState);
}

FMI3_Export fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    return serialized(instance, "fmi3SerializedFMUStateSize", FMUState, size, NULL, 0);
}

FMI3_Export fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                             size_t size)
{
    return serialized(instance, "fmi3SerializeFMUState", FMUState, NULL, serializedState, size);
}

FMI3_Export fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                               fmi3FMUState *FMUState)
{
    return deserialize(instance, "fmi3DeserializeFMUState", serializedState, size, FMUState);
}

/* --- what this FMU does not declare */

#define UNSUPPORTED(call) \
    REFUSE(instance, call, "%s refused: not supported by this FMU (see its modelDescription.xml)", call)

FMI3_Export fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                                           size_t *nDependencies)
{
    (void)valueReference, (void)nDependencies;
    UNSUPPORTED("fmi3GetNumberOfVariableDependencies");
}

FMI3_Export fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                                   size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                                   size_t elementIndicesOfIndependents[],
                                                   fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent, (void)elementIndicesOfDependent, (void)independents, (void)elementIndicesOfIndependents;
    (void)dependencyKinds, (void)nDependencies;
    UNSUPPORTED("fmi3GetVariableDependencies");
}

FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                                    const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                                    size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED("fmi3GetDirectionalDerivative");
}

FMI3_Export fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                                size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                                const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                                size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    UNSUPPORTED("fmi3GetAdjointDerivative");
}

FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { UNSUPPORTED("fmi3EnterConfigurationMode"); }
FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { UNSUPPORTED("fmi3ExitConfigurationMode"); }

FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                              size_t nValueReferences, fmi3Float64 intervals[],
                                              fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences, (void)nValueReferences, (void)intervals, (void)qualifiers;
    UNSUPPORTED("fmi3GetIntervalDecimal");
}

FMI3_Export fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                               fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    UNSUPPORTED("fmi3GetIntervalFraction");
}

FMI3_Export fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                           size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    UNSUPPORTED("fmi3GetShiftDecimal");
}

FMI3_Export fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                            size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3GetShiftFraction");
}

FMI3_Export fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                              size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)valueReferences, (void)nValueReferences, (void)intervals;
    UNSUPPORTED("fmi3SetIntervalDecimal");
}

FMI3_Export fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences, const fmi3UInt64 counters[],
                                               const fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3SetIntervalFraction");
}

FMI3_Export fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                           size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    UNSUPPORTED("fmi3SetShiftDecimal");
}

FMI3_Export fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                            size_t nValueReferences, const fmi3UInt64 counters[],
                                            const fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3SetShiftFraction");
}

FMI3_Export fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { UNSUPPORTED("fmi3EvaluateDiscreteStates"); }

FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                                fmi3Boolean *terminateSimulation,
                                                fmi3Boolean *nominalsOfContinuousStatesChanged,
                                                fmi3Boolean *valuesOfContinuousStatesChanged,
                                                fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate, (void)terminateSimulation, (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged, (void)nextEventTimeDefined, (void)nextEventTime;
    UNSUPPORTED("fmi3UpdateDiscreteStates");
}

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { UNSUPPORTED("fmi3EnterContinuousTimeMode"); }

FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    UNSUPPORTED("fmi3CompletedIntegratorStep");
}

FMI3_Export fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    UNSUPPORTED("fmi3SetTime");
}

FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                               size_t nContinuousStates)
{
    (void)continuousStates, (void)nContinuousStates;
    UNSUPPORTED("fmi3SetContinuousStates");
}

FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                                         size_t nContinuousStates)
{
    (void)derivatives, (void)nContinuousStates;
    UNSUPPORTED("fmi3GetContinuousStateDerivatives");
}

FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                              size_t nEventIndicators)
{
    (void)eventIndicators, (void)nEventIndicators;
    UNSUPPORTED("fmi3GetEventIndicators");
}

FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                               size_t nContinuousStates)
{
    (void)continuousStates, (void)nContinuousStates;
    UNSUPPORTED("fmi3GetContinuousStates");
}

FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                                         size_t nContinuousStates)
{
    (void)nominals, (void)nContinuousStates;
    UNSUPPORTED("fmi3GetNominalsOfContinuousStates");
}

FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    UNSUPPORTED("fmi3GetNumberOfEventIndicators");
}

FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    UNSUPPORTED("fmi3GetNumberOfContinuousStates");
}

FMI3_Export fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                                size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                                size_t nValues)
{
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    UNSUPPORTED("fmi3GetOutputDerivatives");
}

FMI3_Export fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                                  fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    UNSUPPORTED("fmi3ActivateModelPartition");
}
