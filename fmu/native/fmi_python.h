/* What OffshoreCrane.fmu's FMI 2.0 and FMI 3.0 libraries share: the embedded Python and the bridge.
 *
 * Included once by fmi2_python.c and once by fmi3_python.c (static functions: each library is one
 * translation unit).  The layers: fmi_machine.h, which the native FMU's library includes too, holds
 * the FMI state machine (the states, the table of which states each call is allowed in, CHECK) and
 * the instantiation checks; this header adds what both Python libraries do alike: the Python slave
 * (``fmu/offshore_crane.py``, whose bridge ``fmu/bridge.py`` answers every call with (status, payload, messages) and
 * never raises), the FMU states and their serialized bytes (the format is ``fmu/state_bytes.py``'s,
 * ``serialize_state``).  What differs is the includer's: the types, the logger's signature (``emit``),
 * the entry points.
 *
 * Every Python object reference is owned by exactly one C field and released once (see the
 * README's "The FMU" for what pythonfmu 0.7 got wrong).  Python runs in the host's interpreter (an
 * FMI tool written in Python) or in one started here for a host without Python; the libraries are
 * not linked to libpython, so such a host must preload it.
 */
#ifndef FMI_PYTHON_H
#define FMI_PYTHON_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STATE_MAGIC 0x0FC2A7E5u

typedef struct Instance Instance;

/* the host's logger, called in the includer's standard's way */
typedef void (*Emit)(const Instance *inst, int status, const char *category, const char *text);

typedef struct SavedState {
    unsigned magic;          /* guards against a pointer that is not one of ours */
    Instance *owner;         /* the instance whose state freeing or freeing itself frees it */
    int machine;             /* the state machine's state when it was saved */
    PyObject *python;        /* owned: the Python slave's state */
    PyObject *serialized;    /* owned, or NULL: its bytes, made by the size query and kept for serializing */
    struct SavedState *prev, *next;
} SavedState;

struct Instance {
    char *name;
    void *env;
    void (*logger)(void);    /* the host's callback, as emit casts it back */
    Emit emit;
    int fmi;                 /* 2 or 3: the standard of the refusals and of the serialized states */
    int logging_on;
    int machine;             /* the state machine's state (fmi_machine.h) */
    PyObject *bridge;        /* owned */
    char **strings;          /* the last string getter's answers, valid until its next call */
    size_t n_strings;
    SavedState *states;      /* every FMU state of this instance not yet freed */
};

/* the state machine (fmi_machine.h) reads and writes these */
#define FMI_MACHINE_STATE(inst) ((inst)->machine)
#define FMI_MACHINE_VERSION(inst) ((inst)->fmi)
#include "fmi_machine.h"

static void log_text(const Instance *inst, int status, const char *category, const char *text)
{
    if (inst->logger != NULL && inst->emit != NULL) inst->emit(inst, status, category, text);
}

/* --- Python */

/* A Python failure the bridge could not answer: the message goes to the log, the instance is lost. */
static int python_failure(Instance *inst, const char *call)
{
    PyObject *type, *value, *traceback;
    PyErr_Fetch(&type, &value, &traceback);
    const char *text = "unknown error";
    PyObject *str = value ? PyObject_Str(value) : NULL;
    if (str != NULL) text = PyUnicode_AsUTF8(str);
    if (text == NULL) {
        PyErr_Clear();
        text = "unprintable error";
    }
    logf_error(inst, "%s failed in Python, instance lost: %s", call, text);
    Py_XDECREF(str);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    inst->machine = LOST;
    return ST_FATAL;
}

/* Pass the bridge's messages to the host: warnings and errors always, the rest with logging on. */
static void forward_messages(Instance *inst, PyObject *messages)
{
    Py_ssize_t n = PyList_Check(messages) ? PyList_GET_SIZE(messages) : 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyList_GET_ITEM(messages, i);
        int status;
        const char *category, *text;
        if (!PyArg_ParseTuple(item, "iss", &status, &category, &text)) {
            PyErr_Clear();
            continue;
        }
        if (status >= ST_WARNING || inst->logging_on) log_text(inst, status, category, text);
    }
}

/* Call bridge.<method>(*args) (args: a new reference, stolen; NULL = no arguments).  The answer is
 * (status, payload, messages); *payload (if wanted) gets a new reference to the payload. */
