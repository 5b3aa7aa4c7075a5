"""``compile_model``: the only constructor of :class:`CraneModel`.

Builds the rigid-element chain of section 2 from a spec and a discretization:
pedestal rfes (1,i) with three rotations per sde (eqs. 4-6), the king frame {2}
turned by the slew angle, frame rfes (3,i) with one rotation about y (eq. 21),
boom rfe (4,0) on the luffing pin psi and rfes (4,i) with three rotations
(eqs. 23-24).  rfes (1,0) and (3,0) are fixed to their predecessors.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..kernels.kinematics import PAPER_EQ33, PAPER_EQ38, harmonics_array
from ..kernels.layout import N_PAR, BaseMotion, Par
from ..signals import DEFAULT_DISCRETIZATION
from .discretization import Discretization, divide_beam, parse_discretization, sde_stiffness
from .equivalent_pedestal import equivalent_law, equivalent_pedestal
from .model import CraneModel, KernelData, RigidBody
from .spec import CraneSpec

EX, EY, EZ = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
MINUS_EY = (0.0, -1.0, 0.0)
# what compile_model builds: the crane, or one component alone as a cantilever (verification)
STRUCTURES = ("crane", "pedestal", "frame", "boom")


def _diag(a: float, b: float, c: float) -> tuple[float, ...]:
    return (a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c)


def pedestal_section(spec: CraneSpec) -> tuple[float, float, float]:
    """Area, bending second moment and polar moment of the pedestal tube."""
    d_out = spec.pedestal.outer_diameter
    d_in = d_out - 2.0 * spec.pedestal.wall_thickness
    area = math.pi / 4.0 * (d_out**2 - d_in**2)
    second_moment = math.pi / 64.0 * (d_out**4 - d_in**4)
    return area, second_moment, 2.0 * second_moment


def _tube_element(spec: CraneSpec, length: float) -> tuple[float, tuple[float, ...]]:
    area, second_moment, polar = pedestal_section(spec)
    rho = spec.pedestal.density
    mass = rho * area * length
    transverse = rho * second_moment * length + mass * length**2 / 12.0
    return mass, _diag(transverse, transverse, rho * polar * length)


def _beam_element(mass_per_length: float, rg_t: float, rg_p: float, length: float, axial: int):
    mass = mass_per_length * length
    transverse = mass * (rg_t**2 + length**2 / 12.0)
    polar = mass * rg_p**2
    diag = [transverse, transverse, transverse]
    diag[axial] = polar
    return mass, _diag(*diag)


def compile_model(
    spec: CraneSpec,
    discretization: str | Discretization = DEFAULT_DISCRETIZATION,
    pedestal_model: str = "rfem",
    *,
    structure: str = "crane",
) -> CraneModel:
    """Compile a spec and a ``KxWyJz`` discretization into an immutable model.

    ``pedestal_model`` is ``"rfem"`` (classical division) or ``"equivalent"``
    (section 4: two elements whose first length and sde stiffness follow the
    pedestal-top moment through Table 1; the K count is then ignored).
    ``structure = "pedestal"`` builds the pedestal alone as a cantilever on the
    base (no king frame, ropes or load), for verification against beam theory;
    ``"frame"`` and ``"boom"`` build the frame (W count) or the boom (J count)
    alone, clamped at its foot or heel on top of a rigid pedestal fixed to the
    base (no king frame, no luffing pin psi, no ropes or load): the frame stands
    vertical, the boom lies horizontal along x.
    """
    disc = parse_discretization(discretization)
    if pedestal_model not in ("rfem", "equivalent"):
        raise InputError(
            f"`pedestal_model`: unknown pedestal model, got {pedestal_model!r}; expected one of: rfem, equivalent"
        )
    if structure not in STRUCTURES:
        raise InputError(f"`structure`: unknown structure, got {structure!r}; expected one of: "
                         f"{', '.join(STRUCTURES)}")
    if pedestal_model == "equivalent":
        disc = Discretization(1, disc.frame, disc.boom)
    if structure == "pedestal":
        disc = Discretization(disc.pedestal, 0, 0)
    elif structure in ("frame", "boom"):  # the component alone, on a rigid pedestal (K0)
        if pedestal_model != "rfem":
            raise InputError(f"`pedestal_model`: the {structure} alone stands on a rigid pedestal, got "
                             f"{pedestal_model!r}; expected rfem")
        disc = Discretization(0, disc.frame if structure == "frame" else 0, disc.boom if structure == "boom" else 0)

    bodies: list[RigidBody] = []
    names: list[str] = []
    ped = spec.pedestal
    area, second_moment, polar = pedestal_section(spec)
    ei_ped = ped.youngs_modulus * second_moment
    gj_ped = ped.shear_modulus * polar
    stiffness: list[float] = []

    # --- pedestal (component 1)
    eq_law = None
    if pedestal_model == "equivalent":
        eq_law = equivalent_law(
            equivalent_pedestal(spec.equivalent_pedestal.fem_table, ped.height, ped.flange_radius),
            ped.height, ei_ped / ped.height,  # the law's stiffness at phi -> 0: EI/H_k of the tube
        )
        l10 = float(eq_law.l10(0.0))
        starts = [0.0, l10]
        lengths = [l10, ped.height - l10]
        n_ped = 1
    else:
        n_ped = disc.pedestal
        elements, _ = divide_beam(ped.height, n_ped)
        starts = [e.start for e in elements]
        lengths = [e.length for e in elements]
    for i, (start, length) in enumerate(zip(starts, lengths, strict=True)):
        mass, inertia = _tube_element(spec, length)
        rotations: tuple = ()
        if i > 0:
            c0 = 3 * (i - 1)
            rotations = ((EX, c0), (EY, c0 + 1), (EZ, c0 + 2))
            names += [f"pedestal_{i}_x", f"pedestal_{i}_y", f"pedestal_{i}_z"]
            if pedestal_model == "equivalent":
                c_bend = float(eq_law.stiffness(0.0))
                stiffness += [c_bend, c_bend, gj_ped / ped.height]
            else:
                c_bend = sde_stiffness(ei_ped, ped.height, n_ped)
                stiffness += [c_bend, c_bend, sde_stiffness(gj_ped, ped.height, n_ped)]
        offset = (0.0, 0.0, start - (starts[i - 1] if i > 0 else 0.0))
        if pedestal_model == "equivalent" and i > 0:
            # section 4 as a Lagrangian: the sde's joint (massless, at l(1,0) on rfe(1,0)'s axis) and
            # rfe(1,1) framed at the pedestal top, reaching down to the joint, so that its material is
            # fixed in its frame while l(1,0) moves (material leaves or joins it at the joint only)
            bodies.append(RigidBody("rfe(1,1) joint", i - 1, offset, rotations, 0.0, (0.0, 0.0, 0.0),
                                    _diag(0.0, 0.0, 0.0), 1))
            bodies.append(RigidBody(f"rfe(1,{i})", i, (0.0, 0.0, length), (), mass, (0.0, 0.0, -length / 2.0),
                                    inertia, 1))
            continue
        bodies.append(
            RigidBody(f"rfe(1,{i})", i - 1, offset, rotations, mass, (0.0, 0.0, length / 2.0), inertia, 1)
        )
    top_body = len(bodies) - 1
    top_local = (0.0, 0.0, 0.0) if pedestal_model == "equivalent" else (0.0, 0.0, lengths[-1])

    n_frame = disc.frame
    n_boom = disc.boom
    n_struct = 3 * n_ped + {"crane": n_frame + 1 + 3 * n_boom, "frame": n_frame, "boom": 3 * n_boom}.get(structure, 0)
    i_slew = n_struct + 4
    king = apex_body = head_body = top_body
    apex_local = head_local = drum_local = luff_drum_local = top_local
    kf = spec.king_frame
    # where the frame's foot and the boom's heel sit: on the king frame, or (a component alone) on the
    # pedestal top, clamped
    frame_foot, boom_heel = tuple(kf.frame_foot), tuple(kf.boom_heel)
    coord = 3 * n_ped
    if structure == "crane":
        # --- king frame (component 2), turned by the prescribed slew angle
        bodies.append(
            RigidBody("king_frame", top_body, top_local, ((EZ, i_slew),), kf.mass, tuple(kf.center_of_mass),
                      _diag(*kf.inertia), 2)
        )
        king = len(bodies) - 1
        drum_local = tuple(kf.hoist_drum)
        luff_drum_local = tuple(kf.luffing_drum)
    else:
        frame_foot = boom_heel = top_local
    if structure in ("crane", "frame"):
        # --- frame (component 3): bending in the boom plane only (eq. 21)
        fr = spec.frame
        elements, _ = divide_beam(fr.height, n_frame)
        parent = king
        for i, e in enumerate(elements):
            mass, inertia = _beam_element(
                fr.mass_per_length, fr.radius_of_gyration_transverse, fr.radius_of_gyration_polar, e.length, 2
            )
            if i == 0:
                offset, rotations = frame_foot, ()
            else:
                offset = (0.0, 0.0, e.start - elements[i - 1].start)
                rotations = ((EY, coord),)
                names.append(f"frame_{i}_y")
                stiffness.append(sde_stiffness(fr.bending_stiffness, fr.height, n_frame))
                coord += 1
            bodies.append(RigidBody(f"rfe(3,{i})", parent, offset, rotations, mass, (0.0, 0.0, e.length / 2.0),
                                    inertia, 3))
            parent = len(bodies) - 1
        apex_body, apex_local = parent, (0.0, 0.0, elements[-1].length)
    i_psi = boom_root = -1
    if structure in ("crane", "boom"):
        # --- boom (component 4): luffing pin psi (not in the boom alone: clamped), then three rotations
        # per sde (eqs. 23-24)
        bm = spec.boom
        elements, _ = divide_beam(bm.length, n_boom)
        heel_rotations: tuple = ()
        if structure == "crane":
            i_psi = coord
            names.append("psi")
            stiffness.append(0.0)
            coord += 1
            heel_rotations = ((MINUS_EY, i_psi),)
        parent = king
        for i, e in enumerate(elements):
            mass, inertia = _beam_element(
                bm.mass_per_length, bm.radius_of_gyration_transverse, bm.radius_of_gyration_polar, e.length, 0
            )
            if i == 0:
                offset, rotations = boom_heel, heel_rotations
            else:
                offset = (e.start - elements[i - 1].start, 0.0, 0.0)
                rotations = ((EX, coord), (EY, coord + 1), (EZ, coord + 2))
                names += [f"boom_{i}_x", f"boom_{i}_y", f"boom_{i}_z"]
                stiffness += [
                    sde_stiffness(bm.torsional_stiffness, bm.length, n_boom),
                    sde_stiffness(bm.bending_stiffness_luffing, bm.length, n_boom),
                    sde_stiffness(bm.bending_stiffness_slewing, bm.length, n_boom),
                ]
                coord += 3
            if i == 0 and structure == "crane":
                boom_root = len(bodies)
            bodies.append(RigidBody(f"rfe(4,{i})", parent, offset, rotations, mass, (e.length / 2.0, 0.0, 0.0),
                                    inertia, 4))
            parent = len(bodies) - 1
        head_body, head_local = parent, (elements[-1].length, 0.0, 0.0)
    assert coord == n_struct
    names += ["load_x", "load_y", "load_z", "hoist_drum", "slew", "luffing_winch"]
    assert len(stiffness) == n_struct

    kernel = _kernel_arrays(
        spec, bodies, n_struct, stiffness,
        points=((king, drum_local), (apex_body, apex_local), (head_body, head_local), (top_body, top_local),
                (king, luff_drum_local)),
        has_crane=structure == "crane", eq_law=eq_law, king=king, top_body=top_body, gj_ped=gj_ped,
        i_psi=i_psi, boom_root=boom_root,
    )
    return CraneModel(spec, disc, pedestal_model, structure, tuple(bodies), tuple(names), n_struct, kernel)


def _kernel_arrays(spec, bodies, n_struct, stiffness, *, points, has_crane, eq_law, king, top_body, gj_ped, i_psi,
                   boom_root):
    nb = len(bodies)
    parent = np.array([b.parent for b in bodies], dtype=np.int64)
    offset = np.array([b.offset for b in bodies], dtype=np.float64)
    nrot = np.array([len(b.rotations) for b in bodies], dtype=np.int64)
    axes = np.zeros((nb, 3, 3))
    coords = np.full((nb, 3), -1, dtype=np.int64)
    chain = np.full((nb, max(n_struct, 1)), -1, dtype=np.int64)
    nchain = np.zeros(nb, dtype=np.int64)
    chains: list[list[int]] = []
    for b, body in enumerate(bodies):
        own = []
        for k, (axis, c) in enumerate(body.rotations):
            axes[b, k] = axis
            coords[b, k] = c
            if c < n_struct:
                own.append(c)
        cols = sorted((chains[body.parent] if body.parent >= 0 else []) + own)
        chains.append(cols)
        chain[b, : len(cols)] = cols
        nchain[b] = len(cols)
    stiff = np.array(stiffness, dtype=np.float64)
    par = np.zeros(N_PAR)
    par[Par.GRAVITY] = spec.environment.gravity
    par[Par.REEVING] = spec.hoist_rope.reeving
    par[Par.DRUM_RADIUS] = spec.hoist.drum_radius
    par[Par.DRUM_INERTIA] = spec.hoist.drum_inertia
    par[Par.HOIST_EF] = spec.hoist_rope.youngs_modulus * spec.hoist_rope.area
    par[Par.HOIST_DAMPING_TIME] = spec.hoist_rope.damping_time
    par[Par.LUFF_STIFFNESS] = spec.luffing_rope.stiffness
    par[Par.LUFF_DAMPING_TIME] = spec.luffing_rope.damping_time
    par[Par.LUFF_FALLS] = spec.luffing_rope.falls
    par[Par.LUFF_EF] = spec.luffing_rope.youngs_modulus * spec.luffing_rope.area
    par[Par.LUFF_ELASTIC] = 1.0 if spec.luffing_rope.stiffness_law == "elastic" else 0.0
    par[Par.DECK_STIFFNESS] = spec.deck.stiffness
    par[Par.DECK_DAMPING] = spec.deck.damping
    par[Par.DECK_FRICTION] = spec.deck.friction
    par[Par.DECK_MU] = spec.deck.friction_coefficient
    par[Par.DECK_STICK_STIFFNESS] = spec.deck.friction_stiffness
    par[Par.DECK_HEIGHT] = spec.deck.height
    par[Par.HAS_CRANE] = 1.0 if has_crane else 0.0
    par[Par.SDE_DAMPING_TIME] = spec.sde.damping_time
    par[Par.TOP_BODY] = top_body
    par[Par.I_PSI] = i_psi
    par[Par.BOOM_ROOT] = boom_root
    area, second_moment, polar = pedestal_section(spec)
    par[Par.PEDESTAL_HEIGHT] = spec.pedestal.height
    par[Par.PEDESTAL_LINEAR_DENSITY] = spec.pedestal.density * area
    par[Par.PEDESTAL_ROTARY] = spec.pedestal.density * second_moment
    par[Par.PEDESTAL_POLAR] = spec.pedestal.density * polar
    knots = np.zeros((3, 2))
    if eq_law is not None:
        par[Par.EQUIVALENT] = 1.0
        par[Par.EQ_BODY] = 1
        par[Par.EQ_TOP] = top_body
        assert top_body == 2 and all(b.parent >= top_body for b in bodies[top_body + 1 :])  # the slide's subtree
        par[Par.EQ_TORSION] = gj_ped / spec.pedestal.height
        knots = np.array(eq_law.table, dtype=np.float64)
    _drive_limits(spec, par)
    # the prescribed base motions, one table per base_motion choice (none and input have no rows)
    tables = {BaseMotion.PAPER_EQ33: PAPER_EQ33, BaseMotion.PAPER_EQ38: PAPER_EQ38,
              BaseMotion.HARMONIC: harmonics_array(spec.base_motion.harmonics)}
    rows = [tables.get(mode, np.zeros((0, 4))) for mode in BaseMotion]
    start = np.cumsum([0] + [len(r) for r in rows]).astype(np.int64)
    arrays = KernelData(
        body_parent=parent,
        body_offset=offset,
        body_nrot=nrot,
        body_axes=axes,
        body_coord=coords,
        body_mass=np.array([b.mass for b in bodies], dtype=np.float64),
        body_com=np.array([b.com for b in bodies], dtype=np.float64),
        body_inertia=np.array([np.reshape(b.inertia, (3, 3)) for b in bodies], dtype=np.float64),
        body_chain=chain,
        body_nchain=nchain,
        sde_stiffness=stiff,
        sde_damping=stiff * spec.sde.damping_time,
        point_body=np.array([p[0] for p in points], dtype=np.int64),
        point_local=np.array([p[1] for p in points], dtype=np.float64),
        par=par,
        eq_knots=knots,
        base_harmonics=np.ascontiguousarray(np.concatenate(rows), dtype=np.float64),
        base_harmonic_start=start,
        deck_harmonics=harmonics_array(spec.deck_motion.harmonics),
        sea_omega=np.zeros(0),
        sea_phase=np.zeros(0),
        sea_response=np.zeros((2, 6, 2, 0)),
    )
    for array in arrays:
        array.setflags(write=False)  # the model is shared: no simulator may change it
    return arrays


def _drive_limits(spec: CraneSpec, par: np.ndarray) -> None:
    """The drives' limits and the hoist motor's characteristic (section 2.3) into ``par``."""
    hoist = spec.hoist
    nominal_torque = hoist.torque_margin * hoist.rated_load * spec.environment.gravity / spec.hoist_rope.reeving
    nominal_torque *= hoist.drum_radius
    par[Par.HOOK_ACC] = hoist.acceleration_limit
    par[Par.HOOK_SPEED] = hoist.speed_limit
    par[Par.SLEW_ACC] = spec.slew.acceleration_limit
    par[Par.SLEW_SPEED] = spec.slew.speed_limit
    par[Par.LUFF_ACC] = spec.luffing_winch.acceleration_limit
    par[Par.LUFF_SPEED] = spec.luffing_winch.speed_limit
    par[Par.MOTOR_NOMINAL] = nominal_torque
    par[Par.NO_LOAD_RATIO] = hoist.no_load_speed_ratio
    par[Par.MAX_TORQUE_RATIO] = hoist.max_torque_ratio
    par[Par.BRAKE_TORQUE] = hoist.brake_torque_ratio * nominal_torque
    winch = spec.luffing_winch
    par[Par.PSI_MIN], par[Par.PSI_MAX] = winch.minimum_boom_angle, winch.maximum_boom_angle
    par[Par.ROPE_MAX] = hoist.rope_length - hoist.minimum_wraps * 2 * math.pi * hoist.drum_radius
    par[Par.TWO_BLOCK] = hoist.two_block_clearance


MAX_SEA_COMPONENTS = 4096  # wave components of one sea state (a few hundred resolve any spectrum)
MAX_SEA_OMEGA = 50.0  # rad/s: far above any wave that moves a vessel
# the largest excursion a frame may reach (the sum of its components' amplitudes): as the base inputs
MAX_SEA_EXCURSION = (50.0, 50.0, 50.0, 0.5, 0.5, 0.5)  # m (x, y, z), rad (roll, pitch, yaw)


def with_sea(model: CraneModel, omega, phase, base_response, deck_response) -> CraneModel:
    """The model with a sea state's waves moving its base and its supply-vessel deck.

    Wave component i (``omega[i]`` rad/s, ``phase[i]`` rad) moves dof d (x, y, z, roll, pitch, yaw)
    of the crane base {A} (at the pedestal foot) by ``base_response[i, d, 0] sin(omega_i t + phase_i)
    + base_response[i, d, 1] cos(omega_i t + phase_i)``, and the deck frame (at the landing spot)
    by ``deck_response`` likewise, on top of the simulation's ``base_motion`` (``none`` for a lift
    in a sea) and the spec's deck harmonics.  The velocities and accelerations are the analytic
    derivatives (``dynamics.sea_motion``).  The model is otherwise the same (no compilation: the
    kernels' types do not change); its arrays stay read-only.  ``crane_model.sea`` makes these
    tables from a spectrum and the vessels' RAOs."""
    omega = np.array(omega, dtype=np.float64)
    phase = np.array(phase, dtype=np.float64)
    n = omega.shape[0] if omega.ndim == 1 else -1
    if n < 0 or n > MAX_SEA_COMPONENTS:
        raise InputError(f"`omega`: not a list of at most {MAX_SEA_COMPONENTS} wave frequencies, got shape "
                         f"{omega.shape}; expected (N,)")
    if not np.all(np.isfinite(omega)) or np.any(omega <= 0) or np.any(omega > MAX_SEA_OMEGA):
        raise InputError(f"`omega`: out of range, got values from {omega.min(initial=0):g} to "
                         f"{omega.max(initial=0):g}; expected finite frequencies > 0 and <= {MAX_SEA_OMEGA:g} rad/s")
    if phase.shape != (n,) or not np.all(np.isfinite(phase)):
        raise InputError(f"`phase`: not {n} finite phases, got shape {phase.shape}; expected one per frequency (rad)")
    tables = []
    for name, response in (("base_response", base_response), ("deck_response", deck_response)):
        table = np.array(response, dtype=np.float64)
        if table.shape != (n, 6, 2) or not np.all(np.isfinite(table)):
            raise InputError(f"`{name}`: not ({n}, 6, 2) finite coefficients, got shape {table.shape}; expected "
                             f"sine and cosine amplitudes per component and dof (m, rad)")
        reach = np.hypot(table[:, :, 0], table[:, :, 1]).sum(axis=0)
        for d, (value, limit) in enumerate(zip(reach, MAX_SEA_EXCURSION, strict=True)):
            if value > limit:
                raise InputError(f"`{name}`: dof {d} ({'x y z roll pitch yaw'.split()[d]}) may reach {value:.4g}, "
                                 f"got the sum of its amplitudes; expected at most {limit:g} "
                                 f"({'m' if d < 3 else 'rad'})")
        tables.append(table)
    response = np.ascontiguousarray(np.stack(tables, axis=0).transpose(0, 2, 3, 1))  # (2, 6, 2, N)
    for array in (omega, phase, response):
        array.setflags(write=False)
    return replace(model, kernel=model.kernel._replace(sea_omega=omega, sea_phase=phase, sea_response=response))
