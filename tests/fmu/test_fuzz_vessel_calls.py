"""Random FMI call sequences against the vessel FMU (issue 23: the vessel FMU's call sequences), by
the crane FMU's fuzz (``test_fuzz_calls.py``): the same bare host process, sessions, values and
checks (documented statuses only, the state machine's refusals, a message with every fmi2Error, a
refused or discarded call leaves the outputs as they were).

Step sizes: the crane's list without 1e20, which hangs the vessel FMU's doStep until the step limit
of issue 23's defect 3 (the "stop" part) is in; 100 s stands in for a long step."""

from __future__ import annotations

from pathlib import Path

import test_fuzz_calls as crane_fuzz
from fmpy import extract
from fuzz_budget import examples, report
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

VESSEL_STEPS = [s for s in crane_fuzz.STEPS if s != 1e20] + [100.0]


def test_fuzz_vessel_fmi_call_sequences(vessel_fmu, tmp_path_factory, monkeypatch):
    unzipped = extract(str(vessel_fmu), unzipdir=str(tmp_path_factory.mktemp("vessel_fuzz")))
    monkeypatch.setattr(crane_fuzz, "STEPS", VESSEL_STEPS)  # read when the strategy below is made
    refs = crane_fuzz._refs(Path(unzipped) / "modelDescription.xml")
    figures = {"hosts": 0, "sessions": 0, "calls": 0}
    sessions = 20

    @settings(max_examples=examples(2, long=500), phases=[Phase.generate], deadline=None)
    @given(st.lists(crane_fuzz._sessions(refs), min_size=sessions, max_size=sessions))
    def fuzz(program):
        lines = crane_fuzz.run_host(unzipped, program)
        figures["calls"] += crane_fuzz.check_trace(program, lines)
        figures["hosts"] += 1
        figures["sessions"] += len(program)

    fuzz()
    print(f"vessel fuzz: {figures}")
    report("vessel FMU call sequences", **figures)
    assert figures["hosts"] == examples(2, long=500)  # long: 500 hosts x 20 sessions = 10,000 sessions
