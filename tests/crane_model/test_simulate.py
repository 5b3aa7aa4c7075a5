"""The Simulator's contract: inputs, parameters, exact restore, divergence."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.compile import pedestal_section
from crane_model.api.equivalent_pedestal import equivalent_law


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K1W1J1")


def test_get_set_state_restores_exactly(model):
    sim = cm.Simulator(model, base_motion="paper_eq33")
    sim.advance(1.0, hoist_speed_cmd=0.7)
    saved = sim.get_state()
    first = sim.advance(1.5, hoist_speed_cmd=0.3)
    sim.set_state(saved)
    again = sim.advance(1.5, hoist_speed_cmd=0.3)
    assert first == again  # bit-identical
    sim.reset()
    assert sim.t == 0.0


@pytest.mark.parametrize("inputs,fragment", [
    ({"hoist_speed_cmd": math.nan}, "`hoist_speed_cmd`: out of range, got nan; expected a finite number from -5 to 5"),
    ({"slew_speed_cmd": 3.0}, "`slew_speed_cmd`: out of range, got 3.0; expected a finite number from -1 to 1"),
    ({"hoist_speed": 0.5}, "`hoist_speed`: unknown input, got 0.5; expected one of: slew_speed_cmd"),
    ({"luff_speed_cmd": "up"}, "`luff_speed_cmd`: not a number, got 'up'"),
])
def test_bad_inputs_are_rejected_before_the_state_is_touched(model, inputs, fragment):
    sim = cm.Simulator(model, base_motion="none")
    before = sim.get_state()
    with pytest.raises(cm.InputError) as err:
        sim.advance(0.1, **inputs)
    assert fragment in str(err.value)
    assert sim.t == before.t and np.array_equal(sim.y, before.y)


@pytest.mark.parametrize("params,fragment", [
    ({"load_mass": -5.0}, "`load_mass`: out of range, got -5.0; expected a finite number from 1 to 1e+06"),
    ({"load_start": "air"}, "`load_start`: not allowed, got 'air'; expected one of: deck, hanging"),
    ({"base_motion": "waves"}, "`base_motion`: not allowed, got 'waves'; expected one of: none, paper_eq33"),
    ({"hoist_drive": 3}, "`hoist_drive`: not allowed, got 3; expected one of: kinematic, torque"),
    ({"load_mas": 1.0}, "`load_mas`: unknown parameter, got 1.0; expected one of: load_mass"),
])
def test_bad_parameters_name_the_parameter(model, params, fragment):
    with pytest.raises(cm.InputError) as err:
        cm.Simulator(model, **params)
    assert fragment in str(err.value)


def test_bad_discretization_and_pedestal_model():
    with pytest.raises(cm.InputError, match=r"`discretization`: not of the form KxWyJz, got 'K1W1'"):
        cm.compile_model(cm.load_spec(), "K1W1")
    with pytest.raises(cm.InputError, match=r"`discretization`: too many sdes in the boom \(J\), got 99"):
        cm.compile_model(cm.load_spec(), "K1W1J99")
    with pytest.raises(cm.InputError, match=r"`pedestal_model`: unknown pedestal model, got 'fem'"):
        cm.compile_model(cm.load_spec(), "K1W1J1", pedestal_model="fem")


def test_time_must_move_forward(model):
    sim = cm.Simulator(model, base_motion="none")
    sim.advance(0.5)
    with pytest.raises(cm.InputError, match=r"`t_end`: not after the current time, got 0.2"):
        sim.advance(0.2)


def test_diverging_run_stops_with_step_error_and_keeps_history(model):
    """A state blown up from outside (a huge sde rate) stops the run with the good part kept."""
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    sim.run(0.2, output_step=0.01)
    state = sim.get_state()
    y = state.y.copy()
    y[model.nq] = 2000.0  # rad/s on the first pedestal sde: beyond 0.5 rad within one step
    sim.set_state(cm.SimState(state.t, y, state.inputs, state.base_in))
    with pytest.raises(cm.StepError) as err:
        sim.run(1.0, output_step=0.01)
    error = err.value
    assert "integration stopped at t = 0.2 s: the state blew up" in str(error)
    assert error.t == pytest.approx(0.2)
    np.testing.assert_array_equal(error.last_state.y, y)  # the last good state, untouched
    assert error.history["time"][0] == pytest.approx(0.2) and np.all(np.isfinite(error.history["time"]))


@pytest.mark.parametrize("rollback", [False, True])
def test_failed_advance_keeps_last_good_or_rolls_back(model, rollback):
    """A blow-up a few RK4 steps into an advance: the last good state is kept, or with
    rollback=True the state the call started from (an FMI master's discarded step)."""
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    sim.advance(0.1)
    state = sim.get_state()
    y = state.y.copy()
    y[model.nq] = 40.0  # rad/s on the first pedestal sde: past 0.5 rad after about 12 ms
    sim.set_state(cm.SimState(state.t, y, state.inputs, state.base_in))
    with pytest.raises(cm.StepError):
        sim.advance(0.2, rollback=rollback)
    if rollback:
        assert sim.t == state.t
        np.testing.assert_array_equal(sim.y, y)
    else:
        assert state.t + 0.005 < sim.t < state.t + 0.05  # stopped a few steps in, at the last good state
        assert abs(sim.y[0]) <= 0.5


def test_kinematic_hoist_follows_the_rate_limited_demand(model):
    spec = model.spec
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    z0 = sim.outputs()["load_z"]
    rope0 = sim.outputs()["hoist_rope_length"]
    sim.advance(0.25, hoist_speed_cmd=0.7)  # half the ramp: 0.7 m/s is reached in 0.5 s at 1.4 m/s^2
    drum_speed = sim.outputs()["hoist_drum_speed"]
    assert drum_speed * spec.hoist.drum_radius / spec.hoist_rope.reeving == pytest.approx(0.35, rel=1e-9)
    sim.advance(4.5)
    out = sim.outputs()
    assert out["hoist_drum_speed"] * 0.6 / 2 == pytest.approx(0.7, rel=1e-12)
    # the drum takes in the integral of the speed profile (ramp 0.5 s, then 0.7 m/s): 0.7 (4.5 - 0.25) m of hook
    taken_in = (rope0 - out["hoist_rope_length"]) / spec.hoist_rope.reeving
    assert taken_in == pytest.approx(0.7 * (4.5 - 0.25), rel=1e-9)
    # the load follows within its dynamic rope stretch (m a / k, about 1 cm, overshooting after the ramp)
    assert out["load_z"] - z0 == pytest.approx(taken_in, abs=0.05)


def test_equivalent_pedestal_follows_table_1(model):
    spec = cm.load_spec()
    eq_model = cm.compile_model(spec, "K0W0J0", pedestal_model="equivalent")
    sim = cm.Simulator(eq_model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    sim.advance(0.01)
    data = sim.data
    phi = math.hypot(sim.y[0], sim.y[1])
    _, second_moment, _ = pedestal_section(spec)
    law = equivalent_law(cm.equivalent_pedestal(spec.equivalent_pedestal.fem_table, spec.pedestal.height,
                                                spec.pedestal.flange_radius),
                         spec.pedestal.height, spec.pedestal.youngs_modulus * second_moment / spec.pedestal.height)
    assert data.offset[1, 2] == pytest.approx(law.l10(phi), rel=1e-3)
    assert data.stiffness[0] == pytest.approx(law.stiffness(phi), rel=1e-3)
    # both pedestals carry the same top moment (the crane's overturning moment): tilt x stiffness agree
    rfem = cm.Simulator(cm.compile_model(spec, "K1W0J0"), load_start="hanging", base_motion="none",
                        hoist_drive="kinematic")
    moment_eq = math.hypot(*sim.joint_efforts()[:2])  # the bending moments about x and y
    moment_rfem = math.hypot(*rfem.joint_efforts()[:2])
    assert moment_eq == pytest.approx(moment_rfem, rel=5e-3)
    assert moment_eq == pytest.approx(law.moment(phi), rel=1e-3)


def test_base_heave_outputs_follow_eq38(model):
    """The motion-reference outputs equal the prescribed heave of eq. (38), 1.5 sin(2 pi t / 8)."""
    import math

    sim = cm.Simulator(model, load_start="hanging", base_motion="paper_eq38", hoist_drive="kinematic")
    w = 2 * math.pi / 8
    for t in (0.5, 1.7, 3.3):
        out = sim.advance(t)
        assert out["base_heave"] == pytest.approx(1.5 * math.sin(w * t), abs=1e-12)
        assert out["base_heave_rate"] == pytest.approx(1.5 * w * math.cos(w * t), abs=1e-12)
