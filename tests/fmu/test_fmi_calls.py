"""FMI 2.0's rules at the FMU's C interface: statuses, the calling-sequence state machine, rollback.

A call in the wrong state, with an unknown value reference, of the wrong type or with values no
master may pass returns fmi2Error with a message and changes nothing: the instance goes on as if
the call had not been made.  FMPy raises ``FMICallException`` for any status above fmi2Warning.
"""

from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException

HANGING = {"load_start": "hanging", "base_motion": "none"}
DISCARD, ERROR = 2, 3


def _status(call, *args) -> int:
    try:
        call(*args)
    except FMICallException as exc:
        return exc.status
    return 0


def _refused(d, call, *args, status: int = ERROR) -> None:
    """``call`` returns ``status`` with a message, and the outputs are what they were."""
    before = d.read()
    d.messages.clear()
    assert _status(call, *args) == status
    assert d.messages and all(s in (2, 3) for s, _ in d.messages), d.messages
    assert d.read() == before


def _running(driver, **start):
    d = driver(**{**HANGING, **start})
    d.initialize()
    d.step(0.01)
    return d


def test_setting_an_output_is_an_error_and_changes_nothing(driver):
    d = _running(driver)
    _refused(d, d.fmu.setReal, [d.vr["load_z"]], [1.0])
    assert "`load_z` is an output" in d.messages[0][1]
    d.step(0.01)  # the instance goes on


def test_fixed_parameter_after_initialization_is_refused_and_reads_back_unchanged(driver):
    d = _running(driver)
    _refused(d, d.fmu.setReal, [d.vr["load_mass"]], [5000.0])
    assert d.fmu.getReal([d.vr["load_mass"]]) == [10000.0]
    _refused(d, d.fmu.setString, [d.vr["discretization"]], ["K3W3J3"])
    assert d.fmu.getString([d.vr["discretization"]]) == [b"K1W1J1"]


def test_a_refused_set_of_several_values_sets_none_of_them(driver):
    d = _running(driver, hoist_drive="kinematic")
    d.set(hoist_speed_cmd=0.0)
    _refused(d, d.fmu.setReal, [d.vr["hoist_speed_cmd"], d.vr["load_z"]], [0.5, 1.0])
    assert d.fmu.getReal([d.vr["hoist_speed_cmd"]]) == [0.0]


@pytest.mark.parametrize("call", ["getReal", "setReal", "getBoolean", "getString", "getInteger"])
def test_unknown_value_reference_is_an_error(driver, call):
    d = _running(driver)
    args = ([100_000], [1.0]) if call == "setReal" else ([100_000],)
    _refused(d, getattr(d.fmu, call), *args)
    assert "unknown value reference 100000" in d.messages[0][1]


def test_type_mismatch_is_an_error(driver):
    d = _running(driver)
    _refused(d, d.fmu.getReal, [d.vr["discretization"]])
    _refused(d, d.fmu.getBoolean, [d.vr["load_z"]])
    _refused(d, d.fmu.getString, [d.vr["load_mass"]])
    assert "not a String" in d.messages[0][1]


@pytest.mark.parametrize("t, h", [(math.nan, 0.01), (0.01, math.nan), (0.01, math.inf), (0.01, 0.0),
                                  (0.01, -0.01), (5.0, 0.01)])
def test_bad_communication_point_or_step_size_is_an_error(driver, t, h):
    d = _running(driver)
    _refused(d, d.fmu.doStep, t, h)
    d.step(0.01)  # from 0.01, unchanged


def test_a_step_too_long_to_compute_is_discarded(driver):
    d = _running(driver)
    _refused(d, d.fmu.doStep, 0.01, 1e20, status=DISCARD)
    assert "RK4 steps" in d.messages[0][1]
    d.step(0.01)


