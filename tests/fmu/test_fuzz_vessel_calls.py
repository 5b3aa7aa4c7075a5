"""Random FMI call sequences against the vessel FMU (issue 23: the vessel FMU's call sequences), by
the crane FMU's fuzz (``test_fuzz_calls.py``): the same bare host process, sessions, values and
checks (documented statuses only, the state machine's refusals, a message with every fmi2Error, a
refused or discarded call leaves the outputs as they were).

Step sizes: the crane's whole list, 1e20 s included (issue 23, defect 3: it used to hang the vessel
FMU's doStep; the vessel FMU now discards a step of more than ``vessel.MAX_SUBSTEPS`` RK4 steps at
once, which ``check_trace`` takes as a documented status), and 100 s, a long step that is still
taken (10,000 steps of 10 ms).  Every host also runs one fixed session that steps 1e20 s from an
initialized vessel, so each run of the test makes the call at least once in the state where it
integrates: it must come back fmi2Discard, and the step after it is still taken."""

from __future__ import annotations

from pathlib import Path

import test_fuzz_calls as crane_fuzz
from fmpy import extract
from fuzz_budget import examples, report
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

VESSEL_STEPS = [*crane_fuzz.STEPS, 100.0]
DISCARD = 2
# a session that reaches fmi2DoStep(now, 1e20) in the step-complete state, whatever Hypothesis draws
HUGE_STEP = [["instantiate", "huge", 0], ["setup", 0.0, 0, 0.0], ["enter"], ["exit"], ["step", "now", 1e20],
             ["step", "now", 0.01]]


def test_fuzz_vessel_fmi_call_sequences(vessel_fmu, tmp_path_factory, monkeypatch):
    unzipped = extract(str(vessel_fmu), unzipdir=str(tmp_path_factory.mktemp("vessel_fuzz")))
    monkeypatch.setattr(crane_fuzz, "STEPS", VESSEL_STEPS)  # read when the strategy below is made
    refs = crane_fuzz._refs(Path(unzipped) / "modelDescription.xml")
    figures = {"hosts": 0, "sessions": 0, "calls": 0, "steps_1e20": 0}
    sessions = 20

    @settings(max_examples=examples(2, long=500), phases=[Phase.generate], deadline=None)
    @given(st.lists(crane_fuzz._sessions(refs), min_size=sessions, max_size=sessions))
    def fuzz(program):
        program = [*program, HUGE_STEP]
        lines = crane_fuzz.run_host(unzipped, program)
        figures["calls"] += crane_fuzz.check_trace(program, lines)
        last = [line["status"] for line in lines if line.get("session") == len(program) - 1 and "call" in line]
        assert last[-2:] == [DISCARD, 0], last  # 1e20 s discarded, then 0.01 s taken
        figures["hosts"] += 1
        figures["sessions"] += len(program)
        figures["steps_1e20"] += sum(c[0] == "step" and c[2] == 1e20 for session in program for c in session)

    fuzz()
    print(f"vessel fuzz: {figures}")
    report("vessel FMU call sequences", **figures)
    assert figures["hosts"] == examples(2, long=500)  # long: 500 hosts x 21 sessions = 10,500 sessions
