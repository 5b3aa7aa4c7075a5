"""Client of tests/ros2_node/test_std_messages.py: drives the node through its standard-message
topics (~/velocity_controller/commands, ~/in/base_odometry, ~/in/base_accel) and reads ~/out/.

Prints one JSON object with what it measured; the test asserts on it.
"""

from __future__ import annotations

import json
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, WrenchStamped
from nav_msgs.msg import Odometry
from ros_client import reporting_errors, spin_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray

NS = "/crane_sim"


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("crane_std_client")
    seen: dict = {"t": None, "diag": {}}

    def keep(key):
        return lambda msg: seen.__setitem__(key, msg)

    def on_odom(msg: Odometry):
        seen["odom"] = msg
        seen["t"] = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    node.create_subscription(Odometry, f"{NS}/out/load_odometry", on_odom, 10)
    node.create_subscription(JointState, f"{NS}/out/joint_states", keep("joints"), 10)
    node.create_subscription(WrenchStamped, f"{NS}/out/hook_load", keep("hook"), 10)
    node.create_subscription(Bool, f"{NS}/out/load_on_deck", keep("deck"), 10)
    node.create_subscription(Float64, f"{NS}/hoist_rope_force", keep("force"), 10)
    node.create_subscription(Float64, f"{NS}/base_heave", keep("heave"), 10)
    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: seen.__setitem__("diag", {kv.key: kv.value for kv in m.status[0].values}), 10)
    velocity = node.create_publisher(Float64MultiArray, f"{NS}/velocity_controller/commands", 10)
    odom_pub = node.create_publisher(Odometry, f"{NS}/in/base_odometry", 10)
    accel_pub = node.create_publisher(AccelStamped, f"{NS}/in/base_accel", 10)

    def until(cond, wall=60.0, publish=None):
        spin_until(node, cond, wall, publish)

    until(lambda: all(k in seen for k in ("odom", "joints", "hook", "deck", "force", "heave")))
    j, h = seen["joints"], seen["hook"]
    result: dict = {"names": list(j.name), "frames": [j.header.frame_id, h.header.frame_id,
                                                      seen["odom"].header.frame_id, seen["odom"].child_frame_id],
                    "efforts": list(j.effort), "n_position": len(j.position),
                    "hook": [h.wrench.force.x, h.wrench.force.y, h.wrench.force.z], "force": seen["force"].data,
                    "on_deck": seen["deck"].data}
    z0, t0 = seen["odom"].pose.pose.position.z, seen["t"]
    # 1. ros2_control style: hoist at 0.5 m/s for 2 s of simulated time, then stop
    until(lambda: seen["t"] >= t0 + 2.0, publish=lambda: velocity.publish(Float64MultiArray(data=[0.0, 0.0, 0.5])))
    t1 = seen["t"]
    until(lambda: seen["t"] >= t1 + 1.0, publish=lambda: velocity.publish(Float64MultiArray(data=[0.0, 0.0, 0.0])))
    result["rise"] = seen["odom"].pose.pose.position.z - z0
    for data in ([0.5], [0.0, float("nan"), 0.0], [0.0, 0.0, 99.0], [1.0, 2.0, 3.0, 4.0]):
        velocity.publish(Float64MultiArray(data=data))
        rclpy.spin_once(node, timeout_sec=0.05)
    t2 = seen["t"]
    until(lambda: seen["t"] >= t2 + 1.2)
    result["dropped"] = int(seen["diag"].get("dropped_velocity_controller/commands", "-1"))
    # 2. base motion as nav_msgs/Odometry (twist in crane_base axes) + AccelStamped: rising at 0.2 m/s
    start = seen["t"]

    def send_base():
        s = seen["t"] - start
        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = "world", "crane_base"
        msg.pose.pose.position.z = 0.2 * s
        msg.pose.pose.orientation.w = 1.0
        msg.twist.twist.linear.z = 0.2
        odom_pub.publish(msg)
        acc = AccelStamped()
        acc.header.frame_id = "crane_base"
        accel_pub.publish(acc)
        time.sleep(0.02)

    until(lambda: seen["t"] >= start + 1.5, publish=send_base)
    silent = seen["t"]
    result["heave_at_silence"] = seen["heave"].data
    track = []
    until(lambda: seen["t"] >= silent + 2.5, publish=lambda: track.append((seen["t"] - silent, seen["heave"].data)))
    result["track"] = track
    result["dropped_base"] = [int(seen["diag"].get(f"dropped_in/{k}", "0")) for k in ("base_odometry", "base_accel")]
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    reporting_errors(main)
