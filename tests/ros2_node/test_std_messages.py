"""The node's standard-message topics (issue 16 parts 1 and 2), the node in its own process and
std_client.py in another, over loopback only (a private network namespace, ROS_DOMAIN_ID 58)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_sandbox import domain
from test_node import run_node_with_client

import crane_model as cm


@pytest.fixture(scope="module")
def std_session(tmp_path_factory):
    import test_node

    tmp = tmp_path_factory.mktemp("std")
    env = test_node.ENV
    test_node.ENV = {**env, "ROS_DOMAIN_ID": domain("58")}  # not test_node.py's 57: they may run at once
    try:
        result, log = run_node_with_client(tmp, "-p", "load_start:=hanging", "-p", "base_motion:=input",
                                           "-p", "hoist_drive:=kinematic", "-p", "command_timeout:=0.5",
                                           client_script="std_client.py", timeout=150.0)
    finally:
        test_node.ENV = env
    assert "error" not in result, f"{result}\nnode log:\n{log[-3000:]}"
    return result, log


def test_joint_states_carry_the_joints_with_their_efforts_and_frames(std_session):
    result, _ = std_session
    model = cm.compile_model(cm.load_spec(), "K1W1J1")
    sdes = [n for n in model.coordinate_names[:model.n_struct] if n != "psi"]
    assert result["names"] == ["slew", "luffing", "luffing_winch", "hoist_drum", *sdes]
    assert result["n_position"] == len(result["names"])
    assert result["frames"] == ["crane_base", "world", "world", "load"]
    spec = cm.load_spec()
    # the drum holds one fall of the hanging 10 t on its radius; a hanging load swings a little
    # (the base input is 0 but the start is the static state), hence 2 %
    assert result["efforts"][3] == pytest.approx(10000 * 9.81 / spec.hoist_rope.reeving * spec.hoist.drum_radius,
                                                 rel=0.02)
    assert result["efforts"][2] > 1e5  # the luffing rope's tension, ~570 kN
    assert max(abs(e) for e in result["efforts"][4:]) > 1e6  # the sdes' bending moments under self-weight


def test_hook_load_is_the_rope_force_along_the_falls(std_session):
    result, _ = std_session
    assert math.hypot(*result["hook"]) == pytest.approx(result["force"], rel=0.02)  # one update apart
    assert result["hook"][2] > 0.99 * result["force"]  # the falls hang about vertically
    assert result["on_deck"] is False


def test_velocity_controller_commands_drive_the_hoist_and_bad_ones_are_dropped(std_session):
    result, log = std_session
    # 2 s at 0.5 m/s = 1 m (the ramp up loses 0.5^2 / (2 * 1.4) m, the ramp down after the stop gains
    # as much); less up to 0.05 m for the first ~0.1 s before DDS has matched the new publisher, and the
    # load's bounce on the elastic rope (+-0.07 m, test_node.py) either way
    assert 0.85 <= result["rise"] <= 1.08
    assert result["dropped"] == 4 and "dropped a message on ~/velocity_controller/commands" in log


def test_a_silent_base_source_is_extrapolated_then_held_never_snapped_to_zero(std_session):
    result, log = std_session
    assert result["dropped_base"] == [0, 0]
    h0 = result["heave_at_silence"]
    assert h0 > 0.2  # it rose with the odometry for 1.5 s at 0.2 m/s
    track = result["track"]
    # within command_timeout (0.5 s of wall time = simulated time at factor 1) it goes on at 0.2 m/s:
    # the slope of a line fitted over 0.15 to 0.35 s after the client went silent (the ends left out:
    # the last messages arrive ~0.1 s late, and the timeout ends by 0.6 s); 10 % for the 2 mm steps of
    # the 10 ms updates over the 0.2 s window
    mid = np.array([(s, h) for s, h in track if 0.15 <= s <= 0.35])
    assert len(mid) > 10
    assert np.polyfit(mid[:, 0], mid[:, 1], 1)[0] == pytest.approx(0.2, rel=0.1)
    late = [h for s, h in track if s >= 1.5]
    assert late and max(late) - min(late) < 1e-9 and min(late) > h0  # held at rest, not back to 0
    assert "silent for more than command_timeout" in log


def test_velocity_controller_joints_are_checked_by_name():
    from ros2_node.node import check_node_parameter
    from ros2_node.std_messages import parse_joint_order

    assert parse_joint_order("hoist, slew") == ("hoist_speed_cmd", "slew_speed_cmd")
    for bad, why in (("hoist,winch", "unknown joint 'winch'"), ("slew,slew", "a joint named twice"),
                     ("", "unknown joint ''")):
        with pytest.raises(cm.InputError, match=f"`velocity_controller_joints`: {why}.*got {bad!r}"):
            check_node_parameter("velocity_controller_joints", bad)


def test_the_lifecycle_node_is_chosen_by_flag_or_parameter():
    from ros2_node.node import lifecycle_requested

    assert lifecycle_requested(["crane-sim", "--lifecycle", "--ros-args", "-p", "x:=1"]) == \
        (True, ["crane-sim", "--ros-args", "-p", "x:=1"])
    assert lifecycle_requested(["crane-sim", "--ros-args", "-p", "lifecycle:=true"])[0]
    assert not lifecycle_requested(["crane-sim", "--ros-args", "-p", "lifecycle:=false"])[0]
    assert not lifecycle_requested(["crane-sim"])[0]


def test_odometry_twist_is_taken_in_the_child_frame_and_accel_in_its_own():
    """nav_msgs/Odometry gives the twist in child_frame_id's axes: a base yawed by 0.3 rad moving at
    1 m/s along its own x moves along (cos 0.3, sin 0.3, 0) in world; an AccelStamped in crane_base
    axes turns the same way, one in world stays; a wrong frame is refused by name."""
    from geometry_msgs.msg import AccelStamped
    from nav_msgs.msg import Odometry

    from ros2_node.node import accel_world, odometry_state

    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "world", "crane_base"
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(0.15), math.cos(0.15)
    msg.twist.twist.linear.x = 1.0
    msg.twist.twist.angular.z = 0.1
    state = odometry_state(msg)
    np.testing.assert_allclose(state[2], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-15)
    np.testing.assert_allclose(state[3], [0.0, 0.0, 0.1], atol=1e-15)  # about z, unchanged by a yaw
    acc = AccelStamped()
    acc.header.frame_id = "crane_base"
    acc.accel.linear.x = 2.0
    np.testing.assert_allclose(accel_world(acc, state)[0], [2 * math.cos(0.3), 2 * math.sin(0.3), 0.0], atol=1e-15)
    acc.header.frame_id = "world"
    np.testing.assert_allclose(accel_world(acc, state)[0], [2.0, 0.0, 0.0])
    msg.header.frame_id = "map"
    with pytest.raises(ValueError, match="header.frame_id 'map'"):
        odometry_state(msg)
