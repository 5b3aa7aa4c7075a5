/* The FMI calling-sequence state machine and the instantiation checks, one copy for the four libraries
 * of this FMU's two kinds: fmi2_python.c and fmi3_python.c (the Python FMUs, through fmi_python.h) and
 * fmi2_native.c with fmi3_native.c (the native FMU, which maps FMI 3.0 onto its FMI 2.0 layer).
 *
 * Here: the status values, the states (one bit each), the one table of which states each call is
 * allowed in, the standards' names of the states, allowed() / instance_ok() / CHECK, the formatted
 * error message, the argument checks every getter and setter starts with, and what an instantiation
 * must ask for (the instance name, the co-simulation interface, this FMU's GUID or instantiation token,
 * a resource location, which becomes a path).  What differs stays with the includer: its types, its
 * Instance, its logger's signature, its entry points and what each call does once it is allowed.
 *
 * The includer defines, before including this header:
 * - `struct Instance` (typedef'd `Instance`), complete, with a `char *name`: live_instances.h, included
 *   here, keeps copies of freed instances to log later calls with;
 * - FMI_MACHINE_STATE(inst): the int, an lvalue, that holds the instance's state bit;
 * - FMI_MACHINE_VERSION(inst): 2 or 3, the standard whose state names and name the refusals give;
 * and, anywhere in its translation unit, log_text() (declared below): the host's logger, called in its
 * standard's way.
 * Accessors rather than a common struct member, because the two Instance structs keep the state where
 * their FMU states need it: the Python FMU beside its bridge (`inst->machine`, saved in SavedState next
 * to the Python slave's state), the native FMU in its variables (`inst->v.machine`), which an FMU state
 * copies, serializes and restores whole.  A common member would force one layout on the other library's
 * FMU states; a macro names where each keeps it and changes neither.
 *
 * Static functions (each library is one translation unit), every one used by all four libraries but
 * the few of one standard, which are static inline.
 */
#ifndef FMI_MACHINE_H
#define FMI_MACHINE_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if !defined(FMI_MACHINE_STATE) || !defined(FMI_MACHINE_VERSION)
#error "define FMI_MACHINE_STATE(inst) and FMI_MACHINE_VERSION(inst) before including fmi_machine.h"
#endif

/* fmi2Status and fmi3Status alike (FMI 2.0 section 2.1.3 and FMI 3.0's "Status Returned by Functions":
 * OK, Warning, Discard, Error, Fatal = 0..4; plain ints, each converts to either enum without a warning) */
#define ST_OK 0
#define ST_WARNING 1
#define ST_DISCARD 2
#define ST_ERROR 3
#define ST_FATAL 4

/* --- the states: FMI 2.0 section 4.2.4 (co-simulation), FMI 3.0 section 4.2 without event mode; one
 * bit each, so that a set of states is a mask */
enum {
    INSTANTIATED = 1,  /* after instantiation and after reset */
    INIT_MODE = 2,     /* between entering and exiting initialization mode */
    STEP_MODE = 4,     /* initialized: FMI 2.0's stepComplete, FMI 3.0's Step Mode; a discarded step stays here */
    TERMINATED = 8,
    LOST = 16          /* after a fatal error: only freeing (the instance, its FMU states) */
};
#define ANY_LIVE (INSTANTIATED | INIT_MODE | STEP_MODE | TERMINATED)
#define INITIALIZED (STEP_MODE | TERMINATED)

/* --- which states each call is allowed in: the one table the four libraries read (FMI 2.0 section
 * 4.2.4, the table of the co-simulation calling sequence; FMI 3.0 section 4.2, its co-simulation state
 * machine, without event mode).  Outside them CHECK refuses the call with fmiXError and
 * "<call> refused: not allowed when the instance is <state>", and changes nothing. */
#define SET_DEBUG_LOGGING_STATES ANY_LIVE
#define SETUP_EXPERIMENT_STATES INSTANTIATED      /* fmi2SetupExperiment (in fmi3EnterInitializationMode) */
#define ENTER_INITIALIZATION_STATES INSTANTIATED  /* then INIT_MODE */
#define EXIT_INITIALIZATION_STATES INIT_MODE      /* then STEP_MODE */
#define DO_STEP_STATES STEP_MODE
#define TERMINATE_STATES STEP_MODE                /* then TERMINATED */
#define RESET_STATES ANY_LIVE                     /* then INSTANTIATED */
#define GET_STATES (INIT_MODE | STEP_MODE | TERMINATED)   /* the getters: values from initialization on */
#define SET_STATES (INSTANTIATED | INIT_MODE | STEP_MODE) /* the setters: until terminated */
#define GET_STATUS_STATES INITIALIZED             /* FMI 2.0's fmi2Get*Status */
#define FMU_STATE_STATES ANY_LIVE                 /* getting, setting, (de)serializing an FMU state */
#define FREE_FMU_STATE_STATES (ANY_LIVE | LOST)   /* also when lost, so that a host can free what it holds */
/* The functions of what this FMU does not declare (FMI 2.0: derivatives, and asynchronous steps, so
 * fmi2CancelStep; FMI 3.0: event mode, model exchange, clocks, ...): refused with their reason, which
 * the FMI 3.0 libraries give even after a fatal error. */
