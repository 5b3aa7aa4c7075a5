"""The Python side of our C libraries (``fmu/native/fmi2_python.c``, ``fmi3_python.c``): answers, never exceptions.

Owns the bridge between the C library's entry points and a pythonfmu slave.  The C side enforces the
standard's state machine and calls one method per FMI call (``fmu/native/fmi_python.h``, ``call_bridge``:
``setup_experiment``, ``get_real``, ``set_string``, ``do_step``, ``serialize_state``, ...); each answers
(status, payload, messages) and never raises (``answers``), after checking what only Python knows (value
references, types, causalities, ranges) before anything changes: a refused call is fmi2Error with a
message (``Refused``) and changes nothing.  ``Fmi2Bridge`` is the crane's, ``Fmi3Bridge`` the same under
FMI 3.0's names and its variable ``time``; the vessel's bridge (``vessel.py``) subclasses the first.  The
slave class is the caller's: the slave scripts' ``fmi2_instantiate``/``fmi3_instantiate``, which the C
library calls, hand theirs in.  Bundled in every built FMU as ``crane_core_<hash>.fmu.bridge``
(``core.py`` says why).
"""

from __future__ import annotations

import functools
import math
import sys
from typing import Any

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from .core import cm, simulate
from .state_bytes import StateFormatError, deserialize_state, serialize_state

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4  # fmi2Status, as the C library reads it



def article(kind: str) -> str:
    """``kind`` with its indefinite article: a Real, an Integer."""
    return f"{'an' if kind[0] in 'AEIOU' else 'a'} {kind}"

class Refused(Exception):
    """A call the FMU refuses: fmi2Error with this message, and nothing changed."""


# the FMI 2.0 type of each pythonfmu variable class (the crane has no Integer variables, the vessel has)
KIND_OF = {Real: "Real", Boolean: "Boolean", String: "String", Integer: "Integer"}