static int call_bridge(Instance *inst, const char *method, PyObject *args, PyObject **payload)
{
    if (payload != NULL) *payload = NULL;
    if (args == NULL && PyErr_Occurred()) return python_failure(inst, method);
    PyObject *fn = PyObject_GetAttrString(inst->bridge, method);
    PyObject *answer = NULL;
    if (fn != NULL) {
        answer = args != NULL ? PyObject_CallObject(fn, args) : PyObject_CallNoArgs(fn);
        Py_DECREF(fn);
    }
    Py_XDECREF(args);
    if (answer == NULL) return python_failure(inst, method);
    if (!PyTuple_Check(answer) || PyTuple_GET_SIZE(answer) != 3) {
        Py_DECREF(answer);
        PyErr_SetString(PyExc_TypeError, "the bridge did not answer (status, payload, messages)");
        return python_failure(inst, method);
    }
    long status = PyLong_AsLong(PyTuple_GET_ITEM(answer, 0));
    if (status < ST_OK || status > ST_FATAL) {
        Py_DECREF(answer);
        if (!PyErr_Occurred()) PyErr_Format(PyExc_ValueError, "status %ld is not a status", status);
        return python_failure(inst, method);
    }
    forward_messages(inst, PyTuple_GET_ITEM(answer, 2));
    if (payload != NULL) {
        *payload = PyTuple_GET_ITEM(answer, 1);
        Py_INCREF(*payload);
    }
    Py_DECREF(answer);
    if (status == ST_FATAL) inst->machine = LOST;
    return (int)status;
}

/* call_bridge under the GIL */
static int call_bridge_locked(Instance *inst, const char *method, const char *format, ...)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *args = NULL;
    if (format != NULL) {
        va_list ap;
        va_start(ap, format);
        args = Py_VaBuildValue(format, ap);
        va_end(ap);
    }
    int status = call_bridge(inst, method, args, NULL);
    PyGILState_Release(gil);
    return status;
}

static PyObject *vr_list(const unsigned int vr[], size_t nvr)
{
    PyObject *list = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; list != NULL && i < nvr; i++) {
        PyObject *item = PyLong_FromUnsignedLong(vr[i]);
        if (item == NULL) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    return list;
}

static void free_strings(Instance *inst)
{
    for (size_t i = 0; i < inst->n_strings; i++) free(inst->strings[i]);
    free(inst->strings);
    inst->strings = NULL;
    inst->n_strings = 0;
}

static void unlink_state(SavedState *s)
{
    if (s->prev) s->prev->next = s->next;
    else s->owner->states = s->next;
    if (s->next) s->next->prev = s->prev;
    s->magic = 0;
    Py_XDECREF(s->python);
    Py_XDECREF(s->serialized);
    free(s);
}

/* Python for a host that has none running (a C or C++ tool): started once, never finalized, since
 * finalizing while another FMU or the host may still hold Python objects is unsafe. */
static int ensure_python(void)
{
    if (Py_IsInitialized()) return 1;
    Py_InitializeEx(0);
    if (!Py_IsInitialized()) return 0;
    PyEval_SaveThread();  /* release the GIL: every call below takes it with PyGILState_Ensure */
    return 1;
}

/* Import the slave module named in resources/slavemodule.txt and make its bridge with `factory`. */
static PyObject *make_bridge(const char *resources, const char *factory, const char *name, int visible,
                             int logging_on, char *why, size_t why_size)
{
    char file[4096], module[256] = "";
    snprintf(file, sizeof file, "%s/slavemodule.txt", resources);
    FILE *f = fopen(file, "r");
    if (f == NULL || fgets(module, sizeof module, f) == NULL) {
        if (f) fclose(f);
        snprintf(why, why_size, "cannot read %s", file);
        return NULL;
    }
    fclose(f);
    module[strcspn(module, "\r\n \t")] = '\0';
    PyObject *bridge = NULL, *mod = NULL;
    PyObject *sys_path = PySys_GetObject("path");  /* borrowed */
    PyObject *dir = PyUnicode_DecodeFSDefault(resources);
    if (sys_path != NULL && dir != NULL) {
        int present = PySequence_Contains(sys_path, dir);
        if (present == 0) PyList_Insert(sys_path, 0, dir);
    }
    Py_XDECREF(dir);
    if (!PyErr_Occurred()) mod = PyImport_ImportModule(module);
    if (mod != NULL) {
        bridge = PyObject_CallMethod(mod, factory, "ssii", name, resources, visible, logging_on);
        Py_DECREF(mod);
    }
    if (bridge == NULL) {
        PyObject *type, *value, *traceback;
        PyErr_Fetch(&type, &value, &traceback);
        PyObject *str = value ? PyObject_Str(value) : NULL;
        const char *text = str ? PyUnicode_AsUTF8(str) : NULL;
        if (text == NULL) PyErr_Clear();
        snprintf(why, why_size, "cannot make the Python slave of module %s: %s", module, text ? text : "?");
        Py_XDECREF(str);
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(traceback);
    }
    return bridge;
}

