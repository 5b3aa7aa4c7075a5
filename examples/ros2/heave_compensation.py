"""Lift the load to a target height and hold it against the base heave: a ROS 2 controller for crane_sim.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=57 crane-sim node --ros-args \\
        -p load_start:=hanging -p hoist_drive:=kinematic -p base_motion:=paper_eq38 &
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=57 python examples/ros2/heave_compensation.py --lift 2

A separate node: it reads ``/crane_sim/load_z`` and ``/crane_sim/boom_head_z``
and publishes ``/crane_sim/hoist_speed_cmd`` at 50 Hz: a proportional height
loop plus the boom head's vertical velocity (from its position, filtered) fed
forward against the heave, a simple heave compensation clipped to the hoist's
speed limit.  It reports the height error once a second.  With the heave of
eq. (38) (1.5 m at 0.785 rad/s, up to 1.18 m/s) the 0.7 m/s hoist saturates,
so the compensation reduces the load's heave rather than cancelling it.
"""

from __future__ import annotations

import argparse

import rclpy
from rclpy.node import Node
from std_msgs.msg import Float64

GAIN = 0.8  # 1/s: hook speed demand per metre of height error
SPEED_LIMIT = 0.7  # m/s, the reference crane's hoist


class HeaveCompensation(Node):
    def __init__(self, lift: float, crane: str):
        super().__init__("heave_compensation")
        self.lift = lift
        self.target: float | None = None
        self.z: float | None = None
        self.head: tuple[float, float] | None = None  # (time, z) of the last boom-head sample
        self.head_speed = 0.0
        self.create_subscription(Float64, f"{crane}/load_z", self._on_z, 10)
        self.create_subscription(Float64, f"{crane}/boom_head_z", self._on_head, 10)
        self.command = self.create_publisher(Float64, f"{crane}/hoist_speed_cmd", 10)
        self.create_timer(0.02, self._control)
        self.create_timer(1.0, self._report)

    def _on_z(self, msg: Float64) -> None:
        self.z = msg.data
        if self.target is None:
            self.target = msg.data + self.lift

    def _on_head(self, msg: Float64) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        if self.head is not None and now > self.head[0]:
            rate = (msg.data - self.head[1]) / (now - self.head[0])
            self.head_speed += 0.2 * (rate - self.head_speed)  # first-order filter of the difference
        self.head = (now, msg.data)

    def _control(self) -> None:
        if self.z is None:
            return
        demand = GAIN * (self.target - self.z) - self.head_speed
        self.command.publish(Float64(data=max(-SPEED_LIMIT, min(SPEED_LIMIT, demand))))

    def _report(self) -> None:
        if self.z is not None:
            self.get_logger().info(f"load z {self.z:.3f} m, target {self.target:.3f} m, "
                                   f"error {self.z - self.target:+.3f} m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lift", type=float, default=2.0, help="height to lift the load by, m (default 2)")
    parser.add_argument("--crane", default="/crane_sim", help="the crane node's namespace and name")
    args, ros_args = parser.parse_known_args()
    rclpy.init(args=ros_args)
    node = HeaveCompensation(args.lift, args.crane)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
