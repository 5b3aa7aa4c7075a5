"""Random FMI call sequences against the FMU, run by a bare host process (``fmi_host.py``).

Each Hypothesis example is one host process running ``SESSIONS`` sessions (instantiate, then random
calls with valid and invalid value references, NaN/inf/huge values, odd times and step sizes,
FMU states, reset, terminate, free).  Checked: the host exits with status 0 within its time limit;
every status is a documented one (never fmi2Fatal: no session here loses its instance); a call
the FMI 2.0 state machine forbids returns fmi2Error; every fmi2Error comes with a message; a
refused or discarded call leaves the outputs as they were.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from fuzz_budget import examples, report
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

HOST = Path(__file__).with_name("fmi_host.py")
SESSIONS = 60
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4

# the FMI 2.0 co-simulation state machine, written out independently of the C library
INSTANTIATED, INIT, STEP, TERMINATED = "instantiated", "init", "step", "terminated"
LIVE = {INSTANTIATED, INIT, STEP, TERMINATED}
ALLOWED = {
    "setup": {INSTANTIATED}, "enter": {INSTANTIATED}, "exit": {INIT}, "terminate": {STEP}, "reset": LIVE,
    "step": {STEP}, "get_state": LIVE, "set_state": LIVE, "free_state": LIVE,
    **{f"get_{k}": {INIT, STEP, TERMINATED} for k in ("real", "bool", "int", "string")},
    **{f"set_{k}": {INSTANTIATED, INIT, STEP} for k in ("real", "bool", "int", "string")},
}
NEXT = {"enter": INIT, "exit": STEP, "terminate": TERMINATED, "reset": INSTANTIATED}

REALS = [0.0, 0.3, -0.5, 1.0, 0.001, 5000.0, 8000.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 5e-324]
STRINGS = ["K1W1J1", "K0W0J0", "K2W1J0", "K9", "", "rfem", "equivalent", "hanging", "deck", "input",
           "paper_eq38", "kinematic", "/nonexistent.toml", "é", "x" * 300, "\udcff"]
STEPS = [0.01, 0.001, 0.05, 0.3, 1e-9, 0.0, -0.01, math.nan, math.inf, 1e20]
TIMES = ["now"] * 6 + [math.nan, -math.inf, 1e300, "later"]
BAD_VRS = [100_000, 2**32 - 1]


def _refs(description: Path) -> dict[str, list[int]]:
    import xml.etree.ElementTree as ET

    refs: dict[str, list[int]] = {"real": [], "bool": [], "string": [], "int": []}
    kinds = {"Real": "real", "Boolean": "bool", "String": "string", "Integer": "int"}
    for v in ET.parse(description).getroot().find("ModelVariables"):
        if v.get("name") == "internal_step":
            continue  # below 1 us it is refused (test_step_limits); at 1 us a 0.3 s step is seconds of work
        kind = next(kinds[child.tag] for child in v if child.tag in kinds)
        refs[kind].append(int(v.get("valueReference")))
    return refs


def _calls(refs: dict[str, list[int]]):
    def vrs(kind):
        return st.lists(st.sampled_from(refs[kind] + BAD_VRS if refs[kind] else BAD_VRS), max_size=4)

    values = {"real": st.sampled_from(REALS) | st.integers(-20, 20).map(lambda k: k / 4),
              "bool": st.sampled_from([0, 1, 7]), "int": st.integers(-5, 5), "string": st.sampled_from(STRINGS)}
    setters = [vrs(k).flatmap(lambda v, k=k: st.lists(values[k], min_size=len(v), max_size=len(v)).map(
        lambda x, v=v, k=k: [f"set_{k}", v, x])) for k in values]
    getters = [vrs(k).map(lambda v, k=k: [f"get_{k}", v]) for k in values]
    return st.one_of(
        *setters, *getters,
        st.tuples(st.sampled_from(TIMES), st.sampled_from(STEPS)).map(lambda a: ["step", *a]),
        st.tuples(st.sampled_from([0.0, 5.0, math.nan, -1.0]), st.sampled_from([0, 1]),
                  st.sampled_from([10.0, -5.0, math.nan])).map(lambda a: ["setup", *a]),
        st.sampled_from([["enter"], ["exit"], ["terminate"], ["reset"], ["get_state"], ["free"]]),
        st.integers(0, 5).map(lambda i: ["set_state", i]), st.integers(0, 5).map(lambda i: ["free_state", i]),
    )


def _sessions(refs):
    prefix = st.sampled_from([[], [["setup", 0.0, 0, 0.0], ["enter"], ["exit"]], [["enter"], ["exit"]]])
    body = st.lists(_calls(refs), min_size=5, max_size=40)
    return st.tuples(prefix, body, st.booleans()).map(
        lambda p: [["instantiate", "fuzz", int(p[2])], *p[0], *p[1]])


def _same(a, b) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b, strict=True))


def check_trace(program: list, lines: list[dict]) -> int:
    """Check one host's trace against the rules above; returns how many calls it checked."""
    by_session: dict[int, list[dict]] = {}
    for line in lines:
        by_session.setdefault(line["session"], []).append(line)
    checked = 0
    for number in range(len(program)):
        trace = [line for line in by_session.get(number, []) if "call" in line]
        assert by_session.get(number, [{}])[-1].get("end"), f"session {number} did not finish"
        state, saved, probe = None, [], None
        for line in trace:
            name, status, where = line["call"][0], line["status"], f"session {number}: {line['call']}"
            checked += 1
            assert status in (-1, OK, WARNING, DISCARD, ERROR), (where, line)
            if name == "instantiate":
                assert status == OK, where
                state = INSTANTIATED
            elif name == "free":
                state = None
            elif state not in ALLOWED[name]:
                assert status == ERROR, (where, state, line)
            elif name == "get_state" and status == OK:
                saved.append(state)
            elif name == "set_state" and status == OK:
                state = saved[line["call"][1] % len(saved)]
            elif name in NEXT and status == OK:
                state = NEXT[name]
            if name == "free_state" and saved:
                saved.pop(line["call"][1] % len(saved))
            if status == ERROR:
                assert line["messages"], (where, "fmi2Error without a message")
            now = line["probe"]
            if status in (DISCARD, ERROR) and probe and now and probe[0] == OK and now[0] == OK:
                assert _same(probe[1], now[1]), (where, "a refused call changed the outputs")
            probe = now
    return checked