#define UNDECLARED_FMI2_STATES ANY_LIVE
#define UNDECLARED_FMI3_STATES (ANY_LIVE | LOST)

/* the standards' names of the states, in bit order, and of the standards, in messages */
static const char *const STATE_NAMES[2][5] = {
    {"instantiated", "initialization mode", "step complete", "terminated", "lost (after fmi2Fatal)"},
    {"instantiated", "initialization mode", "step mode", "terminated", "lost (after fmi3Fatal)"},
};
static const char *const STANDARD_NAMES[2] = {"FMI 2.0", "FMI 3.0"};

static const char *state_name(int version, int machine)
{
    for (int i = 0; i < 5; i++)
        if (machine == (1 << i)) return STATE_NAMES[version == 3][i];
    return "?";
}

/* --- messages */

/* the includer's: `text` to the host's logger, if it gave one (FMI 2.0 section 2.1.5 fmi2CallbackLogger,
 * FMI 3.0's fmi3LogMessageCallback) */
static void log_text(const Instance *inst, int status, const char *category, const char *text);

__attribute__((format(printf, 3, 4))) static void logf_status(const Instance *inst, int status, const char *fmt, ...)
{
    char text[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_text(inst, status, status == ST_WARNING ? "logStatusWarning" : "logStatusError", text);
}
#define logf_error(inst, ...) logf_status(inst, ST_ERROR, __VA_ARGS__)

/* FMI 2.0's logger takes a printf format (section 2.1.5, fmi2CallbackLogger), which many hosts (FMPy)
 * show unformatted: the message itself as the format, with every '%' doubled, shows as it is in both
 * kinds of host.  Inline: FMI 3.0's logger takes the text. */
static inline void fmi2_format_of(const char *text, char *format, size_t size)
{
    size_t o = 0;
    for (const char *p = text; *p && o + 2 < size; p++) {
        if (*p == '%') format[o++] = '%';
        format[o++] = *p;
    }
    format[o] = '\0';
}

/* --- the state machine */

#include "live_instances.h"

/* Is `call` allowed now?  If not, say why and change nothing. */
static int allowed(Instance *inst, const char *call, int states)
{
    if (FMI_MACHINE_STATE(inst) & states) return 1;
    int version = FMI_MACHINE_VERSION(inst);
    logf_error(inst, "%s refused: not allowed when the instance is %s (%s co-simulation state machine)", call,
               state_name(version, FMI_MACHINE_STATE(inst)), STANDARD_NAMES[version == 3]);
    return 0;
}

/* Is `c` a live instance of this library?  A freed one is refused with a message to its host's
 * logger when it is one of the last freed (live_instances.h), any other pointer silently. */
static int instance_ok(const void *c, const char *call)
{
    if (live_has(c)) return 1;
    Instance note;
    if (live_freed_note(c, &note)) logf_error(&note, "%s refused: the instance was freed; nothing was done", call);
    return 0;
}

/* The start of every call on an instance: `inst` for `c`, or fmiXError when `c` is not a live instance
 * or the call is not allowed in its state. */
#define CHECK(c, call, states)                                   \
    Instance *inst = (Instance *)(c);                            \
    if (!instance_ok(inst, call)) return ST_ERROR;               \
    if (!allowed(inst, call, states)) return ST_ERROR

/* The getters' and setters' arrays (FMI 2.0 section 2.1.7, and FMI 3.0's fmi3Get/fmi3Set{VariableType}):
 * none NULL unless there are no values. */
static int vr_ok(Instance *inst, const char *call, const unsigned int vr[], size_t nvr, const void *values)
{
    if (nvr == 0 || (vr != NULL && values != NULL)) return 1;
    logf_error(inst, "%s refused: NULL value reference or value array for %zu values", call, nvr);
    return 0;
}

/* --- instantiation (FMI 2.0 section 2.1.5 fmi2Instantiate, FMI 3.0 section 2.2's
 * fmi3InstantiateCoSimulation): what the host must ask for, checked in one order for every library:
 * the instance name, the co-simulation interface, this FMU's GUID or token, (FMI 3.0) no event mode
 * and no intermediate variables, a resource location.  `probe` is the instance to be, with its name and
 * logger (nothing it owns), so that a refusal reaches the host's logger.  The two standards' entries
 * are static inline: each library calls its own standard's only, and an unused inline function is no
 * warning. */

/* The refusal of an interface other than co-simulation: fmi2Instantiate's fmuType (version 2), or
 * fmi3InstantiateModelExchange and fmi3InstantiateScheduledExecution themselves (version 3). */
static void refuse_interface(const Instance *probe, const char *call, int version, int fmu_type)
{
    if (version == 2) logf_error(probe, "%s: this FMU is for co-simulation only, got fmuType %d", call, fmu_type);
    else logf_error(probe, "%s: this FMU is for co-simulation only", call);
}

/* what both standards ask alike; 1 when the instantiation may go on, 0 with the reason logged */
static int name_and_token_ok(const Instance *probe, const char *call, int version, const char *instance_name,
                             int co_simulation, int fmu_type, const char *token, const char *expected)
{
    if (instance_name == NULL || instance_name[0] == '\0') {
        logf_error(probe, "%s: the instance name must not be empty", call);
        return 0;
    }
    if (!co_simulation) {
        refuse_interface(probe, call, version, fmu_type);
        return 0;
    }
    if (token == NULL || strcmp(token, expected) != 0) {
        logf_error(probe, "%s: %s %s does not match this FMU's %s", call, version == 2 ? "GUID" : "instantiation token",
                   token ? token : "NULL", expected);
        return 0;
    }
    return 1;
}

static int resource_location_ok(const Instance *probe, const char *call, const char *resource_location)
{
    if (resource_location != NULL) return 1;
    logf_error(probe, "%s: no resource location", call);
    return 0;
}

/* fmi2Instantiate's arguments; `co_simulation`: fmuType == fmi2CoSimulation */
static inline int fmi2_instantiation_ok(const Instance *probe, const char *instance_name, int co_simulation,
                                        int fmu_type, const char *guid, const char *expected,
                                        const char *resource_location)
{
    return name_and_token_ok(probe, "fmi2Instantiate", 2, instance_name, co_simulation, fmu_type, guid, expected)
        && resource_location_ok(probe, "fmi2Instantiate", resource_location);
}

/* fmi3InstantiateCoSimulation's arguments */
static inline int fmi3_instantiation_ok(const Instance *probe, const char *instance_name, const char *token,
                                        const char *expected, int event_mode_used, size_t n_intermediate,
                                        const char *resource_path)
{
    const char *call = "fmi3InstantiateCoSimulation";
    if (!name_and_token_ok(probe, call, 3, instance_name, 1, 0, token, expected)) return 0;
    if (event_mode_used) {
        logf_error(probe, "%s: this FMU has no event mode (hasEventMode=\"false\")", call);
        return 0;
    }
    if (n_intermediate > 0) {
        logf_error(probe, "%s: this FMU provides no intermediate variables, %zu asked for", call, n_intermediate);
        return 0;
    }
    return resource_location_ok(probe, call, resource_path);
}

/* The resources folder of an instantiation (malloc'd; NULL when out of memory): "file:///a/b%20c/" ->
 * "/a/b c" for FMI 2.0's fmuResourceLocation (an RFC 8089 file URI, FMI 2.0 section 2.1.5); a plain
 * path, FMI 3.0's resourcePath, is kept as it is.  Without trailing separators. */
static char *resource_path(const char *uri)
{
    const char *p = uri;
    int is_uri = 1;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file:/", 6) == 0) p += 5;
    else is_uri = 0;
    char *out = malloc(strlen(p) + 1), *o = out;
    if (out == NULL) return NULL;
    for (; *p; p++) {
        unsigned hex;
        if (is_uri && p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &hex) == 1) {
            *o++ = (char)hex;
            p += 2;
        } else {
            *o++ = *p;
        }
    }
    while (o > out + 1 && o[-1] == '/') o--;
    *o = '\0';
    return out;
}

/* A new instance, a copy of the checked `probe` with its own name, in the state INSTANTIATED, and its
 * resources folder in *resources (both malloc'd: the includer keeps or frees the folder); NULL, with
 * the reason logged, when out of memory.  The includer adds what it owns, then live_add()s it. */
static Instance *allocate_instance(const Instance *probe, const char *call, const char *resource_location,
                                   char **resources)
{
    Instance *inst = calloc(1, sizeof *inst);
    char *name = strdup(probe->name);
    *resources = resource_path(resource_location);
    if (inst == NULL || name == NULL || *resources == NULL) {
        free(inst);
        free(name);
        free(*resources);
        *resources = NULL;
        logf_error(probe, "%s: out of memory", call);
        return NULL;
    }
    *inst = *probe;
    inst->name = name;
    FMI_MACHINE_STATE(inst) = INSTANTIATED;
    return inst;
}

#endif /* FMI_MACHINE_H */
