"""A bare FMI 2.0 host for the FMU, run as its own process by the tests: it calls the FMU's C
functions through ctypes and reports every status, so a crash of the host is its exit status.

    python fmi_host.py UNZIPPED_FMU < program.json > trace.jsonl

The program is a list of sessions; a session is a list of calls ``[name, *args]`` on one instance
(``instantiate`` first; the host frees what the session leaves).  For every call the host writes
one JSON line: ``{"call": name, "status": s, "values": [...], "probe": [status, outputs]}`` where
``probe`` is a read of every Real output right after the call (the tests check that a refused call
left the outputs as they were).  Status -1: the call has no status (``free``) or instantiate
returned NULL.
"""

from __future__ import annotations

import ctypes as C
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)
STEP_FINISHED = C.CFUNCTYPE(None, C.c_void_p, C.c_int)


class Callbacks(C.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", C.c_void_p)]


MESSAGES: list[str] = []


@LOGGER
def _log(_env, _name, status, _category, message):
    MESSAGES.append(f"{status}: {message.decode('utf-8', 'replace')}")


_libc = C.CDLL(None)
_libc.calloc.restype = C.c_void_p
_libc.calloc.argtypes = [C.c_size_t, C.c_size_t]
_libc.free.argtypes = [C.c_void_p]
CALLBACKS = Callbacks(_log, ALLOC(lambda n, size: _libc.calloc(n, size)), FREE(lambda p: _libc.free(p)),
                      STEP_FINISHED(0), None)


class Host:
    def __init__(self, unzipped: Path):
        root = ET.parse(unzipped / "modelDescription.xml").getroot()
        self.guid = root.get("guid").encode()
        ident = root.find("CoSimulation").get("modelIdentifier")
        self.resources = (unzipped / "resources").as_uri().encode()
        self.outputs = [int(v.get("valueReference")) for v in root.find("ModelVariables")
                        if v.get("causality") == "output" and v.find("Real") is not None]
        lib = self.lib = C.CDLL(str(unzipped / "binaries" / "linux64" / f"{ident}.so"))
        lib.fmi2Instantiate.restype = C.c_void_p
        lib.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.POINTER(Callbacks),
                                        C.c_int, C.c_int]
        lib.fmi2FreeInstance.argtypes = [C.c_void_p]
        lib.fmi2FreeInstance.restype = None
        for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset"):
            getattr(lib, name).argtypes = [C.c_void_p]
        lib.fmi2SetupExperiment.argtypes = [C.c_void_p, C.c_int, C.c_double, C.c_double, C.c_int, C.c_double]
        lib.fmi2DoStep.argtypes = [C.c_void_p, C.c_double, C.c_double, C.c_int]
        lib.fmi2GetFMUstate.argtypes = [C.c_void_p, C.POINTER(C.c_void_p)]
        lib.fmi2SetFMUstate.argtypes = [C.c_void_p, C.c_void_p]
        lib.fmi2FreeFMUstate.argtypes = [C.c_void_p, C.POINTER(C.c_void_p)]
        self.types = {"real": C.c_double, "bool": C.c_int, "int": C.c_int, "string": C.c_char_p}
        self.names = {"real": "Real", "bool": "Boolean", "int": "Integer", "string": "String"}
        self.c = None
        self.states: list[tuple[C.c_void_p, float]] = []  # with the time each was saved at
        self.t = 0.0  # the communication point: "now" in a step call

    def _values(self, kind, values):
        if kind == "string":
            return [v.encode("utf-8", "surrogateescape") for v in values]
        return values

    def call(self, name: str, *args):
        lib, c = self.lib, self.c
        if name == "instantiate":
            inst_name, logging_on = args
            c = lib.fmi2Instantiate(inst_name.encode(), 1, self.guid, self.resources, C.byref(CALLBACKS),
                                    0, logging_on)
            self.c = C.c_void_p(c) if c else None  # a pointer, not a C int, for the functions without argtypes
            self.t = 0.0
            return (0 if self.c else -1), None
        if name == "free":
            self.free()
            return -1, None
        if name == "setup":
            start, stop_defined, stop = args
            status = lib.fmi2SetupExperiment(c, 0, 0.0, start, stop_defined, stop)
            if status <= 1:
                self.t = start
            return status, None
        if name in ("enter", "exit", "terminate", "reset"):
            fn = {"enter": "fmi2EnterInitializationMode", "exit": "fmi2ExitInitializationMode",
                  "terminate": "fmi2Terminate", "reset": "fmi2Reset"}[name]
            status = getattr(lib, fn)(c)
            if name == "reset" and status <= 1:
                self.t = 0.0
            return status, None
        if name == "step":
            t, h = args
            t = {"now": self.t, "later": self.t + 1.0}.get(t, t)
            status = lib.fmi2DoStep(c, t, h, 0)
            if status <= 1:
                self.t = t + h
            return status, None
        if name.startswith(("get_", "set_")) and not name.endswith("_state"):
            op, kind = name.split("_")
            vrs, = args[:1]
            n = len(vrs)
            vr = (C.c_uint * n)(*vrs)
            typ = self.types[kind]
            fn = getattr(lib, f"fmi2{op.capitalize()}{self.names[kind]}")
            if op == "get":
                out = (typ * n)()
                status = fn(c, vr, C.c_size_t(n), out)
                if status > 1:
                    return status, None
                return status, [v.decode("utf-8", "replace") if kind == "string" else v for v in out]
            values = (typ * n)(*self._values(kind, args[1]))
            return fn(c, vr, C.c_size_t(n), values), None
        if name == "get_state":
            state = C.c_void_p()
            status = lib.fmi2GetFMUstate(c, C.byref(state))
            if status <= 1:
                self.states.append((state, self.t))
            return status, None
        if name == "set_state":
            state, t = self.states[args[0] % len(self.states)]
            status = lib.fmi2SetFMUstate(c, state)
            if status <= 1:
                self.t = t
            return status, None
        if name == "free_state":
            state, _ = self.states.pop(args[0] % len(self.states))
            return lib.fmi2FreeFMUstate(c, C.byref(state)), None
        raise ValueError(f"unknown call {name!r}")

    def probe(self):
        if not self.c:
            return None
        n = len(self.outputs)
        out = (C.c_double * n)()
        status = self.lib.fmi2GetReal(self.c, (C.c_uint * n)(*self.outputs), C.c_size_t(n), out)
        return [status, list(out) if status <= 1 else None]

    def free(self):
        if self.c:
            for state, _ in self.states:
                self.lib.fmi2FreeFMUstate(self.c, C.byref(state))
            self.lib.fmi2FreeInstance(self.c)
        self.c = None
        self.states = []


def main() -> int:
    host = Host(Path(sys.argv[1]))
    program = json.load(sys.stdin)
    for number, session in enumerate(program):
        for call in session:
            name, args = call[0], call[1:]
            if name != "instantiate" and not host.c:
                continue  # instantiate failed: nothing to call
            if name in ("set_state", "free_state") and not host.states:
                continue
            MESSAGES.clear()
            status, values = host.call(name, *args)
            messages = MESSAGES[:]
            line = {"session": number, "call": call, "status": status, "values": values, "probe": host.probe(),
                    "messages": messages}
            print(json.dumps(line), flush=True)
        host.free()
        print(json.dumps({"session": number, "end": True}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
