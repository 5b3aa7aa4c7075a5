"""The crane's vessel as an FMI 2.0 co-simulation slave (pythonfmu): a thin shell over
``crane_model.sea.vessel_motion`` (issue 15, part 5). Nothing here computes physics.

Variables: parameters ``vessel`` (a built-in hull), ``hs``, ``tp``, ``heading`` (the waves' direction
of travel in the crane's frame {0}), ``seed``, ``n_components``, ``internal_step`` and the ballast
wrench ``ballast_force_local_*`` / ``ballast_torque_local_*`` (the crane's static base wrench the
vessel is trimmed for); inputs the crane's base wrench in the vessel's axes under the crane FMU's
output names (``base_force_local_*``, ``base_torque_local_*``); outputs the pedestal foot's motion
under the crane FMU's input names (``base_x`` ... ``base_yaw_ddot``), so an SSP connects the two
name to name. The outputs are the state at the end of the step (the wrench is held over a step):
they depend on no input directly.

Our linux64 library (fmu/native/fmi2_python.c, built with its Integer functions for the vessel) calls
``fmi2_instantiate`` below; the bridge is the crane FMU's (``bridge.Fmi2Bridge``, with the Integer
getter and setter added), so both FMUs answer FMI calls alike. Inside a built FMU the core and the FMI
layer (``core``, ``units``, ``state_bytes``, ``bridge``) are bundled in one package unique to the build,
which ``resources/crane_core_package.txt`` names (``fmu/vessel_build.py``, ``fmu/core.py``).
"""

from __future__ import annotations

import importlib
import math
from typing import Any
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

# the crane FMU's FMI layer; in a built FMU its copy in the build's package (build.bundle_script points this
# line there)
from fmu import bridge, core, state_bytes, units

cm = core.cm
vm = importlib.import_module(cm.__name__ + ".sea.vessel_motion")
# the built-in hulls' data, read now: a host that loads the FMU again imports this module's cached copy,
# whose files it deleted with the first extraction (as the crane slave's built-in spec)
vm.preload()
OK, DISCARD, ERROR = bridge.OK, bridge.DISCARD, bridge.ERROR
answers, Refused = bridge.answers, bridge.Refused

MODEL_NAME = "Vessel"
# a communication step longer than this many RK4 steps is discarded, as the crane FMU discards one longer
# than its MAX_SUBSTEPS: the vessel's steps are numpy in Python (~0.1 ms each with 200 wave components),
# so 100,000 of them are 10-20 s of wall time, and 1000 s of simulated time at the default 10 ms step
MAX_SUBSTEPS = 100_000
COMMUNICATION_STEP = 0.01
STOP_TIME = 100.0
BALLAST = tuple(name.replace("base_", "ballast_") for name in vm.WRENCH_INPUTS)
# name: (unit, description, start, minimum, maximum)
REALS = {
    "hs": ("m", "significant wave height (JONSWAP, DNV-RP-C205's gamma); 0 = calm water", 0.0, 0.0, 30.0),
    "tp": ("s", "spectral peak period", 10.0, 1.0, 40.0),
    "heading": ("rad", "direction the waves travel toward, counter-clockwise from the x axis of the crane's frame "
                       "{0} (= the vessel's at rest): pi = head seas", math.pi, -2 * math.pi, 2 * math.pi),
    "internal_step": ("s", "RK4 step of the vessel", 0.01, 1e-4, 1.0),
    **{name: ("N" if "force" in name else "N.m",
              f"the crane's static base wrench the vessel is trimmed (ballasted) for, vessel axes at the foot: "
              f"{name.rsplit('_', 1)[1]}", 0.0, -1e9, 1e9) for name in BALLAST},
}
WRENCH_LIMIT = 1e9  # N, N.m: the ballast wrench's bound; the crane's base wrench is orders of magnitude below
INTEGERS = {"seed": ("seed of the wave realisation's phases and frequencies", 1, 0, 2**31 - 1),
            "n_components": ("harmonic components of the wave realisation", 200, 1, 5000)}


def _unit_of(output: str) -> str:
    linear = output.split("_")[1] in ("x", "y", "z")
    base = "m" if linear else "rad"
    return base + ("/s2" if output.endswith("_ddot") else "/s" if output.endswith("_dot") else "")


