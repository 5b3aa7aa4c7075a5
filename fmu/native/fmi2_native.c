/* FMI 2.0 co-simulation entry points of the native OffshoreCrane.fmu: no Python, no numba.
 *
 * Written for this project from the FMI 2.0 standard (section 2.1 types and functions, section 4
 * co-simulation and its state machine).  The state machine (the states, which states each call is
 * allowed in, the refusals and their messages) and the instantiation checks are fmi_machine.h's, the
 * same header the Python FMU's libraries include (through fmi_python.h); this file keeps its own
 * Instance, logger and entry points.
 * The physics is the core's own kernels, compiled ahead of time by numba to object code
 * (crane_model/api/native_entry.py, fmu/native_build.py) and linked here: one C function
 *
 *   crane_kernel(op, model pointers, model shapes, data pointers, data shapes, args, work, info, mat)
 *
 * that sets a simulation up (the static state, the hoist limits, the stability limit and the step:
 * crane_model/kernels/init_kernels.py), advances it (stepping.rollout) or computes its outputs
 * (stepping.outputs).  This file holds no physics: it keeps the FMU's variables (the table
 * crane_variables.h, generated from crane_model/signals.py), checks values against the signal
 * table's ranges and internal_step against the core's floor, reads the compiled model the parameters
 * select (resources/models/<case>.img, written at build time), and answers every call with a status
 * and a logged message.
 *
 * Every instance owns its memory (several instances per process, no global state).  FMU states are
 * copies of the instance's variables and of the simulation's whole data, so a restored state
 * continues bit for bit; serialised, they are the same bytes with a header.
 *
 * Built by fmu/native_build.py with -DFMU_GUID="..." and crane_variables.h in the include path;
 * fmi3_native.c includes this file and adds the FMI 3.0 functions over the same instances.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crane_variables.h"

#ifndef FMU_GUID
#error "compile with -DFMU_GUID=\"<guid of modelDescription.xml>\""
#endif

#define FMI2_EXPORT __attribute__((visibility("default")))

/* --- FMI 2.0 types: the standard's own header, as FMPy ships it (the build's -I) */
#include "fmi2FunctionTypes.h"

/* the compiled kernels (crane_model/api/native_entry.py) */
extern int32_t crane_kernel(int32_t op, void **mp, int64_t *ms, void **dp, int64_t *ds, double *args, double *work,
                            double *info, double *mat);

#define STATE_MAGIC 0x0FC2A7E6u
#define SERIAL_MAGIC "OCNSTAT2"  /* 2: with the SHA-256 trailer */
#define MAX_ARRAYS 64
#define ALIGN 64

/* the image header (crane_model/api/native_entry.py HEADER_FORMAT, little-endian) */
typedef struct {
    char magic[8];
    uint32_t version, table_offset;
    int64_t n_model, n_data, nq, ns, work_len, n_out, n_in, n_setup, n_info, total, data_bytes, reserved;
    char digest[16];
    char discretization[32], pedestal_model[32];
} ImageHeader;

typedef struct {
    int64_t offset, nbytes, dtype, ndim, shape[4];
} ImageArray;

typedef struct Instance Instance;

/* what an FMU state holds: the variables and, once initialized, the simulation's whole data */
typedef struct {
    int machine;                 /* the state machine's state (fmi_machine.h), saved and restored with the rest */
    double start_time;
    double params[N_PARAMS];     /* the real parameters' values (strings in pstrings) */
    char *pstrings[N_PARAMS];    /* owned; NULL for a real parameter */
    double inputs[N_INPUTS];
    unsigned char changed[N_INPUTS];  /* set since the simulation last took them */
    double outputs[N_OUTPUTS];
    double internal_step;
    size_t data_size;            /* 0 before initialization */
    unsigned char *data;         /* owned copy of the data block */
    char case_name[64];
} Vars;

typedef struct SavedState {
    unsigned magic;
    Instance *owner;
    Vars vars;
    struct SavedState *prev, *next;
} SavedState;

struct Instance {
    char *name;
    void *env;
    fmi2CallbackLogger logger;
    void (*logger3)(void *env, int status, const char *category, const char *message);  /* FMI 3.0's */
    int logging_on;
    char *resources;
    Vars v;                      /* v.data is the live data block */
    /* the compiled model (read-only after loading) and the simulation's views of v.data */
    unsigned char *image;
    int64_t n_model, n_data, nq, ns, work_len;
    void *mp[MAX_ARRAYS];
    int64_t ms[4 * MAX_ARRAYS];
    void *dp[MAX_ARRAYS];
    int64_t ds[4 * MAX_ARRAYS];
    size_t data_offset[MAX_ARRAYS], data_nbytes[MAX_ARRAYS];
    double *work, *mat;
    double *saved_y, *saved_sim;  /* a step's start, for a discarded step */
    double kernel_out[N_OUTPUTS];
    char *strings[N_PARAMS];     /* fmi2GetString's answers */
    SavedState *states;
};

/* the state machine (fmi_machine.h) reads and writes the state in the variables; its refusals name
 * FMI 2.0's state machine, which the FMI 3.0 layer (fmi3_native.c) maps onto */
#define FMI_MACHINE_STATE(inst) ((inst)->v.machine)
#define FMI_MACHINE_VERSION(inst) 2
#include "fmi_machine.h"
#include "sha256.h"

/* fmi_machine.h's messages to the host: FMI 3.0's logger takes the text, FMI 2.0's a printf format, the
 * message as one that shows as it is (fmi2_format_of) */
static void log_text(const Instance *inst, int status, const char *category, const char *text)
{
    if (inst->logger3 != NULL) {
        inst->logger3(inst->env, status, category, text);
        return;
    }
    if (inst->logger == NULL) return;
    char format[4096];
    fmi2_format_of(text, format, sizeof format);
    inst->logger(inst->env, inst->name, (fmi2Status)status, category, format);
}

static const Variable *variable(fmi2ValueReference vr)
{
    return vr < N_VARIABLES ? &VARIABLES[vr] : NULL;
}

