"""The crane as an FMI 2.0 co-simulation slave (pythonfmu): a thin shell over ``crane_model``.

Every variable comes from the core's signal table (``crane_model.signals``):
inputs, outputs and parameters with their units, ranges, start values and
descriptions.  Nothing here computes physics.

Inside a built FMU the core is bundled under a package name unique to the
build (``resources/crane_core_package.txt`` names it), so it cannot collide
with another FMU's modules or with a ``crane_model`` the host has installed.
Run from the source tree, the installed ``crane_model`` is used.

pythonfmu maps any exception raised here to ``fmi2Fatal``; so a bad parameter
raises from ``exit_initialization_mode`` with a message naming it, while a
bad input or a diverging step is logged as an error and discards the step
(``do_step`` returns False) with the state untouched.
"""

from __future__ import annotations

import ctypes
import importlib
import math
import sys
from pathlib import Path
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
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

_MODELS: dict[tuple[str, str, str], Any] = {}  # compiled models, shared by the instances of a process


def _compiled_model(spec_file: str, discretization: str, pedestal_model: str):
    key = (spec_file, discretization, pedestal_model)
    if key not in _MODELS:
        spec = cm.load_spec(spec_file or None)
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

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = MODEL_NAME
        self.sim = None
        self.params: dict[str, Any] = {p.name: p.default for p in signals.PARAMETERS}
        self.inputs: dict[str, float] = {s.name: float(s.default) for s in signals.INPUTS}
        self.outputs: dict[str, Any] = {s.name: s.default for s in signals.OUTPUTS}
        self._changed: set[str] = set()  # inputs set since the last step (validated there)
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
            SubElement(SubElement(unit_defs, "Unit", name=unit), "BaseUnit",
                       {k: str(v) for k, v in BASE_UNITS[unit].items()})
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
            if math.isfinite(sig.minimum):
                typed.set("min", _fmi_number(sig.minimum))
            if math.isfinite(sig.maximum):
                typed.set("max", _fmi_number(sig.maximum))
        if element_parameters := [e for e in variables if e.get("causality") == "parameter"]:
            for element in element_parameters:
                element.set("initial", "exact")
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for index in output_indices:  # outputs are calculated at initialization
            SubElement(initial, "Unknown", index=str(index))
        return root

    def get_real(self, vrs: list[int]) -> list[float]:
        # the host reads every output each step: answer that from one list made per step
        if vrs == self._output_vrs:
            if self._output_values is None:
                self._output_values = [float(self.outputs[name]) for name in self._output_names]
            return self._output_values
        try:
            return [float(store[name]) for store, name in map(self._real_ref.__getitem__, vrs)]
        except KeyError:
            return super().get_real(vrs)  # not a Real: pythonfmu's own error

    # --- FMI life cycle
    def exit_initialization_mode(self) -> None:
        p = self.params
        try:
            model = _compiled_model(p["spec_file"], p["discretization"], p["pedestal_model"])
            sim_params = {name: p[name] for name in simulate.SIM_PARAMETERS}
            self.sim = cm.Simulator(model, inputs=dict(self.inputs), **sim_params)
        except (cm.CraneError, OSError) as exc:
            self._fail(f"{MODEL_NAME} initialization failed: {exc}")
        self._changed.clear()
        self.outputs.update(self.sim.outputs())
        self._output_values = None

    def _fail(self, message: str):
        """Log ``message`` as an error and raise: the host gets a failing status (pythonfmu
        reports any exception as fmi2Fatal).

        pythonfmu 0.7 releases its references to the instance, the class and the log
        queue once when it catches the exception and once more when the host frees the
        instance; without one extra reference each, that second release frees live
        objects and crashes the host in fmi2FreeInstance.  The extra references are
        exactly what the second release takes back.
        """
        self.log(message, Fmi2Status.error)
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
        if self._changed:
            try:  # validated first: on error nothing changes
                sim.set_inputs(**{name: self.inputs[name] for name in self._changed})
            except cm.InputError as exc:
                self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
                return False
            self._changed.clear()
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
        self._changed.clear()  # the simulator's inputs came back with its state
        self._output_values = None
