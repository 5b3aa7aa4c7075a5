"""The suite's marker table (tests/suite_markers.py) covers every test file, names only what exists, and
pyproject.toml declares every marker it uses: no new file is fast, or unbounded, by accident."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import suite_markers as S

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def _test_files() -> set[str]:
    return {p.relative_to(TESTS).as_posix() for p in TESTS.rglob("test_*.py")}


def test_every_test_file_is_in_the_table_and_every_entry_is_a_test_file():
    files = _test_files()
    assert sorted(files - set(S.FILES)) == [], "add these files to tests/suite_markers.py FILES"
    assert sorted(set(S.FILES) - files) == [], "these FILES entries name no test file"


def test_every_named_test_and_bound_exists():
    for key in [*S.TESTS, *S.TIMEOUTS, *S.THREAD_TIMEOUT, *S.FIRST]:
        file, _, name = key.partition("::")
        assert file in S.FILES, key
        if name:
            tree = ast.parse((TESTS / file).read_text())
            assert name in {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}, key
    assert all(300 < seconds <= 3600 for seconds in S.TIMEOUTS.values()), "pyproject's 300 s is the default"
    assert not any(S.FMU in S.FILES[file] for file in S.FIRST), "a file that waits for an FMU goes last"


def test_the_markers_used_are_the_ones_pyproject_declares():
    declared = {m.split(":")[0] for m in
                tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["markers"]}
    used = {m for markers in [*S.FILES.values(), *S.TESTS.values()] for m in markers}
    assert used <= declared == {S.FMU, S.ROS, S.SLOW}


def test_a_file_of_the_adapters_carries_its_adapters_marker():
    for file, markers in S.FILES.items():
        if file.startswith("fmu/"):
            assert S.FMU in markers, file
        source = (TESTS / file).read_text()
        if file.startswith("ros2_node/") and ("rclpy" in source or "crane-sim node" in source
                                             or "run_node_with_client" in source):
            assert S.ROS in markers, file