class Vessel(Fmi2Slave):
    """FMI 2.0 co-simulation slave of the crane's vessel (crane_model.sea.vessel_motion)."""

    author, license, version = "offshore-crane-sim", "MIT", cm.__version__  # the crane FMU's (OffshoreCrane)
    description = "6-DOF crane vessel in waves, linear seakeeping, two-way coupled to the crane's base wrench"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=STOP_TIME, step_size=COMMUNICATION_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = MODEL_NAME
        self.sim = None
        self.start_time = 0.0
        self.params: dict[str, Any] = {"vessel": "crane_vessel", **{k: v[2] for k, v in REALS.items()},
                                       **{k: v[1] for k, v in INTEGERS.items()}}
        self.inputs: dict[str, float] = {name: 0.0 for name in vm.WRENCH_INPUTS}
        self.outputs: dict[str, float] = {name: 0.0 for name in vm.OUTPUT_NAMES}
        self._provisional_key: tuple | None = None
        self._changed: set[str] = set()  # the crane's protocol (bridge.Fmi2Bridge); inputs need no check
        self._units: dict[str, str] = {}
        self._limits: dict[str, tuple[float, float]] = {}
        store = self.params
        self._param(String("vessel", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                           description=f"the hull: {', '.join(vm.VESSELS)}", getter=lambda: store["vessel"],
                           setter=lambda v: store.__setitem__("vessel", v)))
        for name, (unit, text, _, lo, hi) in REALS.items():
            self._param(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                             description=text, getter=lambda n=name: store[n],
                             setter=lambda v, n=name: store.__setitem__(n, v)), unit, (lo, hi))
        for name, (text, _, lo, hi) in INTEGERS.items():
            self._param(Integer(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                description=text, getter=lambda n=name: store[n],
                                setter=lambda v, n=name: store.__setitem__(n, v)), "", (lo, hi))
        for name in vm.WRENCH_INPUTS:
            self._param(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                             description=f"the crane's base wrench in the vessel's axes (the crane FMU's output "
                                         f"{name})", getter=lambda n=name: self.inputs[n],
                             setter=lambda v, n=name: self.inputs.__setitem__(n, v)),
                        "N" if "force" in name else "N.m", (-WRENCH_LIMIT, WRENCH_LIMIT))
        for name in vm.OUTPUT_NAMES:
            self._param(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                             description=f"pedestal foot: the crane FMU's input {name}",
                             getter=lambda n=name: self.outputs[n]), _unit_of(name))
        self._output_vrs = [vr for vr, v in self.vars.items() if v.causality == Fmi2Causality.output]

    def _param(self, var, unit: str = "", limits: tuple[float, float] | None = None) -> None:
        self.register_variable(var)
        if unit:
            self._units[var.name] = unit
        if limits:
            self._limits[var.name] = limits

    def to_xml(self, model_options: dict[str, str] | None = None):
        root = super().to_xml(model_options or {})
        unit_defs = Element("UnitDefinitions")
        for unit in sorted(set(self._units.values())):
            base = units.BASE_UNITS[unit]
            SubElement(SubElement(unit_defs, "Unit", name=unit), "BaseUnit", {k: str(v) for k, v in base.items()})
        root.insert(list(root).index(root.find("CoSimulation")) + 1, unit_defs)
        variables = root.find("ModelVariables")
        output_indices = []
        for index, element in enumerate(variables, start=1):
            name = element.get("name")
            if element.get("causality") == "output":
                output_indices.append(index)
            if element.get("causality") == "parameter":
                element.set("initial", "exact")
            typed = element.find("Real")
            if typed is None:
                typed = element.find("Integer")
            if typed is None:
                continue
            if name in self._units:
                typed.set("unit", self._units[name])
            if name in self._limits:
                lo, hi = self._limits[name]
                typed.set("min", repr(lo) if typed.tag == "Real" else str(int(lo)))
                typed.set("max", repr(hi) if typed.tag == "Real" else str(int(hi)))
        structure = root.find("ModelStructure")
        for unknown in structure.find("Outputs"):
            unknown.set("dependencies", "")  # the state at the step's end: no direct feedthrough
        initial = SubElement(structure, "InitialUnknowns")
        for index in output_indices:
            SubElement(initial, "Unknown", index=str(index))
        return root

    # --- life cycle (the crane slave's protocol, which Fmi2Bridge calls)
    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.start_time = start_time

    def exit_initialization_mode(self) -> None:
        self._initialize()

    def _check_params(self) -> None:
        p = self.params
        if p["vessel"] not in vm.VESSELS:
            raise cm.InputError(f"parameter `vessel` is {p['vessel']!r}; expected one of {', '.join(vm.VESSELS)}")
        for name, (lo, hi) in self._limits.items():
            if name in p and not (isinstance(p[name], (int, float)) and lo <= p[name] <= hi):
                raise cm.InputError(f"parameter `{name}` is {p[name]!r}; expected {lo:g} <= {name} <= {hi:g}")

    def get_real(self, vrs: list[int]) -> list[float]:
        if self.sim is None:
            self._provisional_outputs()
        return super().get_real(vrs)

    def _provisional_outputs(self) -> None:
        """In Initialization Mode the outputs are the start of the motion the parameters set so far
        give (FMI 2.0: initial unknowns), so that a master can hand the crane its starting pose before
        the crane computes its static state; parameters still out of range leave them as they are."""
        key = tuple(sorted(self.params.items())) + (self.start_time,)
        if key == self._provisional_key:
            return
        self._provisional_key = key
        try:
            self.outputs.update(self._motion().outputs())
        except cm.CraneError:
            pass

    def _initialize(self) -> None:
        self.sim = self._motion()
        self.outputs.update(self.sim.outputs())

    def _motion(self):
        self._check_params()
        p = self.params
        return vm.VesselMotion(p["vessel"], hs=p["hs"], tp=p["tp"], heading=p["heading"], seed=int(p["seed"]),
                               n_components=int(p["n_components"]), start_time=self.start_time,
                               ballast=[p[name] for name in BALLAST], internal_step=p["internal_step"])

    def do_step(self, current_time: float, step_size: float) -> bool:
        return self.step(current_time, step_size) == OK

    def step(self, current_time: float, step_size: float) -> int:
        sim = self.sim
        if sim is None:
            self.log("do_step before initialization", Fmi2Status.error)
            return ERROR
        if not (math.isfinite(current_time) and math.isfinite(step_size) and step_size > 0):
            self.log(f"step refused: got the communication point {current_time!r} and step {step_size!r}",
                     Fmi2Status.error)
            return ERROR
        if abs(current_time - sim.t) > 1e-9 * max(1.0, abs(sim.t)):
            self.log(f"step from t = {current_time!r} refused: the vessel is at t = {sim.t!r}", Fmi2Status.error)
            return ERROR
        if step_size > MAX_SUBSTEPS * sim.internal_step:  # as the crane FMU decides (issue 23, defect 3)
            self.log(f"step of {step_size!r} s discarded, state unchanged: more than {MAX_SUBSTEPS} RK4 steps of "
                     f"{sim.internal_step!r} s; take communication steps of at most "
                     f"{MAX_SUBSTEPS * sim.internal_step!r} s", Fmi2Status.error)
            return DISCARD
        wrench = [float(self.inputs[name]) for name in vm.WRENCH_INPUTS]
        if not all(math.isfinite(w) for w in wrench):
            self.log(f"step at t = {current_time!r} discarded: the wrench input is not finite ({wrench})",
                     Fmi2Status.error)
            return DISCARD
        saved = sim.get_state()
        try:
            sim.step(step_size, wrench)
        except cm.CraneError as exc:
            sim.set_state(saved)
            self.log(f"step at t = {current_time!r} discarded, state unchanged: {exc}", Fmi2Status.error)
            return DISCARD
        self.outputs.update(sim.outputs())
        return OK

    spec = None  # the crane's spec digest, which the bridge's set_state compares: a vessel has none

    def _get_fmu_state(self) -> dict[str, Any]:
        return {"sim": None if self.sim is None else self.sim.get_state(), "params": dict(self.params),
                "inputs": dict(self.inputs), "outputs": dict(self.outputs), "changed": set(),
                "start_time": self.start_time, "spec": None}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        if state["sim"] is not None:
            self.sim.set_state(state["sim"])
        self.params.update(state["params"])
        self.inputs.update(state["inputs"])
        self.outputs.update(state["outputs"])
        self.start_time = state["start_time"]


