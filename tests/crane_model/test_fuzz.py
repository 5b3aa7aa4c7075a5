"""Fuzzing what users feed the core (issue 11): spec files and dicts, the simulator's parameters,
set_state, advance and run.

Every generated case must end in a result or in one of the documented errors (SpecError,
InputError, StaticsError, StepError) with a message of the house form (a key path in backticks,
what is wrong, what was expected); a refused call must leave the simulator's state as it was.
``fuzz_budget.examples`` sizes each test: a few thousand cases in ``make test``, 10,000 per test
with ``CRANE_FUZZ=long``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from fuzz_budget import examples
from hypothesis import given, settings
from hypothesis import strategies as st

import crane_model as cm
from crane_model.api.spec import RULES
from crane_model.signals import INPUT_NAMES, PARAMETERS

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, 1e200, 1e30, 0.5, 2.0, 59.0, 1e6]),
    st.integers(min_value=-10**20, max_value=10**20),
)
SCALARS = st.one_of(NUMBERS, st.booleans(), st.text(max_size=8), st.none())
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                        st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=12)
SECTION_NAMES = st.one_of(st.sampled_from(list(RULES)), st.text(max_size=10))
# times a fuzz can afford to simulate (a valid 1e6 s is a legitimate, long run, not a fuzz case),
# and times the core must refuse at once
TIMES = st.one_of(st.floats(0.2, 0.8), st.sampled_from([math.nan, math.inf, -math.inf, 1e8, 9.3e15, 1e18, -1.0, 0.0]),
                  st.text(max_size=4), st.booleans(), st.none(), st.integers(min_value=10**8, max_value=10**20))


@st.composite
def spec_overrides(draw):
    out = {}
    for section in draw(st.lists(SECTION_NAMES, max_size=3)):
        keys = list(RULES.get(section, {})) or ["x"]
        table = {}
        for _ in range(draw(st.integers(0, 3))):
            key = draw(st.one_of(st.sampled_from(keys), st.text(max_size=8)))
            table[key] = draw(VALUES)
        out[section] = draw(st.one_of(st.just(table), VALUES)) if draw(st.integers(0, 9)) == 0 else table
    return out


def assert_house_message(error: cm.CraneError) -> None:
    text = str(error)
    assert text and "Traceback" not in text
    if isinstance(error, cm.SpecError):
        assert error.problems
        for line in error.problems:
            assert line.startswith("`") and "got " in line and "expected " in line, line
    elif isinstance(error, cm.InputError):
        assert text.startswith("`") and "expected" in text, text


@settings(max_examples=examples(800, long=10_000))
@given(spec_overrides())
def test_spec_dicts_load_or_say_what_is_wrong(override):
    try:
        spec = cm.load_spec(overrides=override)
    except cm.SpecError as err:
        assert_house_message(err)
    else:
        assert isinstance(spec, cm.CraneSpec)


@settings(max_examples=examples(400, long=10_000))
@given(st.one_of(st.text(max_size=300), st.binary(max_size=300).map(lambda b: b.decode("latin-1"))))
def test_spec_files_of_any_text_load_or_say_what_is_wrong(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("spec") / "crane.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        cm.load_spec(path)
    except cm.SpecError as err:
        assert_house_message(err)


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K0W0J0")


def parameter_values(sig):
    if sig.kind == "string":
        return st.one_of(st.sampled_from(sig.choices or (sig.default,)), st.text(max_size=6), NUMBERS)
    lo, hi = sig.minimum, sig.maximum
    return st.one_of(st.floats(min_value=lo, max_value=hi), NUMBERS, st.text(max_size=4), st.booleans())


@st.composite
def parameter_sets(draw):
    params = {}
    for sig in PARAMETERS:
        if draw(st.integers(0, 3)) == 0:
            params[sig.name] = draw(parameter_values(sig))
    if draw(st.integers(0, 9)) == 0:
        params[draw(st.text(min_size=1, max_size=8))] = draw(SCALARS)
    return params


@settings(max_examples=examples(150, long=10_000))
@given(parameter_sets())
def test_simulator_parameters_build_a_simulator_or_say_why(model, params):
    try:
        sim = cm.Simulator(model, **params)
    except TypeError:  # a name Python itself refuses as a keyword (not a str): not ours to judge
        assume_not_keyword(params)
    except (cm.InputError, cm.StaticsError) as err:
        assert_house_message(err)
    else:
        assert all(math.isfinite(v) for v in sim.outputs().values())


def assume_not_keyword(params):
    assert any(not isinstance(k, str) or not k.isidentifier() for k in params), params


@pytest.fixture(scope="module")
def running(model):
    sim = cm.Simulator(model, load_start="hanging", base_motion="paper_eq38", hoist_drive="kinematic")
    sim.advance(0.2, hoist_speed_cmd=0.4, slew_speed_cmd=0.05)
    return sim, sim.get_state()


def same(a: cm.SimState, b: cm.SimState) -> bool:
    return (a.t == b.t and np.array_equal(a.y, b.y) and np.array_equal(a.inputs, b.inputs)
            and np.array_equal(a.base_in, b.base_in) and a.hook_clearance == b.hook_clearance)


ARRAY_EDITS = st.one_of(
    st.tuples(st.just("scale"), NUMBERS), st.tuples(st.just("set"), st.integers(0, 40), NUMBERS),
    st.tuples(st.just("resize"), st.integers(0, 60)), st.tuples(st.just("dtype"), st.sampled_from(["i8", "f4", "U3"])),
)


def edit(array: np.ndarray, how) -> object:
    a = array.copy()
    if how[0] == "scale":
        with np.errstate(all="ignore"):
            return a * float(how[1])
    if how[0] == "set":
        a[how[1] % len(a)] = float(how[2])
        return a
    if how[0] == "resize":
        return np.resize(a, how[1])
    return a.astype(how[1])


@settings(max_examples=examples(300, long=10_000))
@given(field=st.sampled_from(["t", "y", "inputs", "base_in", "hook_clearance"]), how=ARRAY_EDITS,
       value=SCALARS)
def test_set_state_is_all_or_nothing(running, field, how, value):
    sim, good = running
    sim.set_state(good)
    if field in ("t", "hook_clearance"):
        bad = dataclasses.replace(good, **{field: value})
    else:
        bad = dataclasses.replace(good, **{field: edit(getattr(good, field), how)})
    try:
        sim.set_state(bad)
    except cm.InputError as err:
        assert_house_message(err)
        assert same(sim.get_state(), good)
        return
    taken = sim.get_state()
    try:  # taken: it is a state the simulator can go on from, stops cleanly, or (at the last time
        sim.advance(sim.t + 0.01)  # allowed, 1e7 s) refuses to go past it, changing nothing
    except cm.StepError:
        pass
    except cm.InputError as err:
        assert_house_message(err)
        assert same(sim.get_state(), taken)


# any name but advance's own parameters (t_end, rollback): advance(1.0, **{"t_end": 0.0}) is Python's
# TypeError for a doubled argument before advance runs (found by the long mode), not an input
INPUT_VALUES = st.dictionaries(st.one_of(st.sampled_from(INPUT_NAMES),
                                         st.text(max_size=6).filter(lambda n: n not in ("t_end", "rollback"))),
                               NUMBERS, max_size=3)


@settings(max_examples=examples(300, long=10_000))
@given(t_end=TIMES, inputs=INPUT_VALUES)
def test_advance_takes_a_step_or_changes_nothing(running, t_end, inputs):
    sim, good = running
    sim.set_state(good)
    try:
        out = sim.advance(t_end, **inputs)
    except cm.InputError as err:
        assert_house_message(err)
        assert same(sim.get_state(), good)
    except cm.StepError:
        pass
    else:
        assert sim.t == float(t_end) and all(math.isfinite(v) for v in out.values())


SCHEDULES = st.one_of(
    st.none(), SCALARS,
    st.lists(st.one_of(st.tuples(st.floats(0.2, 1.0), INPUT_VALUES), st.tuples(TIMES, INPUT_VALUES),
                       st.tuples(SCALARS), SCALARS), max_size=4),
)


@settings(max_examples=examples(200, long=10_000))
@given(t_end=TIMES, output_step=st.one_of(st.floats(0.005, 0.5), NUMBERS),
       schedule=SCHEDULES)
def test_run_records_a_history_or_changes_nothing(running, t_end, output_step, schedule):
    sim, good = running
    sim.set_state(good)
    try:
        history = sim.run(t_end, output_step=output_step, schedule=schedule)
    except cm.InputError as err:
        assert_house_message(err)
        assert same(sim.get_state(), good)
    except cm.StepError as err:
        assert err.history is not None
    else:
        values = np.column_stack([history[name] for name in history if name != "state"])
        assert np.all(np.isfinite(values))
