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
    """One line on the real stderr (not captured by pytest): ``FUZZ {"surface": ..., **figures}``."""
    print("FUZZ " + json.dumps({"surface": surface, **figures}), file=sys.__stderr__, flush=True)