def test_calls_in_the_wrong_state_are_errors(driver):
    d = driver(**HANGING)
    assert _status(d.fmu.exitInitializationMode) == ERROR  # not entered
    assert "fmi2ExitInitializationMode refused" in d.messages[-1][1]
    assert _status(d.fmu.doStep, 0.0, 0.01) == ERROR  # not initialized
    d.initialize()
    assert _status(d.fmu.enterInitializationMode) == ERROR  # entered twice
    assert _status(d.fmu.exitInitializationMode) == ERROR  # exited twice: no silent re-initialization
    assert _status(d.fmu.setupExperiment, None, 5.0) == ERROR  # after initialization
    d.step(0.01)
    before = d.read()
    d.fmu.terminate()
    assert _status(d.fmu.doStep, 0.01, 0.01) == ERROR  # after terminate
    assert _status(d.fmu.terminate) == ERROR
    assert d.read() == before  # terminated instances still answer reads
    d.fmu.reset()  # back to instantiated: a new run from the start works
    d.initialize()
    d.step(0.01)
    assert d.read() == _running(driver).read()


def test_getting_values_before_initialization_mode_is_an_error(driver):
    d = driver(**HANGING)
    assert _status(d.fmu.getReal, [d.vr["load_z"]]) == ERROR
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    assert d.fmu.getReal([d.vr["load_mass"]]) == [10000.0]


def test_failed_initialization_changes_nothing_and_can_be_retried(driver):
    d = driver(**{**HANGING, "load_mass": -5.0})
    with pytest.raises(FMICallException) as info:
        d.initialize()
    assert info.value.status == ERROR
    d.set(load_mass=8000.0)  # still in initialization mode: fix the parameter and exit again
    d.fmu.exitInitializationMode()
    d.fatal, d.initialized = False, True
    d.step(0.01)
    assert d.fmu.getReal([d.vr["load_mass"]]) == [8000.0]


def test_initialization_failing_outside_the_core_errors_is_an_error(driver, tmp_path, capfd):
    spec = tmp_path / "huge.toml"
    spec.write_text("[boom]\nlength = 1e200\n")
    d = driver(**{**HANGING, "spec_file": str(spec)})
    with pytest.raises(FMICallException) as info:
        d.initialize()
    assert info.value.status == ERROR
    assert any("OffshoreCrane initialization failed" in m for _, m in d.messages)


def test_rollback_restores_the_inputs_set_before_the_state_was_saved(driver):
    d = _running(driver, hoist_drive="kinematic")
    for _ in range(10):
        d.set(hoist_speed_cmd=0.5)
        d.step(0.01)
    d.set(hoist_speed_cmd=0.0)
    state = d.fmu.getFMUstate()
    t_saved = d.t
    d.step(0.01)
    first = d.read()
    d.set(hoist_speed_cmd=-0.5)  # set after the save: the rollback must forget it
    d.step(0.01)
    d.fmu.setFMUstate(state)
    d.t = t_saved
    assert d.fmu.getReal([d.vr["hoist_speed_cmd"]]) == [0.0]
    d.step(0.01)
    assert d.read() == first
    d.fmu.freeFMUstate(state)


def test_state_of_another_discretization_is_an_error(driver):
    a = _running(driver, discretization="K1W1J1")
    b = driver("b", **{**HANGING, "discretization": "K0W4J1"})  # the same number of coordinates
    b.initialize()
    b.step(0.01)
    state = a.fmu.getFMUstate()
    _refused(b, b.fmu.setFMUstate, state)
    assert "other parameters (discretization)" in b.messages[0][1]
    b.step(0.01)
    a.fmu.freeFMUstate(state)


def test_state_saved_after_terminate_restores_a_running_instance(driver):
    d = _running(driver)
    state = d.fmu.getFMUstate()
    t_saved = d.t
    d.step(0.01)
    first = d.read()
    d.fmu.terminate()
    d.fmu.setFMUstate(state)  # back to step complete at the saved time
    d.t = t_saved
    d.step(0.01)
    assert d.read() == first
    d.fmu.freeFMUstate(state)
