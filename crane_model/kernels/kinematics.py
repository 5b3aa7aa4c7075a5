"""Homogeneous-transform kinematics helpers and prescribed 6-DOF motions.

Rotations follow the paper's homogeneous transforms (eqs. 2-3): a frame's
rotation matrix maps its own coordinates into its parent's.  Prescribed 6-DOF
motions (crane base {A}, supply-vessel deck) are sums of harmonics per degree
of freedom, or (for the base) values given from outside with their rates.
Euler angles are applied as R = Rz(yaw) Ry(pitch) Rx(roll).

Everything here is compiled with numba and allocation-free: results go into
arrays the caller owns.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit import KERNEL

DOF_INDEX = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}

# base_in layout (base_motion = "input"): t_ref, 6 positions, 6 rates, 6 accelerations
BASE_IN_SIZE = 19


@njit(**KERNEL, inline="always")
def axis_rotation(x, y, z, angle, out):
    """Rodrigues' formula: rotation by ``angle`` about the unit axis (x, y, z) (3x3 into out)."""
    c = math.cos(angle)
    s = math.sin(angle)
    k = 1.0 - c
    out[0, 0] = c + k * x * x
    out[0, 1] = k * x * y - s * z
    out[0, 2] = k * x * z + s * y
    out[1, 0] = k * y * x + s * z
    out[1, 1] = c + k * y * y
    out[1, 2] = k * y * z - s * x
    out[2, 0] = k * z * x - s * y
    out[2, 1] = k * z * y + s * x
    out[2, 2] = c + k * z * z


@njit(**KERNEL, inline="always")
def harmonic_rows(harmonics, first, last, t, eta):
    """Sum of harmonics ``amplitude sin(omega t + phase)`` per degree of freedom over the rows
    ``first:last`` of ``harmonics``.

    ``harmonics`` rows: (dof index, amplitude, omega, phase).  Writes the six
    values and their first and second time derivatives into rows 0, 1, 2 of
    ``eta`` (3 x 6).
    """
    for i in range(6):
        eta[0, i] = 0.0
        eta[1, i] = 0.0
        eta[2, i] = 0.0
    for r in range(first, last):
        d = int(harmonics[r, 0])
        a = harmonics[r, 1]
        w = harmonics[r, 2]
        arg = w * t + harmonics[r, 3]
        s = math.sin(arg)
        eta[0, d] += a * s
        eta[1, d] += a * w * math.cos(arg)
        eta[2, d] -= a * w * w * s


@njit(**KERNEL, inline="always")
def harmonic_motion(harmonics, t, eta):
    """:func:`harmonic_rows` over every row of ``harmonics``."""
    harmonic_rows(harmonics, 0, harmonics.shape[0], t, eta)


@njit(**KERNEL, inline="always")
def input_motion(base_in, t, eta):
    """Base motion given from outside, held over a communication step.

    Position, rate and acceleration given at ``t_ref`` are extrapolated with
    constant acceleration, so the three stay consistent within the step.
    """
    dt = t - base_in[0]
    for i in range(6):
        p = base_in[1 + i]
        v = base_in[7 + i]
        a = base_in[13 + i]
        eta[0, i] = p + v * dt + 0.5 * a * dt * dt
        eta[1, i] = v + a * dt
        eta[2, i] = a


@njit(**KERNEL, inline="always")
def euler_frame(eta, ox, oy, oz, R, f, k):
    """Pose, angular velocity/acceleration and origin velocity/acceleration of a
    frame moved by 6-DOF motion ``eta`` (rows: values, rates, accelerations of
    x, y, z, roll, pitch, yaw) from (ox, oy, oz), into ``R[k]`` and ``f[k]``
    (rows of f[k]: position, velocity, angular velocity, angular acceleration,
    acceleration)."""
    f[k, 0, 0] = ox + eta[0, 0]
    f[k, 0, 1] = oy + eta[0, 1]
    f[k, 0, 2] = oz + eta[0, 2]
    for i in range(3):
        f[k, 1, i] = eta[1, i]
        f[k, 4, i] = eta[2, i]
    if eta[0, 3] == 0.0 and eta[0, 4] == 0.0 and eta[0, 5] == 0.0 and eta[1, 3] == 0.0 and eta[1, 4] == 0.0 \
            and eta[1, 5] == 0.0 and eta[2, 3] == 0.0 and eta[2, 4] == 0.0 and eta[2, 5] == 0.0:
        for i in range(3):  # translation only (pure heave, a still deck): no trigonometry
            f[k, 2, i] = 0.0
            f[k, 3, i] = 0.0
            for j in range(3):
                R[k, i, j] = 1.0 if i == j else 0.0
        return
    cr, sr = math.cos(eta[0, 3]), math.sin(eta[0, 3])
    cp, sp = math.cos(eta[0, 4]), math.sin(eta[0, 4])
    cy, sy = math.cos(eta[0, 5]), math.sin(eta[0, 5])
    # R = Rz(yaw) Ry(pitch) Rx(roll)
    R[k, 0, 0] = cy * cp
    R[k, 0, 1] = cy * sp * sr - sy * cr
    R[k, 0, 2] = cy * sp * cr + sy * sr
    R[k, 1, 0] = sy * cp
    R[k, 1, 1] = sy * sp * sr + cy * cr
    R[k, 1, 2] = sy * sp * cr - cy * sr
    R[k, 2, 0] = -sp
    R[k, 2, 1] = cp * sr
    R[k, 2, 2] = cp * cr
    rd, pd, yd = eta[1, 3], eta[1, 4], eta[1, 5]
    # axes of the three Euler rotations in {0}: e_z, Rz e_y, Rz Ry e_x
    a2x, a2y = -sy, cy
    a3x, a3y, a3z = cy * cp, sy * cp, -sp
    f[k, 2, 0] = pd * a2x + rd * a3x
    f[k, 2, 1] = pd * a2y + rd * a3y
    f[k, 2, 2] = yd + rd * a3z
    # time derivatives of the axes: a2' = (yd e_z) x a2, a3' = (yd e_z + pd a2) x a3
    a2dx, a2dy = -yd * a2y, yd * a2x
    ox, oy, oz = pd * a2x, pd * a2y, yd
    a3dx = oy * a3z - oz * a3y
    a3dy = oz * a3x - ox * a3z
    a3dz = ox * a3y - oy * a3x
    rdd, pdd, ydd = eta[2, 3], eta[2, 4], eta[2, 5]
    f[k, 3, 0] = pdd * a2x + pd * a2dx + rdd * a3x + rd * a3dx
    f[k, 3, 1] = pdd * a2y + pd * a2dy + rdd * a3y + rd * a3dy
    f[k, 3, 2] = ydd + rdd * a3z + rd * a3dz


def harmonics_array(harmonics) -> np.ndarray:
    """Rows (dof index, amplitude, omega, phase) from spec ``Harmonic`` objects."""
    rows = [(DOF_INDEX[h.dof], h.amplitude, h.omega, h.phase) for h in harmonics]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


# Paper base motions (reference-crane.md, "Base motion")
PAPER_EQ33 = np.array(
    [[2, 1.2, 0.52, 1.57], [2, 1.2 / 4.0, 1.04, 1.57], [2, 1.2 / 9.0, 1.56, 1.57]], dtype=np.float64
)  # eq. (33)
PAPER_EQ38 = np.array([[2, 1.5, 2.0 * math.pi / 8.0, 0.0]], dtype=np.float64)  # eq. (38)