/* The instance the includer's instantiation arguments describe, checked by instantiation_ok (`probe`:
 * its name, logger, standard), with its Python slave; NULL, with the reason logged, if it cannot be
 * made. */
static Instance *new_instance(const Instance *probe, const char *call, const char *resource_location,
                              const char *factory, int visible)
{
    if (!ensure_python()) {
        logf_error(probe, "%s: cannot start Python", call);
        return NULL;
    }
    char *resources;
    Instance *inst = allocate_instance(probe, call, resource_location, &resources);
    if (inst == NULL) return NULL;
    char why[2048];
    PyGILState_STATE gil = PyGILState_Ensure();
    inst->bridge = make_bridge(resources, factory, inst->name, visible, inst->logging_on, why, sizeof why);
    PyGILState_Release(gil);
    free(resources);
    if (inst->bridge == NULL || !live_add(inst)) {
        if (inst->bridge == NULL) logf_error(inst, "%s: %s", call, why);
        else logf_error(inst, "%s: out of memory", call);
        if (inst->bridge != NULL) {
            gil = PyGILState_Ensure();
            Py_CLEAR(inst->bridge);
            PyGILState_Release(gil);
        }
        free(inst->name);
        free(inst);
        return NULL;
    }
    return inst;
}

static void free_instance(Instance *inst, const char *call)
{
    if (!live_remove(inst)) {  /* freed already, or not ours: touch nothing */
        instance_ok(inst, call);
        return;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    while (inst->states != NULL) unlink_state(inst->states);
    Py_CLEAR(inst->bridge);
    PyGILState_Release(gil);
    free_strings(inst);
    free(inst->name);
    free(inst);
}

/* A call without arguments that moves the state machine to `next` when it succeeds. */
static int transition(void *c, const char *call, int from, const char *method, int next)
{
    CHECK(c, call, from);
    int status = call_bridge_locked(inst, method, NULL);
    if (status <= ST_WARNING) inst->machine = next;
    return status;
}

/* --- getting and setting values */

/* Ask the bridge for nvr values; on success *payload is a list of exactly nvr items. */
static int get_values(Instance *inst, const char *call, const char *method, const unsigned int vr[], size_t nvr,
                      PyObject **payload)
{
    int status = call_bridge(inst, method, Py_BuildValue("(N)", vr_list(vr, nvr)), payload);
    if (status <= ST_WARNING && (!PyList_Check(*payload) || PyList_GET_SIZE(*payload) != (Py_ssize_t)nvr)) {
        Py_CLEAR(*payload);
        PyErr_Format(PyExc_TypeError, "%s: the bridge answered the wrong number of values", call);
        return python_failure(inst, call);
    }
    if (status > ST_WARNING) Py_CLEAR(*payload);
    return status;
}

/* Stores item i of the bridge's answer into a C array of FMI values (a Python error set on failure). */
typedef void (*FromPython)(void *values, size_t i, PyObject *item);

static void store_double(void *values, size_t i, PyObject *item) { ((double *)values)[i] = PyFloat_AsDouble(item); }

/* What every getter but the string one does once its arguments are checked: the bridge's `method`
   answers under the GIL, and each value is stored into the caller's array. */
static int get_into_c(Instance *inst, const char *call, const char *method, const unsigned int vr[], size_t nvr,
                      void *value, FromPython store)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *values;
    int status = get_values(inst, call, method, vr, nvr, &values);
    for (size_t i = 0; values != NULL && i < nvr; i++) store(value, i, PyList_GET_ITEM(values, i));
    if (values != NULL && PyErr_Occurred()) status = python_failure(inst, call);
    Py_XDECREF(values);
    PyGILState_Release(gil);
    return status;
}

/* The string getter: copies of the bridge's strings, valid until its next call. */
static int get_strings(Instance *inst, const char *call, const unsigned int vr[], size_t nvr, const char *value[])
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *values;
    int status = get_values(inst, call, "get_string", vr, nvr, &values);
    if (values != NULL) {
        char **copies = calloc(nvr ? nvr : 1, sizeof *copies);
        for (size_t i = 0; copies != NULL && i < nvr; i++) {
            const char *text = PyUnicode_AsUTF8(PyList_GET_ITEM(values, i));
            copies[i] = text ? strdup(text) : NULL;
            if (copies[i] == NULL) {
                for (size_t j = 0; j < i; j++) free(copies[j]);
                free(copies);
                copies = NULL;
            }
        }
        Py_DECREF(values);
        if (copies == NULL) {
            if (!PyErr_Occurred()) PyErr_NoMemory();
            status = python_failure(inst, call);
        } else {
            free_strings(inst);  /* the previous answers are valid until now */
            inst->strings = copies;
            inst->n_strings = nvr;
            for (size_t i = 0; i < nvr; i++) value[i] = copies[i];
        }
    }
    PyGILState_Release(gil);
    return status;
}