/* --- variables */
static void vars_defaults(Vars *v)
{
    memset(v, 0, sizeof *v);
    v->machine = INSTANTIATED;
    for (int i = 0; i < N_VARIABLES; i++) {
        const Variable *var = &VARIABLES[i];
        if (var->causality == C_PARAMETER) {
            if (var->kind == K_STRING) v->pstrings[var->index] = strdup(var->start_string);
            else v->params[var->index] = var->start;
        } else if (var->causality == C_INPUT) {
            v->inputs[var->index] = var->start;
        } else {
            v->outputs[var->index] = var->start;
        }
    }
}

static void vars_free(Vars *v)
{
    for (int i = 0; i < N_PARAMS; i++) {
        free(v->pstrings[i]);
        v->pstrings[i] = NULL;
    }
    free(v->data);
    v->data = NULL;
    v->data_size = 0;
}

/* a deep copy; 0 when out of memory (dst then holds nothing to free) */
static int vars_copy(Vars *dst, const Vars *src)
{
    *dst = *src;
    dst->data = NULL;
    for (int i = 0; i < N_PARAMS; i++) dst->pstrings[i] = NULL;
    int ok = 1;
    for (int i = 0; i < N_PARAMS; i++)
        if (src->pstrings[i] != NULL && (dst->pstrings[i] = strdup(src->pstrings[i])) == NULL) ok = 0;
    if (src->data_size) {
        dst->data = malloc(src->data_size);
        if (dst->data == NULL) ok = 0;
        else memcpy(dst->data, src->data, src->data_size);
    }
    if (!ok) {
        vars_free(dst);
        return 0;
    }
    return 1;
}

/* --- the compiled model */
static void release_model(Instance *inst)
{
    free(inst->image);
    free(inst->work);
    free(inst->mat);
    free(inst->saved_y);
    free(inst->saved_sim);
    inst->image = NULL;
    inst->work = inst->mat = inst->saved_y = inst->saved_sim = NULL;
    free(inst->v.data);
    inst->v.data = NULL;
    inst->v.data_size = 0;
}

static void *aligned(size_t size)
{
    void *p = NULL;
    if (posix_memalign(&p, ALIGN, size ? size : ALIGN) != 0) return NULL;
    return p;
}

/* point the data views at v.data (after it was allocated or replaced) */
static void bind_data(Instance *inst)
{
    for (int64_t i = 0; i < inst->n_data; i++) inst->dp[i] = inst->v.data + inst->data_offset[i];
}

/* "K3w3J3" -> "K3W3J3" with counts 0..40, as crane_model.api.discretization.parse_discretization; the
 * equivalent pedestal ignores K (compile_model: K = 1).  0 when it is no KxWyJz. */
static int case_name(const char *disc, const char *pedestal, char *out, size_t size)
{
    int counts[3];
    const char *letters = "KWJ";
    const char *p = disc;
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\f' || *p == '\v') p++;
    for (int k = 0; k < 3; k++) {
        if (*p != letters[k] && *p != letters[k] + ('a' - 'A')) return 0;
        p++;
        if (*p < '0' || *p > '9') return 0;
        long n = 0;
        while (*p >= '0' && *p <= '9') {
            n = n * 10 + (*p - '0');
            if (n > 1000000) return 0;
            p++;
        }
        if (n > MAX_SDES) return 0;
        counts[k] = (int)n;
    }
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r' || *p == '\f' || *p == '\v') p++;
    if (*p) return 0;
    if (strcmp(pedestal, "equivalent") == 0) counts[0] = 1;
    snprintf(out, size, "K%dW%dJ%d-%s", counts[0], counts[1], counts[2], pedestal);
    return 1;
}