class VesselBridge(bridge.Fmi2Bridge):
    """The crane FMU's bridge to our C library around a Vessel, with its Integer parameters."""

    @answers
    def exit_initialization_mode(self):
        try:
            self.slave._initialize()
        except Exception as exc:  # noqa: BLE001 - reported as a bad parameter, the instance stays as it was
            raise Refused(f"{MODEL_NAME} initialization failed: {exc}") from exc
        return OK, None

    @answers
    def set_state(self, state: dict[str, Any]):
        slave = self.slave
        if state["sim"] is not None and slave.sim is not None:
            shapes = [np.shape(a) for a in slave.sim.get_state()[1:]]
            if [np.shape(a) for a in state["sim"][1:]] != shapes:
                raise Refused("fmi2SetFMUstate: the state's vessel arrays are not this vessel's")
        return bridge.Fmi2Bridge.set_state.__wrapped__(self, state)

    @answers
    def serialize_state(self, state: dict[str, Any], fmi: int, machine: int):
        sim = state["sim"]
        return OK, state_bytes.pack_state(MODEL_NAME, {
            **{k: state[k] for k in ("params", "inputs", "outputs", "start_time")},
            "sim": None if sim is None else [sim[0], *(np.asarray(a).tolist() for a in sim[1:])]}, fmi, machine)

    @answers
    def deserialize_state(self, data: bytes, fmi: int):
        try:
            raw, machine = state_bytes.unpack_state(data, fmi, MODEL_NAME)
            return OK, (_state_from_json(self.slave, raw), machine)
        except state_bytes.StateFormatError as exc:
            raise Refused(f"fmi2DeSerializeFMUstate refused: {exc}") from exc

    @answers
    def get_integer(self, vrs: list[int]):
        self._check(vrs, "Integer")
        return OK, self.slave.get_integer(vrs)

    def _range_of(self, name: str) -> tuple[float, float, str]:
        lo, hi = self.slave._limits[name]  # every settable Real and Integer of the vessel has limits
        return lo, hi, self.slave._units.get(name, "")

    @answers
    def set_integer(self, vrs: list[int], values: list[int]):
        self._check(vrs, "Integer", setting=True)
        for vr, value in zip(vrs, values, strict=True):  # checked at set time, as the Reals (issue 23, defect 11)
            name = self._variable[vr].name
            lo, hi, _ = self._range_of(name)
            if not lo <= value <= hi:
                raise Refused(f"fmi2SetInteger refused: `{name}`: out of range, got {value!r}; expected an integer "
                              f"from {lo:g} to {hi:g}; `{name}` keeps {self._variable[vr].getter()!r}")
        self.slave.set_integer(vrs, values)
        return OK, None


