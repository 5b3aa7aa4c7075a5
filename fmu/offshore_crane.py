"""The crane as an FMI 2.0 co-simulation slave (pythonfmu): a thin shell over ``crane_model``.

Every variable comes from the core's signal table (``crane_model.signals``):
inputs, outputs and parameters with their units, ranges, start values and
descriptions.  Nothing here computes physics.

Inside a built FMU the core is bundled under a package name unique to the
build (``resources/crane_core_package.txt`` names it), so it cannot collide
with another FMU's modules or with a ``crane_model`` the host has installed.
Run from the source tree, the installed ``crane_model`` is used.

The simulation starts at the master's start time (``fmi2SetupExperiment``).
Outputs declare the inputs they depend on directly (``Signal.depends_on``)
and follow them at once, before the next step, as declared.

Failures.  The FMU's linux64 library is ours (``fmu/native/fmi2_python.c``): it
enforces FMI 2.0's state machine and calls ``Fmi2Bridge`` below, which answers
every call with a status and messages and never raises.  A bad parameter fails
``fmi2ExitInitializationMode`` with fmi2Error and a message naming the
parameter, its value and what is allowed; a bad input or a diverging step is
logged and discards the step (fmi2Discard) with the state untouched.  Under
pythonfmu's own library (the win64 binary) the ``OffshoreCrane`` methods are
called directly: there every exception is fmi2Fatal (``_fail``).

The FMI 3.0 FMU (``fmu/native/fmi3_python.c``) calls the same slave through
``Fmi3Bridge``.  FMU states serialize to bytes (``serialize_state``) that
``deserialize_state`` checks in full before anything is restored.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import importlib
import json
import math
import os
import struct
import sys
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

HERE = Path(__file__).resolve().parent
PACKAGE_MARKER = "crane_core_package.txt"
STAMP_MARKER = "crane_core_stamp.txt"  # the bundled sources' modification time, for numba's cache (build.py)


def _restore_source_times(bundle: Path) -> None:
    """Give the bundled sources back the time the build compiled their numba cache at (unzipping set
    them to now), so the cache shipped in the FMU is used; where they cannot be set numba compiles."""
    try:
        stamp = int((HERE / STAMP_MARKER).read_text(encoding="utf-8").strip())
        for path in bundle.rglob("*.py"):
            if path.stat().st_mtime != stamp:
                os.utime(path, (stamp, stamp))
    except (OSError, ValueError):
        pass


def _import_core():
    marker = HERE / PACKAGE_MARKER
    if marker.exists():
        tag = marker.read_text(encoding="utf-8").strip()
        if str(HERE) not in sys.path:
            sys.path.insert(0, str(HERE))
        _restore_source_times(HERE / tag)
        # numba's on-disk cache is safe here: the heap corruption once blamed on it was pythonfmu's
        # (the reference below); a host that keeps the FMU unzipped loads the kernels in seconds
        return importlib.import_module(f"{tag}.crane_model")
    return importlib.import_module("crane_model")


cm = _import_core()
# the build this module belongs to: the bundled core's package name carries the digest of every bundled
# source (build.build_hash), so a serialized state is restored only by an FMU running the same code
BUILD = cm.__name__.removesuffix(".crane_model") if cm.__name__ != "crane_model" else f"crane_model {cm.__version__}"

# pythonfmu 0.7's own library (the FMU's win64 binary) runs this module's code again at every
# fmi2Instantiate (findClass in PySlaveInstance.cpp) and then releases the module's dictionary,
# a borrowed reference (PyModule_GetDict), once each time: this dictionary ends up freed while
# the module still uses it, and the process aborts at exit on a corrupted heap.  This reference,
# taken each time the code runs, is the one findClass gives back.  Our linux64 library imports
# the module once: one reference more on a dictionary that lives until exit anyway.
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
signals = importlib.import_module(cm.__name__ + ".signals")
simulate = importlib.import_module(cm.__name__ + ".api.simulate")  # the step floor's check (set_real)

MODEL_NAME = "OffshoreCrane"
# FMI unit definitions: SI base-unit exponents of every unit in the signal table
BASE_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s2": {"rad": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
}
# what a tool shows by default: (display unit, factor), display value = factor * value in the unit
DEGREE = 180.0 / math.pi
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "rad": ("deg", DEGREE),
    "rad/s": ("deg/s", DEGREE),
    "rad/s2": ("deg/s2", DEGREE),
    "N": ("kN", 1e-3),
    "N.m": ("kN.m", 1e-3),
    "J": ("MJ", 1e-6),  # the crane's energy is tens of MJ
}
# a master's default run: the paper's section-3 lift; 10 ms steps suit the default 1 ms RK4 step
COMMUNICATION_STEP = 0.01
STOP_TIME = cm.SCENARIOS["paper_section3"].t_end
# inputs that some output depends on directly: setting one refreshes the outputs before the next step
FEEDTHROUGH = frozenset(name for sig in signals.OUTPUTS for name in sig.depends_on)

# a communication step longer than this many RK4 steps is discarded: it would run for hours (1e20 s)
MAX_SUBSTEPS = 10_000_000
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4  # fmi2Status

# the built-in spec, read now: a host that loads the FMU again (FMPy's simulate_fmu, twice) imports this
# module's cached copy, whose files FMPy deleted with the first extraction.  Compiled models are the
# core's (crane_model.api.build caches them by spec, discretization and pedestal model), shared by the
# instances of a process.
_REFERENCE_SPEC = cm.load_spec()


def initialization_failure(exc: Exception) -> str:
    """The message of a failed initialization: the core's own for its errors, the exception otherwise."""
    reason = str(exc) if isinstance(exc, cm.CraneError) else repr(exc)
    return f"{MODEL_NAME} initialization failed: {reason}"


