/* FMI 3.0 co-simulation entry points of the native OffshoreCrane.fmu (--fmi-version 3).
 *
 * Written for this project from the FMI 3.0 standard (section 2.2 common functions, section 4
 * co-simulation).  The instances are those of the FMI 2.0 layer (fmi2_native.c, included below:
 * the same variables, checks, kernels, FMU states and messages); each FMI 3.0 function maps to the
 * FMI 2.0 one of the same meaning, so the state machine is FMI 2.0's (fmi_machine.h, which
 * fmi2_native.c includes: its table of which states each call is allowed in, and its refusals naming
 * FMI 2.0's states), and fmi3InstantiateCoSimulation makes its instance with the same instantiation
 * checks.  FMI 3.0 differs where it must:
 * - the independent variable `time` (value reference TIME_VR, after the signal table's);
 * - fmi3EnterInitializationMode carries the experiment's start time (fmi2SetupExperiment's);
 * - no event mode, no intermediate update, no clocks: those calls answer fmi3Error;
 * - the types FMI 3.0 adds (Float32, Int8..UInt64, Binary, Clock) have no variables here: a value
 *   reference of them is refused as in FMI 2.0 for an unknown one.
 */
#include <stdbool.h>

#include "fmi2_native.c"

#define FMI3_EXPORT __attribute__((visibility("default")))

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef unsigned int fmi3ValueReference;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef unsigned char fmi3Byte;
typedef const fmi3Byte *fmi3Binary;
typedef bool fmi3Clock;
typedef int fmi3Status;  /* fmi3OK .. fmi3Fatal: the numbers of fmi2Status */
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, double, fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean *, double *);

FMI3_EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

FMI3_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                                           const fmi3String categories[])
{
    return fmi2SetDebugLogging(c, loggingOn, nCategories, categories);
}

/* The instance to be of an instantiate call, with its name and FMI 3.0's logger (fmi_machine.h's `probe`). */
static Instance probe_of(fmi3String instanceName, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                         fmi3LogMessageCallback logMessage)
{
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName ? instanceName : "?");
    probe.logging_on = loggingOn;
    probe.env = instanceEnvironment;
    probe.logger3 = (void (*)(void *, int, const char *, const char *))logMessage;
    return probe;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequiredIntermediateVariables,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
    fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    if (!fmi3_instantiation_ok(&probe, instanceName, instantiationToken, FMU_GUID, eventModeUsed,
                               nRequiredIntermediateVariables, resourcePath))
        return NULL;
    return new_instance(&probe, "fmi3InstantiateCoSimulation", resourcePath);
}

FMI3_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                                      fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    refuse_interface(&probe, "fmi3InstantiateModelExchange", 3, 0);
    return NULL;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                                           fmi3String resourcePath, fmi3Boolean visible,
                                                           fmi3Boolean loggingOn,
                                                           fmi3InstanceEnvironment instanceEnvironment,
                                                           fmi3LogMessageCallback logMessage, void *clockUpdate,
                                                           void *lockPreemption, void *unlockPreemption)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    Instance probe = probe_of(instanceName, loggingOn, instanceEnvironment, logMessage);
    refuse_interface(&probe, "fmi3InstantiateScheduledExecution", 3, 0);
    return NULL;
}

FMI3_EXPORT void fmi3FreeInstance(fmi3Instance c) { fmi2FreeInstance(c); }

FMI3_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, double tolerance,
                                                   double startTime, fmi3Boolean stopTimeDefined, double stopTime)
{
    fmi3Status s = fmi2SetupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    return s != fmi2OK ? s : (fmi3Status)fmi2EnterInitializationMode(c);
}

FMI3_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi2ExitInitializationMode(c); }
FMI3_EXPORT fmi3Status fmi3Terminate(fmi3Instance c) { return fmi2Terminate(c); }
FMI3_EXPORT fmi3Status fmi3Reset(fmi3Instance c) { return fmi2Reset(c); }

/* What this FMU does not declare (event mode, clocks, other types, ...): refused with `what`, its
 * reason, in any state (UNDECLARED_FMI3_STATES). */
static fmi3Status refuse(fmi3Instance c, const char *what)
{
    CHECK(c, what, UNDECLARED_FMI3_STATES);
    logf_error(inst, "%s", what);
    return fmi2Error;
}

FMI3_EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance c)
{
    return refuse(c, "fmi3EnterEventMode: this FMU has no event mode (hasEventMode = false)");
}

FMI3_EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    return refuse(c, "fmi3EnterStepMode: this FMU has no event mode; it is in step mode after initialization");
}

static int scalars(Instance *inst, const char *call, size_t nvr, size_t nValues)
{
    if (nvr == nValues) return 1;
    logf_error(inst, "%s: %zu values for %zu value references; every variable here is a scalar", call, nValues, nvr);
    return 0;
}