def _state_from_json(slave: Vessel, raw: Any) -> dict[str, Any]:
    """The state dict of a serialized vessel state, every name and value checked against the slave's."""
    number = state_bytes.json_number
    if not isinstance(raw, dict) or set(raw) != {"params", "inputs", "outputs", "start_time", "sim"}:
        raise state_bytes.StateFormatError("not a vessel state (params, inputs, outputs, start_time, sim)")
    state: dict[str, Any] = {"changed": set(), "spec": None, "start_time": number("`start_time`", raw["start_time"])}
    for key, names in (("params", slave.params), ("inputs", slave.inputs), ("outputs", slave.outputs)):
        values = raw[key]
        if not isinstance(values, dict) or sorted(values) != sorted(names):
            raise state_bytes.StateFormatError(f"`{key}`: not the FMU's {key}")
        state[key] = {name: value if isinstance(names[name], str) and isinstance(value, str)
                      else number(f"`{key}.{name}`", value) for name, value in values.items()}
        for name, value in values.items():  # an Integer parameter stays an int
            if isinstance(names[name], int) and not isinstance(names[name], bool):
                if not float(value).is_integer():
                    raise state_bytes.StateFormatError(f"`{key}.{name}`: not a whole number, got {value!r}")
                state[key][name] = int(value)
    sim = raw["sim"]
    if sim is None:
        state["sim"] = None
    elif isinstance(sim, list) and len(sim) == 4 and all(isinstance(a, list) for a in sim[1:]):
        state["sim"] = (number("`sim.t`", sim[0]),
                        *(np.array([number(f"`sim[{i}]`", v) for v in a], dtype=np.float64)
                          for i, a in enumerate(sim[1:], start=1)))
    else:
        raise state_bytes.StateFormatError("`sim`: not a vessel motion state (t, y, wrench, acceleration)")
    return state


def fmi2_instantiate(instance_name: str, resources: str, visible: int, logging_on: int) -> VesselBridge:
    """The C library's fmi2Instantiate: a new vessel."""
    return VesselBridge(Vessel, instance_name, resources, bool(visible))
