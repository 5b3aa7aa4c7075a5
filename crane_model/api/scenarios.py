"""Named scenarios: parameters plus a schedule of input changes."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from .model import CraneModel
from .simulate import Simulator


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    t_end: float
    params: dict[str, Any] = field(default_factory=dict)
    schedule: tuple[tuple[float, dict[str, float]], ...] = ()


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "paper_section3",
            "Section 3: lift of the 10 t load from a motionless supply vessel while the base heaves by eq. (33); "
            "rope slack by 0.75 m; torque-driven hoist toward 0.7 m/s; reeving 2",
            40.0,
            dict(load_start="deck", rope_slack=0.75, hoist_drive="torque", base_motion="paper_eq33",
                 load_mass=10000.0, initial_boom_angle=math.radians(30.0)),
            ((0.0, {"hoist_speed_cmd": 0.7}),),
        ),
        Scenario(
            "paper_section4",
            "Section 4: boom horizontal, 10 t load hanging on the braked hoist, base heave by eq. (38)",
            40.0,
            dict(load_start="hanging", hanging_rope_length=20.0, hoist_drive="torque", base_motion="paper_eq38",
                 load_mass=10000.0, initial_boom_angle=0.0),
        ),
        Scenario(
            "hanging_still",
            "Load hanging 30 m below the boom head, no base motion, drives at rest",
            10.0,
            dict(load_start="hanging", base_motion="none", hoist_drive="kinematic"),
        ),
    )
}


def run_scenario(model: CraneModel, name: str, t_end: float | None = None, *, output_step: float = 0.01,
                 progress: Callable[[float], None] | None = None, record_state: bool = False,
                 **params: Any) -> dict[str, np.ndarray]:
    """Run a named scenario; ``params`` override the scenario's parameters (``record_state``:
    see :meth:`Simulator.run`)."""
    sim = scenario_simulator(model, name, **params)
    scenario = SCENARIOS[name]
    return sim.run(scenario.t_end if t_end is None else t_end, output_step=output_step,
                   schedule=list(scenario.schedule), progress=progress, record_state=record_state)


def scenario_simulator(model: CraneModel, name: str, **params: Any) -> Simulator:
    """A simulator at the static initial state of a named scenario (``params`` override the
    scenario's); its schedule is ``SCENARIOS[name].schedule``."""
    if name not in SCENARIOS:
        raise InputError(f"`scenario`: unknown scenario, got {name!r}; expected one of: {', '.join(SCENARIOS)}")
    return Simulator(model, **{**SCENARIOS[name].params, **params})
