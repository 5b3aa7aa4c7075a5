"""The model/data split: a shared read-only model, one data per simulation, and the stateless rollout
that ``Simulator.run`` and ``Simulator.advance`` both go through (bit-identical by construction)."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.simulate import new_data
from crane_model.api.statics import newton
from crane_model.kernels import stepping as S
from crane_model.kernels.layout import N_PAR, Par
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES

# a lift with every kind of input change: hoisting, slewing, luffing and a base moved from outside
PARAMS = dict(load_start="hanging", hanging_rope_length=25.0, base_motion="input", hoist_drive="torque")
SCHEDULE = [(0.0, {"hoist_speed_cmd": 0.4, "base_z": 0.3, "base_z_dot": 0.2}),
            (0.73, {"slew_speed_cmd": 0.05, "base_roll": 0.01}),
            (1.5, {"luff_speed_cmd": -0.1, "hoist_speed_cmd": 0.0, "base_z_dot": -0.1})]
T_END, DT = 2.5, 0.01


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K1W1J1")


def _advanced(model):
    """The lift by Simulator.advance at every output time, the schedule's inputs set on the way."""
    sim = cm.Simulator(model, **PARAMS)
    rows = [list(sim.outputs().values())]
    changes = list(SCHEDULE)
    for r in range(round(T_END / DT)):
        while changes and changes[0][0] <= r * DT + 1e-12:
            sim.set_inputs(**changes.pop(0)[1])
        rows.append(list(sim.advance((r + 1) * DT).values()))
    return np.array(rows, dtype=float)


def _table(history):
    return np.column_stack([history[name] for name in OUTPUT_NAMES])


def test_run_equals_advance_at_every_output_time_to_the_bit(model):
    history = cm.Simulator(model, **PARAMS).run(T_END, output_step=DT, schedule=SCHEDULE)
    assert np.array_equal(history["time"], np.arange(round(T_END / DT) + 1) * DT)
    assert np.array_equal(_table(history), _advanced(model))
    assert history["slew_angle"][-1] > 0.05 and history["hoist_drum_angle"][-1] > 1.0  # the inputs acted


def test_progress_reports_do_not_change_the_run(model):
    seen = []
    chunked = cm.Simulator(model, **PARAMS).run(T_END, output_step=DT, schedule=SCHEDULE, progress=seen.append)
    whole = cm.Simulator(model, **PARAMS).run(T_END, output_step=DT, schedule=SCHEDULE)
    assert seen == pytest.approx([1.0, 2.0, 2.5])
    assert np.array_equal(_table(chunked), _table(whole))


def _commands(sim, rows):
    """Every input for each row, as the schedule holds them."""
    held = sim.get_state().inputs.copy()
    out = np.empty((rows, len(INPUT_NAMES)))
    changes = list(SCHEDULE)
    for r in range(rows):
        while changes and changes[0][0] <= r * DT + 1e-12:
            for name, value in changes.pop(0)[1].items():
                held[INPUT_NAMES.index(name)] = value
        out[r] = held
    return out


def test_the_stateless_rollout_fills_the_callers_arrays_and_repeats(model):
    sim = cm.Simulator(model, **PARAMS)
    start = sim.get_state()
    rows = round(T_END / DT)
    grid = np.arange(rows + 1) * DT
    commands = _commands(sim, rows)
    data = sim.make_data()  # the simulation's set-up, scratch of its own: the simulator stays where it is
    first = np.full((rows + 1, 1 + len(OUTPUT_NAMES) + 2 * model.nq), np.nan)
    result = cm.rollout(model, data, start, grid, commands, first, sim.internal_step)
    assert result.ok and result.rows == rows and result.t == grid[-1]
    again = np.zeros_like(first)
    cm.rollout(model, data, start, grid, commands, again, sim.internal_step)
    assert np.array_equal(first[1:], again[1:])  # from the same state, the same rows
    assert np.array_equal(first[1:, 1 : 1 + len(OUTPUT_NAMES)], _advanced(model)[1:])
    assert np.array_equal(first[-1, 1 + len(OUTPUT_NAMES) :], data.y)  # the state column is the state
    assert sim.t == 0.0 and np.array_equal(sim.y, start.y)


