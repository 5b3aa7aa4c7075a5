"""How many generated cases a fuzz test runs: ``examples(n)`` is n, or with ``CRANE_FUZZ=long`` the
long count (``long``, default 10 n). Issue 23's long campaign asks for at least 10,000 inputs per
surface: a surface's test passes ``long=10_000`` (or more) and keeps ``n`` small for ``make test``.

``report(surface, **figures)`` prints one ``FUZZ {...}`` line with a test's own counts (hosts,
sessions, calls, flips, ...) where Hypothesis's example count is not the whole story;
``tests/fuzz_campaign.py`` collects these lines and Hypothesis's statistics into its table."""

from __future__ import annotations

import json
import os
import sys

LONG = os.environ.get("CRANE_FUZZ", "") == "long"


def examples(n: int, long: int | None = None) -> int:
    if not LONG:
        return n
    return long if long is not None else 10 * n


def report(surface: str, **figures: int | float | str) -> None:
    """One line ``FUZZ {"surface": ..., **figures}`` on stderr (pytest shows it for a failed test) and,
    when ``CRANE_FUZZ_REPORT`` names a file (tests/fuzz_campaign.py sets it), appended to that file."""
    line = "FUZZ " + json.dumps({"surface": surface, **figures})
    print(line, file=sys.stderr, flush=True)
    target = os.environ.get("CRANE_FUZZ_REPORT")
    if target:
        with open(target, "a", encoding="utf-8") as f:
            f.write(line + "\n")
