"""The compiled model's arrays as the kernels read them (:class:`KernelData`): built by
crane_model.api.compile, read-only, indexed by ``layout``."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class KernelData(NamedTuple):
    """Flat arrays of the compiled model, read by the numba kernels: every constant of a compiled
    crane (chain, springs, rope points, scalars and drive limits, prescribed motions, the
    equivalent-pedestal law).  ``compile_model`` makes every array read-only, so models can be
    shared between simulators (FMU instances, sweeps) and a kernel that tried to write one would
    not compile.  Indices: ``layout``.

    Bodies are in topological order (a parent before its children).
    """

    body_parent: np.ndarray  # (nb,) int64: parent body, -1 = crane base {A}
    body_offset: np.ndarray  # (nb, 3): joint origin in the parent's frame
    body_nrot: np.ndarray  # (nb,) int64: number of joint rotations (0..3)
    body_axes: np.ndarray  # (nb, 3, 3): unit axis of each joint rotation, in the joint frame
    body_coord: np.ndarray  # (nb, 3) int64: coordinate index of each rotation
    body_mass: np.ndarray  # (nb,)
    body_com: np.ndarray  # (nb, 3): centre of mass in the body frame
    body_inertia: np.ndarray  # (nb, 3, 3): central inertia in the body frame
    body_chain: np.ndarray  # (nb, n_struct) int64: structure coordinates moving the body
    body_nchain: np.ndarray  # (nb,) int64
    sde_stiffness: np.ndarray  # (n_struct,): c of eqs. (12)-(14) per coordinate (0 for psi)
    sde_damping: np.ndarray  # (n_struct,): b of eqs. (15)-(17)
    point_body: np.ndarray  # (N_POINTS,) int64
    point_local: np.ndarray  # (N_POINTS, 3)
    par: np.ndarray  # (N_PAR,): layout.Par
    eq_knots: np.ndarray  # (3, nk): equivalent pedestal law (phi, M, l10)
    base_harmonics: np.ndarray  # (k, 4): every prescribed base motion's harmonics, one table after another
    base_harmonic_start: np.ndarray  # (len(BaseMotion) + 1,) int64: base motion m is rows start[m]:start[m + 1]
    deck_harmonics: np.ndarray  # (k, 4): the supply-vessel deck's motion
    # a sea state's waves moving both frames (crane_model.with_sea; none by default): component i,
    # of frequency sea_omega[i] and phase sea_phase[i], moves dof d of frame f (0 the base, 1 the deck)
    # by sea_response[f, d, 0, i] sin(omega t + phase) + sea_response[f, d, 1, i] cos(omega t + phase)
    sea_omega: np.ndarray  # (N,) rad/s
    sea_phase: np.ndarray  # (N,) rad
    sea_response: np.ndarray  # (2, 6, 2, N): m (x, y, z) and rad (roll, pitch, yaw); components last, so
    # the sums over them run through contiguous memory
