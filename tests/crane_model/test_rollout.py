"""The model/data split: a shared read-only model, one data per simulation, and the stateless rollout
that ``Simulator.run`` and ``Simulator.advance`` both go through (bit-identical by construction)."""

import math
import subprocess
import sys

import numpy as np
import pytest

import crane_model as cm
from crane_model.api.setup_messages import setup_error
from crane_model.kernels import init_kernels as IK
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
    data = sim.make_data()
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
    assert 1 <= sim.statics.iterations <= IK.MAX_ITERATIONS and sim.statics.residual < IK.RESIDUAL_TOLERANCE
    # a failed Newton is said with the figures the kernel left: its iterations and residual
    info = np.zeros(IK.N_INFO)
    info[IK.Info.RESIDUAL] = 0.0123
    error = setup_error(IK.InitStatus.NEWTON_DIVERGED, info, sim.params, model.name)
    assert isinstance(error, cm.StaticsError)
    assert str(error) == (f"static initial state ({model.name}, load_start = hanging): Newton's method did not "
                          f"converge in {IK.MAX_ITERATIONS} iterations; largest residual 0.0123")


def test_the_set_up_solves_as_lapack_does_and_says_when_it_cannot():
    rng = np.random.default_rng(24)
    a = rng.normal(size=(7, 7)) + 7 * np.eye(7)
    b = rng.normal(size=7)
    x = b.copy()
    assert IK.solve_in_place(a.copy(), x)
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=1e-14)
    singular = a.copy()
    singular[3] = 0.0  # a zero row: no pivot in its column below the others
    assert not IK.solve_in_place(singular, b.copy())


def test_the_step_is_chosen_without_a_second_simulator(model):
    sim = cm.Simulator(model, **PARAMS, internal_step=0.0)
    chosen = sim.internal_step
    assert 0 < chosen <= sim.stable_step
    sim.set_internal_step(chosen / 2)
    assert sim.internal_step == chosen / 2
    with pytest.raises(cm.InputError, match="`internal_step`: too large for RK4 stability"):
        sim.set_internal_step(min(0.1, 2 * sim.stable_step))
    assert sim.internal_step == chosen / 2  # unchanged by the refusal


ORDER_SCRIPT = """
import sys
import numpy as np
import crane_model as cm
sim = cm.build_simulator({"discretization": "K1W1J1", "rope_slack": 0.05, "load_start": "deck"})
if sys.argv[1] == "asks_first":
    sim.joint_efforts()  # what the node does before its first step
    sim.geometry()
rows = [list(sim.advance(sim.t + 0.01, **({"hoist_speed_cmd": 0.7} if k == 0 else {})).values())
        for k in range(60)]
sys.stdout.write(np.array(rows, dtype=np.float64).tobytes().hex())
"""


def test_a_process_that_asks_before_it_steps_steps_bit_for_bit_as_one_that_does_not():
    """numba links the kernels' cached libraries by name as they load: before the Simulator evaluated
    the model once ahead of its set-up, a process that asked joint_efforts before its first step ran
    other compiled code than one that did not (1 ulp from row 10 on; the node against the API)."""
    runs = [subprocess.run([sys.executable, "-c", ORDER_SCRIPT, order], capture_output=True, text=True, timeout=300)
            for order in ("steps_first", "asks_first")]
    for run in runs:
        assert run.returncode == 0, run.stderr[-2000:]
    assert len(runs[0].stdout) > 1000 and runs[0].stdout == runs[1].stdout
