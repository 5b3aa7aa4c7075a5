"""The one table of inputs, outputs and parameters.

The FMU, the ROS node, the CLI and the CSV/MCAP writers all take their names,
units, ranges and descriptions from here (docs/interfaces.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

BASE_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
# the one default model of the FMU, the node, `crane-sim run` and compile_model: one sde per component
# resolves the load motion and eta (the paper's conclusion, docs/paper); finer cases resolve frequencies
DEFAULT_DISCRETIZATION = "K1W1J1"


@dataclass(frozen=True)
class Signal:
    """One named input, output or parameter.

    ``kind`` is ``"real"``, ``"bool"`` or ``"string"``; ``minimum``/``maximum``
    bound real values (inclusive); ``choices`` lists allowed strings and
    ``allowed`` describes a free-form string's values (``expected()`` prints it).
    ``depends_on`` (outputs only) names the inputs the output depends on
    directly: a new value changes it at once, before the state moves
    (``Simulator.set_inputs`` then ``Simulator.outputs``); the FMU declares
    these as its outputs' dependencies.
    """

    name: str
    unit: str
    description: str
    kind: str = "real"
    default: Any = 0.0
    minimum: float = -math.inf
    maximum: float = math.inf
    choices: tuple[str, ...] = ()
    depends_on: tuple[str, ...] = ()
    allowed: str = ""

    def expected(self) -> str:
        if self.allowed:
            return self.allowed
        if self.kind == "string":
            return "one of: " + ", ".join(self.choices) if self.choices else "a string"
        if self.kind == "bool":
            return "true or false"
        return f"a finite number from {self.minimum:g} to {self.maximum:g}"


def _base_inputs() -> list[Signal]:
    out = []
    for dof in BASE_DOFS:
        linear = dof in ("x", "y", "z")
        unit = "m" if linear else "rad"
        limit = 50.0 if linear else 0.5
        out += [
            Signal(f"base_{dof}", unit, f"base {dof} (base_motion = input)", minimum=-limit, maximum=limit),
            Signal(f"base_{dof}_dot", f"{unit}/s", f"base {dof} rate (base_motion = input)", minimum=-20.0, maximum=20.0),
            Signal(f"base_{dof}_ddot", f"{unit}/s2", f"base {dof} acceleration (base_motion = input)", minimum=-50.0, maximum=50.0),
        ]
    return out


INPUTS: tuple[Signal, ...] = (
    Signal("slew_speed_cmd", "rad/s", "slewing speed demand, positive counter-clockwise seen from above", minimum=-1.0, maximum=1.0),
    Signal("luff_speed_cmd", "m/s", "luffing winch haul-in speed demand, positive raises the boom", minimum=-2.0, maximum=2.0),
    Signal("hoist_speed_cmd", "m/s", "hook speed demand, positive up", minimum=-5.0, maximum=5.0),
    *_base_inputs(),
)

# Direct dependencies of the outputs on the inputs (stepping.outputs_into): the slew command sets the
# slewing acceleration (eq. 31), which enters the accelerations of everything above the slew bearing and
# so the base wrench.  The hoist and luffing commands act only on the accelerations of the drum and the
# winch, which no output shows, and the load's acceleration follows from the rope force alone.  The base
# inputs are taken up when the next step starts (Simulator._load_base_inputs), so they change no output
# before a step.  tests/crane_model/test_signals.py checks every input against every output.
# the base wrench carries the elements' inertia at once: the slew drive's acceleration, and the hoist drum's
# (its inertia torque -J (theta'' + ...) e on the king frame; a kinematic drum's theta'' and a motor's
# torque follow the hook demand within the step, dynamics.drum_spin)
_BASE_WRENCH_INPUTS = ("slew_speed_cmd", "hoist_speed_cmd")

OUTPUTS: tuple[Signal, ...] = (
    Signal("hoist_rope_force", "N", "force of the hoist rope system on the hook (all falls), S_L of eq. (34); 0 when slack"),
    Signal("dynamic_coefficient", "1", "eta = S_L / (m_L g), eq. (34)"),
    Signal("load_x", "m", "load position x"),
    Signal("load_y", "m", "load position y"),
    Signal("load_z", "m", "load position z"),
    Signal("load_vx", "m/s", "load velocity x"),
    Signal("load_vy", "m/s", "load velocity y"),
    Signal("load_vz", "m/s", "load velocity z"),
    Signal("load_az", "m/s2", "vertical load acceleration (the paper's z double dot)"),
    Signal("load_on_deck", "1", "the load touches the supply-vessel deck", kind="bool", default=False),
    Signal("luff_rope_force", "N", "luffing rope force"),
    Signal("slew_angle", "rad", "slew angle"),
    Signal("boom_angle", "rad", "angle of the boom above the horizontal plane of {0}: of its root element "
                                "rfe(4,0)'s axis, so the base's roll and pitch and the pedestal's and frame's "
                                "deflections count"),
    Signal("hoist_drum_angle", "rad", "hoist drum angle, positive hauling in"),
    Signal("hoist_drum_speed", "rad/s", "hoist drum speed"),
    Signal("hoist_rope_length", "m", "unstretched hoist rope length between drum and hook"),
    Signal("boom_head_x", "m", "boom head sheave position x"),
    Signal("boom_head_y", "m", "boom head sheave position y"),
    Signal("boom_head_z", "m", "boom head sheave position z"),
    Signal("pedestal_top_tilt", "rad", "inclination of the pedestal's upper plane"),
    Signal("base_force_x", "N", "force the crane exerts on its base at the pedestal foot, x", depends_on=_BASE_WRENCH_INPUTS),
    Signal("base_force_y", "N", "force the crane exerts on its base at the pedestal foot, y", depends_on=_BASE_WRENCH_INPUTS),
    Signal("base_force_z", "N", "force the crane exerts on its base at the pedestal foot, z", depends_on=_BASE_WRENCH_INPUTS),
    Signal("base_torque_x", "N.m", "moment the crane exerts on its base about the pedestal foot, x",
           depends_on=_BASE_WRENCH_INPUTS),
    Signal("base_torque_y", "N.m", "moment the crane exerts on its base about the pedestal foot, y",
           depends_on=_BASE_WRENCH_INPUTS),
    Signal("base_torque_z", "N.m", "moment the crane exerts on its base about the pedestal foot, z",
           depends_on=_BASE_WRENCH_INPUTS),
    Signal("energy_total", "J", "kinetic + potential (gravity, sdes, ropes, deck) energy of the crane and load"),
    Signal("base_heave", "m", "vertical position of the crane base (the pedestal foot), as a motion reference unit measures it"),
    Signal("base_heave_rate", "m/s", "vertical velocity of the crane base (the pedestal foot)"),
    Signal("luff_limit", "1", "luffing end stop reached: -1 the lower, +1 the upper (the winch stops that way), 0 none"),
    Signal("hoist_limit", "1", "hoist limit reached: -1 the lower (last wraps on the drum), +1 the upper (two-block clearance), 0 none"),
    # added after the others (issue 14), so the FMU's value references and the CSV columns before them stay
    Signal("boom_luff_angle", "rad", "luffing coordinate psi: the boom's angle relative to the king frame (eq. 23)"),
    *(Signal(f"base_force_local_{a}", "N", f"base_force_* in the base's own axes {{A}} (moving with it), {a}",
             depends_on=_BASE_WRENCH_INPUTS) for a in "xyz"),
    # about the base's own z the drum's torque has no part: its axis lies in the king frame's x-y plane,
    # square to the pedestal, whose torsion (a flexible one's sde) carries the rest
    *(Signal(f"base_torque_local_{a}", "N.m", f"base_torque_* in the base's own axes {{A}} (moving with it), {a}",
             depends_on=_BASE_WRENCH_INPUTS if a != "z" else _BASE_WRENCH_INPUTS[:1]) for a in "xyz"),
)

PARAMETERS: tuple[Signal, ...] = (
    Signal("discretization", "", "the paper's KxWyJz: sdes in pedestal, frame, boom; 0 = rigid", kind="string", default=DEFAULT_DISCRETIZATION, allowed="KxWyJz, x, y and z whole numbers from 0 to 40"),
    Signal("pedestal_model", "", "rfem, or equivalent (section 4, variable-length elements)", kind="string", default="rfem", choices=("rfem", "equivalent")),
    Signal("spec_file", "", "a crane spec TOML; empty = the built-in reference crane", kind="string", default="", allowed="a readable crane spec TOML file, or empty"),
    Signal("load_mass", "kg", "load and hook block", default=10000.0, minimum=1.0, maximum=1.0e6),
    Signal("initial_slew_angle", "rad", "slew angle at the start", default=0.0, minimum=-2 * math.pi, maximum=2 * math.pi),
    Signal("initial_boom_angle", "rad", "luffing angle psi (boom_luff_angle) at the start", default=0.5236, minimum=-0.2, maximum=1.45),
    Signal("load_start", "", "deck (resting on the deck, rope slack by rope_slack) or hanging", kind="string", default="deck", choices=("deck", "hanging")),
    Signal("rope_slack", "m", "initial slack of the hoist rope for load_start = deck", default=0.75, minimum=0.0, maximum=20.0),
    Signal("hanging_rope_length", "m", "distance boom head to hook for load_start = hanging", default=30.0, minimum=1.0, maximum=200.0),
    Signal("base_motion", "", "none, paper_eq33, paper_eq38, harmonic (from the spec) or input", kind="string", default="paper_eq33", choices=("none", "paper_eq33", "paper_eq38", "harmonic", "input")),
    Signal("hoist_drive", "", "kinematic or torque", kind="string", default="torque", choices=("kinematic", "torque")),
    Signal("internal_step", "s", "RK4 step; 0 = chosen from the stability limit", default=0.001, minimum=0.0, maximum=0.1),
)

# what a drive reaching a limit means, by (limit output, its value): the FMU, the node and the CLI say it
LIMIT_MESSAGES: dict[tuple[str, float], str] = {
    ("luff_limit", -1.0): "the boom reached its lower luffing end stop: the winch stops lowering it",
    ("luff_limit", 1.0): "the boom reached its upper luffing end stop: the winch stops raising it",
    ("hoist_limit", -1.0): "the hoist reached its lower limit (the last wraps on the drum): it stops lowering",
    ("hoist_limit", 1.0): "the hook reached the upper hoist limit (the two-block clearance below the boom "
                          "head): it stops hoisting",
}

INPUT_NAMES = tuple(s.name for s in INPUTS)
OUTPUT_NAMES = tuple(s.name for s in OUTPUTS)
PARAMETER_NAMES = tuple(s.name for s in PARAMETERS)
BY_NAME: dict[str, Signal] = {s.name: s for s in (*INPUTS, *OUTPUTS, *PARAMETERS)}
