"""The physics checks behind ``crane-sim verify``: every independent reference the tests compare the
model with (beam theory, spring-mass, pendulum, energy balance, momentum balance, a second
formulation, Table 1, the RK4 order, the brake's and the deck's Coulomb laws), as functions that
return a :class:`CheckResult`.

The tests assert the same results (``result(name)``), so the report and the tests cannot disagree.

Adding a check: write a function without arguments returning a :class:`CheckResult` (in the module
of its topic, or a new one), and add it to :data:`CHECKS` below: one line.  Its name in the report
and for ``crane-sim verify --check`` is the function's name.

Nothing here imports matplotlib; :func:`crane_model.apps.verification.report.write_report` draws the
figures when the `plot` extra is installed.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable

from ...errors import InputError
from . import beam, drives, energy, formulations, modes, ropes, table1
from .core import Check, CheckResult, Figure, Series, run_check

# The checks in the report's order: structure, ropes and load, the drum's brake and the deck's friction,
# modes, energy and the integrator, the equations and the base wrench, the equivalent pedestal.
CHECKS: tuple[Check, ...] = (
    beam.beam_frequencies,
    beam.beam_tip_deflection,
    beam.beam_tip_rotation,
    ropes.hoist_spring_mass,
    ropes.hoist_two_dof,
    ropes.pendulum_period,
    ropes.slack_rope,
    ropes.lift_off_at_weight,
    drives.brake_stick_and_slip,
    drives.deck_coulomb_friction,
    drives.drum_motor_reaction,
    modes.sway_modes_are_the_pendulum,
    modes.structural_mode_free_vibration,
    energy.energy_conserved_without_damping,
    energy.energy_never_increases_with_damping,
    energy.equivalent_pedestal_energy,
    energy.rk4_order,
    formulations.fast_equals_reference,
    formulations.static_base_wrench,
    formulations.momentum_balance,
    table1.table1_reproduced,
)
BY_NAME: dict[str, Check] = {check.__name__: check for check in CHECKS}

__all__ = ["BY_NAME", "CHECKS", "CheckResult", "Figure", "Series", "check_names", "result", "run_checks"]


def check_names(names: Iterable[str] | None) -> list[str]:
    """The names asked for (default: every check), each known; an unknown one is an InputError."""
    if names is None:
        return list(BY_NAME)
    names = list(dict.fromkeys(names))
    unknown = [n for n in names if n not in BY_NAME]
    if unknown or not names:
        raise InputError(f"`check`: unknown or none, got {unknown or names!r}; expected some of: {', '.join(BY_NAME)}")
    return names


@functools.cache
def result(name: str) -> CheckResult:
    """The result of the check ``name``, computed once per process (the tests and ``verify`` share it:
    the checks are deterministic)."""
    return run_check(BY_NAME[check_names([name])[0]])


def run_checks(names: Iterable[str] | None = None,
               progress: Callable[[int, int, CheckResult], None] | None = None) -> list[CheckResult]:
    """Run the checks ``names`` (default: all, in :data:`CHECKS`'s order); ``progress(done, total, result)``
    after each."""
    chosen = check_names(names)
    results = []
    for i, name in enumerate(chosen, start=1):
        results.append(result(name))
        if progress is not None:
            progress(i, len(chosen), results[-1])
    return results
