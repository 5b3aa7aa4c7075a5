"""How many generated cases a fuzz test runs: ``examples(n)`` is n, or 10 n with ``CRANE_FUZZ=long``."""

from __future__ import annotations

import os

LONG = os.environ.get("CRANE_FUZZ", "") == "long"


def examples(n: int) -> int:
    return 10 * n if LONG else n