def _fmi_number(value: float) -> str:
    return repr(float(value))


def unit_definitions(sigs) -> Element:
    """``UnitDefinitions`` of the real signals ``sigs``, the same in FMI 2.0 and 3.0: each unit's SI base-unit
    exponents and the display unit tools show it in."""
    units = sorted({s.unit for s in sigs if s.unit and s.kind == "real"})
    unknown = [u for u in units if u not in BASE_UNITS]
    if unknown:
        raise ValueError(f"no FMI base units for {unknown}; add them to BASE_UNITS")
    unit_defs = Element("UnitDefinitions")
    for unit in units:
        unit_def = SubElement(unit_defs, "Unit", name=unit)
        SubElement(unit_def, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
        if unit in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[unit]
            SubElement(unit_def, "DisplayUnit", name=name, factor=_fmi_number(factor))
    return unit_defs


def _spec_digest(spec_file: str) -> str:
    """What identifies the crane spec a simulator is built from: the built-in one, or the file's content."""
    if not spec_file:
        return "built-in"
    try:
        return hashlib.sha256(Path(spec_file).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"  # initialization has read it; a state of it then fits no other


class OffshoreCrane(Fmi2Slave):
    """FMI 2.0 co-simulation slave of the offshore pedestal crane (MRFEM, crane_model)."""

    author = "offshore-crane-sim"
    description = "Offshore pedestal crane, modified rigid finite element method (crane_model core)"
    license = "MIT"
    version = cm.__version__
    # no tolerance: the core steps with fixed-step RK4 and has none to set
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=STOP_TIME, step_size=COMMUNICATION_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = MODEL_NAME
        self.sim = None
        self.spec: str | None = None  # the digest of the spec the simulator was built from (_spec_digest)
        self.start_time = 0.0  # fmi2SetupExperiment's, the simulation's first time
        self.params: dict[str, Any] = {p.name: p.default for p in signals.PARAMETERS}
        self.inputs: dict[str, float] = {s.name: float(s.default) for s in signals.INPUTS}
        self.outputs: dict[str, Any] = {s.name: s.default for s in signals.OUTPUTS}
        self._changed: set[str] = set()  # inputs set since the simulator last took them (validated then)
        self._signal_of: dict[str, Any] = {}
        self._real_ref: dict[int, tuple[dict[str, Any], str]] = {}  # value reference -> (store, name)
        self._output_values: list[float] | None = None
        for sig in signals.PARAMETERS:
            self._register(sig, Fmi2Causality.parameter, Fmi2Variability.fixed, self.params)
        for sig in signals.INPUTS:
            self._register(sig, Fmi2Causality.input, Fmi2Variability.continuous, self.inputs)
        for sig in signals.OUTPUTS:
            variability = Fmi2Variability.discrete if sig.kind == "bool" else Fmi2Variability.continuous
            self._register(sig, Fmi2Causality.output, variability, self.outputs)
        self._output_names = [s.name for s in signals.OUTPUTS if s.kind == "real"]
        self._output_vrs = [vr for vr, (store, _) in self._real_ref.items() if store is self.outputs]

    def _register(self, sig, causality, variability, store: dict[str, Any]) -> None:
        name = sig.name
        kind = {"real": Real, "bool": Boolean, "string": String}[sig.kind]
        setter = None
        if causality == Fmi2Causality.input:
            def setter(value, n=name):
                if value != store[n] or value != value:  # unchanged values need no new validation (NaN != NaN)
                    store[n] = value
                    self._changed.add(n)
        elif causality == Fmi2Causality.parameter:
            setter = lambda value, n=name: store.__setitem__(n, value)  # noqa: E731
        var = kind(name, causality=causality, variability=variability, description=sig.description,
                   getter=lambda n=name: store[n], setter=setter)
        self._signal_of[name] = sig
        self.register_variable(var)
        if sig.kind == "real":
            self._real_ref[var.value_reference] = (store, name)

    # --- model description: what pythonfmu leaves out
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
        variables = root.find("ModelVariables")
        unit_defs = unit_definitions(self._signal_of.values())
        root.insert(list(root).index(root.find("CoSimulation")) + 1, unit_defs)
        output_indices = []
        for index, element in enumerate(variables, start=1):
            sig = self._signal_of[element.get("name")]
            if element.get("causality") == "output":
                output_indices.append(index)
            if sig.kind != "real":
                continue
            typed = element.find("Real")
            if sig.unit:
                typed.set("unit", sig.unit)
                if sig.unit in DISPLAY_UNITS:
                    typed.set("displayUnit", DISPLAY_UNITS[sig.unit][0])
            if math.isfinite(sig.minimum):
                typed.set("min", _fmi_number(sig.minimum))
            if math.isfinite(sig.maximum):
                typed.set("max", _fmi_number(sig.maximum))
        if element_parameters := [e for e in variables if e.get("causality") == "parameter"]:
            for element in element_parameters:
                element.set("initial", "exact")
        structure = root.find("ModelStructure")
        index_of = {element.get("name"): index for index, element in enumerate(variables, start=1)}
        for unknown in structure.find("Outputs"):  # the inputs each output depends on directly
            sig = self._signal_of[variables[int(unknown.get("index")) - 1].get("name")]
            unknown.set("dependencies", " ".join(str(i) for i in sorted(index_of[n] for n in sig.depends_on)))
        initial = SubElement(structure, "InitialUnknowns")
        # outputs are calculated at initialization, from every parameter and input (the static state
        # depends on all of them): no dependencies attribute, which in FMI 2.0 means all knowns
        for index in output_indices:
            SubElement(initial, "Unknown", index=str(index))
        return root

    def get_real(self, vrs: list[int]) -> list[float]:
        if self._changed and not self._changed.isdisjoint(FEEDTHROUGH):
            self._feed_through()
        # the host reads every output each step: answer that from one list made per step
        if vrs == self._output_vrs:
            if self._output_values is None:
                self._output_values = [float(self.outputs[name]) for name in self._output_names]
            return self._output_values
        try:
            return [float(store[name]) for store, name in map(self._real_ref.__getitem__, vrs)]
        except KeyError:
            return super().get_real(vrs)  # not a Real: pythonfmu's own error

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        if self._changed and not self._changed.isdisjoint(FEEDTHROUGH):
            self._feed_through()
        return super().get_boolean(vrs)

    def _feed_through(self) -> None:
        """An input that outputs depend on directly has changed: the outputs follow it now."""
        if self.sim is None:
            return  # not initialized: the outputs come with initialization
        try:
            self._take_inputs()
        except cm.InputError:
            return  # do_step reports the bad value and discards the step; the outputs stay as they were
        self.outputs.update(self.sim.outputs())
        self._output_values = None

    def _take_inputs(self) -> None:
        """Hand the inputs set since they were last taken to the simulator (validated first: on
        error, raises InputError and nothing changes)."""
        if self._changed:
            self.sim.set_inputs(**{name: self.inputs[name] for name in self._changed})
            self._changed.clear()

    # --- FMI life cycle
    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.start_time = start_time  # the crane's static state is computed at this time

    def exit_initialization_mode(self) -> None:
        try:
            self._initialize()
        except Exception as exc:  # every exception must go through _fail, or pythonfmu's library crashes the host
            self._fail(initialization_failure(exc))

    def _initialize(self) -> None:
        """Compile the model and compute the static state; raises on a bad parameter, changing nothing."""
        sim = cm.build_simulator(self.params, spec=None if self.params["spec_file"] else _REFERENCE_SPEC,
                                 inputs=self.inputs, start_time=self.start_time)
        outputs = sim.outputs()
        spec = _spec_digest(self.params["spec_file"])
        self.sim = sim  # only now, when nothing more can fail
        self.spec = spec
        self._changed.clear()
        self.outputs.update(outputs)
        self._output_values = None

    def _fail(self, message: str):
        """Under pythonfmu's own library (the FMU's win64 binary) only: log ``message`` as an
        error, write it to standard error, and raise, which that library reports as fmi2Fatal.

        pythonfmu 0.7's ``handle_py_exception`` releases its references to the instance, the
        class and the log queue (``cleanPyObject``) and leaves the pointers set, so the
        instance's destructor in fmi2FreeInstance releases them once more and frees live
        objects.  The extra references are exactly what that second release takes back.  Our
        own linux64 library (``fmu/native``) never sees an exception and needs none of this.
        """
        self.log(message, Fmi2Status.error)
        print(f"{self.instance_name}: {message}", file=sys.stderr, flush=True)
        for obj in (self, type(self), self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise RuntimeError(message)

    def do_step(self, current_time: float, step_size: float) -> bool:
        return self.step(current_time, step_size) == OK

    def step(self, current_time: float, step_size: float) -> int:
        """One communication step: OK, DISCARD (state untouched, the master may retry) or ERROR
        (arguments no master may pass; nothing changed).  The reason is logged."""
        sim = self.sim
        if sim is None:
            self.log("do_step before initialization", Fmi2Status.error)
            return ERROR
        if not (math.isfinite(current_time) and math.isfinite(step_size) and step_size > 0):
            self.log(f"step refused: the communication point must be finite and the step size finite and > 0, "
                     f"got {current_time!r} and {step_size!r}", Fmi2Status.error)
            return ERROR
        if abs(current_time - sim.t) > 1e-9 * max(1.0, abs(sim.t)):
            self.log(f"step from t = {current_time!r} refused: the crane is at t = {sim.t!r}", Fmi2Status.error)
            return ERROR
        if step_size > MAX_SUBSTEPS * sim.internal_step:
            self.log(f"step of {step_size!r} s discarded, state unchanged: more than {MAX_SUBSTEPS} RK4 steps of "
                     f"{sim.internal_step!r} s; take communication steps of at most "
                     f"{MAX_SUBSTEPS * sim.internal_step!r} s", Fmi2Status.error)
            return DISCARD
        try:
            self._take_inputs()
        except cm.InputError as exc:
            self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
            return DISCARD
        try:
            values = sim.advance(sim.t + step_size, rollback=True)
        except cm.CraneError as exc:
            self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
            return DISCARD
        self._warn_of_limits(values)
        self.outputs.update(values)
        self._output_values = None
        return OK

    def _warn_of_limits(self, values: dict[str, Any]) -> None:
        """A drive that has just reached one of its limits stops there: the master hears of it once."""
        for (name, value), message in signals.LIMIT_MESSAGES.items():
            if values[name] == value != self.outputs[name]:
                self.log(f"t = {self.sim.t:.6g} s: {message}", Fmi2Status.warning)

    # --- FMU state: the simulator's state plus every variable, restored exactly
    def _get_fmu_state(self) -> dict[str, Any]:
        return {
            "sim": None if self.sim is None else self.sim.get_state(),
            "params": dict(self.params),
            "inputs": dict(self.inputs),
            "outputs": dict(self.outputs),
            "changed": set(self._changed),  # inputs set but not yet handed to the simulator
            "start_time": self.start_time,
            "spec": self.spec,
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        if state["sim"] is not None:
            if self.sim is None:
                self.log("set FMU state: this instance is not initialized; state not restored", Fmi2Status.error)
                return
            self.sim.set_state(state["sim"])
        self.params.update(state["params"])
        self.inputs.update(state["inputs"])
        self.outputs.update(state["outputs"])
        self._changed = set(state["changed"])  # the rest of the inputs came back with the simulator's state
        self.start_time = state["start_time"]
        self._output_values = None


# --- our linux64 library's side (fmu/native/fmi2_python.c): answers, never exceptions


class Refused(Exception):
    """A call the FMU refuses: fmi2Error with this message, and nothing changed."""


KIND_OF = {Real: "Real", Boolean: "Boolean", String: "String"}


def _answers(method):
    """Turn a bridge method's (status, payload) or Refused into (status, payload, messages).

    An unexpected exception is a bug, not a lost instance: every method changes the slave only
    after its last check, and ``do_step`` restores the state it started from, so it is fmi2Error.
    """
    @functools.wraps(method)  # __wrapped__: a subclass's answer may add checks and call this one's
    def answer(self, *args):
        try:
            status, payload = method(self, *args)
        except Refused as exc:
            self.slave.log(str(exc), Fmi2Status.error)
            status, payload = ERROR, None
        except Exception as exc:  # noqa: BLE001 - the C side must get an answer, never an exception
            self.slave.log(f"{method.__name__} failed, nothing changed: {exc!r}", Fmi2Status.error)
            status, payload = ERROR, None
        queue = self.slave.log_queue
        if not queue:
            return status, payload, ()
        messages = [(int(m.status), m.category, m.msg) for m in queue]
        queue.clear()
        return status, payload, messages

    answer.__name__ = method.__name__
    return answer


class Fmi2Bridge:
    """One FMU instance as our C library calls it: each method answers (status, payload, messages).

    The C side enforces FMI 2.0's state machine; this side checks what only Python knows (value
    references, causalities, values) before anything changes.  ``CALLS`` names the standard's
    functions in messages and ``REAL`` its type of real numbers (``Fmi3Bridge`` changes both).
    """

    REAL = "Real"
    CALLS = {"setup": "fmi2SetupExperiment", "exit": "fmi2ExitInitializationMode", "reset": "fmi2Reset",
             "set_string": "fmi2SetString",
             "set_real": "fmi2SetReal", "set_state": "fmi2SetFMUstate", "deserialize": "fmi2DeSerializeFMUstate"}

    def __init__(self, instance_name: str, resources: str, visible: bool):
        self._kwargs = {"instance_name": instance_name, "resources": resources, "visible": bool(visible)}
        self.slave = OffshoreCrane(**self._kwargs)
        self._kind = {vr: KIND_OF[type(v)].replace("Real", self.REAL) for vr, v in self.slave.vars.items()}
        self._variable = dict(self.slave.vars)

    def _check(self, vrs: list[int], kind: str, setting: bool = False) -> None:
        for vr in vrs:
            var = self._variable.get(vr)
            if var is None:
                raise Refused(f"unknown value reference {vr}")
            if self._kind[vr] != kind:
                raise Refused(f"value reference {vr} is `{var.name}`, a {self._kind[vr]}, not a {kind}")
            if not setting:
                continue
            if var.causality == Fmi2Causality.output:
                raise Refused(f"`{var.name}` is an output: it cannot be set")
            if var.causality == Fmi2Causality.parameter and self.slave.sim is not None:
                raise Refused(f"`{var.name}` is a fixed parameter: it can be set only before "
                              f"{self.CALLS['exit']} ({self.CALLS['reset']} returns to then)")

    @_answers
    def setup_experiment(self, tolerance_defined: int, tolerance: float, start: float, stop_defined: int,
                         stop: float):
        if not math.isfinite(start):
            raise Refused(f"{self.CALLS['setup']}: the start time must be finite, got {start!r}")
        if stop_defined and not stop >= start:
            raise Refused(f"{self.CALLS['setup']}: the stop time must not be before the start time, got {stop!r}")
        self.slave.setup_experiment(start, stop if stop_defined else None, tolerance if tolerance_defined else None)
        return OK, None

    @_answers
    def enter_initialization_mode(self):
        return OK, None

    @_answers
    def exit_initialization_mode(self):
        try:
            self.slave._initialize()
        except Exception as exc:  # noqa: BLE001 - a spec the core cannot handle is still a bad parameter
            message = initialization_failure(exc)
            print(f"{self.slave.instance_name}: {message}", file=sys.stderr, flush=True)
            raise Refused(message) from exc
        return OK, None

    @_answers
    def terminate(self):
        return OK, None

    @_answers
    def reset(self):
        self.slave = OffshoreCrane(**self._kwargs)
        return OK, None

    @_answers
    def get_real(self, vrs: list[int]):
        if vrs != self.slave._output_vrs:  # the master's every-step read of all outputs needs no check
            self._check(vrs, self.REAL)
        return OK, self.slave.get_real(vrs)

    @_answers
    def get_boolean(self, vrs: list[int]):
        self._check(vrs, "Boolean")
        return OK, self.slave.get_boolean(vrs)

    @_answers
    def get_string(self, vrs: list[int]):
        self._check(vrs, "String")
        return OK, self.slave.get_string(vrs)

    @_answers
    def get_integer(self, vrs: list[int]):
        self._check(vrs, "Integer")
        return OK, []

    def _range_of(self, name: str) -> tuple[float, float, str]:
        """The range a value of the settable Real ``name`` must lie in, and its unit (the signal table's)."""
        sig = self.slave._signal_of[name]
        return sig.minimum, sig.maximum, sig.unit

    def _check_values(self, vrs: list[int], values: list[float]) -> None:
        """Every value in its variable's range before any is set (issue 23, defect 11): NaN, an
        infinity or a value out of range is refused at once, naming the variable, and nothing changes;
        so is an ``internal_step`` below the core's floor (``simulate.check_step_count``, defect 2)."""
        for vr, value in zip(vrs, values, strict=True):
            name = self._variable[vr].name
            lo, hi, unit = self._range_of(name)
            if not (math.isfinite(value) and lo <= value <= hi):
                held = self._variable[vr].getter()
                raise Refused(f"{self.CALLS['set_real']} refused: `{name}`: out of range, got {value!r}; expected a "
                              f"finite number from {lo:g} to {hi:g} ({unit}); `{name}` keeps {held!r}")
            if name == "internal_step":  # the core's RK4 step floor, now and not at initialization (defect 2)
                try:
                    simulate.check_step_count(value)
                except cm.InputError as exc:
                    held = self._variable[vr].getter()
                    raise Refused(f"{self.CALLS['set_real']} refused: {exc}; `{name}` keeps {held!r}") from exc

    @_answers
    def set_real(self, vrs: list[int], values: list[float]):
        self._check(vrs, self.REAL, setting=True)
        self._check_values(vrs, values)
        self.slave.set_real(vrs, values)
        return OK, None

    @_answers
    def set_boolean(self, vrs: list[int], values: list[bool]):
        self._check(vrs, "Boolean", setting=True)
        self.slave.set_boolean(vrs, values)
        return OK, None

    @_answers
    def set_string(self, vrs: list[int], values: list[str]):
        self._check(vrs, "String", setting=True)
        for value in values:
            try:
                value.encode("utf-8")
            except UnicodeEncodeError as exc:
                raise Refused(f"{self.CALLS['set_string']}: not UTF-8, got {value!r}") from exc
        self.slave.set_string(vrs, values)
        return OK, None

    @_answers
    def set_integer(self, vrs: list[int], values: list[int]):
        self._check(vrs, "Integer", setting=True)
        return OK, None

    @_answers
    def do_step(self, current_time: float, step_size: float):
        slave = self.slave
        sim = slave.sim
        # what a step changes before it can fail: the simulator's state and the inputs it was handed
        saved = None if sim is None else (sim.get_state(), set(slave._changed))
        try:
            return slave.step(current_time, step_size), None
        except Exception:
            if saved is not None:
                sim.set_state(saved[0])
                slave._changed = saved[1]
            raise

    @_answers
    def get_state(self):
        return OK, self.slave._get_fmu_state()

    @_answers
    def set_state(self, state: dict[str, Any]):
        slave = self.slave
        if (state["sim"] is None) != (slave.sim is None):
            raise Refused(f"{self.CALLS['set_state']}: the state and the instance differ in being initialized")
        if slave.sim is not None and state["params"] != slave.params:
            differ = sorted(k for k in slave.params if state["params"].get(k) != slave.params[k])
            raise Refused(f"{self.CALLS['set_state']}: the state is of an instance with other parameters "
                          f"({', '.join(differ)})")
        if slave.sim is not None and state["spec"] != slave.spec:
            raise Refused(f"{self.CALLS['set_state']}: the state is of a crane built from another spec "
                          f"({state['spec']}), this instance's is {slave.spec}")
        slave._set_fmu_state(state)
        return OK, None


    @_answers
    def serialize_state(self, state: dict[str, Any], fmi: int, machine: int):
        return OK, serialize_state(state, fmi, machine)

    @_answers
    def deserialize_state(self, data: bytes, fmi: int):
        try:
            return OK, deserialize_state(data, fmi)
        except StateFormatError as exc:
            raise Refused(f"{self.CALLS['deserialize']} refused: {exc}") from exc


# --- serialized FMU states (fmi2SerializeFMUstate, fmi3SerializeFMUState)
#
# header  <8s H H I Q, little-endian: magic, format version, FMI major version, the C library's state
#         machine state when the state was saved, length of the body in bytes
# digest  32 bytes: SHA-256 of the header and the body, so that any changed or cut byte is found
# body    UTF-8 JSON: {"model", "build", "state"}; every float as Python's repr, which reads back to the
#         same double (NaN and infinities as JSON's NaN, Infinity), the arrays as lists of them
#
# JSON, not pickle: bytes a master hands back are data, and unpickling runs whatever they name.
STATE_MAGIC = b"OCRSTATE"
STATE_FORMAT = 1
_HEADER = struct.Struct("<8sHHIQ")
_DIGEST_SIZE = 32
_SIM_FIELDS = ("t", "y", "inputs", "base_in", "hook_clearance", "last_step", "switches")
_ARRAYS = ("y", "inputs", "base_in")
_STATE_KEYS = frozenset(("sim", "params", "inputs", "outputs", "changed", "start_time", "spec"))


class StateFormatError(ValueError):
    """Bytes that are not a serialized state this FMU can restore."""


def pack_state(model: str, state: dict[str, Any], fmi: int, machine: int) -> bytes:
    """The bytes of a JSON-ready FMU state of ``model``: header, digest, body (the layout above)."""
    body = {"model": model, "build": BUILD, "state": state}
    data = json.dumps(body, separators=(",", ":"), sort_keys=True).encode("utf-8")
    header = _HEADER.pack(STATE_MAGIC, STATE_FORMAT, fmi, machine, len(data))
    return header + hashlib.sha256(header + data).digest() + data


def unpack_state(data: bytes, fmi: int, model: str) -> tuple[Any, int]:
    """(the JSON state, machine) of bytes of ``pack_state`` for ``model``, the envelope checked in full;
    StateFormatError saying what does not fit."""
    data = bytes(data)
    start = _HEADER.size + _DIGEST_SIZE
    if len(data) < start:
        raise StateFormatError(f"{len(data)} bytes, fewer than the {start} of the header alone")
    magic, version, saved_by, machine, length = _HEADER.unpack_from(data)
    if magic != STATE_MAGIC:
        raise StateFormatError(f"not an {model} FMU state (magic {magic!r}, expected {STATE_MAGIC!r})")
    if version != STATE_FORMAT:
        raise StateFormatError(f"format version {version}; this FMU reads version {STATE_FORMAT}")
    if saved_by != fmi:
        raise StateFormatError(f"saved by the FMI {saved_by} FMU; this one is FMI {fmi}")
    if len(data) != start + length:
        raise StateFormatError(f"{len(data)} bytes, the header announces {start + length} (cut or padded)")
    if hashlib.sha256(data[:_HEADER.size] + data[start:]).digest() != data[_HEADER.size:start]:
        raise StateFormatError("checksum mismatch: the bytes were changed after serialization")
    try:
        body = json.loads(data[start:].decode("utf-8"))
    except ValueError as exc:
        raise StateFormatError(f"unreadable body: {exc}") from exc
    if not isinstance(body, dict) or body.get("model") != model:
        raise StateFormatError(f"not a state of the {model} model")
    if body.get("build") != BUILD:
        raise StateFormatError(f"saved by FMU build {body.get('build')!r}, this FMU is build {BUILD!r} "
                               "(other code: restore it with the FMU that saved it)")
    return body.get("state"), machine


def json_number(where: str, value: Any) -> float:
    """A number of a JSON state, or StateFormatError naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StateFormatError(f"{where}: not a number, got {value!r}")
    return float(value)


def serialize_state(state: dict[str, Any], fmi: int, machine: int) -> bytes:
    """The bytes of an FMU state (a dict of ``OffshoreCrane._get_fmu_state``)."""
    sim = state["sim"]
    return pack_state(MODEL_NAME, {
        **{k: state[k] for k in ("params", "inputs", "outputs", "start_time", "spec")},
        "changed": sorted(state["changed"]),
        "sim": None if sim is None else {
            "t": sim.t, "y": sim.y.tolist(), "inputs": sim.inputs.tolist(), "base_in": sim.base_in.tolist(),
            "hook_clearance": sim.hook_clearance, "last_step": sim.last_step, "switches": list(sim.switches)},
    }, fmi, machine)


def deserialize_state(data: bytes, fmi: int) -> tuple[dict[str, Any], int]:
    """(state, machine) from the bytes of ``serialize_state``; StateFormatError saying what does not fit."""
    raw, machine = unpack_state(data, fmi, MODEL_NAME)
    return _state_from_json(raw), machine


def _state_from_json(raw: Any) -> dict[str, Any]:
    """The state dict of a JSON body, every key and value checked against the signal table."""
    if not isinstance(raw, dict) or set(raw) != _STATE_KEYS:
        raise StateFormatError(f"the state's keys are not {sorted(_STATE_KEYS)}")

    number = json_number

    def variables(table, key: str) -> dict[str, Any]:
        values = raw[key]
        names = [sig.name for sig in table]
        if not isinstance(values, dict) or sorted(values) != sorted(names):
            raise StateFormatError(f"`{key}`: not the FMU's {key} ({len(names)} names)")
        out = {}
        for sig in table:
            value = values[sig.name]
            if sig.kind == "string" and not isinstance(value, str):
                raise StateFormatError(f"`{key}.{sig.name}`: not a string, got {value!r}")
            if sig.kind == "bool" and not isinstance(value, bool):
                raise StateFormatError(f"`{key}.{sig.name}`: not a Boolean, got {value!r}")
            out[sig.name] = number(f"`{key}.{sig.name}`", value) if sig.kind == "real" else value
        return out

    state = {"params": variables(signals.PARAMETERS, "params"), "inputs": variables(signals.INPUTS, "inputs"),
             "outputs": variables(signals.OUTPUTS, "outputs"), "start_time": number("`start_time`", raw["start_time"])}
    changed = raw["changed"]
    if not isinstance(changed, list) or not set(changed) <= set(state["inputs"]):
        raise StateFormatError(f"`changed`: not a list of input names, got {changed!r}")
    state["changed"] = set(changed)
    if raw["spec"] is not None and not isinstance(raw["spec"], str):
        raise StateFormatError(f"`spec`: not a spec digest, got {raw['spec']!r}")
    state["spec"] = raw["spec"]
    sim = raw["sim"]
    if sim is None:
        state["sim"] = None
        return state
    if not isinstance(sim, dict) or set(sim) != set(_SIM_FIELDS):
        raise StateFormatError(f"`sim`: not a simulator state with {', '.join(_SIM_FIELDS)}")
    fields = {}
    for name in _SIM_FIELDS:
        value = sim[name]
        if name in _ARRAYS or name == "switches":
            if not isinstance(value, list):
                raise StateFormatError(f"`sim.{name}`: not a list of numbers")
            items = [number(f"`sim.{name}[{i}]`", v) for i, v in enumerate(value)]
            fields[name] = np.array(items, dtype=np.float64) if name in _ARRAYS else tuple(items)
        else:
            fields[name] = number(f"`sim.{name}`", value)
    state["sim"] = cm.SimState(**fields)  # its sizes and values are checked by Simulator.set_state
    return state


class Fmi3Bridge(Fmi2Bridge):
    """The same instance as our FMI 3.0 library (``fmu/native/fmi3_python.c``) calls it: FMI 3.0's
    names, and its independent variable ``time`` (value reference ``TIME_VR``, after every other)."""

    REAL = "Float64"
    CALLS = {"setup": "fmi3EnterInitializationMode", "exit": "fmi3ExitInitializationMode", "reset": "fmi3Reset",
             "set_string": "fmi3SetString",
             "set_real": "fmi3SetFloat64", "set_state": "fmi3SetFMUState", "deserialize": "fmi3DeserializeFMUState"}

    def __init__(self, instance_name: str, resources: str, visible: bool):
        super().__init__(instance_name, resources, visible)
        self.time_vr = len(self._variable)
        self._kind[self.time_vr] = self.REAL

    def _check(self, vrs: list[int], kind: str, setting: bool = False) -> None:
        if self.time_vr in vrs:
            if setting:
                raise Refused("`time` is the independent variable: it cannot be set")
            if kind != self.REAL:
                raise Refused(f"value reference {self.time_vr} is `time`, a {self.REAL}, not a {kind}")
            vrs = [vr for vr in vrs if vr != self.time_vr]
        super()._check(vrs, kind, setting)

    @_answers
    def get_real(self, vrs: list[int]):
        if vrs == self.slave._output_vrs:
            return OK, self.slave.get_real(vrs)
        self._check(vrs, self.REAL)
        if self.time_vr not in vrs:
            return OK, self.slave.get_real(vrs)
        slave = self.slave
        now = slave.start_time if slave.sim is None else slave.sim.t
        others = iter(slave.get_real([vr for vr in vrs if vr != self.time_vr]))
        return OK, [now if vr == self.time_vr else next(others) for vr in vrs]


def fmi3_instantiate(instance_name: str, resources: str, visible: int, logging_on: int) -> Fmi3Bridge:
    """The FMI 3.0 library's fmi3InstantiateCoSimulation: a new instance of the crane."""
    return Fmi3Bridge(instance_name, resources, bool(visible))


def fmi2_instantiate(instance_name: str, resources: str, visible: int, logging_on: int) -> Fmi2Bridge:
    """The C library's fmi2Instantiate: a new instance of the crane."""
    return Fmi2Bridge(instance_name, resources, bool(visible))
