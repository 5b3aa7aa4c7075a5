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

Failures.  pythonfmu 0.7 turns every exception raised from Python into
``fmi2Fatal`` and ignores what any callback but ``do_step`` returns, so no
Python slave can answer ``fmi2Error``: a bad parameter raises from
``exit_initialization_mode`` (``fmi2Fatal``) with a message naming the
parameter, its value and what is allowed.  pythonfmu passes log messages to
the host only when logging is on, so that message also goes to standard
error.  A bad input or a diverging step is logged as an error and discards
the step (``do_step`` returns False: ``fmi2Discard``) with the state untouched.
"""

from __future__ import annotations

import ctypes
import importlib
import math
import sys
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

HERE = Path(__file__).resolve().parent
PACKAGE_MARKER = "crane_core_package.txt"


def _import_without_numba_cache(name: str):
    """Import the bundled core with numba's on-disk cache off for its kernels.

    Loading numba's cached machine code inside a call from the pythonfmu
    wrapper corrupted the heap of an FMPy host (glibc aborted at exit in 4 of
    6 runs; compiling afresh, 0 of 6).  So the FMU compiles its kernels once
    per process, when the first instance initializes (about 45 s here);
    further instances in that process reuse them.
    """
    from numba.core.dispatcher import Dispatcher

    enable = Dispatcher.enable_caching
    Dispatcher.enable_caching = lambda self: None  # leaves the dispatcher's NullCache in place
    try:
        return importlib.import_module(name)
    finally:
        Dispatcher.enable_caching = enable


def _import_core():
    marker = HERE / PACKAGE_MARKER
    if marker.exists():
        tag = marker.read_text(encoding="utf-8").strip()
        if str(HERE) not in sys.path:
            sys.path.insert(0, str(HERE))
        return _import_without_numba_cache(f"{tag}.crane_model")
    return importlib.import_module("crane_model")


cm = _import_core()
signals = importlib.import_module(cm.__name__ + ".signals")
simulate = importlib.import_module(cm.__name__ + ".simulate")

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

_MODELS: dict[tuple[str, str, str], Any] = {}  # compiled models, shared by the instances of a process


def _compiled_model(spec_file: str, discretization: str, pedestal_model: str):
    key = (spec_file, discretization, pedestal_model)
    if key not in _MODELS:
        try:
            spec = cm.load_spec(spec_file or None)
        except (cm.SpecError, OSError) as exc:  # the spec's own message names the file, not the parameter
            raise cm.InputError(f"`spec_file`: no usable crane spec, got {spec_file!r}: {exc}") from exc
        _MODELS[key] = cm.compile_model(spec, discretization, pedestal_model=pedestal_model)
    return _MODELS[key]


def _fmi_number(value: float) -> str:
    return repr(float(value))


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
        units = sorted({s.unit for s in self._signal_of.values() if s.unit and s.kind == "real"})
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
        p = self.params
        try:
            model = _compiled_model(p["spec_file"], p["discretization"], p["pedestal_model"])
            sim_params = {name: p[name] for name in simulate.SIM_PARAMETERS}
            self.sim = cm.Simulator(model, inputs=dict(self.inputs), start_time=self.start_time, **sim_params)
        except Exception as exc:  # every exception must go through _fail, or the host crashes
            reason = str(exc) if isinstance(exc, cm.CraneError) else repr(exc)
            self._fail(f"{MODEL_NAME} initialization failed: {reason}")
        self._changed.clear()
        self.outputs.update(self.sim.outputs())
        self._output_values = None

    def _fail(self, message: str):
        """Log ``message`` as an error, write it to standard error, and raise: the host gets
        fmi2Fatal (pythonfmu reports any exception so).  pythonfmu hands log messages to the
        host only with logging on; standard error reaches the user at every logging level.

        pythonfmu 0.7 releases its references to the instance, the class and the log
        queue once when it catches the exception and once more when the host frees the
        instance; without one extra reference each, that second release frees live
        objects and crashes the host in fmi2FreeInstance.  The extra references are
        exactly what the second release takes back.
        """
        self.log(message, Fmi2Status.error)
        print(f"{self.instance_name}: {message}", file=sys.stderr, flush=True)
        for obj in (self, type(self), self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise RuntimeError(message)

    def do_step(self, current_time: float, step_size: float) -> bool:
        sim = self.sim
        if sim is None:
            self.log("do_step before initialization", Fmi2Status.error)
            return False
        if abs(current_time - sim.t) > 1e-9 * max(1.0, abs(sim.t)):
            self.log(f"step from t = {current_time!r} discarded: the crane is at t = {sim.t!r}", Fmi2Status.error)
            return False
        try:
            self._take_inputs()
        except cm.InputError as exc:
            self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
            return False
        try:
            values = sim.advance(sim.t + step_size, rollback=True)
        except cm.CraneError as exc:
            self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
            return False
        self.outputs.update(values)
        self._output_values = None
        return True

    # --- FMU state: the simulator's state plus every variable, restored exactly
    def _get_fmu_state(self) -> dict[str, Any]:
        return {
            "sim": None if self.sim is None else self.sim.get_state(),
            "params": dict(self.params),
            "inputs": dict(self.inputs),
            "outputs": dict(self.outputs),
            "changed": set(self._changed),  # inputs set but not yet handed to the simulator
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
        self._output_values = None
