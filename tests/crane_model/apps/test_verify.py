"""`crane-sim verify`: the report, its exit status, and the committed docs/verification/report.md being
the report of the checks as they are now.  The checks' results are the ones the physics tests computed
(``crane_model.apps.verification.result`` computes each once per process), so this file adds little time."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from crane_model.apps import cli
from crane_model.apps.verification import BY_NAME, CHECKS, CheckResult, Figure, Series, run_checks
from crane_model.apps.verification.report import PLOT_EXTRA_NOTE, expected_rows, summary_rows, write_report

ROOT = Path(__file__).resolve().parents[3]
COMMITTED = ROOT / "docs" / "verification" / "report.md"


def test_every_check_passes_and_the_committed_report_is_up_to_date():
    """docs/verification/report.md lists every check with its reference, tolerance and verdict as they
    are now (regenerate it with `crane-sim verify --out docs/verification`); the measured figures and the
    timing lines are not compared (they vary in the last digits from one machine to another)."""
    results = run_checks()
    assert [r.name for r in results] == [c.__name__ for c in CHECKS]
    failed = [r.failure() for r in results if not r.passed]
    assert not failed, "\n".join(failed)
    text = COMMITTED.read_text(encoding="utf-8")
    assert summary_rows(text) == expected_rows(results), "regenerate: crane-sim verify --out docs/verification"
    for image in re.findall(r"!\[[^]]*\]\(([^)]+)\)", text):
        assert (COMMITTED.parent / image).is_file(), image
    assert len(re.findall(r"!\[", text)) == sum(len(r.figures) for r in results)


def test_verify_writes_the_report_and_exits_0(tmp_path, capsys):
    names = ["beam_tip_rotation", "rk4_order"]
    argv = ["verify", "--out", str(tmp_path), "--no-progress", *(f"--check={n}" for n in names)]
    assert cli.main(argv) == 0
    text = (tmp_path / "report.md").read_text()
    assert [row[0] for row in summary_rows(text)] == names
    assert (tmp_path / "rk4_order_order.png").is_file()  # the plot extra is installed for the tests
    assert "![RK4" in text and "## RK4 order of convergence (rk4_order)" in text
    assert "2/2 checks passed" in capsys.readouterr().out


def _failing() -> CheckResult:
    return CheckResult(title="A check that fails", checked="nothing", reference="1", tolerance="0",
                       measured="2", passed=False)


def _raising() -> CheckResult:
    raise ZeroDivisionError("a broken check")


def test_a_failing_check_is_named_and_exits_1(tmp_path, capsys, monkeypatch):
    for check in (_failing, _raising):
        monkeypatch.setitem(BY_NAME, check.__name__, check)
    argv = ["verify", "--out", str(tmp_path), "--check", "_failing", "--check", "_raising", "--check",
            "beam_tip_rotation"]
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "verify: _failing failed: measured 2; tolerance 0" in err
    assert "verify: _raising failed: measured raised ZeroDivisionError: a broken check" in err
    text = (tmp_path / "report.md").read_text()
    assert "**Failed:** `_failing`, `_raising`." in text and "ZeroDivisionError" in text
    assert [row[3] for row in summary_rows(text)] == ["FAIL", "FAIL", "pass"]


def test_an_unknown_check_is_refused_naming_the_known_ones(tmp_path, capsys):
    assert cli.main(["verify", "--out", str(tmp_path), "--check", "no_such_check"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: `check`: unknown or none, got ['no_such_check']; expected some of: ")
    assert "momentum_balance" in err and not list(tmp_path.iterdir())


def test_an_output_directory_that_cannot_be_made_is_refused_before_any_check_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(BY_NAME, "_raising", _raising)
    (tmp_path / "file.txt").write_text("a file where a directory is expected\n")
    assert cli.main(["verify", "--out", str(tmp_path / "file.txt"), "--check", "_raising"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("crane-sim: error: cannot write the report into ") and "_raising" not in captured.err


def test_without_matplotlib_the_report_says_the_plots_were_left_out(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib fails as a missing module
    figure = Figure("line", "a line", "x", "y", (Series("s", [1.0, 2.0], [1.0, 2.0]),))
    result = CheckResult(title="T", checked="c", reference="r", tolerance="t", measured="m", passed=True,
                         figures=(figure,), name="with_a_figure")
    paths, drawn = write_report([result], tmp_path, wall=0.0)
    assert not drawn and paths == [tmp_path / "report.md"] and not list(tmp_path.glob("*.png"))
    assert PLOT_EXTRA_NOTE in paths[0].read_text()


@pytest.mark.parametrize("cells", [("a | b", "c"), ("x", "|y| < 1")])
def test_summary_rows_read_back_cells_with_bars(tmp_path, cells):
    result = CheckResult(title="T", checked="c", reference=cells[0], tolerance=cells[1], measured="|m|",
                         passed=True, name="bars")
    path = write_report([result], tmp_path, wall=0.0)[0][0]
    assert summary_rows(path.read_text()) == expected_rows([result])
