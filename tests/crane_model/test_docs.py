"""The documents a user is pointed to exist in the repository and agree with the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from crane_model.report import signal_table_markdown, spec_keys_markdown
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
            "print(sorted(m for m in sys.modules if m.startswith(('crane_model.paper', 'matplotlib', 'fmu', "
            "'ros2_node', 'rclpy', 'pythonfmu', 'mcap', 'crane_model.verification'))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr
