"""crane_model.api.base_pose against the kernels' own base motion (kinematics.euler_frame): the pose,
angular velocity and acceleration that euler_frame makes of a motion eta give back eta."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from crane_model.api.base_pose import base_inputs, rotation
from crane_model.kernels.kinematics import euler_frame
from crane_model.signals import BASE_DOFS


@pytest.mark.parametrize("seed", range(5))
def test_base_inputs_invert_the_kernels_euler_frame(seed):
    rng = np.random.default_rng(seed)
    eta = np.empty((3, 6))
    eta[0, :3], eta[0, 3:] = rng.uniform(-5, 5, 3), rng.uniform(-0.45, 0.45, 3)  # within the inputs' ranges
    eta[1:] = rng.uniform(-1.0, 1.0, (2, 6))
    R, f = np.zeros((1, 3, 3)), np.zeros((1, 5, 3))
    euler_frame(eta, 0.0, 0.0, 0.0, R, f, 0)
    # scipy's quaternion of the kernel's R: an independent route from the matrix to the angles
    quat = Rotation.from_matrix(R[0]).as_quat()  # x, y, z, w
    got = base_inputs(f[0, 0], quat, f[0, 1], f[0, 2], f[0, 4], f[0, 3])
    want = {f"base_{d}{s}": eta[k, i] for i, d in enumerate(BASE_DOFS) for k, s in enumerate(("", "_dot", "_ddot"))}
    # the inversion is exact algebra: only round-off of solving 3x3 systems with cond(E) < 10
    for name, value in want.items():
        assert got[name] == pytest.approx(value, abs=1e-12), name
    np.testing.assert_allclose(rotation(*eta[0, 3:]), R[0], atol=1e-15)
