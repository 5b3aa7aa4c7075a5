"""Force laws: ropes (eqs. 25-27), deck contact, hoist motor (Fig. 5), sde springs.

Pure scalar functions, compiled with numba, called by the equations of motion.
"""

from __future__ import annotations

import math

from numba import njit

from .jit import KERNEL


@njit(**KERNEL, inline="always")
def unilateral_spring(extension, extension_rate, stiffness, damping):
    """A spring-damper that only pulls (a rope) or only pushes (a contact): c x + b x' while the
    extension x is positive and the force too, else 0."""
    if extension <= 0.0:
        return 0.0
    s = stiffness * extension + damping * extension_rate
    return s if s > 0.0 else 0.0


@njit(**KERNEL, inline="always")
def rope_tension(elongation, elongation_rate, stiffness, damping):
    """Unilateral rope (eqs. 25-26): c D + b D' while stretched, never pushing, 0 when slack."""
    return unilateral_spring(elongation, elongation_rate, stiffness, damping)


@njit(**KERNEL, inline="always")
def hoist_rope_stiffness(ef, unstretched_length):
    """Eq. (27): c = E_6 F_6 / (L_6,0 - alpha r_6), with the paid-out length as argument."""
    return ef / unstretched_length


@njit(**KERNEL, inline="always")
def contact_force(penetration, penetration_rate, stiffness, damping):
    """Unilateral deck contact: k p + c p' while touching, never pulling."""
    return unilateral_spring(penetration, penetration_rate, stiffness, damping)


@njit(**KERNEL, inline="always")
def motor_torque(drum_speed, zero_torque_speed, slope, lower, upper):
    """Hoist motor characteristic (Fig. 5, reference-crane.md): a falling line
    M = slope (w_0 - w), zero at the no-load speed w_0, clipped to [lower, upper]."""
    m = slope * (zero_torque_speed - drum_speed)
    if m < lower:
        return lower
    if m > upper:
        return upper
    return m


@njit(**KERNEL, inline="always")
def norm3(x, y, z):
    return math.sqrt(x * x + y * y + z * z)
