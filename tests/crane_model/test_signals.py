"""The signal table's output dependencies against the simulator itself.

``Signal.depends_on`` claims which inputs change an output at once, before the
state moves.  Each input is changed in turn on a moving crane and the outputs
are read again without stepping: exactly the declared outputs must change.
"""

from __future__ import annotations

import pytest

import crane_model as cm
from crane_model.signals import INPUT_NAMES, INPUTS, OUTPUT_NAMES, OUTPUTS, PARAMETERS

# nonzero commands and base motion, so that a dependency, if there were one, would show
MOVING = {
    "slew_speed_cmd": 0.02, "luff_speed_cmd": 0.1, "hoist_speed_cmd": 0.3,
    "base_x_dot": 0.1, "base_z": 0.5, "base_z_dot": 0.2, "base_z_ddot": 0.1,
    "base_roll": 0.01, "base_roll_dot": 0.02, "base_pitch_ddot": 0.01, "base_yaw": 0.005,
}


def test_dependencies_name_inputs_and_only_outputs_have_them():
    for sig in OUTPUTS:
        assert set(sig.depends_on) <= set(INPUT_NAMES), sig.name
    assert all(not sig.depends_on for sig in (*INPUTS, *PARAMETERS))


# declared, but carried by a spring in a flexible pedestal: about the base's own z axis (the pedestal's
# axis, along which the first sde sits above the foot) the moment at the foot is the torsion sde's,
# whatever the slewing acceleration; on a rigid pedestal (K0) the slew drive's reaction reaches the base at
# once, so the declaration holds for the product (the FMU declares one set for every model)
SPRING_CARRIED = {("base_torque_local_z", "slew_speed_cmd")}
# declared, but a pure moment on a rigid pedestal: the drum's inertia torque reaches a rigid pedestal's
# foot as a moment (the drum's mass is the king frame's), and only through the structure's accelerations,
# a flexible pedestal's, as forces too
PURE_MOMENT = {(f"base_force{frame}_{a}", "hoist_speed_cmd") for frame in ("", "_local") for a in "xyz"}
# not declared, and zero but for round-off: the drum's axis lies in the king frame's x-y plane, square to the
# base's own z on a rigid pedestal, and a flexible pedestal's torsion sde carries that moment
SQUARE_TO_IT = {("base_torque_local_z", "hoist_speed_cmd")}


@pytest.mark.parametrize("discretization, hoist_drive, load_start", [("K1W1J1", "torque", "hanging"),
                                                           ("K1W1J1", "kinematic", "deck"),
                                                           ("K0W1J1", "torque", "hanging")])
def test_exactly_the_declared_outputs_follow_each_input_at_once(discretization, hoist_drive, load_start):
    model = cm.compile_model(cm.load_spec(), discretization)
    sim = cm.Simulator(model, inputs=MOVING, base_motion="input", hoist_drive=hoist_drive,
                       load_start=load_start, rope_slack=0.05)
    sim.advance(0.3)  # slewing (still accelerating), luffing, hoisting, the base moving
    before = sim.outputs()
    state = sim.get_state()
    declared = {(s.name, i) for s in OUTPUTS for i in s.depends_on}
    found = set()
    for sig in INPUTS:
        held = float(state.inputs[INPUT_NAMES.index(sig.name)])
        # a quarter of the range down: every command crosses its drive's present speed, so the
        # drive's acceleration changes even where the acceleration limit clips it
        sim.set_inputs(**{sig.name: held - 0.25 * (sig.maximum - sig.minimum)})
        after = sim.outputs()
        assert sim.t == state.t
        for name in OUTPUT_NAMES:
            if ((name, sig.name) in SPRING_CARRIED and model.discretization.pedestal > 0
                    or (name, sig.name) in PURE_MOMENT and model.discretization.pedestal == 0
                    or (name, sig.name) in SQUARE_TO_IT):
                assert abs(after[name] - before[name]) < 1e-12 * abs(before[name]), (name, sig.name)
            elif (name, sig.name) in declared:
                assert abs(after[name] - before[name]) > 1e-9 * max(1.0, abs(before[name])), (name, sig.name)
            elif after[name] != before[name]:
                found.add((name, sig.name))
        sim.set_state(state)
    assert not found, f"undeclared direct dependencies (output, input): {sorted(found)}"
    assert sim.outputs() == before


def test_discretization_range_as_printed_is_the_parsers():
    from crane_model.api.discretization import MAX_SDES
    from crane_model.signals import BY_NAME

    assert f"from 0 to {MAX_SDES}" in BY_NAME["discretization"].expected()
    cm.parse_discretization(f"K{MAX_SDES}W0J0")
    with pytest.raises(cm.InputError):
        cm.parse_discretization(f"K{MAX_SDES + 1}W0J0")
