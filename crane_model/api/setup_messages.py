"""The set-up's words: one message for each way the compiled set-up can fail.

``Simulator`` raises :func:`setup_error` from the status and the figures the set-up kernel
(``kernels.init_kernels.setup_simulation``) answered; the native FMU's C layer says the same words,
generated from this table into its ``crane_variables.h`` (fmu/native_build.py), so that the two
cannot drift apart (tests/fmu/test_native_fmu.py holds them to the same text).

A message is a template of text and ``{field}`` or ``{field:format}`` cuts:

- an ``Info`` member (``{GROWTH:.3g}``): the figure the kernel left in ``info``;
- a parameter of the signal table (``{hanging_rope_length}``): with no format its value as the
  shortest text that reads back as it (:func:`shortest`, which the C layer computes alike), with a
  format as formatted;
- what the caller knows: ``{model}`` (the model's name), ``{case}`` (the model and its load start),
  ``{load_start}``, ``{rope_parameter}`` and ``{rope_value}`` (the parameter that sets the hoist rope
  paid out at the start, and its value).

Formats are the printf conversions Python's ``format`` reads alike (``g``, ``.3g``, ``.4g``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import CraneError, InputError, StaticsError
from ..kernels.init_kernels import MAX_ITERATIONS, MAX_STEPS_PER_SECOND, MIN_INTERNAL_STEP, Info, InitStatus
from ..signals import PARAMETER_NAMES

CONTEXT_FIELDS = ("model", "case", "load_start", "rope_parameter", "rope_value")
INFO_FIELDS = tuple(Info.__members__)  # the figures a template may cut in, by name
FIELD = re.compile(r"\{(\w+)(?::([^}]*))?\}")


@dataclass(frozen=True)
class SetupMessage:
    """What a failed set-up says: the ``error`` raised (``InputError`` for a parameter the user can
    change, ``StaticsError`` for a state the statics cannot find) and its ``template``."""

    error: type[CraneError]
    template: str


STEP_FLOOR = (f"`internal_step`: too small, got {{internal_step}}; expected 0 (the simulator's choice) or at least "
              f"{MIN_INTERNAL_STEP:g} s: a smaller step needs more than {MAX_STEPS_PER_SECOND:d} RK4 steps per "
              f"simulated second (the paper takes 1 ms)")

SETUP_MESSAGES: dict[InitStatus, SetupMessage] = {
    InitStatus.BOOM_ANGLE: SetupMessage(InputError, (
        "`initial_boom_angle`: beyond the luffing end stops, got {initial_boom_angle}; expected from {PSI_MIN:g} to "
        "{PSI_MAX:g} rad (luffing_winch.minimum_boom_angle and maximum_boom_angle of the spec)")),
    InitStatus.HOOK_IN_DECK: SetupMessage(InputError, (
        "`hanging_rope_length`: the hook would hang in the supply-vessel deck, got {hanging_rope_length}; expected "
        "less than {HEAD_ABOVE_DECK:.4g} m, the height of the boom head above the deck (or load_start = deck)")),
    InitStatus.NEWTON_SINGULAR: SetupMessage(StaticsError, (
        "static initial state ({case}): singular Jacobian")),
    InitStatus.NEWTON_DIVERGED: SetupMessage(StaticsError, (
        f"static initial state ({{case}}): Newton's method did not converge in {MAX_ITERATIONS:d} iterations; "
        f"largest residual {{RESIDUAL:.3g}}")),
    InitStatus.ROPE_TOO_LONG: SetupMessage(InputError, (
        "`{rope_parameter}`: the start needs {PAID_OUT:.4g} m of hoist rope paid out, got {rope_value} (load_start = "
        "{load_start}); expected at most {ROPE_MAX:.4g} m (hoist.rope_length less hoist.minimum_wraps on the drum)")),
    InitStatus.TWO_BLOCK: SetupMessage(InputError, (
        "`hanging_rope_length`: the hook would start within the two-block clearance, got {hanging_rope_length}; "
        "expected more than hoist.two_block_clearance = {TWO_BLOCK:g} m below the boom-head sheave")),
    InitStatus.UNSTABLE: SetupMessage(StaticsError, (
        "static initial state ({model}): unstable, its linearisation grows at {GROWTH:.3g} 1/s (doubling every "
        "{DOUBLING:.3g} s); with load_mass = {load_mass:g} kg and load_start = {load_start} the structure would "
        "buckle or collapse instead of holding the load: expected a load the crane can carry")),
    InitStatus.EIGENVALUES: SetupMessage(StaticsError, (
        "static initial state ({model}): the eigenvalues of its linearisation did not converge")),
    InitStatus.STEP_TOO_LARGE: SetupMessage(InputError, (
        "`internal_step`: too large for RK4 stability of {model}, got {internal_step}; expected at most "
        "{STABLE_STEP:.4g} s (the largest stable step of the linearised model at the static state), or 0 to let "
        "the simulator choose")),
    InitStatus.STEP_TOO_SMALL: SetupMessage(InputError, STEP_FLOOR),
}


def shortest(value: float) -> str:
    """The shortest %g text of ``value`` that reads back as it (1e-09, 0.5236), a whole number below
    1e16 in full (10000, not 1e+04), as the C layer writes a value it was given."""
    for digits in range(1, 18):
        text = f"{value:.{digits}g}"
        if float(text) == value:
            break
    else:
        return f"{value:.17g}"  # nan: no text reads back as it
    exponent = int(text.partition("e")[2] or "-1")
    return f"{value:.{exponent + 1}g}" if 0 <= exponent < 16 else text


def fields(template: str) -> list[tuple[str, str]]:
    """The ``(field, format)`` cuts of a template, in order (format "" when none)."""
    return [(m.group(1), m.group(2) or "") for m in FIELD.finditer(template)]


def render(template: str, info: np.ndarray, params: dict[str, Any], context: dict[str, Any]) -> str:
    """The template's text with every cut filled (see the module's docstring)."""
    def fill(match: re.Match) -> str:
        name, form = match.group(1), match.group(2) or ""
        if name in INFO_FIELDS:
            value = float(info[Info[name]])
        elif name in PARAMETER_NAMES:
            value = params[name]
        else:
            value = context[name]
        if isinstance(value, str):
            return value
        return format(float(value), form) if form else shortest(float(value))

    return FIELD.sub(fill, template)


def setup_error(status: int, info: np.ndarray, params: dict[str, Any], model_name: str,
                has_crane: bool = True) -> CraneError:
    """The exception for a set-up that answered ``status`` (not OK) with ``info``, for the checked
    simulation ``params`` of model ``model_name``."""
    hanging = params["load_start"] == "hanging"
    rope_parameter = "hanging_rope_length" if hanging else "rope_slack"
    context = {"model": model_name, "load_start": params["load_start"], "rope_parameter": rope_parameter,
               "rope_value": params[rope_parameter],
               "case": f"{model_name}, load_start = {params['load_start']}" if has_crane else model_name}
    try:
        message = SETUP_MESSAGES[InitStatus(status)]
    except ValueError:
        return StaticsError(f"static initial state ({model_name}): the compiled set-up failed (status {status})")
    return message.error(render(message.template, info, params, context))


def check_step_count(internal_step: float) -> None:
    """Refuse an RK4 step needing more than MAX_STEPS_PER_SECOND steps per simulated second (0, the
    simulator's choice, passes: it is a fraction of the stability limit, at most 10 ms)."""
    if 0.0 < internal_step < MIN_INTERNAL_STEP:
        raise InputError(render(STEP_FLOOR, np.zeros(len(Info)), {"internal_step": internal_step}, {}))


__all__ = ["CONTEXT_FIELDS", "INFO_FIELDS", "MIN_INTERNAL_STEP", "SETUP_MESSAGES", "SetupMessage", "check_step_count",
           "fields", "render", "setup_error", "shortest"]