/* Read resources/models/<case>.img and make the views; 0 with a message in why. */
static int load_model(Instance *inst, const char *name, char *why, size_t why_size)
{
    char file[4096];
    snprintf(file, sizeof file, "%s/models/%s.img", inst->resources, name);
    FILE *f = fopen(file, "rb");
    if (f == NULL) {
        snprintf(why, why_size, "NOT_CARRIED");
        return 0;
    }
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *image = size > (long)sizeof(ImageHeader) ? aligned((size_t)size) : NULL;
    if (image == NULL || fread(image, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(image);
        snprintf(why, why_size, "cannot read the compiled model %s", file);
        return 0;
    }
    fclose(f);
    ImageHeader h;
    memcpy(&h, image, sizeof h);
    if (memcmp(h.magic, "CRANEIMG", 8) != 0 || h.version != IMAGE_VERSION || memcmp(h.digest, LAYOUT_DIGEST, 16) != 0
        || h.n_out != N_OUTPUTS || h.n_in != N_INPUTS || h.n_setup != N_SETUP || h.n_info != N_INFO
        || h.n_model + h.n_data > MAX_ARRAYS || h.n_model != N_MODEL_ARRAYS || h.n_data != N_DATA_ARRAYS
        || h.total != size) {
        free(image);
        snprintf(why, why_size, "the compiled model %s is not of this FMU's build (rebuild the FMU)", file);
        return 0;
    }
    const ImageArray *table = (const ImageArray *)(image + h.table_offset);
    size_t data_size = 0;
    for (int64_t i = 0; i < h.n_model + h.n_data; i++) {
        if (table[i].offset < 0 || table[i].offset + table[i].nbytes > size) {
            free(image);
            snprintf(why, why_size, "the compiled model %s is damaged", file);
            return 0;
        }
        if (i >= h.n_model) {
            inst->data_offset[i - h.n_model] = data_size;
            inst->data_nbytes[i - h.n_model] = (size_t)table[i].nbytes;
            data_size += ((size_t)table[i].nbytes + ALIGN - 1) / ALIGN * ALIGN;
        }
    }
    int64_t n = 2 * (h.nq);
    inst->v.data = aligned(data_size);
    inst->work = malloc(sizeof(double) * (size_t)(h.work_len > N_OUTPUTS + 1 ? h.work_len : N_OUTPUTS + 1));
    inst->mat = malloc(sizeof(double) * (size_t)(n * n));
    inst->saved_y = malloc(sizeof(double) * (size_t)n);
    inst->saved_sim = malloc(sizeof(double) * (size_t)N_SIM);
    inst->image = image;
    if (inst->v.data == NULL || inst->work == NULL || inst->mat == NULL || inst->saved_y == NULL
        || inst->saved_sim == NULL) {
        release_model(inst);
        snprintf(why, why_size, "out of memory");
        return 0;
    }
    inst->v.data_size = data_size;
    inst->n_model = h.n_model;
    inst->n_data = h.n_data;
    inst->nq = h.nq;
    inst->ns = h.ns;
    inst->work_len = h.work_len;
    for (int64_t i = 0; i < h.n_model + h.n_data; i++) {
        int64_t *shape = i < h.n_model ? &inst->ms[4 * i] : &inst->ds[4 * (i - h.n_model)];
        for (int d = 0; d < 4; d++) shape[d] = table[i].shape[d];
        if (i < h.n_model) inst->mp[i] = image + table[i].offset;
        else memcpy(inst->v.data + inst->data_offset[i - h.n_model], image + table[i].offset, (size_t)table[i].nbytes);
    }
    bind_data(inst);
    return 1;
}

#define DATA(inst, k) ((double *)(inst)->dp[k])

/* --- values against the signal table */
static int real_ok(const Variable *var, double value)
{
    return isfinite(value) && value >= var->min && value <= var->max;
}

static void refuse_real(Instance *inst, const char *prefix, const Variable *var, double value)
{
    logf_error(inst, "%s`%s`: out of range, got %.17g; expected a finite number from %g to %g (%s)", prefix, var->name,
               value, var->min, var->max, var->unit);
}

/* the core's floor on the RK4 step (crane_model/api/simulate.py check_step_count; issue 23, defect 2): 0 is
 * the simulator's choice, a positive step must be at least MIN_INTERNAL_STEP, or one simulated second
 * would take more than MAX_STEPS_PER_SECOND RK4 steps (1e-12 s never ended) */
static int step_count_ok(const Variable *var, double value)
{
    return !(var->causality == C_PARAMETER && var->index == P_INTERNAL_STEP && value > 0.0
             && value < MIN_INTERNAL_STEP);
}

/* the core's message for a step below the floor (the set-up's own words, crane_variables.h) */
static void step_floor_text(char *out, size_t size, double value)
{
    double params[N_PARAMS] = {0}, info[N_INFO] = {0};
    params[P_INTERNAL_STEP] = value;
    const SetupContext c = {"", "", "", "", 0.0, params, info};
    setup_message(out, size, INIT_STEP_TOO_SMALL, &c);
}

static const Variable *param(int index)
{
    for (int i = 0; i < N_VARIABLES; i++)
        if (VARIABLES[i].causality == C_PARAMETER && VARIABLES[i].index == index) return &VARIABLES[i];
    return NULL;
}

static int choice(const Variable *var, const char *value)
{
    for (int i = 0; i < var->n_choices; i++)
        if (strcmp(var->choices[i], value) == 0) return i;
    return -1;
}

/* hand the inputs set since they were last taken to the simulation, each checked first (on error
 * nothing changes and the reason is logged with `prefix`) */
static int take_inputs(Instance *inst, const char *prefix, int quiet)
{
    for (int i = 0; i < N_INPUTS; i++) {
        if (!inst->v.changed[i]) continue;
        const Variable *var = &VARIABLES[INPUT_VR[i]];
        if (!real_ok(var, inst->v.inputs[i])) {
            if (!quiet) refuse_real(inst, prefix, var, inst->v.inputs[i]);
            return 0;
        }
    }
    double *held = DATA(inst, D_INPUTS);
    for (int i = 0; i < N_INPUTS; i++) {
        if (inst->v.changed[i]) held[i] = inst->v.inputs[i];
        inst->v.changed[i] = 0;
    }
    return 1;
}

static int kernel_outputs(Instance *inst)
{
    crane_kernel(OP_OUTPUTS, inst->mp, inst->ms, inst->dp, inst->ds, NULL, inst->kernel_out, NULL, NULL);
    for (int i = 0; i < N_OUTPUTS; i++)
        if (!isfinite(inst->kernel_out[i])) return 0;
    return 1;
}

static void refresh_if_fed_through(Instance *inst)
{
    if (!(inst->v.machine & INITIALIZED)) return;
    int fed = 0;
    for (int i = 0; i < N_INPUTS; i++) fed |= inst->v.changed[i] && FEEDTHROUGH[i];
    if (!fed || !take_inputs(inst, "", 1)) return;  /* a bad value: fmi2DoStep reports it */
    if (kernel_outputs(inst)) memcpy(inst->v.outputs, inst->kernel_out, sizeof inst->v.outputs);
}

/* --- initialization: the parameters checked, the model loaded, the kernels' set-up */
static const char *const INIT_PREFIX = MODEL_NAME " initialization failed: ";

static fmi2Status initialize(Instance *inst)
{
    Vars *v = &inst->v;
    for (int i = 0; i < N_VARIABLES; i++) {
        const Variable *var = &VARIABLES[i];
        if (var->kind == K_REAL && var->causality == C_PARAMETER && !real_ok(var, v->params[var->index])) {
            refuse_real(inst, INIT_PREFIX, var, v->params[var->index]);
            return fmi2Error;
        }
        if (var->kind == K_REAL && var->causality == C_INPUT && !real_ok(var, v->inputs[var->index])) {
            refuse_real(inst, INIT_PREFIX, var, v->inputs[var->index]);
            return fmi2Error;
        }
        if (var->kind == K_STRING && var->n_choices && choice(var, v->pstrings[var->index]) < 0) {
            logf_error(inst, "%s`%s`: not allowed, got '%s'; expected one of: %s", INIT_PREFIX, var->name,
                       v->pstrings[var->index], var->allowed);
            return fmi2Error;
        }
    }
    const char *disc = v->pstrings[P_DISCRETIZATION];
    const char *pedestal = v->pstrings[P_PEDESTAL_MODEL];
    if (v->pstrings[P_SPEC_FILE][0] != '\0') {
        logf_error(inst, "%s`spec_file`: this native FMU carries its crane compiled in (%s), got '%s'; expected "
                   "empty. For another crane rebuild it: crane-sim build-fmu --native --spec FILE", INIT_PREFIX,
                   CARRIED_SPEC, v->pstrings[P_SPEC_FILE]);
        return fmi2Error;
    }
    char name[64], why[1024];
    if (!case_name(disc, pedestal, name, sizeof name)) {
        logf_error(inst, "%s`discretization`: not of the form KxWyJz, got '%s'; expected e.g. 'K3W3J3' with x, y, z "
                   "whole numbers from 0 to %d", INIT_PREFIX, disc, MAX_SDES);
        return fmi2Error;
    }
    if (!load_model(inst, name, why, sizeof why)) {
        if (strcmp(why, "NOT_CARRIED") == 0)
            logf_error(inst, "%s`discretization`: this native FMU carries no compiled model %s, got '%s' with "
                       "pedestal_model '%s'; expected one of the models it carries: %s. For another, rebuild it: "
                       "crane-sim build-fmu --native --discretizations %s,...", INIT_PREFIX, name, disc, pedestal,
                       CARRIED_CASES, disc);
        else
            logf_error(inst, "%s%s", INIT_PREFIX, why);
        return fmi2Error;
    }
    snprintf(v->case_name, sizeof v->case_name, "%s", name);
    memcpy(DATA(inst, D_INPUTS), v->inputs, sizeof v->inputs);  /* every input held from the start */
    memset(v->changed, 0, sizeof v->changed);
    /* the set-up vector in the signal table's index space (init_kernels.Setup): a number as it is, a
     * string of choices as its value's index among them, a free-form one as 0; the start time after */
    double args[N_SETUP + 1], info[N_INFO];
    memset(info, 0, sizeof info);
    for (int i = 0; i < N_PARAMS; i++) {
        const Variable *var = param(i);
        args[i] = var->kind == K_REAL ? v->params[i] : var->n_choices ? choice(var, v->pstrings[i]) : 0.0;
    }
    args[N_PARAMS] = v->start_time;
    args[N_SETUP] = (double)inst->work_len;
    int status = crane_kernel(OP_SETUP, inst->mp, inst->ms, inst->dp, inst->ds, args, inst->work, info, inst->mat);
    if (status != INIT_OK) {
        const int hanging = strcmp(v->pstrings[P_LOAD_START], "hanging") == 0;
        char model[80], case_name[128], text[2048];
        snprintf(model, sizeof model, "%s", name);
        char *dash = strstr(model, "-rfem");
        if (dash) *dash = '\0';  /* the core's model name: K1W1J1, or K1W1J1-equivalent */
        snprintf(case_name, sizeof case_name, "%s, load_start = %s", model, v->pstrings[P_LOAD_START]);
        const SetupContext c = {model, case_name, v->pstrings[P_LOAD_START],
                                hanging ? "hanging_rope_length" : "rope_slack",
                                hanging ? v->params[P_HANGING_ROPE_LENGTH] : v->params[P_ROPE_SLACK], v->params, info};
        setup_message(text, sizeof text, status, &c);
        logf_error(inst, "%s%s", INIT_PREFIX, text);
        release_model(inst);
        return fmi2Error;
    }
    v->internal_step = info[I_INTERNAL_STEP];
    if (!kernel_outputs(inst)) {
        logf_error(inst, "%sintegration stopped at t = %.6g s: an output became non-finite (NaN or inf) from a finite "
                   "state", INIT_PREFIX, v->start_time);
        release_model(inst);
        return fmi2Error;
    }
    memcpy(v->outputs, inst->kernel_out, sizeof v->outputs);
    return fmi2OK;
}

/* --- FMI 2.0 functions */
FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

/* The instance `probe` (its name, logger and logging) describes, once fmiX_instantiation_ok passed it;
 * NULL, with the reason logged, when out of memory. */
static Instance *new_instance(const Instance *probe, const char *call, const char *resource_location)
{
    char *resources;
    Instance *inst = allocate_instance(probe, call, resource_location, &resources);
    if (inst == NULL) return NULL;
    inst->resources = resources;
    vars_defaults(&inst->v);
    if (!live_add(inst)) {
        vars_free(&inst->v);
        free(inst->resources);
        free(inst->name);
        free(inst);
        logf_error(probe, "%s: out of memory", call);
        return NULL;
    }
    return inst;
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName ? instanceName : "?");
    probe.logging_on = loggingOn != fmi2False;
    if (functions != NULL) {
        probe.logger = functions->logger;
        probe.env = functions->componentEnvironment;
    }
    if (!fmi2_instantiation_ok(&probe, instanceName, fmuType == fmi2CoSimulation, (int)fmuType, fmuGUID, FMU_GUID,
                               fmuResourceLocation))
        return NULL;
    return new_instance(&probe, "fmi2Instantiate", fmuResourceLocation);
}

