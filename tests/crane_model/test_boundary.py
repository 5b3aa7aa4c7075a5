"""The core refuses bad input at its boundary, and a refused call changes nothing (issue 11).

Each test here failed before the fix it guards: set_state took NaN, strings and wrong shapes;
advance overflowed its step count; Simulator ignored model parameters; specs had no upper bounds;
a non-finite output went silently into the history; an unstable static state went unreported.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import crane_model as cm


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K0W0J0")


@pytest.fixture
def sim(model):
    s = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    s.advance(0.05, hoist_speed_cmd=0.3)
    return s


def assert_same_state(a: cm.SimState, b: cm.SimState) -> None:
    assert a.t == b.t and a.hook_clearance == b.hook_clearance
    assert np.array_equal(a.y, b.y) and np.array_equal(a.inputs, b.inputs) and np.array_equal(a.base_in, b.base_in)


def bad_states(state: cm.SimState):
    nan_y = state.y.copy()
    nan_y[3] = np.nan
    inf_y = state.y.copy()
    inf_y[-1] = np.inf
    return {
        "nan y": dataclasses.replace(state, y=nan_y),
        "inf y": dataclasses.replace(state, y=inf_y),
        "nan t": dataclasses.replace(state, t=math.nan),
        "string t": dataclasses.replace(state, t="0.1"),
        "huge t": dataclasses.replace(state, t=9.3e15),
        "short y": dataclasses.replace(state, y=state.y[:-1]),
        "short inputs": dataclasses.replace(state, inputs=np.zeros(3)),
        "input out of range": dataclasses.replace(state, inputs=np.full_like(state.inputs, 1e6)),
        "text y": dataclasses.replace(state, y=["a"] * len(state.y)),
        "nan clearance": dataclasses.replace(state, hook_clearance=math.nan),
    }


@pytest.mark.parametrize("case", list(bad_states(cm.SimState(0.0, np.zeros(14), np.zeros(21), np.zeros(19)))))
def test_set_state_refuses_a_bad_state_and_keeps_its_own(sim, case):
    before = sim.get_state()
    with pytest.raises(cm.InputError, match=r"^`state\."):
        sim.set_state(bad_states(before)[case])
    assert_same_state(sim.get_state(), before)


def test_set_state_takes_integers_as_floats(sim):
    """An int64 y integrated in integers before (load_z 7.0 instead of the real value)."""
    state = sim.get_state()
    as_int = dataclasses.replace(state, y=np.round(state.y).astype(np.int64))
    sim.set_state(as_int)
    assert sim.y.dtype == np.float64
    sim.advance(sim.t + 0.1)
    twin = cm.Simulator(sim.model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    twin.set_state(dataclasses.replace(as_int, y=as_int.y.astype(float)))
    assert np.array_equal(twin.advance(twin.t + 0.1)["load_z"], sim.outputs()["load_z"])


@pytest.mark.parametrize("t_end", [9.3e15, 1e18, math.nan, math.inf, "1", True, None, -1.0])
def test_advance_refuses_a_bad_end_time(sim, t_end):
    before = sim.get_state()
    with pytest.raises(cm.InputError, match=r"^`t_end`"):
        sim.advance(t_end)
    assert_same_state(sim.get_state(), before)


@pytest.mark.parametrize("kwargs", [
    dict(t_end=math.nan), dict(t_end=math.inf), dict(t_end="2"), dict(t_end=-1.0),
    dict(t_end=1.0, output_step=1e-300), dict(t_end=1.0, output_step=0.0), dict(t_end=1.0, output_step=math.nan),
    dict(t_end=1e6, output_step=1e-5),  # 1e11 rows: refused before a single byte is allocated
    dict(t_end=1.0, schedule=[(0.5,)]), dict(t_end=1.0, schedule=[("a", {})]), dict(t_end=1.0, schedule="x"),
    dict(t_end=1.0, schedule=[(0.5, {"hoist_speed_cmd": math.nan})]),
    dict(t_end=1.0, schedule=[(0.5, {"no_such_input": 1.0})]),
    dict(t_end=1.0, progress=3),
], ids=lambda k: ",".join(f"{a}={b!r}"[:30] for a, b in k.items()))
def test_run_refuses_bad_arguments_before_running(sim, kwargs):
    before = sim.get_state()
    with pytest.raises(cm.InputError):
        sim.run(**kwargs)
    assert_same_state(sim.get_state(), before)


@pytest.mark.parametrize("name,value", [("discretization", "garbage"), ("discretization", "K1W1J1"),
                                        ("pedestal_model", "equivalent"), ("spec_file", "/no/such/crane.toml"),
                                        ("discretization", 3)])
def test_simulator_refuses_model_parameters_other_than_its_models(model, name, value):
    with pytest.raises(cm.InputError, match=f"^`{name}`"):
        cm.Simulator(model, **{name: value})


def test_simulator_takes_model_parameters_that_name_its_model(model):
    sim = cm.Simulator(model, discretization="k0w0j0", pedestal_model="rfem", spec_file="")
    assert sim.model is model


@pytest.mark.parametrize("override,bound", [
    ({"boom": {"length": 1e200}}, "<= 1000 m"),
    ({"hoist": {"rated_load": 1e300}}, "<= 1e+08 kg"),
    ({"pedestal": {"youngs_modulus": 1e30}}, "<= 1e+13 Pa"),
    ({"king_frame": {"boom_heel": [1e9, 0.0, 3.0]}}, "from -1000 to 1000"),
    ({"deck": {"stiffness": 1e300}}, "<= 1e+13 N/m"),
    ({"base_motion": {"harmonics": [{"dof": "z", "amplitude": 1.0, "omega": 1.0, "phase": 1e300}]}}, "1000 rad"),
    ({"luffing_winch": {"minimum_boom_angle": 1.0, "maximum_boom_angle": 0.5}}, "< luffing_winch.maximum"),
    ({"hoist": {"minimum_wraps": 1000.0}}, "< rope_length"),
])
def test_spec_values_beyond_physical_bounds_are_refused_with_the_bound(override, bound):
    with pytest.raises(cm.SpecError) as info:
        cm.load_spec(overrides=override)
    assert bound in str(info.value)


def test_a_deeply_nested_spec_value_is_a_spec_error(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("[deck]\nheight = " + "[" * 500 + "]" * 500 + "\n")
    with pytest.raises(cm.SpecError, match="nested too deep|wrong type"):
        cm.load_spec(path)
    with pytest.raises(cm.SpecError):
        nested: list = []
        for _ in range(5000):
            nested = [nested]
        cm.load_spec(overrides={"deck": {"height": nested}})


def test_a_fifo_as_spec_file_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "crane.toml"
    os.mkfifo(fifo)
    code = f"import crane_model as cm\ntry:\n    cm.load_spec({str(fifo)!r})\nexcept cm.SpecError as e:\n    print(e)\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "not a regular file" in done.stdout


def test_a_non_finite_output_stops_the_run_with_the_history_kept(sim):
    """A finite state whose outputs overflow (the drum spinning at 1e200 rad/s: inf kinetic energy)."""
    state = sim.get_state()
    y = state.y.copy()
    y[sim.model.nq + sim.model.i_drum] = 1e200
    sim.set_state(dataclasses.replace(state, y=y))
    with pytest.raises(cm.StepError, match="energy_total"):
        sim.outputs()
    with pytest.raises(cm.StepError) as info:
        sim.run(sim.t + 1.0)
    history = info.value.history
    assert len(history["time"]) == 0  # not even the first row: no NaN row ever reaches a history or a CSV


def test_an_unstable_static_state_is_reported_at_construction():
    model = cm.compile_model(cm.load_spec(), "K1W1J1")
    with pytest.raises(cm.StaticsError, match=r"unstable, its linearisation grows at 11\.\d 1/s"):
        cm.Simulator(model, load_mass=1e6, load_start="hanging")
    cm.Simulator(model, load_mass=3e5, load_start="hanging")  # heavy, but stable


def test_a_hook_hanging_into_the_deck_is_explained(model):
    with pytest.raises(cm.InputError, match=r"^`hanging_rope_length`: the hook would hang in the supply-vessel deck"):
        cm.Simulator(model, load_start="hanging", hanging_rope_length=200.0)


def test_advance_ends_exactly_at_the_time_asked_for(model):
    """Found by the fuzz suite: t0 + n h missed t_end by an ulp (0.6182575153408496 for ...495), and an
    FMI master compares the crane's time with its own communication point."""
    sim = cm.Simulator(model, load_start="hanging", base_motion="none")
    sim.advance(0.2)
    for t_end in (0.6182575153408495, 0.7 + 1e-13, 1.0 / 3.0 + 0.5):
        sim.advance(t_end)
        assert sim.t == t_end