def answers(method):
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

    One getter and one setter per FMI type the crane has a variable of (Real, Boolean, String): the C
    library calls each by name, and each checks what its type needs (the every-step read of all
    outputs answered unchecked, ranges and the step floor for Reals, UTF-8 for Strings).  The crane has
    no Integer variable, so there is no ``get_integer``/``set_integer`` here: our FMI 2.0 library answers
    fmi2GetInteger and fmi2SetInteger itself, unless it is built for the vessel, whose bridge has them.
    """

    REAL = "Real"
    CALLS = {"setup": "fmi2SetupExperiment", "exit": "fmi2ExitInitializationMode", "reset": "fmi2Reset",
             "set_string": "fmi2SetString",
             "set_real": "fmi2SetReal", "set_state": "fmi2SetFMUstate", "deserialize": "fmi2DeSerializeFMUstate"}

    def __init__(self, slave_class: type[Fmi2Slave], instance_name: str, resources: str, visible: bool):
        self._slave_class = slave_class  # what reset makes anew
        self._kwargs = {"instance_name": instance_name, "resources": resources, "visible": bool(visible)}
        self.slave = slave_class(**self._kwargs)
        self._kind = {vr: KIND_OF[type(v)].replace("Real", self.REAL) for vr, v in self.slave.vars.items()}
        self._variable = dict(self.slave.vars)

    def _check(self, vrs: list[int], kind: str, setting: bool = False) -> None:
        for vr in vrs:
            var = self._variable.get(vr)
            if var is None:
                raise Refused(f"unknown value reference {vr}")
            if self._kind[vr] != kind:
                raise Refused(f"value reference {vr} is `{var.name}`, {article(self._kind[vr])}, not {article(kind)}")
            if not setting:
                continue
            if var.causality == Fmi2Causality.output:
                raise Refused(f"`{var.name}` is an output: it cannot be set")
            if var.causality == Fmi2Causality.parameter and self.slave.sim is not None:
                raise Refused(f"`{var.name}` is a fixed parameter: it can be set only before "
                              f"{self.CALLS['exit']} ({self.CALLS['reset']} returns to then)")

    @answers
    def setup_experiment(self, tolerance_defined: int, tolerance: float, start: float, stop_defined: int,
                         stop: float):
        if not math.isfinite(start):
            raise Refused(f"{self.CALLS['setup']}: the start time must be finite, got {start!r}")
        if stop_defined and not stop >= start:
            raise Refused(f"{self.CALLS['setup']}: the stop time must not be before the start time, got {stop!r}")
        self.slave.setup_experiment(start, stop if stop_defined else None, tolerance if tolerance_defined else None)
        return OK, None

    @answers
    def enter_initialization_mode(self):
        return OK, None

    @answers
    def exit_initialization_mode(self):
        try:
            self.slave._initialize()
        except Exception as exc:  # noqa: BLE001 - a spec the core cannot handle is still a bad parameter
            message = self.slave.initialization_failure(exc)
            print(f"{self.slave.instance_name}: {message}", file=sys.stderr, flush=True)
            raise Refused(message) from exc
        return OK, None

    @answers
    def terminate(self):
        return OK, None

    @answers
    def reset(self):
        self.slave = self._slave_class(**self._kwargs)
        return OK, None

    @answers
    def get_real(self, vrs: list[int]):
        if vrs != self.slave._output_vrs:  # the master's every-step read of all outputs needs no check
            self._check(vrs, self.REAL)
        return OK, self.slave.get_real(vrs)

    @answers
    def get_boolean(self, vrs: list[int]):
        self._check(vrs, "Boolean")
        return OK, self.slave.get_boolean(vrs)

    @answers
    def get_string(self, vrs: list[int]):
        self._check(vrs, "String")
        return OK, self.slave.get_string(vrs)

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

    @answers
    def set_real(self, vrs: list[int], values: list[float]):
        self._check(vrs, self.REAL, setting=True)
        self._check_values(vrs, values)
        self.slave.set_real(vrs, values)
        return OK, None

    @answers
    def set_boolean(self, vrs: list[int], values: list[bool]):
        self._check(vrs, "Boolean", setting=True)
        self.slave.set_boolean(vrs, values)
        return OK, None

    @answers
    def set_string(self, vrs: list[int], values: list[str]):
        self._check(vrs, "String", setting=True)
        for value in values:
            try:
                value.encode("utf-8")
            except UnicodeEncodeError as exc:
                raise Refused(f"{self.CALLS['set_string']}: not UTF-8, got {value!r}") from exc
        self.slave.set_string(vrs, values)
        return OK, None

    @answers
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

    @answers
    def get_state(self):
        return OK, self.slave._get_fmu_state()

    @answers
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

    @answers
    def serialize_state(self, state: dict[str, Any], fmi: int, machine: int):
        return OK, serialize_state(self.slave.modelName, state, fmi, machine)

    @answers
    def deserialize_state(self, data: bytes, fmi: int):
        try:
            return OK, deserialize_state(self.slave.modelName, data, fmi)
        except StateFormatError as exc:
            raise Refused(f"{self.CALLS['deserialize']} refused: {exc}") from exc


class Fmi3Bridge(Fmi2Bridge):
    """The same instance as our FMI 3.0 library (``fmu/native/fmi3_python.c``) calls it: FMI 3.0's
    names, and its independent variable ``time`` (value reference ``TIME_VR``, after every other)."""

    REAL = "Float64"
    CALLS = {"setup": "fmi3EnterInitializationMode", "exit": "fmi3ExitInitializationMode", "reset": "fmi3Reset",
             "set_string": "fmi3SetString",
             "set_real": "fmi3SetFloat64", "set_state": "fmi3SetFMUState", "deserialize": "fmi3DeserializeFMUState"}

    def __init__(self, slave_class: type[Fmi2Slave], instance_name: str, resources: str, visible: bool):
        super().__init__(slave_class, instance_name, resources, visible)
        self.time_vr = len(self._variable)
        self._kind[self.time_vr] = self.REAL

    def _check(self, vrs: list[int], kind: str, setting: bool = False) -> None:
        if self.time_vr in vrs:
            if setting:
                raise Refused("`time` is the independent variable: it cannot be set")
            if kind != self.REAL:
                raise Refused(f"value reference {self.time_vr} is `time`, {article(self.REAL)}, not {article(kind)}")
            vrs = [vr for vr in vrs if vr != self.time_vr]
        super()._check(vrs, kind, setting)

    @answers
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