@pytest.mark.parametrize("change,fragment", [
    (lambda g, c, o: (g[::-1], c, o), "`grid`: not an increasing time grid"),
    (lambda g, c, o: (g, c[:-1], o), "`commands`: wrong shape"),
    (lambda g, c, o: (g, np.where(np.arange(c.shape[1]) == 2, 9.0, c), o), "`commands[0, 2]` (hoist_speed_cmd)"),
    (lambda g, c, o: (g, c, o[:, :5]), "`out`: not a writeable C-contiguous float64 array"),
    (lambda g, c, o: (g, c, o.astype(np.float32)), "`out`: not a writeable"),
])
def test_a_refused_rollout_runs_nothing(model, change, fragment):
    sim = cm.Simulator(model, **PARAMS)
    data = new_data(model, sim.params)
    before = data.y.copy()
    blank = (np.arange(4) * DT, np.zeros((3, len(INPUT_NAMES))), np.zeros((4, 1 + len(OUTPUT_NAMES))))
    grid, commands, out = change(*blank)
    with pytest.raises(cm.InputError) as err:
        cm.rollout(model, data, sim.get_state(), grid, commands, out, sim.internal_step)
    assert fragment in str(err.value)
    assert np.array_equal(data.y, before)


def test_a_diverging_rollout_reports_and_keeps_the_last_good_state(model):
    sim = cm.Simulator(model, **PARAMS)
    data = sim.make_data()
    rows = 40
    out = np.full((rows + 1, 1 + len(OUTPUT_NAMES)), np.nan)
    # an RK4 step 5 times the stable one: the structure's fastest mode grows until a state is refused
    result = cm.rollout(model, data, sim.get_state(), np.arange(rows + 1) * 0.1, np.zeros((rows, len(INPUT_NAMES))),
                        out, 5 * sim.stable_step)
    assert not result.ok and result.reason in S.STATUS_TEXT.values()
    assert result.rows < rows and np.all(np.isfinite(data.y))
    assert np.all(np.isfinite(out[1 : result.rows + 1])) and np.all(np.isnan(out[result.rows + 2 :]))


def test_the_model_is_read_only_and_shared_the_data_is_not(model):
    for name, array in model.kernel._asdict().items():
        with pytest.raises(ValueError):
            array.flat[0] = 1.0  # every constant of the compiled crane
        assert not array.flags.writeable, name
    assert model.kernel.par.shape == (N_PAR,)
    a = cm.Simulator(model, **PARAMS)
    b = cm.Simulator(model, **PARAMS)
    a.advance(0.2, hoist_speed_cmd=0.5)
    assert b.t == 0.0 and not np.shares_memory(a.data.y, b.data.y)
    assert b.advance(0.2, hoist_speed_cmd=0.5) == a.outputs()


def test_the_drive_limits_live_in_the_model(model):
    spec = model.spec
    par = model.kernel.par
    assert par[Par.HOOK_SPEED] == spec.hoist.speed_limit
    assert par[Par.PSI_MAX] == spec.luffing_winch.maximum_boom_angle
    assert par[Par.ROPE_MAX] == pytest.approx(
        spec.hoist.rope_length - spec.hoist.minimum_wraps * 2 * math.pi * spec.hoist.drum_radius)
    assert par[Par.I_PSI] == model.i_psi


def test_newton_reports_its_status_and_iterations(model):
    sim = cm.Simulator(model, **PARAMS)
    assert sim.statics.converged and 1 <= sim.statics.iterations <= 40 and sim.statics.residual < 1e-6
    # x^2 + 1 = 0 has no real root: reported, not raised
    failed = newton(lambda x: x**2 + 1.0, np.array([0.5]), max_iter=10)
    assert not failed.converged and failed.iterations == 10 and "did not converge" in failed.reason
    solved = newton(lambda x: x**2 - 4.0, np.array([1.0]))
    assert solved.converged and solved.x[0] == pytest.approx(2.0, rel=1e-12)


def test_the_step_is_chosen_without_a_second_simulator(model):
    sim = cm.Simulator(model, **PARAMS, internal_step=0.0)
    chosen = sim.internal_step
    assert 0 < chosen <= sim.stable_step
    sim.set_internal_step(chosen / 2)
    assert sim.internal_step == chosen / 2
    with pytest.raises(cm.InputError, match="`internal_step`: too large for RK4 stability"):
        sim.set_internal_step(min(0.1, 2 * sim.stable_step))
    assert sim.internal_step == chosen / 2  # unchanged by the refusal
