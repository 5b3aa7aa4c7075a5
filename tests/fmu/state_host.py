"""An FMPy host of the FMU (FMI 2.0 or 3.0) run as a process of its own, to carry a serialized FMU
state from one process to another (tests/fmu/test_fmu_state_bytes.py, tests/fmu/test_fmu3.py).

    python state_host.py 2|3 UNZIPPED_FMU save STATE_FILE OUT_JSON
        initialize, step STEPS_BEFORE times, serialize the state into STATE_FILE, step STEPS_AFTER times
        more (the uninterrupted run) and write every output of those steps to OUT_JSON
    python state_host.py 2|3 UNZIPPED_FMU restore STATE_FILE OUT_JSON
        initialize with the same parameters, deserialize STATE_FILE, set it, step STEPS_AFTER times
        and write every output of those steps to OUT_JSON
    python state_host.py 2|3 UNZIPPED_FMU refuse STATE_FILE OUT_JSON
        initialize, try to deserialize STATE_FILE; write the status and the messages logged

The hoist and slewing commands change at every step, so a state that lost the inputs, the switch
states or any bit of the simulator's state would not continue the same way.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

START = {"load_start": "deck", "rope_slack": 0.05, "hoist_drive": "torque", "base_motion": "paper_eq33",
         "discretization": "K1W1J1"}
STEPS_BEFORE, STEPS_AFTER, H = 150, 200, 0.01  # the load lifts off within the run after the save (~3.2 s)


def commands(k: int) -> dict[str, float]:
    return {"hoist_speed_cmd": 0.7 if k >= 20 else 0.0, "slew_speed_cmd": 0.02 * (1 + (k % 7) / 7)}


class Host:
    def __init__(self, version: int, unzipped: str):
        self.version = version
        md = self.md = read_model_description(unzipped)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.kind = {v.name: v.type for v in md.modelVariables}
        self.reals = [v.name for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
        self.bools = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Boolean"]
        self.messages: list[tuple[int, str]] = []
        ident = md.coSimulation.modelIdentifier
        if version == 2:
            from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

            self._logger = fmi2CallbackLoggerTYPE(lambda _env, _name, status, _cat, msg: self._log3(None, status,
                                                                                                   None, msg))
            callbacks = self._callbacks = fmi2CallbackFunctions()
            callbacks.logger = self._logger
            callbacks.allocateMemory = defaultCallbacks.allocateMemory
            callbacks.freeMemory = defaultCallbacks.freeMemory
            self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident, instanceName="crane")
            self.fmu.instantiate(callbacks=callbacks, loggingOn=False)
        else:
            from fmpy.fmi3 import FMU3Slave

            self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=ident, instanceName="crane")
            self.fmu.instantiate(loggingOn=False, logMessage=self._log3)
        self.t = 0.0

    def _log3(self, _env, status, _category, message):
        self.messages.append((status, message.decode("utf-8", "replace")))

    def set(self, **values) -> None:
        f = self.fmu
        for name, value in values.items():
            if self.kind[name] == "String":
                f.setString([self.vr[name]], [value])
            elif self.version == 2:
                f.setReal([self.vr[name]], [float(value)])
            else:
                f.setFloat64([self.vr[name]], [float(value)])

    def initialize(self) -> None:
        f = self.fmu
        if self.version == 2:
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        else:
            f.enterInitializationMode(startTime=0.0)
        self.set(**START)
        f.exitInitializationMode()

    def step(self, k: int) -> dict[str, object]:
        self.set(**commands(k))
        self.fmu.doStep(self.t, H)
        self.t += H
        get_real = self.fmu.getReal if self.version == 2 else self.fmu.getFloat64
        row: dict[str, object] = dict(zip(self.reals, get_real([self.vr[n] for n in self.reals]), strict=True))
        row.update(zip(self.bools, map(bool, self.fmu.getBoolean([self.vr[n] for n in self.bools])), strict=True))
        return row

    def serialize(self) -> bytes:
        f = self.fmu
        if self.version == 2:
            state = f.getFMUstate()
            data = f.serializeFMUstate(state)
            f.freeFMUstate(state)
        else:
            state = f.getFMUState()
            data = f.serializeFMUState(state)
            f.freeFMUState(state)
        return data

    def restore(self, data: bytes) -> None:
        f = self.fmu
        if self.version == 2:
            state = f.deSerializeFMUstate(data)
            f.setFMUstate(state)
            f.freeFMUstate(state)
        else:
            state = f.deserializeFMUState(data)
            f.setFMUState(state)
            f.freeFMUState(state)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def main() -> int:
    version, unzipped, mode, state_file, out = int(sys.argv[1]), *sys.argv[2:6]
    host = Host(version, unzipped)
    host.initialize()
    result: dict[str, object] = {}
    if mode == "save":
        for k in range(STEPS_BEFORE):
            host.step(k)
        Path(state_file).write_bytes(host.serialize())
        result["rows"] = [host.step(STEPS_BEFORE + k) for k in range(STEPS_AFTER)]
    elif mode == "restore":
        host.restore(Path(state_file).read_bytes())
        host.t = STEPS_BEFORE * H
        result["rows"] = [host.step(STEPS_BEFORE + k) for k in range(STEPS_AFTER)]
    else:
        try:
            host.restore(Path(state_file).read_bytes())
            result["status"] = 0
        except FMICallException as exc:
            result["status"] = exc.status
        result["messages"] = host.messages
        host.step(0)  # the refused state changed nothing: the instance steps on
    host.close()
    Path(out).write_text(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