static void free_states(Instance *inst)
{
    while (inst->states != NULL) {
        SavedState *s = inst->states;
        inst->states = s->next;
        s->magic = 0;
        vars_free(&s->vars);
        free(s);
    }
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!live_remove(inst)) {  /* freed already, or not ours: touch nothing */
        instance_ok(inst, "fmi2FreeInstance");
        return;
    }
    free_states(inst);
    release_model(inst);
    vars_free(&inst->v);
    for (int i = 0; i < N_PARAMS; i++) free(inst->strings[i]);
    free(inst->resources);
    free(inst->name);
    free(inst);
}

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    CHECK(c, "fmi2SetDebugLogging", SET_DEBUG_LOGGING_STATES);
    inst->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    CHECK(c, "fmi2SetupExperiment", SETUP_EXPERIMENT_STATES);
    if (!isfinite(startTime) || fabs(startTime) > MAX_TIME) {
        logf_error(inst, "fmi2SetupExperiment: the start time must be finite (within +-%g s), got %.17g", MAX_TIME,
                   startTime);
        return fmi2Error;
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logf_error(inst, "fmi2SetupExperiment: the stop time must not be before the start time, got %.17g", stopTime);
        return fmi2Error;
    }
    inst->v.start_time = startTime;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK(c, "fmi2EnterInitializationMode", ENTER_INITIALIZATION_STATES);
    inst->v.machine = INIT_MODE;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK(c, "fmi2ExitInitializationMode", EXIT_INITIALIZATION_STATES);
    fmi2Status status = initialize(inst);
    if (status == fmi2OK) inst->v.machine = STEP_MODE;
    return status;  /* on error the instance stays in initialization mode, nothing changed */
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK(c, "fmi2Terminate", TERMINATE_STATES);
    inst->v.machine = TERMINATED;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK(c, "fmi2Reset", RESET_STATES);
    release_model(inst);
    vars_free(&inst->v);
    vars_defaults(&inst->v);
    return fmi2OK;
}

