"""Outputs that say what their names say (issue 14): the boom's angle above the horizontal of {0}
against its luffing coordinate, and the base wrench in the base's own axes {A}."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model.kernels.layout import Par

FORCE = ("base_force_x", "base_force_y", "base_force_z")
TORQUE = ("base_torque_x", "base_torque_y", "base_torque_z")
FORCE_LOCAL = ("base_force_local_x", "base_force_local_y", "base_force_local_z")
TORQUE_LOCAL = ("base_torque_local_x", "base_torque_local_y", "base_torque_local_z")


def _euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): {A}'s axes in {0} (docs/interfaces.md, base inputs)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


@pytest.fixture(scope="module")
def rigid():
    return cm.compile_model(cm.load_spec(), "K0W0J0")


def _tilted(model, slew, roll=0.0, pitch=0.0, yaw=0.0, psi=0.5236):
    """The static state on a base held tilted (base_motion = input, positions only)."""
    return cm.Simulator(model, load_start="hanging", base_motion="input", hoist_drive="kinematic",
                        initial_slew_angle=slew, initial_boom_angle=psi,
                        inputs={"base_roll": roll, "base_pitch": pitch, "base_yaw": yaw})


@pytest.mark.parametrize("slew, roll, pitch, expected", [
    (math.pi / 2, 0.05, 0.0, 0.5236 + 0.05),  # boom along y: a roll about x raises it by the roll
    (0.0, 0.0, 0.04, 0.5236 - 0.04),  # boom along x: a pitch about y (nose down for > 0) lowers it
    (0.0, 0.05, 0.0, math.asin(math.cos(0.05) * math.sin(0.5236))),  # across the roll: cos r sin psi
])
def test_boom_angle_is_psi_plus_the_base_tilt_in_the_boom_plane(rigid, slew, roll, pitch, expected):
    """Rigid pedestal and boom: the boom's axis is R_A Rz(slew) (cos psi, 0, sin psi) (eqs. 2-3, 23)."""
    out = _tilted(rigid, slew, roll, pitch).outputs()
    assert out["boom_luff_angle"] == pytest.approx(0.5236, abs=1e-12)  # psi itself, the old meaning
    assert out["boom_angle"] == pytest.approx(expected, abs=1e-12)  # round-off of a few rotations


def test_boom_angle_on_a_generally_rotated_base(rigid):
    roll, pitch, yaw, slew, psi = 0.04, -0.03, 0.3, 1.1, 0.8
    out = _tilted(rigid, slew, roll, pitch, yaw, psi).outputs()
    axis = _euler(roll, pitch, yaw) @ np.array([math.cos(slew) * math.cos(psi), math.sin(slew) * math.cos(psi),
                                                math.sin(psi)])
    assert out["boom_angle"] == pytest.approx(math.asin(axis[2]), abs=1e-12)
    assert out["boom_luff_angle"] == pytest.approx(psi, abs=1e-12)


def test_boom_angle_counts_the_pedestal_tilt_on_a_level_base():
    """Flexible pedestal, boom rigid, level base: the boom's angle is psi plus the pedestal top's
    rotation about the boom's normal (here y, the boom along x), eq. (4) chain."""
    model = cm.compile_model(cm.load_spec(), "K2W0J0")
    sim = cm.Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    out = sim.outputs()
    top = sim.data.R[int(model.kernel.par[Par.TOP_BODY])]
    # the boom axis is R_top Rz(0) (cos psi, 0, sin psi): its elevation, from the pedestal top's rotation
    axis = top @ np.array([math.cos(out["boom_luff_angle"]), 0.0, math.sin(out["boom_luff_angle"])])
    assert out["boom_angle"] == pytest.approx(math.asin(axis[2]), abs=1e-12)
    assert abs(out["boom_angle"] - out["boom_luff_angle"]) > 1e-4  # the load bends the pedestal forward


@pytest.mark.parametrize("name", ["K0W0J0", "K1W1J1"])
def test_static_wrench_in_base_axes_is_the_weight_in_base_axes(name):
    """At rest on a tilted base the crane presses on it with its whole weight W, vertical in {0}: in
    {A}'s axes that is -W times {0}'s z axis seen from {A}, R_A^T e_z = (-sin p, cos p sin r, cos p cos r)."""
    model = cm.compile_model(cm.load_spec(), name)
    roll, pitch, yaw = 0.05, -0.03, 0.2
    sim = _tilted(model, 0.7, roll, pitch, yaw)
    out = sim.outputs()
    weight = (sum(b.mass for b in model.bodies) + sim.params["load_mass"]) * model.spec.environment.gravity
    ez_in_a = np.array([-math.sin(pitch), math.cos(pitch) * math.sin(roll), math.cos(pitch) * math.cos(roll)])
    local = np.array([out[n] for n in FORCE_LOCAL])
    # the statics' residual (Newton, 1e-9 of the weight in the existing test) bounds the dynamic part
    np.testing.assert_allclose(local, -weight * ez_in_a, rtol=0, atol=1e-8 * weight)
    # the moment: the weights' moments about the foot, each element at its centre of mass, the load
    # hanging from the boom head (vertical falls at rest), in {A}'s axes
    data = sim.data
    foot = data.frames[0, 0]
    moment = np.zeros(3)
    for b, body in enumerate(model.bodies):
        centre = data.pos[b] + data.R[b] @ data.com[b]
        moment += np.cross(centre - foot, [0.0, 0.0, -body.mass * model.spec.environment.gravity])
    head = np.array([out["boom_head_x"], out["boom_head_y"], out["boom_head_z"]])
    moment += np.cross(head - foot, [0.0, 0.0, -sim.params["load_mass"] * model.spec.environment.gravity])
    R = _euler(roll, pitch, yaw)
    np.testing.assert_allclose([out[n] for n in TORQUE_LOCAL], R.T @ moment, rtol=0,
                               atol=1e-8 * weight * 40.0)  # 40 m: the crane's largest lever arm


def test_moving_wrench_in_base_axes_is_the_world_wrench_turned_back():
    """Slewing, luffing, hoisting on a base held tilted and turned: local = R_A^T world, about the foot."""
    model = cm.compile_model(cm.load_spec(), "K1W1J1")
    roll, pitch, yaw = -0.04, 0.03, 0.25
    sim = cm.Simulator(model, load_start="hanging", base_motion="input", hoist_drive="torque",
                       inputs={"base_roll": roll, "base_pitch": pitch, "base_yaw": yaw})
    sim.advance(1.0, slew_speed_cmd=0.05, luff_speed_cmd=0.2, hoist_speed_cmd=0.3)
    out = sim.outputs()
    R = _euler(roll, pitch, yaw)
    force = np.array([out[n] for n in FORCE])
    torque = np.array([out[n] for n in TORQUE])
    assert np.linalg.norm(force[:2]) > 1e3  # the moving crane's wrench is not just its weight
    np.testing.assert_allclose([out[n] for n in FORCE_LOCAL], R.T @ force, rtol=0, atol=1e-9 * np.abs(force).max())
    np.testing.assert_allclose([out[n] for n in TORQUE_LOCAL], R.T @ torque, rtol=0,
                               atol=1e-9 * np.abs(torque).max())
