"""The documents a user is pointed to exist in the repository and agree with the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from crane_model.apps.report import signal_table_markdown, spec_keys_markdown
from crane_model.signals import INPUTS, OUTPUTS, PARAMETERS

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
USER_DOCUMENTS = ["README.md", "docs/interfaces.md", "docs/spec-format.md", "docs/reference-crane.md"]


def test_spec_format_lists_every_key_as_the_rules_table_does():
    assert spec_keys_markdown() in (DOCS / "spec-format.md").read_text()


def test_interfaces_tables_are_the_signal_table():
    text = (DOCS / "interfaces.md").read_text()
    assert signal_table_markdown(INPUTS, details=True) in text
    assert signal_table_markdown(OUTPUTS) in text
    assert signal_table_markdown(PARAMETERS, details=True) in text


@pytest.mark.parametrize("document", USER_DOCUMENTS)
def test_every_relative_link_resolves(document):
    path = ROOT / document
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text())
    local = [link for link in links if "://" not in link]
    assert local or document == "docs/reference-crane.md"
    for link in local:
        assert (path.parent / link).exists(), f"{document} links to {link}, which does not exist"


def test_nothing_cites_documents_outside_the_repository():
    """shared/ is the maintainers' folder beside the checkout; a user has only the repository."""
    files = [ROOT / d for d in USER_DOCUMENTS]
    for package in ("crane_model", "fmu", "ros2_node"):
        files += [p for p in (ROOT / package).rglob("*") if p.suffix in (".py", ".toml", ".md")]
    cited = [str(p.relative_to(ROOT)) for p in files if "shared/" in p.read_text(encoding="utf-8")]
    assert cited == []


def test_readme_points_to_the_documents():
    text = (ROOT / "README.md").read_text()
    for doc in ("docs/interfaces.md", "docs/spec-format.md", "docs/reference-crane.md"):
        assert f"]({doc})" in text, doc


def test_import_crane_model_loads_no_application_or_adapter():
    """The core alone: no paper package, no plotting, no FMI or ROS (issue 12, layering). numba itself
    loads scipy when scipy is installed, so scipy is not in the list."""
    import subprocess
    import sys

    code = ("import sys, crane_model\n"
            "print(sorted(m for m in sys.modules if m.startswith(('crane_model.apps.paper', 'matplotlib', 'fmu', "
            "'ros2_node', 'rclpy', 'pythonfmu', 'mcap', 'crane_model.apps.verification'))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr


def test_sweep_md_states_the_input_limits_the_code_applies(tmp_path):
    """docs/sweep.md's "Input limits" (issue 23, defects 1, 7 and 8) takes every number from the code: a
    changed limit fails here until the page says it."""
    import argparse

    from crane_model.api import files
    from crane_model.api.spec import MAX_SPEC_BYTES
    from crane_model.apps import cli
    from crane_model.apps.sweep import run as sweep
    from crane_model.apps.sweep import sweep_file
    from crane_model.errors import InputError
    from crane_model.sea import vessel

    section = (DOCS / "sweep.md").read_text().split("\n## Input limits\n", 1)[1].split("\n## ", 1)[0]
    for row, limit in (("sweep file", sweep_file.MAX_SWEEP_BYTES), ("crane spec (`spec`)", MAX_SPEC_BYTES),
                       ("RAO file (`raos`)", vessel.MAX_RAO_BYTES)):
        assert limit % 2**20 == 0 and f"| {row} | {limit} bytes ({limit // 2**20} MiB) |" in section, row
    assert f"within {sweep.SCHEDULER_TIMEOUT:g} s (`crane_model.apps.sweep.run.SCHEDULER_TIMEOUT`)" in section
    assert f"an exclusive lock on `DIR/{sweep.LOCK_FILE}`" in section
    assert "| `--workers N` | an integer 0..4096 " in section
    assert cli._workers("0") == 0 and cli._workers("4096") == 4096
    for bad in ("-1", "4097"):
        with pytest.raises(argparse.ArgumentTypeError):
            cli._workers(bad)
    assert "integer in [1, 100000]" in (DOCS / "sweep.md").read_text()
    from crane_model.api.compile import MAX_SEA_COMPONENTS

    assert f"is at most {sweep_file.MAX_CASES} (`crane_model.apps.sweep.sweep_file.MAX_CASES`" in section
    assert f"`n_components` is at most {MAX_SEA_COMPONENTS} (`crane_model.api.compile.MAX_SEA_COMPONENTS`" in section
    assert f"| `n_components` | - | no (64) | integer in [1, {MAX_SEA_COMPONENTS}] |" in (DOCS / "sweep.md").read_text()
    # nesting: the parser's own depth, a few hundred levels (the page's figures), 3000 refused by name
    assert "about 490 nested arrays or 330 nested inline tables" in section
    shallow, deep = tmp_path / "shallow.toml", tmp_path / "deep.toml"
    shallow.write_text("a = " + "[" * 200 + "]" * 200 + "\nb = " + "{c = " * 150 + "1" + "}" * 150)
    deep.write_text("a = " + "[" * 3000 + "]" * 3000)
    parsed = files.read_toml(shallow, what="sweep file", limit=sweep_file.MAX_SWEEP_BYTES)
    assert set(parsed) == {"a", "b"}
    with pytest.raises(InputError, match="nested too deep"):
        files.read_toml(deep, what="sweep file", limit=sweep_file.MAX_SWEEP_BYTES)
    with pytest.raises(InputError, match="not a regular file"):  # regular files only, as the page says
        files.read_bytes("/dev/zero", what="sweep file", limit=sweep_file.MAX_SWEEP_BYTES)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"a = 1\n\x00")
    with pytest.raises(InputError, match="NUL byte at offset 6"):
        files.read_toml(binary, what="sweep file", limit=sweep_file.MAX_SWEEP_BYTES)