/* --- getting and setting values (fmi_machine.h's GET_STATES and SET_STATES: read from initialization
 * mode on, set until the instance is terminated) */

static fmi2Status check_vrs(Instance *inst, const char *call, const fmi2ValueReference vr[], size_t nvr, int kind,
                            int setting)
{
    static const char *const KINDS[] = {"a Real", "a Boolean", "a String", "an Integer"};
    for (size_t i = 0; i < nvr; i++) {
        const Variable *var = variable(vr[i]);
        if (var == NULL) {
            logf_error(inst, "%s: unknown value reference %u", call, vr[i]);
            return fmi2Error;
        }
        if (var->kind != kind) {
            logf_error(inst, "%s: value reference %u is `%s`, %s, not %s", call, vr[i], var->name,
                       KINDS[var->kind], KINDS[kind]);
            return fmi2Error;
        }
        if (!setting) continue;
        if (var->causality == C_OUTPUT) {
            logf_error(inst, "%s: `%s` is an output: it cannot be set", call, var->name);
            return fmi2Error;
        }
        if (var->causality == C_PARAMETER && !(inst->v.machine & (INSTANTIATED | INIT_MODE))) {
            logf_error(inst, "%s: `%s` is a fixed parameter: it can be set only before fmi2ExitInitializationMode "
                       "(fmi2Reset returns to then)", call, var->name);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK(c, "fmi2GetReal", GET_STATES);
    if (!vr_ok(inst, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    if (check_vrs(inst, "fmi2GetReal", vr, nvr, K_REAL, 0) != fmi2OK) return fmi2Error;
    refresh_if_fed_through(inst);
    for (size_t i = 0; i < nvr; i++) {
        const Variable *var = &VARIABLES[vr[i]];
        value[i] = var->causality == C_PARAMETER ? inst->v.params[var->index]
                 : var->causality == C_INPUT     ? inst->v.inputs[var->index]
                                                 : inst->v.outputs[var->index];
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    CHECK(c, "fmi2GetInteger", GET_STATES);
    if (!vr_ok(inst, "fmi2GetInteger", vr, nvr, value)) return fmi2Error;
    return check_vrs(inst, "fmi2GetInteger", vr, nvr, K_INTEGER, 0);  /* the crane has no Integer variables */
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    CHECK(c, "fmi2GetBoolean", GET_STATES);
    if (!vr_ok(inst, "fmi2GetBoolean", vr, nvr, value)) return fmi2Error;
    if (check_vrs(inst, "fmi2GetBoolean", vr, nvr, K_BOOLEAN, 0) != fmi2OK) return fmi2Error;
    refresh_if_fed_through(inst);
    for (size_t i = 0; i < nvr; i++) value[i] = inst->v.outputs[VARIABLES[vr[i]].index] != 0.0;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    CHECK(c, "fmi2GetString", GET_STATES);
    if (!vr_ok(inst, "fmi2GetString", vr, nvr, value)) return fmi2Error;
    if (check_vrs(inst, "fmi2GetString", vr, nvr, K_STRING, 0) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {  /* copies valid until this parameter is read again */
        int k = VARIABLES[vr[i]].index;
        char *copy = strdup(inst->v.pstrings[k]);
        if (copy == NULL) return fmi2Error;
        free(inst->strings[k]);
        inst->strings[k] = copy;
        value[i] = copy;
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CHECK(c, "fmi2SetReal", SET_STATES);
    if (!vr_ok(inst, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    if (check_vrs(inst, "fmi2SetReal", vr, nvr, K_REAL, 1) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {  /* every value checked before any is taken (issue 23, defect 11) */
        const Variable *var = &VARIABLES[vr[i]];
        if (real_ok(var, value[i]) && step_count_ok(var, value[i])) continue;
        const double held = var->causality == C_PARAMETER ? inst->v.params[var->index] : inst->v.inputs[var->index];
        if (!real_ok(var, value[i])) {
            logf_error(inst, "fmi2SetReal refused: `%s`: out of range, got %.17g; expected a finite number from %g to "
                       "%g (%s); `%s` keeps %.17g", var->name, value[i], var->min, var->max, var->unit, var->name, held);
        } else {  /* in range, but below the RK4 step floor: refused now, not at initialization */
            char text[512], kept[32];
            step_floor_text(text, sizeof text, value[i]);
            shortest(kept, sizeof kept, held);
            logf_error(inst, "fmi2SetReal refused: %s; `%s` keeps %s", text, var->name, kept);
        }
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        const Variable *var = &VARIABLES[vr[i]];
        if (var->causality == C_PARAMETER) {
            inst->v.params[var->index] = value[i];
        } else {
            double *held = &inst->v.inputs[var->index];
            if (value[i] != *held || value[i] != value[i]) {  /* unchanged values need no new check */
                *held = value[i];
                inst->v.changed[var->index] = 1;
            }
        }
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[])
{
    CHECK(c, "fmi2SetInteger", SET_STATES);
    if (!vr_ok(inst, "fmi2SetInteger", vr, nvr, value)) return fmi2Error;
    return check_vrs(inst, "fmi2SetInteger", vr, nvr, K_INTEGER, 1);
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[])
{
    CHECK(c, "fmi2SetBoolean", SET_STATES);
    if (!vr_ok(inst, "fmi2SetBoolean", vr, nvr, value)) return fmi2Error;
    return check_vrs(inst, "fmi2SetBoolean", vr, nvr, K_BOOLEAN, 1);  /* the only Boolean is an output */
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[])
{
    CHECK(c, "fmi2SetString", SET_STATES);
    if (!vr_ok(inst, "fmi2SetString", vr, nvr, value)) return fmi2Error;
    if (check_vrs(inst, "fmi2SetString", vr, nvr, K_STRING, 1) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        if (value[i] == NULL) {
            logf_error(inst, "fmi2SetString: NULL string for `%s`", VARIABLES[vr[i]].name);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; i++) {
        char *copy = strdup(value[i]);
        if (copy == NULL) return fmi2Error;
        int k = VARIABLES[vr[i]].index;
        free(inst->v.pstrings[k]);
        inst->v.pstrings[k] = copy;
    }
    return fmi2OK;
}

/* --- stepping */
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2DoStep", DO_STEP_STATES);
    Vars *v = &inst->v;
    double *sim = DATA(inst, D_SIM);
    double t = sim[SIM_TIME];
    if (!(isfinite(currentCommunicationPoint) && isfinite(communicationStepSize) && communicationStepSize > 0)) {
        logf_error(inst, "step refused: the communication point must be finite and the step size finite and > 0, "
                   "got %.17g and %.17g", currentCommunicationPoint, communicationStepSize);
        return fmi2Error;
    }
    if (fabs(currentCommunicationPoint - t) > 1e-9 * fmax(1.0, fabs(t))) {
        logf_error(inst, "step from t = %.17g refused: the crane is at t = %.17g", currentCommunicationPoint, t);
        return fmi2Error;
    }
    if (communicationStepSize > MAX_SUBSTEPS * v->internal_step) {
        logf_error(inst, "step of %.17g s discarded, state unchanged: more than %d RK4 steps of %.17g s; take "
                   "communication steps of at most %.17g s", communicationStepSize, MAX_SUBSTEPS, v->internal_step,
                   MAX_SUBSTEPS * v->internal_step);
        return fmi2Discard;
    }
    char prefix[128];
    snprintf(prefix, sizeof prefix, "step at t = %.17g discarded, state unchanged: ", currentCommunicationPoint);
    double t_end = t + communicationStepSize;
    if (!isfinite(t_end) || fabs(t_end) > MAX_TIME) {
        logf_error(inst, "%s`t_end`: not a usable time, got %.17g; expected a finite number of seconds from %g to %g",
                   prefix, t_end, -MAX_TIME, MAX_TIME);
        return fmi2Discard;
    }
    if (!take_inputs(inst, prefix, 0)) return fmi2Discard;
    double *y = DATA(inst, D_Y);
    int64_t n = 2 * inst->nq;
    memcpy(inst->saved_y, y, sizeof(double) * (size_t)n);
    memcpy(inst->saved_sim, sim, sizeof(double) * N_SIM);
    int status = 0;
    if (t_end > t) {
        double args[3] = {t, t_end, v->internal_step};
        status = crane_kernel(OP_ADVANCE, inst->mp, inst->ms, inst->dp, inst->ds, args, inst->work, inst->work, NULL);
    }
    int finite = status == 0 && kernel_outputs(inst);
    if (!finite) {
        double at = sim[SIM_TIME];
        memcpy(y, inst->saved_y, sizeof(double) * (size_t)n);
        memcpy(sim, inst->saved_sim, sizeof(double) * N_SIM);
        const char *reason = status > 0 && status < N_STEP_STATUS ? STEP_STATUS_TEXT[status]
                                                                  : STEP_STATUS_TEXT[STEP_OUTPUT_NOT_FINITE];
        logf_error(inst, "%sintegration stopped at t = %.6g s: %s", prefix, at, reason);
        return fmi2Discard;
    }
    fmi2Status answer = fmi2OK;
    for (int k = 0; k < N_LIMIT_MESSAGES; k++) {  /* a drive that has just reached a limit: said once */
        const LimitMessage *m = &LIMIT_MESSAGES[k];
        if (inst->kernel_out[m->output] == m->value && v->outputs[m->output] != m->value)
            logf_status(inst, fmi2Warning, "t = %.6g s: %s", sim[SIM_TIME], m->text);
    }
    memcpy(v->outputs, inst->kernel_out, sizeof v->outputs);
    return answer;
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c, "fmi2CancelStep", UNDECLARED_FMI2_STATES);
    logf_error(inst, "fmi2CancelStep: fmi2DoStep always completes before it returns; nothing to cancel");
    return fmi2Error;
}

static fmi2Status no_status(Instance *inst, const char *call)
{
    logf_error(inst, "%s: no such status: fmi2DoStep completes before it returns", call);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    CHECK(c, "fmi2GetStatus", GET_STATUS_STATES);
    return no_status(inst, "fmi2GetStatus");
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK(c, "fmi2GetRealStatus", GET_STATUS_STATES);
    if (s == fmi2LastSuccessfulTime && value != NULL) {
        *value = DATA(inst, D_SIM)[SIM_TIME];
        return fmi2OK;
    }
    return no_status(inst, "fmi2GetRealStatus");
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    CHECK(c, "fmi2GetIntegerStatus", GET_STATUS_STATES);
    return no_status(inst, "fmi2GetIntegerStatus");
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c, "fmi2GetBooleanStatus", GET_STATUS_STATES);
    if (s == fmi2Terminated && value != NULL) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(inst, "fmi2GetBooleanStatus");
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    CHECK(c, "fmi2GetStringStatus", GET_STATUS_STATES);
    return no_status(inst, "fmi2GetStringStatus");
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    CHECK(c, "fmi2SetRealInputDerivatives", UNDECLARED_FMI2_STATES);
    logf_error(inst, "fmi2SetRealInputDerivatives: the FMU holds its inputs constant over a step "
               "(canInterpolateInputs = false)");
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    CHECK(c, "fmi2GetRealOutputDerivatives", UNDECLARED_FMI2_STATES);
    logf_error(inst, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    CHECK(c, "fmi2GetDirectionalDerivative", UNDECLARED_FMI2_STATES);
    logf_error(inst, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false)");
    return fmi2Error;
}

/* --- FMU states */
/* a state of this instance (NULL otherwise): what fmi2GetFMUstate may overwrite and fmi2FreeFMUstate free */
static SavedState *our_state(Instance *inst, fmi2FMUstate state)
{
    for (SavedState *s = inst->states; s != NULL; s = s->next)
        if (s == state && s->magic == STATE_MAGIC) return s;
    return NULL;
}

/* a state of any instance of this library (as fmi2_python.c: a master may carry a state from one
 * instance to another of the same parameters, which restore() checks) */
static SavedState *any_state(Instance *inst, fmi2FMUstate state)
{
    SavedState *s = our_state(inst, state);
    if (s == NULL && state != NULL && ((SavedState *)state)->magic == STATE_MAGIC) s = (SavedState *)state;
    return s;
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2GetFMUstate", FMU_STATE_STATES);
    if (FMUstate == NULL) {
        logf_error(inst, "fmi2GetFMUstate: NULL state pointer");
        return fmi2Error;
    }
    SavedState *s = our_state(inst, *FMUstate);
    Vars copy;
    if (!vars_copy(&copy, &inst->v)) {
        logf_error(inst, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    if (s != NULL) {  /* FMI 2.0: a state given back is overwritten */
        vars_free(&s->vars);
        s->vars = copy;
        return fmi2OK;
    }
    s = calloc(1, sizeof *s);
    if (s == NULL) {
        vars_free(&copy);
        logf_error(inst, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    s->magic = STATE_MAGIC;
    s->owner = inst;
    s->vars = copy;
    s->next = inst->states;
    if (inst->states) inst->states->prev = s;
    inst->states = s;
    *FMUstate = s;
    return fmi2OK;
}

/* may `vars` replace this instance's variables?  (same initialized-ness; once initialized, the
 * same parameters and compiled model) */
static int compatible(Instance *inst, const Vars *vars, const char *call)
{
    int live = (inst->v.machine & INITIALIZED) != 0, saved = (vars->machine & INITIALIZED) != 0;
    if (live != saved) {
        logf_error(inst, "%s: the state and the instance differ in being initialized", call);
        return 0;
    }
    if (!live) return 1;
    char differ[1024] = "";
    for (int i = 0; i < N_VARIABLES; i++) {
        const Variable *var = &VARIABLES[i];
        if (var->causality != C_PARAMETER) continue;
        int same = var->kind == K_STRING ? strcmp(vars->pstrings[var->index], inst->v.pstrings[var->index]) == 0
                                         : memcmp(&vars->params[var->index], &inst->v.params[var->index],
                                                  sizeof(double)) == 0;
        if (!same) {
            size_t used = strlen(differ);
            snprintf(differ + used, sizeof differ - used, "%s%s", used ? ", " : "", var->name);
        }
    }
    if (differ[0]) {
        logf_error(inst, "%s: the state is of an instance with other parameters (%s)", call, differ);
        return 0;
    }
    if (strcmp(vars->case_name, inst->v.case_name) != 0 || vars->data_size != inst->v.data_size) {
        logf_error(inst, "%s: the state is of another compiled model (%s, not %s)", call, vars->case_name,
                   inst->v.case_name);
        return 0;
    }
    return 1;
}

static fmi2Status restore(Instance *inst, const Vars *vars, const char *call)
{
    if (!compatible(inst, vars, call)) return fmi2Error;
    Vars copy;
    if (!vars_copy(&copy, vars)) {
        logf_error(inst, "%s: out of memory", call);
        return fmi2Error;
    }
    if (inst->v.data_size) {  /* the live block stays (the views point into it): its contents are replaced */
        memcpy(inst->v.data, copy.data, copy.data_size);
        free(copy.data);
        copy.data = inst->v.data;
        inst->v.data = NULL;
    }
    int machine = inst->v.machine;
    vars_free(&inst->v);
    inst->v = copy;
    inst->v.machine = machine & INITIALIZED ? vars->machine : machine;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK(c, "fmi2SetFMUstate", FMU_STATE_STATES);
    SavedState *s = any_state(inst, FMUstate);
    if (s == NULL) {
        logf_error(inst, "fmi2SetFMUstate: not a state of this FMU (or freed)");
        return fmi2Error;
    }
    return restore(inst, &s->vars, "fmi2SetFMUstate");
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2FreeFMUstate", FREE_FMU_STATE_STATES);
    if (FMUstate == NULL || *FMUstate == NULL) return fmi2OK;
    SavedState *s = our_state(inst, *FMUstate);
    if (s == NULL) {
        logf_error(inst, "fmi2FreeFMUstate: not a state of this instance (or freed)");
        return fmi2Error;
    }
    if (s->prev) s->prev->next = s->next;
    else inst->states = s->next;
    if (s->next) s->next->prev = s->prev;
    s->magic = 0;
    vars_free(&s->vars);
    free(s);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialised state: SERIAL_MAGIC, the layout digest, then the fixed part of Vars, the parameter
 * strings (length-prefixed) and the data block, all in this machine's byte order (the state is
 * for the same FMU binary), and last the SHA-256 of all that (issue 23, defect 6: a flipped bit
 * anywhere is refused before any byte is read, as the Python FMU's states are). */
typedef struct {
    char magic[8];
    char digest[16];
    uint64_t total;
    int32_t machine;
    int32_t pad;
    double start_time, internal_step;
    double params[N_PARAMS];
    double inputs[N_INPUTS];
    unsigned char changed[N_INPUTS];
    double outputs[N_OUTPUTS];
    char case_name[64];
    uint64_t string_bytes[N_PARAMS];
    uint64_t data_size;
} SerialHeader;

static size_t serial_size(const Vars *v)
{
    size_t size = sizeof(SerialHeader) + v->data_size + SHA256_BYTES;
    for (int i = 0; i < N_PARAMS; i++)
        if (v->pstrings[i]) size += strlen(v->pstrings[i]);
    return size;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK(c, "fmi2SerializedFMUstateSize", FMU_STATE_STATES);
    SavedState *s = any_state(inst, FMUstate);
    if (s == NULL || size == NULL) {
        logf_error(inst, "fmi2SerializedFMUstateSize: not a state of this instance (or freed), or NULL size");
        return fmi2Error;
    }
    *size = serial_size(&s->vars);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                             size_t size)
{
    CHECK(c, "fmi2SerializeFMUstate", FMU_STATE_STATES);
    SavedState *s = any_state(inst, FMUstate);
    if (s == NULL || serializedState == NULL) {
        logf_error(inst, "fmi2SerializeFMUstate: not a state of this instance (or freed), or NULL buffer");
        return fmi2Error;
    }
    const Vars *v = &s->vars;
    size_t need = serial_size(v);
    if (size < need) {
        logf_error(inst, "fmi2SerializeFMUstate: the buffer of %zu bytes is too small; fmi2SerializedFMUstateSize "
                   "says %zu", size, need);
        return fmi2Error;
    }
    SerialHeader h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, SERIAL_MAGIC, 8);
    memcpy(h.digest, LAYOUT_DIGEST, 16);
    h.total = need;
    h.machine = v->machine;
    h.start_time = v->start_time;
    h.internal_step = v->internal_step;
    memcpy(h.params, v->params, sizeof h.params);
    memcpy(h.inputs, v->inputs, sizeof h.inputs);
    memcpy(h.changed, v->changed, sizeof h.changed);
    memcpy(h.outputs, v->outputs, sizeof h.outputs);
    memcpy(h.case_name, v->case_name, sizeof h.case_name);
    for (int i = 0; i < N_PARAMS; i++) h.string_bytes[i] = v->pstrings[i] ? strlen(v->pstrings[i]) : 0;
    h.data_size = v->data_size;
    char *o = serializedState;
    memcpy(o, &h, sizeof h);
    o += sizeof h;
    for (int i = 0; i < N_PARAMS; i++) {
        memcpy(o, v->pstrings[i] ? v->pstrings[i] : "", h.string_bytes[i]);
        o += h.string_bytes[i];
    }
    if (v->data_size) memcpy(o, v->data, v->data_size);
    o += v->data_size;
    sha256(serializedState, need - SHA256_BYTES, (unsigned char *)o);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                               fmi2FMUstate *FMUstate)
{
    CHECK(c, "fmi2DeSerializeFMUstate", FMU_STATE_STATES);
    SerialHeader h;
    if (serializedState == NULL || FMUstate == NULL || size < sizeof h + SHA256_BYTES) {
        logf_error(inst, "fmi2DeSerializeFMUstate: no serialised state of this FMU (%zu bytes, fewer than the "
                   "%zu of a header and checksum)", size, sizeof h + SHA256_BYTES);
        return fmi2Error;
    }
    unsigned char digest[SHA256_BYTES];
    sha256(serializedState, size - SHA256_BYTES, digest);
    if (memcmp(digest, serializedState + size - SHA256_BYTES, SHA256_BYTES) != 0) {
        logf_error(inst, "fmi2DeSerializeFMUstate refused: the SHA-256 checksum does not match the %zu bytes "
                   "(changed, cut or padded); the instance is as it was", size);
        return fmi2Error;
    }
    memcpy(&h, serializedState, sizeof h);
    size_t strings = 0;
    for (int i = 0; i < N_PARAMS; i++) strings += h.string_bytes[i] < size ? h.string_bytes[i] : size;
    if (memcmp(h.magic, SERIAL_MAGIC, 8) != 0 || memcmp(h.digest, LAYOUT_DIGEST, 16) != 0 || h.total != size
        || h.data_size > size || sizeof h + strings + h.data_size + SHA256_BYTES != size
        || (h.machine & ~(ANY_LIVE)) != 0) {
        logf_error(inst, "fmi2DeSerializeFMUstate: not a state serialised by this FMU's build (%zu bytes)", size);
        return fmi2Error;
    }
    Vars v;
    memset(&v, 0, sizeof v);
    v.machine = h.machine;
    v.start_time = h.start_time;
    v.internal_step = h.internal_step;
    memcpy(v.params, h.params, sizeof v.params);
    memcpy(v.inputs, h.inputs, sizeof v.inputs);
    memcpy(v.changed, h.changed, sizeof v.changed);
    memcpy(v.outputs, h.outputs, sizeof v.outputs);
    memcpy(v.case_name, h.case_name, sizeof v.case_name);
    v.case_name[sizeof v.case_name - 1] = '\0';
    const char *p = serializedState + sizeof h;
    int ok = 1;
    for (int i = 0; i < N_PARAMS; i++) {
        const Variable *var = param(i);
        if (var->kind != K_STRING) {
            p += h.string_bytes[i];
            continue;
        }
        v.pstrings[i] = malloc(h.string_bytes[i] + 1);
        if (v.pstrings[i] == NULL) {
            ok = 0;
            break;
        }
        memcpy(v.pstrings[i], p, h.string_bytes[i]);
        v.pstrings[i][h.string_bytes[i]] = '\0';
        p += h.string_bytes[i];
    }
    for (int i = 0; ok && i < N_PARAMS; i++)
        if (param(i)->kind == K_STRING && v.pstrings[i] == NULL) ok = 0;
    if (ok && h.data_size) {
        v.data = aligned(h.data_size);
        if (v.data == NULL) ok = 0;
        else memcpy(v.data, p, h.data_size);
        v.data_size = h.data_size;
    }
    if (!ok) {
        vars_free(&v);
        logf_error(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    SavedState *s = our_state(inst, *FMUstate);
    if (s != NULL) {
        vars_free(&s->vars);
        s->vars = v;
        return fmi2OK;
    }
    s = calloc(1, sizeof *s);
    if (s == NULL) {
        vars_free(&v);
        logf_error(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    s->magic = STATE_MAGIC;
    s->owner = inst;
    s->vars = v;
    s->next = inst->states;
    if (inst->states) inst->states->prev = s;
    inst->states = s;
    *FMUstate = s;
    return fmi2OK;
}
