"""The limits a real crane has (issue 11): luffing end stops and the hoist's upper (anti-two-block)
and lower (last wraps on the drum) limits stop their drive, and the outputs say so.

Before them the boom luffed past vertical (2.5 rad) and hoisting at 2 m/s pulled the hook over the
boom-head sheave with eta up to 1145.
"""

from __future__ import annotations

import numpy as np
import pytest

import crane_model as cm


@pytest.fixture(scope="module")
def spec():
    return cm.load_spec()


@pytest.fixture(scope="module")
def model(spec):
    return cm.compile_model(spec, "K1W1J1")


def clearance(history) -> np.ndarray:
    head = np.stack([history["boom_head_x"], history["boom_head_y"], history["boom_head_z"]])
    hook = np.stack([history["load_x"], history["load_y"], history["load_z"]])
    return np.linalg.norm(head - hook, axis=0)


def test_luffing_stops_at_both_end_stops_and_backs_off_again(model, spec):
    stops = spec.luffing_winch
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    up = sim.run(90.0, output_step=0.1, schedule=[(0.0, {"luff_speed_cmd": 0.5})])
    assert stops.maximum_boom_angle <= up["boom_luff_angle"][-1] < stops.maximum_boom_angle + 0.005
    assert up["boom_luff_angle"].max() < stops.maximum_boom_angle + 0.005  # no overshoot past the stop
    assert up["luff_limit"][-1] == 1.0 and up["luff_limit"][0] == 0.0
    down = sim.run(260.0, output_step=0.1, schedule=[(90.0, {"luff_speed_cmd": -0.5})])
    assert down["luff_limit"][5] == 0.0  # backing away from a stop is allowed at once
    assert stops.minimum_boom_angle - 0.01 < down["boom_luff_angle"].min() <= stops.minimum_boom_angle
    assert down["luff_limit"][-1] == -1.0


@pytest.mark.parametrize("drive,overshoot", [("kinematic", 0.01), ("torque", 0.3)])
def test_hoisting_stops_short_of_the_boom_head(model, spec, drive, overshoot):
    """Anti-two-block: full speed up (2 m/s) stops the hook two_block_clearance below the sheave; the
    kinematic drive slows down so as to stop there, the torque drive brakes when the switch trips."""
    sim = cm.Simulator(model, load_start="hanging", hanging_rope_length=12.0, base_motion="none", hoist_drive=drive)
    history = sim.run(12.0, output_step=0.02, schedule=[(0.0, {"hoist_speed_cmd": 2.0})])
    gap = clearance(history)
    limit = spec.hoist.two_block_clearance
    assert gap.min() > limit - overshoot
    assert gap[-1] < limit + 0.05  # and it does get there
    assert history["hoist_limit"][-1] == 1.0
    assert abs(history["hoist_drum_speed"][-1]) < 1e-9  # the drive stopped (the load may still bounce)
    assert history["dynamic_coefficient"].max() < 2.0


def test_lowering_stops_at_the_last_wraps(model, tmp_path):
    path = tmp_path / "short_rope.toml"
    path.write_text("[hoist]\nrope_length = 160.0\nminimum_wraps = 3.0\n")
    spec = cm.load_spec(path)
    sim = cm.Simulator(cm.compile_model(spec, "K1W1J1"), load_start="hanging", hanging_rope_length=20.0,
                       base_motion="none", hoist_drive="kinematic")
    longest = 160.0 - 3.0 * 2 * np.pi * spec.hoist.drum_radius
    history = sim.run(60.0, output_step=0.05, schedule=[(0.0, {"hoist_speed_cmd": -1.0})])
    assert history["hoist_rope_length"].max() <= longest + 0.02
    assert history["hoist_rope_length"][-1] > longest - 0.05
    assert history["hoist_limit"][-1] == -1.0
    assert abs(history["hoist_drum_speed"][-1]) < 1e-9


def test_a_start_beyond_a_limit_is_refused(model, spec):
    with pytest.raises(cm.InputError, match=r"^`initial_boom_angle`: beyond the luffing end stops"):
        cm.Simulator(model, initial_boom_angle=spec.luffing_winch.maximum_boom_angle + 0.02)
    with pytest.raises(cm.InputError, match=r"^`hanging_rope_length`: the hook would start within the two-block"):
        cm.Simulator(model, load_start="hanging", hanging_rope_length=1.5)
    short = cm.compile_model(cm.load_spec(overrides={"hoist": {"rope_length": 160.0}}), "K1W1J1")
    with pytest.raises(cm.InputError, match=r"^`hanging_rope_length`: the start needs \d+\.?\d* m of hoist rope"):
        cm.Simulator(short, load_start="hanging", hanging_rope_length=80.0)
    with pytest.raises(cm.InputError, match=r"^`rope_slack`: the start needs"):
        cm.Simulator(short, load_start="deck")


def test_a_state_restored_at_a_limit_repeats_exactly(model):
    sim = cm.Simulator(model, load_start="hanging", hanging_rope_length=5.0, base_motion="none",
                       hoist_drive="kinematic")
    sim.advance(2.0, hoist_speed_cmd=2.0)
    saved = sim.get_state()
    first = sim.advance(3.0)
    sim.set_state(saved)
    again = sim.advance(3.0)
    assert first == again
