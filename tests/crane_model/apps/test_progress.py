"""The progress bars (crane_model/apps/progress.py): a line per update off a terminal, a line redrawn in place
on one, and figures that say where the work is."""

from __future__ import annotations

import io

from crane_model.apps.progress import Progress, WorkProgress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_work_progress_writes_lines_off_a_terminal():
    stream = io.StringIO()
    bar = WorkProgress(stream)
    bar(0.0, 0, 4)
    bar(1.0, 4, 4)
    bar.finish()
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("[" + "." * 30 + "]")
    assert "4/4 runs" in lines[-1] and "100%" in lines[-1]


def test_run_progress_redraws_one_line_on_a_terminal_and_ends_it():
    stream = _Terminal()
    bar = Progress(10.0, stream)
    bar(5.0)
    bar(10.0)  # the final state is drawn whatever the interval
    bar.finish()
    text = stream.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n")
    assert "10.00 / 10.00 s simulated" in text and "100%" in text
    half = text.split("\r")[1]
    assert half.startswith("[" + "#" * 15 + "." * 15 + "]") and " 50%" in half