/* a getter's or setter's first checks: a live instance, one value per value reference */
static int scalar_call(Instance *inst, const char *call, size_t nvr, size_t nValues)
{
    return instance_ok(inst, call) && scalars(inst, call, nvr, nValues);
}

FMI3_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, double values[],
                                      size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3GetFloat64", nvr, nValues)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {  /* the independent variable: one at a time, the rest at once */
        if (vr[i] != TIME_VR) continue;
        fmi3Status s = fmi2OK;
        for (size_t k = 0; k < nvr && s == fmi2OK; k++) {
            if (vr[k] == TIME_VR) {
                if (!allowed(inst, "fmi3GetFloat64", GET_STATES)) return fmi2Error;
                values[k] = inst->v.machine & INITIALIZED ? DATA(inst, D_SIM)[SIM_TIME] : inst->v.start_time;
            } else {
                s = fmi2GetReal(c, &vr[k], 1, &values[k]);
            }
        }
        return s;
    }
    return fmi2GetReal(c, vr, nvr, values);
}

FMI3_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      const double values[], size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3SetFloat64", nvr, nValues)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (vr[i] == TIME_VR) return refuse(c, "fmi3SetFloat64: `time` is the independent variable: it cannot be set");
    return fmi2SetReal(c, vr, nvr, values);
}

FMI3_EXPORT fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                                      size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3GetBoolean", nvr, nValues)) return fmi2Error;
    fmi2Boolean one;
    for (size_t i = 0; i < nvr; i++) {
        fmi3Status s = fmi2GetBoolean(c, &vr[i], 1, &one);
        if (s != fmi2OK) return s;
        values[i] = one != fmi2False;
    }
    return fmi2OK;
}

FMI3_EXPORT fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                      const fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3SetBoolean", nvr, nValues)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        fmi2Boolean one = values[i];
        fmi3Status s = fmi2SetBoolean(c, &vr[i], 1, &one);
        if (s != fmi2OK) return s;
    }
    return fmi2OK;
}

FMI3_EXPORT fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                                     size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3GetString", nvr, nValues)) return fmi2Error;
    return fmi2GetString(c, vr, nvr, values);
}

FMI3_EXPORT fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                     const fmi3String values[], size_t nValues)
{
    Instance *inst = (Instance *)c;
    if (!scalar_call(inst, "fmi3SetString", nvr, nValues)) return fmi2Error;
    return fmi2SetString(c, vr, nvr, values);
}

/* the types without variables here: any value reference is refused, as an unknown one */
#define NO_VARIABLES(Type, T)                                                                                      \
    FMI3_EXPORT fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T values[],    \
                                         size_t nValues)                                                           \
    {                                                                                                              \
        (void)values;                                                                                              \
        (void)nValues;                                                                                             \
        return nvr == 0 ? fmi2OK : refuse(c, "fmi3Get" #Type ": no variable of this type");                        \
        (void)vr;                                                                                                  \
    }                                                                                                              \
    FMI3_EXPORT fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,                \
                                         const T values[], size_t nValues)                                         \
    {                                                                                                              \
        (void)values;                                                                                              \
        (void)nValues;                                                                                             \
        (void)vr;                                                                                                  \
        return nvr == 0 ? fmi2OK : refuse(c, "fmi3Set" #Type ": no variable of this type");                        \
    }
NO_VARIABLES(Float32, float)
NO_VARIABLES(Int8, int8_t)
NO_VARIABLES(UInt8, uint8_t)
NO_VARIABLES(Int16, int16_t)
NO_VARIABLES(UInt16, uint16_t)
NO_VARIABLES(Int32, int32_t)
NO_VARIABLES(UInt32, uint32_t)
NO_VARIABLES(Int64, int64_t)
NO_VARIABLES(UInt64, uint64_t)

FMI3_EXPORT fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                                     fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi3GetBinary: no variable of this type");
}

FMI3_EXPORT fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                     const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi3SetBinary: no variable of this type");
}

FMI3_EXPORT fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi3GetClock: this FMU has no clocks");
}

FMI3_EXPORT fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi3SetClock: this FMU has no clocks");
}

/* not provided: each answers alike, whatever its arguments */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
FMI3_EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n)
{
    return refuse(c, "fmi3GetNumberOfVariableDependencies: the dependencies are in the model description");
}

FMI3_EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                                   size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                                   size_t elementIndicesOfIndependents[], int dependencyKinds[],
                                                   size_t nDependencies)
{
    return refuse(c, "fmi3GetVariableDependencies: the dependencies are in the model description");
}
#pragma GCC diagnostic pop

/* --- FMU states: FMI 2.0's */
FMI3_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) { return fmi2GetFMUstate(c, state); }
FMI3_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) { return fmi2SetFMUstate(c, state); }
FMI3_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) { return fmi2FreeFMUstate(c, state); }

FMI3_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size)
{
    return fmi2SerializedFMUstateSize(c, state, size);
}

