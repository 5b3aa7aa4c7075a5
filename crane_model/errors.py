"""Error types of the crane core.

Every message follows "`<key path>`: <what is wrong>, got <value>; expected <range>".
"""

from __future__ import annotations

from typing import Any


class CraneError(Exception):
    """Base of every error the crane core raises on purpose."""


class SpecError(CraneError, ValueError):
    """A crane spec (or a parameter set) has one or more bad values.

    ``problems`` lists every problem found, each a complete message naming the
    key path, the value and the allowed range; the exception text joins them.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        count = len(self.problems)
        head = f"{count} problem{'s' if count != 1 else ''} in the crane spec:"
        super().__init__("\n  ".join([head, *self.problems]))


class InputError(CraneError, ValueError):
    """An input or parameter value was rejected before the state was touched."""


class StaticsError(CraneError):
    """Newton's method found no static initial state."""


class StepError(CraneError):
    """Integration stopped: the state became non-finite or blew up.

    ``t`` is the time of the last good state, ``last_state`` that state, and
    ``history`` (when the run recorded one) the outputs computed so far.
    """

    def __init__(self, t: float, reason: str, last_state: Any = None, history: Any = None):
        self.t = t
        self.reason = reason
        self.last_state = last_state
        self.history = history
        super().__init__(f"integration stopped at t = {t:.6g} s: {reason}")


def problem(key: str, what: str, value: Any, expected: str) -> str:
    """Format one problem in the project's standard form."""
    return f"`{key}`: {what}, got {value!r}; expected {expected}"
