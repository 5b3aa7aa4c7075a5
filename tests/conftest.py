"""Fuzzing budget for the whole suite (Hypothesis).

``make test`` runs a few thousand generated cases in about a minute, the same ones every run
(derandomized, so CI is reproducible); ``CRANE_FUZZ=long make test`` runs ten times as many,
freshly random each time. Tests size themselves with ``fuzz_budget.examples(n)``.
"""

from __future__ import annotations

from fuzz_budget import LONG
from hypothesis import HealthCheck, settings

settings.register_profile("crane", deadline=None, derandomize=not LONG, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.load_profile("crane")