/* One Python object for value i of a C array of FMI values (NULL with a Python error set). */
typedef PyObject *(*ToPython)(const void *values, size_t i);

static PyObject *double_item(const void *values, size_t i) { return PyFloat_FromDouble(((const double *)values)[i]); }

static PyObject *string_item(const void *values, size_t i)
{
    /* undecodable bytes become surrogates: the bridge refuses them with a message */
    const char *text = ((const char *const *)values)[i];
    return PyUnicode_DecodeUTF8(text, (Py_ssize_t)strlen(text), "surrogateescape");
}

/* What every setter does once its arguments are checked: the values, converted under the GIL, go to
   the bridge's `method` with their references. */
static int set_from_c(Instance *inst, const char *method, const unsigned int vr[], size_t nvr, const void *value,
                      ToPython item_of)
{
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *values = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; values != NULL && i < nvr; i++) {
        PyObject *item = item_of(value, i);
        if (item == NULL) Py_CLEAR(values);
        else PyList_SET_ITEM(values, (Py_ssize_t)i, item);
    }
    PyObject *refs = vr_list(vr, nvr);
    PyObject *args = (refs != NULL && values != NULL) ? Py_BuildValue("(OO)", refs, values) : NULL;
    Py_XDECREF(refs);
    Py_XDECREF(values);
    if (args == NULL && !PyErr_Occurred()) PyErr_NoMemory();
    int status = call_bridge(inst, method, args, NULL);
    PyGILState_Release(gil);
    return status;
}

static int strings_not_null(Instance *inst, const char *call, const char *const value[], size_t nvr)
{
    for (size_t i = 0; i < nvr; i++) {
        if (value[i] == NULL) {
            logf_error(inst, "%s refused: value %zu is NULL", call, i);
            return 0;
        }
    }
    return 1;
}

/* --- FMU states: the Python slave's state and the state machine's, restored together */

static int our_state(Instance *inst, const char *call, const SavedState *s)
{
    if (s != NULL && s->magic == STATE_MAGIC) return 1;
    logf_error(inst, "%s refused: not an FMU state of this FMU (NULL, freed or foreign)", call);
    return 0;
}

/* Keep `python` (a new reference, stolen) and `machine` in *slot: the state there if it is one of
 * this instance's (the standard's "overwrite"), else a new one.  Under the GIL. */
static int keep_state(Instance *inst, const char *call, void **slot, PyObject *python, int machine)
{
    SavedState *s = (SavedState *)*slot;
    if (s == NULL && (s = calloc(1, sizeof *s)) != NULL) {
        s->magic = STATE_MAGIC;
        s->owner = inst;
        s->next = inst->states;
        if (inst->states) inst->states->prev = s;
        inst->states = s;
    }
    if (s == NULL) {
        Py_DECREF(python);
        logf_error(inst, "%s: out of memory", call);
        return ST_ERROR;
    }
    Py_XSETREF(s->python, python);
    Py_CLEAR(s->serialized);  /* the bytes were another state's */
    s->machine = machine;
    *slot = s;
    return ST_OK;
}

/* A non-NULL *slot must be a state of this instance, to be overwritten. */
static int reusable(Instance *inst, const char *call, void **slot)
{
    if (slot == NULL) {
        logf_error(inst, "%s refused: NULL pointer", call);
        return 0;
    }
    SavedState *reuse = (SavedState *)*slot;
    return reuse == NULL || (our_state(inst, call, reuse) && reuse->owner == inst);
}

static int get_state(void *c, const char *call, void **slot)
{
    CHECK(c, call, FMU_STATE_STATES);
    if (!reusable(inst, call, slot)) return ST_ERROR;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *python;
    int status = call_bridge(inst, "get_state", NULL, &python);
    if (status <= ST_WARNING) {
        int kept = keep_state(inst, call, slot, python, inst->machine);
        if (kept != ST_OK) status = kept;
    } else {
        Py_XDECREF(python);
    }
    PyGILState_Release(gil);
    return status;
}