FMI3_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte serializedState[],
                                             size_t size)
{
    return fmi2SerializeFMUstate(c, state, (fmi2Byte *)serializedState, size);
}

FMI3_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                               fmi3FMUState *state)
{
    return fmi2DeSerializeFMUstate(c, (const fmi2Byte *)serializedState, size, state);
}

/* not provided: each answers alike, whatever its arguments */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
FMI3_EXPORT fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                                    size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                                    const double seed[], size_t nSeed, double sensitivity[],
                                                    size_t nSensitivity)
{
    return refuse(c, "fmi3GetDirectionalDerivative: not provided (providesDirectionalDerivatives = false)");
}

FMI3_EXPORT fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                                const fmi3ValueReference knowns[], size_t nKnowns, const double seed[],
                                                size_t nSeed, double sensitivity[], size_t nSensitivity)
{
    return refuse(c, "fmi3GetAdjointDerivative: not provided (providesAdjointDerivatives = false)");
}
#pragma GCC diagnostic pop

FMI3_EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{
    return refuse(c, "fmi3EnterConfigurationMode: this FMU has no structural parameters");
}

FMI3_EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{
    return refuse(c, "fmi3ExitConfigurationMode: this FMU has no structural parameters");
}

FMI3_EXPORT fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                                const int32_t orders[], double values[], size_t nValues)
{
    (void)vr;
    (void)nvr;
    (void)orders;
    (void)values;
    (void)nValues;
    return refuse(c, "fmi3GetOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
}

FMI3_EXPORT fmi3Status fmi3DoStep(fmi3Instance c, double currentCommunicationPoint, double communicationStepSize,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                                  fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                  double *lastSuccessfulTime)
{
    fmi3Status s = fmi2DoStep(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint);
    Instance *inst = (Instance *)c;
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    if (lastSuccessfulTime && live_has(inst) && (inst->v.machine & INITIALIZED))
        *lastSuccessfulTime = DATA(inst, D_SIM)[SIM_TIME];
    return s;
}

/* --- model exchange, scheduled execution and clocks: not this FMU's interfaces (co-simulation only,
 * no clocks); present because a host may bind every FMI 3.0 function when it loads the binary */
#define NOT_HERE(what) return refuse(c, what ": not provided (a co-simulation FMU without clocks)")
/* they answer every call alike, whatever its arguments */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
typedef int fmi3IntervalQualifier;
#define NOT_PROVIDED(Name, ...) \
    FMI3_EXPORT fmi3Status fmi3##Name(fmi3Instance c, __VA_ARGS__) { NOT_HERE("fmi3" #Name); }

FMI3_EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { NOT_HERE("fmi3EnterContinuousTimeMode"); }
FMI3_EXPORT fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { NOT_HERE("fmi3EvaluateDiscreteStates"); }
NOT_PROVIDED(ActivateModelPartition, fmi3ValueReference clock, double t)
NOT_PROVIDED(CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
             fmi3Boolean *terminateSimulation)
NOT_PROVIDED(SetTime, double time)
NOT_PROVIDED(SetContinuousStates, const double values[], size_t n)
NOT_PROVIDED(GetContinuousStateDerivatives, double values[], size_t n)
NOT_PROVIDED(GetEventIndicators, double values[], size_t n)
NOT_PROVIDED(GetContinuousStates, double values[], size_t n)
NOT_PROVIDED(GetNominalsOfContinuousStates, double values[], size_t n)
NOT_PROVIDED(GetNumberOfEventIndicators, size_t *n)
NOT_PROVIDED(GetNumberOfContinuousStates, size_t *n)
NOT_PROVIDED(UpdateDiscreteStates, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
             fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
             fmi3Boolean *nextEventTimeDefined, double *nextEventTime)
NOT_PROVIDED(GetIntervalDecimal, const fmi3ValueReference vr[], size_t n, double intervals[],
             fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(GetIntervalFraction, const fmi3ValueReference vr[], size_t n, uint64_t counters[],
             uint64_t resolutions[], fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(GetShiftDecimal, const fmi3ValueReference vr[], size_t n, double shifts[])
NOT_PROVIDED(GetShiftFraction, const fmi3ValueReference vr[], size_t n, uint64_t counters[], uint64_t resolutions[])
NOT_PROVIDED(SetIntervalDecimal, const fmi3ValueReference vr[], size_t n, const double intervals[])
NOT_PROVIDED(SetIntervalFraction, const fmi3ValueReference vr[], size_t n, const uint64_t counters[],
             const uint64_t resolutions[])
NOT_PROVIDED(SetShiftDecimal, const fmi3ValueReference vr[], size_t n, const double shifts[])
NOT_PROVIDED(SetShiftFraction, const fmi3ValueReference vr[], size_t n, const uint64_t counters[],
             const uint64_t resolutions[])
#pragma GCC diagnostic pop
