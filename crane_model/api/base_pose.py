"""The base motion inputs (``base_x`` ... ``base_yaw_ddot``) from a pose, a twist and an acceleration
given as a vessel's motion reference unit or a ROS ``nav_msgs/Odometry`` gives them.

The core's base motion (``kinematics.euler_frame``) is a displacement of the pedestal foot in the
inertial frame {0} and the angles roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll) (REP-103's
fixed-axis roll-pitch-yaw), with their first and second time derivatives.  A pose gives the angles
from its quaternion; an angular velocity w (in {0}) gives the angle rates through w = E(angles) rates,
where E's columns are the axes of the three rotations in {0} (roll's Rz Ry e_x, pitch's Rz e_y, yaw's
e_z); an angular acceleration gives the second derivatives through alpha = E rates' + E' rates.
Plain numpy: this is for adapters (the ROS node), not for the kernels.
"""

from __future__ import annotations

import math

import numpy as np

from ..signals import BASE_DOFS


def rpy_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad) of a unit quaternion, R = Rz(yaw) Ry(pitch) Rx(roll); the quaternion is
    normalised first (a non-finite or zero one raises ValueError)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"not a rotation: quaternion ({x!r}, {y!r}, {z!r}, {w!r})")
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): the base's axes {A} in {0} (as ``kinematics.euler_frame``)."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), \
        math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _rate_matrix(pitch: float, yaw: float) -> np.ndarray:
    """E of w = E (roll', pitch', yaw'): the rotation axes in {0} as columns."""
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def base_inputs(position, quaternion, velocity, angular_velocity, acceleration=(0.0, 0.0, 0.0),
                angular_acceleration=(0.0, 0.0, 0.0)) -> dict[str, float]:
    """The 18 ``base_*`` inputs of a base pose (``position`` of the pedestal foot's displacement in
    {0}, ``quaternion`` x, y, z, w of {A} in {0}) and its velocity, angular velocity, acceleration and
    angular acceleration, all four in {0} axes.  Raises ValueError at gimbal lock (|pitch| = pi/2,
    far outside the inputs' range)."""
    roll, pitch, yaw = rpy_from_quaternion(*quaternion)
    if abs(math.cos(pitch)) < 1e-6:
        raise ValueError(f"pitch {pitch!r} rad: roll and yaw rates are undefined at +-pi/2")
    E = _rate_matrix(pitch, yaw)
    rates = np.linalg.solve(E, np.asarray(angular_velocity, float))
    rd, pd, yd = rates
    # E' rates: the derivatives of the axes a2 = Rz e_y and a3 = Rz Ry e_x (kinematics.euler_frame)
    a2 = E[:, 1]
    a3 = E[:, 0]
    a2d = np.cross([0.0, 0.0, yd], a2)
    a3d = np.cross(np.array([0.0, 0.0, yd]) + pd * a2, a3)
    accs = np.linalg.solve(E, np.asarray(angular_acceleration, float) - (rd * a3d + pd * a2d))
    values = [*np.asarray(position, float), roll, pitch, yaw]
    rate_values = [*np.asarray(velocity, float), *rates]
    acc_values = [*np.asarray(acceleration, float), *accs]
    out: dict[str, float] = {}
    for i, dof in enumerate(BASE_DOFS):
        out[f"base_{dof}"] = float(values[i])
        out[f"base_{dof}_dot"] = float(rate_values[i])
        out[f"base_{dof}_ddot"] = float(acc_values[i])
    return out
