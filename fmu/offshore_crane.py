"""The crane as an FMI 2.0 co-simulation slave (pythonfmu): a thin shell over ``crane_model``.

Every variable comes from the core's signal table (``crane_model.signals``):
inputs, outputs and parameters with their units, ranges, start values and
descriptions.  Nothing here computes physics.

This module is the FMU's script: pythonfmu's builder finds the slave class
here, and our libraries call ``fmi2_instantiate``/``fmi3_instantiate`` below.
The rest of the FMI layer is in modules of its own: ``core`` (which
``crane_model``), ``units`` (the units of the model description),
``state_bytes`` (serialized FMU states) and ``bridge`` (our C libraries'
side).  Inside a built FMU the core and the layer are bundled in a package
named after the build, ``crane_core_<hash>``, so that they cannot collide with
another FMU's modules or with a ``crane_model`` the host has installed; the
build points this script's one import of the layer at that copy
(``build.bundle_script``).

The simulation starts at the master's start time (``fmi2SetupExperiment``).
Outputs declare the inputs they depend on directly (``Signal.depends_on``)
and follow them at once, before the next step, as declared.

Failures.  The FMU's linux64 library is ours (``fmu/native/fmi2_python.c``): it
enforces FMI 2.0's state machine and calls ``bridge.Fmi2Bridge``, which answers
every call with a status and messages and never raises.  A bad parameter fails
``fmi2ExitInitializationMode`` with fmi2Error and a message naming the
parameter, its value and what is allowed; a bad input or a diverging step is
logged and discards the step (fmi2Discard) with the state untouched.  Under
pythonfmu's own library (the win64 binary) the ``OffshoreCrane`` methods are
called directly: there every exception is fmi2Fatal (``_fail``).

The FMI 3.0 FMU (``fmu/native/fmi3_python.c``) calls the same slave through
``bridge.Fmi3Bridge``.  FMU states serialize to bytes (``state_bytes``) that
are checked in full before anything is restored.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import sys
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

# the FMI layer; in a built FMU its copy in the build's package (build.bundle_script points this line there)
from fmu import bridge, core, units

cm, signals = core.cm, core.signals
OK, DISCARD, ERROR = bridge.OK, bridge.DISCARD, bridge.ERROR

# pythonfmu 0.7's own library (the FMU's win64 binary) runs this module's code again at every
# fmi2Instantiate (findClass in PySlaveInstance.cpp) and then releases the module's dictionary,
# a borrowed reference (PyModule_GetDict), once each time: this dictionary ends up freed while
# the module still uses it, and the process aborts at exit on a corrupted heap.  This reference,
# taken each time the code runs, is the one findClass gives back.  Our linux64 library imports
# the module once: one reference more on a dictionary that lives until exit anyway.
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))

MODEL_NAME = "OffshoreCrane"
# a master's default run: the paper's section-3 lift; 10 ms steps suit the default 1 ms RK4 step
COMMUNICATION_STEP = 0.01
STOP_TIME = cm.SCENARIOS["paper_section3"].t_end
# inputs that some output depends on directly: setting one refreshes the outputs before the next step
FEEDTHROUGH = frozenset(name for sig in signals.OUTPUTS for name in sig.depends_on)

# a communication step longer than this many RK4 steps is discarded: it would run for hours (1e20 s)
MAX_SUBSTEPS = 10_000_000

# the built-in spec, read now: a host that loads the FMU again (FMPy's simulate_fmu, twice) imports this
# module's cached copy, whose files FMPy deleted with the first extraction.  Compiled models are the
# core's (crane_model.api.build caches them by spec, discretization and pedestal model), shared by the
# instances of a process.
_REFERENCE_SPEC = cm.load_spec()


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
        unit_defs = units.unit_definitions(self._signal_of.values())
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
                if sig.unit in units.DISPLAY_UNITS:
                    typed.set("displayUnit", units.DISPLAY_UNITS[sig.unit][0])
            if math.isfinite(sig.minimum):
                typed.set("min", units.fmi_number(sig.minimum))
            if math.isfinite(sig.maximum):
                typed.set("max", units.fmi_number(sig.maximum))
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
            self._fail(self.initialization_failure(exc))

    def initialization_failure(self, exc: Exception) -> str:
        """The message of a failed initialization: the core's own for its errors, the exception otherwise
        (our library's bridge reports it too, ``bridge.Fmi2Bridge.exit_initialization_mode``)."""
        reason = str(exc) if isinstance(exc, cm.CraneError) else repr(exc)
        return f"{MODEL_NAME} initialization failed: {reason}"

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


# --- the entry points our libraries call (fmu/native/fmi_python.h, make_bridge: the module slavemodule.txt names)


def fmi2_instantiate(instance_name: str, resources: str, visible: int, logging_on: int) -> bridge.Fmi2Bridge:
    """The FMI 2.0 library's fmi2Instantiate: a new instance of the crane."""
    return bridge.Fmi2Bridge(OffshoreCrane, instance_name, resources, bool(visible))


def fmi3_instantiate(instance_name: str, resources: str, visible: int, logging_on: int) -> bridge.Fmi3Bridge:
    """The FMI 3.0 library's fmi3InstantiateCoSimulation: a new instance of the crane."""
    return bridge.Fmi3Bridge(OffshoreCrane, instance_name, resources, bool(visible))
