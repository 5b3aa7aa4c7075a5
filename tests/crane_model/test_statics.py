"""Newton's static initial state (section 2.4)."""

import numpy as np
import pytest

import crane_model as cm


@pytest.mark.parametrize("name,load_start", [("K3W3J3", "hanging"), ("K1W1J1", "deck"), ("K0W0J0", "hanging")])
def test_released_static_state_stays_still(name, load_start):
    model = cm.compile_model(cm.load_spec(), name)
    sim = cm.Simulator(model, load_start=load_start, base_motion="none", hoist_drive="kinematic")
    start = sim.outputs()
    hist = sim.run(2.0, output_step=0.01)
    speed = np.sqrt(hist["load_vx"] ** 2 + hist["load_vy"] ** 2 + hist["load_vz"] ** 2)
    assert speed.max() < 1e-5
    assert abs(hist["boom_angle"][-1] - start["boom_angle"]) < 1e-9
    assert np.abs(sim.y[model.nq :]).max() < 1e-5


def test_static_state_meets_its_targets():
    model = cm.compile_model(cm.load_spec(), "K2W2J2")
    sim = cm.Simulator(model, load_start="hanging", hanging_rope_length=25.0, initial_boom_angle=0.6,
                       base_motion="none")
    out = sim.outputs()
    head = np.array([out["boom_head_x"], out["boom_head_y"], out["boom_head_z"]])
    hook = np.array([out["load_x"], out["load_y"], out["load_z"]])
    assert np.linalg.norm(head - hook) == pytest.approx(25.0, abs=1e-9)
    assert out["boom_angle"] == pytest.approx(0.6, abs=1e-12)


def test_deck_start_has_the_requested_slack():
    spec = cm.load_spec()
    model = cm.compile_model(spec, "K1W1J1")
    sim = cm.Simulator(model, load_start="deck", rope_slack=0.75, base_motion="none")
    out = sim.outputs()
    assert out["load_on_deck"] and out["hoist_rope_force"] == 0.0
    # the load rests on the deck contact spring with its weight
    assert out["load_z"] == pytest.approx(spec.deck.height - 1e4 * 9.81 / spec.deck.stiffness, abs=1e-9)
    assert sim.workspace.scal[1] == pytest.approx(-0.75, abs=1e-9)  # hoist rope elongation


def test_moving_base_start_is_quasi_static():
    """With the base accelerating at t0 the structure starts at rest relative to it: no start transient."""
    model = cm.compile_model(cm.load_spec(), "K2W2J2")
    sim = cm.Simulator(model, load_start="hanging", base_motion="paper_eq33", hoist_drive="kinematic")
    y0 = sim.y
    sim.advance(0.05)
    # relative flexible coordinates barely move in 50 ms (a jump start would move them ~1e-4)
    assert np.abs(sim.y[: model.n_struct] - y0[: model.n_struct]).max() < 2e-6
