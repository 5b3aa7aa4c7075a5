"""A small FMPy driver of the FMU that captures its log messages (used by tests/fmu)."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE


class Driver:
    """An FMPy co-simulation instance with captured log messages (``logging_on``: fmi2Instantiate's
    loggingOn; ``start``: start values set in initialization mode)."""

    def __init__(self, fmu: Path, name: str = "crane", *, logging_on: bool = True, **start: object):
        self.description = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.kind = {v.name: v.type for v in self.description.modelVariables}
        self.outputs = [v.name for v in self.description.modelVariables if v.causality == "output"]
        self.dir = extract(str(fmu), unzipdir=tempfile.mkdtemp(prefix="crane_fmu_test_"))
        self.messages: list[tuple[int, str]] = []

        def log(_env, _instance, status, _category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        self._logger = fmi2CallbackLoggerTYPE(log)  # keep a reference for the C side
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = self._logger
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        self._callbacks = callbacks
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)
        self.t = 0.0
        self.start = start
        self.fatal = False
        self.initialized = False  # fmi2Terminate is allowed only after initialization
        self.closed = False

    def initialize(self, start_time: float = 0.0) -> None:
        self.t = start_time
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(**self.start)
        try:
            self.fmu.exitInitializationMode()
        except Exception:
            self.fatal = True  # the host frees an instance whose initialization failed
            raise
        self.initialized = True

    def set(self, **values: object) -> None:
        for name, value in values.items():
            if self.kind[name] == "String":
                self.fmu.setString([self.vr[name]], [str(value)])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def read(self) -> dict[str, float]:
        reals = [n for n in self.outputs if self.kind[n] == "Real"]
        values = dict(zip(reals, self.fmu.getReal([self.vr[n] for n in reals]), strict=True))
        for n in self.outputs:
            if self.kind[n] == "Boolean":
                values[n] = bool(self.fmu.getBoolean([self.vr[n]])[0])
        return values

    def close(self) -> None:
        """Terminate (if initialized and not failed) and free; once only, however often called."""
        if self.closed:
            return
        self.closed = True
        if self.initialized and not self.fatal:
            self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def as_array(rows: list[dict[str, float]], names: list[str]) -> np.ndarray:
    return np.array([[float(r[n]) for n in names] for r in rows])

