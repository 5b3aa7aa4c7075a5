"""Lift the load to a target height and hold it against the base heave: a ROS 2 controller for crane_sim.

    export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=57
    crane-sim node --ros-args -p load_start:=hanging -p hoist_drive:=kinematic -p base_motion:=paper_eq38 &
    python examples/ros2/heave_compensation.py --lift 2

A separate node.  It reads ``/crane_sim/load_z`` and the crane base's
vertical velocity ``/crane_sim/base_heave_rate`` (what a motion reference
unit on the platform measures) and publishes ``/crane_sim/hoist_speed_cmd``
at 50 Hz: the base velocity fed forward against the heave (paying out while
the base rises) plus a gentle proportional height loop, clipped to the
hoist's speed limit.  It reports the height error once a second.
"""

from __future__ import annotations

import argparse

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64

GAIN = 0.3  # 1/s: hook speed per metre of height error (above about 0.5 the load and rope start to swing)
SPEED_LIMIT = 2.0  # m/s, the reference crane's hoist


class HeaveCompensation(Node):
    def __init__(self, lift: float, crane: str):
        super().__init__("heave_compensation")
        self.lift = lift
        self.target: float | None = None
        self.z: float | None = None
        self.heave_rate = 0.0
        self.create_subscription(Float64, f"{crane}/load_z", self._on_z, 10)
        self.create_subscription(Float64, f"{crane}/base_heave_rate", lambda m: setattr(self, "heave_rate", m.data), 10)
        self.command = self.create_publisher(Float64, f"{crane}/hoist_speed_cmd", 10)
        self.create_timer(0.02, self._control)
        self.create_timer(1.0, self._report)

    def _on_z(self, msg: Float64) -> None:
        self.z = msg.data
        if self.target is None:
            self.target = msg.data + self.lift

    def _control(self) -> None:
        if self.z is None:
            return
        demand = GAIN * (self.target - self.z) - self.heave_rate
        self.command.publish(Float64(data=max(-SPEED_LIMIT, min(SPEED_LIMIT, demand))))

    def _report(self) -> None:
        if self.z is not None:
            error = self.z - self.target
            self.get_logger().info(f"load z {self.z:.3f} m, target {self.target:.3f} m, error {error:+.3f} m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lift", type=float, default=2.0, help="height to lift the load by, m (default 2)")
    parser.add_argument("--crane", default="/crane_sim", help="the crane node's namespace and name")
    args, ros_args = parser.parse_known_args()
    rclpy.init(args=ros_args)
    node = HeaveCompensation(args.lift, args.crane)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