def run_host(unzipped: str, program: list, timeout: float = 300) -> list[dict]:
    run = subprocess.run([sys.executable, str(HOST), unzipped], input=json.dumps(program), capture_output=True,
                         text=True, timeout=timeout)
    assert run.returncode == 0, (run.returncode, run.stderr[-3000:])
    return [json.loads(line) for line in run.stdout.splitlines()]


FIGURES = {"hosts": 0, "sessions": 0, "calls": 0}


def test_fuzz_fmi_call_sequences(unzipped_fmu):
    # this module also runs against the native FMU (tests/fmu/native_calls imports it): count anew
    FIGURES.update(hosts=0, sessions=0, calls=0)
    refs = _refs(Path(unzipped_fmu) / "modelDescription.xml")

    @settings(max_examples=examples(2), phases=[Phase.generate])  # a host process per example: no shrinking
    @given(st.lists(_sessions(refs), min_size=SESSIONS, max_size=SESSIONS))
    def fuzz(program):
        lines = run_host(unzipped_fmu, program)
        FIGURES["calls"] += check_trace(program, lines)
        FIGURES["hosts"] += 1
        FIGURES["sessions"] += len(program)

    fuzz()
    print(f"fuzz: {FIGURES}")
    report("FMI call sequences: " + ("native" if "native" in str(unzipped_fmu) else "pythonfmu"), **FIGURES)
    assert FIGURES["hosts"] == examples(2)