static int set_state(void *c, const char *call, void *state)
{
    CHECK(c, call, FMU_STATE_STATES);
    SavedState *s = (SavedState *)state;
    if (!our_state(inst, call, s)) return ST_ERROR;
    if (!(s->machine & INITIALIZED) != !(inst->machine & INITIALIZED)) {
        logf_error(inst, "%s refused: the state was saved %s, the instance is %s", call,
                   s->machine & INITIALIZED ? "after initialization" : "before initialization",
                   inst->machine & INITIALIZED ? "initialized" : "not initialized");
        return ST_ERROR;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    Py_INCREF(s->python);
    int status = call_bridge(inst, "set_state", Py_BuildValue("(N)", s->python), NULL);
    PyGILState_Release(gil);
    if (status <= ST_WARNING) inst->machine = s->machine;
    return status;
}

static int free_state(void *c, const char *call, void **slot)
{
    CHECK(c, call, FREE_FMU_STATE_STATES);
    if (slot == NULL || *slot == NULL) return ST_OK;  /* freeing NULL does nothing */
    SavedState *s = (SavedState *)*slot;
    if (!our_state(inst, call, s)) return ST_ERROR;
    if (s->owner != inst) {
        logf_error(inst, "%s refused: the state belongs to instance %s", call, s->owner->name);
        return ST_ERROR;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    unlink_state(s);
    PyGILState_Release(gil);
    *slot = NULL;
    return ST_OK;
}

/* The bytes of state s, made by the bridge once and kept with it (the size query, then the copy). */
static int serialized_bytes(Instance *inst, const char *call, SavedState *s)
{
    if (s->serialized != NULL) return ST_OK;
    PyObject *bytes;
    int status = call_bridge(inst, "serialize_state",
                             Py_BuildValue("(Oii)", s->python, inst->fmi, s->machine), &bytes);
    if (status > ST_WARNING) {
        Py_XDECREF(bytes);
        return status;
    }
    if (!PyBytes_Check(bytes)) {
        Py_XDECREF(bytes);
        PyErr_Format(PyExc_TypeError, "%s: the bridge did not answer bytes", call);
        return python_failure(inst, call);
    }
    s->serialized = bytes;
    return status;
}

/* The size of state's serialized bytes into *size_out (the size query), or, size_out NULL, the bytes
 * into bytes[size], which must be exactly that size. */
static int serialized(void *c, const char *call, void *state, size_t *size_out, void *bytes, size_t size)
{
    CHECK(c, call, FMU_STATE_STATES);
    SavedState *s = (SavedState *)state;
    if (!our_state(inst, call, s)) return ST_ERROR;
    if (size_out == NULL && bytes == NULL) {
        logf_error(inst, "%s refused: NULL pointer", call);
        return ST_ERROR;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    int status = serialized_bytes(inst, call, s);
    if (status <= ST_WARNING) {
        size_t needed = (size_t)PyBytes_GET_SIZE(s->serialized);
        if (size_out != NULL) {
            *size_out = needed;
        } else if (size != needed) {
            logf_error(inst, "%s refused: a buffer of %zu bytes, the state takes %zu (its serialized size)", call,
                       size, needed);
            status = ST_ERROR;
        } else {
            memcpy(bytes, PyBytes_AS_STRING(s->serialized), needed);
        }
    }
    PyGILState_Release(gil);
    return status;
}

/* A new state of this instance from serialized bytes: the bridge checks them (format, version,
 * checksum, build, every value) and refuses what does not fit; here, the state machine's state. */
static int deserialize(void *c, const char *call, const void *bytes, size_t size, void **slot)
{
    CHECK(c, call, FMU_STATE_STATES);
    if (!reusable(inst, call, slot)) return ST_ERROR;
    if (bytes == NULL && size > 0) {
        logf_error(inst, "%s refused: NULL bytes", call);
        return ST_ERROR;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *answer;
    int status = call_bridge(inst, "deserialize_state",
                             Py_BuildValue("(y#i)", bytes ? (const char *)bytes : "", (Py_ssize_t)size, inst->fmi),
                             &answer);
    if (status <= ST_WARNING) {
        PyObject *python;
        int machine;
        if (!PyArg_ParseTuple(answer, "Oi", &python, &machine)) {
            status = python_failure(inst, call);
        } else if (machine != INSTANTIATED && machine != INIT_MODE && machine != STEP_MODE && machine != TERMINATED) {
            logf_error(inst, "%s refused: the state was saved in no state an FMU state can be saved in (%d)", call,
                       machine);
            status = ST_ERROR;
        } else {
            Py_INCREF(python);
            int kept = keep_state(inst, call, slot, python, machine);
            if (kept != ST_OK) status = kept;
        }
    }
    Py_XDECREF(answer);
    PyGILState_Release(gil);
    return status;
}

#endif /* FMI_PYTHON_H */
