"""The frames of the crane (``/tf`` of the logs and of the live view): names, tree and the lines that draw
each rigid element in its own frame.  Plain numpy over ``Simulator.geometry``: no ROS, no mcap, so the
MCAP writer and the Foxglove live view share it.

The frames (docs/interfaces.md, "Frames"): `world` is the inertial frame {0}; `crane_base` the crane
base {A} at the pedestal foot, moving with the crane vessel; one frame per rigid element, named after its
component and its index along it (the paper's rfe(p, i): pedestal_i, king_frame, frame_i, boom_i; the
equivalent pedestal's massless sde joint pedestal_1_joint), each child of the element it hangs on; `load`
at the load (a point mass: the axes of `world`); `deck` the supply-vessel deck below the landing spot (z
its normal).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

BASE_FRAME = "crane_base"  # the crane base's own axes {A}, origin at the pedestal foot, moving with the base
WORLD_FRAME = "world"
LOAD_FRAME = "load"
DECK_FRAME = "deck"
COMPONENT_FRAMES = {1: "pedestal", 3: "frame", 4: "boom"}


def element_frames(model) -> list[str]:
    """The frame id of every rigid element of ``model`` (in the order of ``model.bodies``)."""
    names = []
    for body in model.bodies:
        match = re.fullmatch(r"rfe\((\d+),(\d+)\)( joint)?", body.name)
        if match is None:  # the king frame
            names.append(body.name)
            continue
        component, index, joint = match.groups()
        prefix = COMPONENT_FRAMES.get(body.component, f"component{component}")
        names.append(f"{prefix}_{index}" + ("_joint" if joint else ""))
    if len(set(names)) != len(names):
        raise ValueError(f"element frame names are not unique: {names}")
    return names


def quaternion(rotation) -> dict[str, float]:
    """geometry_msgs/Quaternion of a rotation matrix (Shepperd's method: the largest of the four
    candidates under the square root, so no precision is lost near 180 degrees)."""
    m = rotation
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > max(m[0][0], m[1][1], m[2][2]):
        r = (1.0 + trace) ** 0.5
        s = 0.5 / r
        q = (0.5 * r, (m[2][1] - m[1][2]) * s, (m[0][2] - m[2][0]) * s, (m[1][0] - m[0][1]) * s)
    elif m[0][0] >= m[1][1] and m[0][0] >= m[2][2]:
        r = (1.0 + m[0][0] - m[1][1] - m[2][2]) ** 0.5
        s = 0.5 / r
        q = ((m[2][1] - m[1][2]) * s, 0.5 * r, (m[0][1] + m[1][0]) * s, (m[0][2] + m[2][0]) * s)
    elif m[1][1] >= m[2][2]:
        r = (1.0 + m[1][1] - m[0][0] - m[2][2]) ** 0.5
        s = 0.5 / r
        q = ((m[0][2] - m[2][0]) * s, (m[0][1] + m[1][0]) * s, 0.5 * r, (m[1][2] + m[2][1]) * s)
    else:
        r = (1.0 + m[2][2] - m[0][0] - m[1][1]) ** 0.5
        s = 0.5 / r
        q = ((m[1][0] - m[0][1]) * s, (m[0][2] + m[2][0]) * s, (m[1][2] + m[2][1]) * s, 0.5 * r)
    w, x, y, z = q
    if w < 0.0:  # one of the two signs, always the same for the same rotation
        w, x, y, z = -w, -x, -y, -z
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def frame_tree(geo: dict[str, Any], names: list[str]) -> list[tuple[str, str, Any, Any]]:
    """``(parent, child, translation, rotation)`` of every frame of ``/tf``: the child's origin and axes
    in the parent's frame, from the geometry of one state (``Simulator.geometry``)."""
    pos, rot, parents = geo["elements"], geo["element_rotation"], geo["element_parent"]
    tree = [(WORLD_FRAME, BASE_FRAME, geo["base"], geo["base_rotation"])]
    for b, p in enumerate(parents):
        p_pos, p_rot = (geo["base"], geo["base_rotation"]) if p < 0 else (pos[p], rot[p])
        tree.append((BASE_FRAME if p < 0 else names[p], names[b], p_rot.T @ (pos[b] - p_pos), p_rot.T @ rot[b]))
    tree.append((WORLD_FRAME, LOAD_FRAME, geo["hook"], np.eye(3)))
    tree.append((WORLD_FRAME, DECK_FRAME, geo["deck"], geo["deck_rotation"]))
    return tree


DECK_SIZE = (30.0, 15.0, 0.5)  # m, display only: a supply vessel's cargo deck (the model knows its plane only)
VESSEL_SIZE = (30.0, 30.0, 0.5)  # m, display only: the crane vessel's deck around the pedestal foot


def element_ends(model, geo: dict[str, Any]) -> dict[int, list[Any]]:
    """The rope points each element carries besides its children (the frame's apex, the boom head):
    element -> points in {0}, for :func:`element_lines`."""
    ends: dict[int, list[Any]] = {}
    for key in ("apex", "head"):
        ends.setdefault(model.carrier(key), []).append(geo[key])
    return ends


ROPE_POINTS = ("drum", "apex", "head", "hook")  # the hoist rope's path, drum to hook


def element_lines(geo: dict[str, Any], ends: dict[int, list[Any]]) -> list[tuple[int, list[Any]]]:
    """``(element, tips)``: the far ends of the lines that draw each element from its own origin, in its
    own frame: its children's origins and the rope points it carries (``ends``, :func:`element_ends`)."""
    pos, rot, parents = geo["elements"], geo["element_rotation"], geo["element_parent"]
    out = []
    for b in range(len(parents)):
        tips = [pos[c] for c, p in enumerate(parents) if p == b] + list(ends.get(b, []))
        if tips:
            out.append((b, [rot[b].T @ (tip - pos[b]) for tip in tips]))
    return out
