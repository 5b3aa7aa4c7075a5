"""A sea state's waves moving the base and the deck (crane_model.with_sea): the motion is the sum of
the components, with analytic rates, and a sea of no components changes nothing."""

import math

import numpy as np
import pytest

import crane_model as cm

PARAMS = dict(load_start="hanging", hanging_rope_length=25.0, base_motion="none", hoist_drive="kinematic")


@pytest.fixture(scope="module")
def model():
    return cm.compile_model(cm.load_spec(), "K1W1J1")


def _one_component(amplitude_sin, amplitude_cos, frame, dof, omega=0.7, phase=0.3):
    base = np.zeros((1, 6, 2))
    deck = np.zeros((1, 6, 2))
    (base if frame == "base" else deck)[0, dof] = (amplitude_sin, amplitude_cos)
    return [omega], [phase], base, deck


def test_the_base_heaves_as_the_component_says_with_analytic_rates(model):
    omega, phase = 0.7, 0.3
    sea = cm.with_sea(model, *_one_component(0.4, -0.25, "base", 2, omega, phase))
    sim = cm.Simulator(sea, **PARAMS)
    for t in (0.5, 1.25, 3.0):
        out = sim.advance(t)
        arg = omega * t + phase
        assert out["base_heave"] == pytest.approx(0.4 * math.sin(arg) - 0.25 * math.cos(arg), abs=1e-12)
        assert out["base_heave_rate"] == pytest.approx(omega * (0.4 * math.cos(arg) + 0.25 * math.sin(arg)),
                                                       abs=1e-12)


def test_several_components_add_up(model):
    rng = np.random.default_rng(3)
    n = 12
    omega = rng.uniform(0.3, 1.5, n)
    phase = rng.uniform(0, 2 * np.pi, n)
    base = np.zeros((n, 6, 2))
    base[:, 2] = rng.normal(0, 0.05, (n, 2))
    sim = cm.Simulator(cm.with_sea(model, omega, phase, base, np.zeros((n, 6, 2))), **PARAMS)
    t = 2.0
    arg = omega * t + phase
    expected = np.sum(base[:, 2, 0] * np.sin(arg) + base[:, 2, 1] * np.cos(arg))
    assert sim.advance(t)["base_heave"] == pytest.approx(expected, abs=1e-12)


def test_a_deck_component_moves_the_deck_as_the_specs_harmonic_does(model):
    """The same heave given as a deck harmonic of the spec and as a sea component: the same lift."""
    from dataclasses import replace

    from crane_model.api.spec import Harmonic

    spec = model.spec
    harmonic = Harmonic(dof="z", amplitude=0.5, omega=0.8, phase=0.2)
    by_spec = cm.compile_model(replace(spec, deck_motion=replace(spec.deck_motion, harmonics=(harmonic,))), "K1W1J1")
    by_sea = cm.with_sea(model, *_one_component(0.5, 0.0, "deck", 2, 0.8, 0.2))
    params = dict(load_start="deck", rope_slack=0.3, base_motion="none", hoist_drive="torque")
    schedule = [(0.0, {"hoist_speed_cmd": 0.5})]
    a = cm.Simulator(by_spec, **params).run(4.0, schedule=schedule)
    b = cm.Simulator(by_sea, **params).run(4.0, schedule=schedule)
    assert np.allclose(a["load_z"], b["load_z"], rtol=0, atol=1e-9)
    assert np.allclose(a["hoist_rope_force"], b["hoist_rope_force"], rtol=1e-9, atol=1e-3)
    assert np.ptp(a["load_z"][:50]) > 0.1  # the deck did move the resting load


def test_no_components_change_nothing(model):
    empty = cm.with_sea(model, [], [], np.zeros((0, 6, 2)), np.zeros((0, 6, 2)))
    params = dict(load_start="deck", hoist_drive="torque", base_motion="paper_eq33")
    a = cm.Simulator(model, **params).run(2.0, schedule=[(0.0, {"hoist_speed_cmd": 0.7})])
    b = cm.Simulator(empty, **params).run(2.0, schedule=[(0.0, {"hoist_speed_cmd": 0.7})])
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not empty.kernel.sea_response.flags.writeable and model.kernel.sea_omega.shape == (0,)


@pytest.mark.parametrize("change,fragment", [
    (lambda o, p, b, d: ([-1.0], p, b, d), "`omega`: out of range"),
    (lambda o, p, b, d: (o, [0.1, 0.2], b, d), "`phase`: not 1 finite phases"),
    (lambda o, p, b, d: (o, p, b[:, :3], d), "`base_response`: not (1, 6, 2)"),
    (lambda o, p, b, d: (o, p, b, d * np.nan), "`deck_response`: not (1, 6, 2) finite"),
    (lambda o, p, b, d: (o, p, b + 80.0, d), "`base_response`: dof 0 (x) may reach"),
])
def test_bad_sea_tables_are_refused_by_name(model, change, fragment):
    with pytest.raises(cm.InputError) as err:
        cm.with_sea(model, *change(*_one_component(0.1, 0.0, "base", 2)))
    assert fragment in str(err.value)
