"""Names of the indices of every flat array the kernels share: nothing is indexed by a bare number.

numba treats ``IntEnum`` members as compile-time constants, so ``model.par[Par.GRAVITY]`` costs what
``model.par[0]`` did; every size is the length of its enum.

- :class:`Par`: the model's scalar constants (``KernelData.par``): physical parameters, drive limits.
- :class:`Point`: the rope attachment points (``KernelData.point_body``, ``SimData.pt_pos``).
- :class:`Coord`: the coordinates after the structure's ``n_struct`` (load, drum, drives) in ``q``.
- :class:`Sim`: one simulation's scalars (``SimData.sim``): load, rope rest lengths, deck, drives.
- :class:`Drive`: the drive values held over one step (``SimData.drv``), set by the drive logic.
- :class:`Scal`: what the last evaluation leaves behind (``SimData.scal``): rope tensions, contact.
- :class:`BaseMotion`: the ``base_motion`` parameter's choices, in the signal table's order.
"""

from __future__ import annotations

from enum import IntEnum

from ..signals import BY_NAME


class Par(IntEnum):
    GRAVITY = 0
    REEVING = 1
    DRUM_RADIUS = 2
    DRUM_INERTIA = 3
    HOIST_EF = 4  # E F of the hoist rope (N)
    HOIST_DAMPING_TIME = 5
    LUFF_STIFFNESS = 6
    LUFF_DAMPING_TIME = 7
    DECK_STIFFNESS = 8
    DECK_DAMPING = 9
    DECK_FRICTION = 10
    DECK_HEIGHT = 11
    HAS_CRANE = 12  # 0: the bare pedestal cantilever (verification), 1: the crane
    EQUIVALENT = 13  # 1: the equivalent pedestal of section 4
    EQ_BODY = 14  # the equivalent pedestal's joint frame (massless; offset l(1,0), the sde's rotations)
    EQ_TOP = 15  # rfe(1,1), framed at the pedestal top: offset H - l(1,0) from the joint, the king on it
    PEDESTAL_HEIGHT = 16
    PEDESTAL_LINEAR_DENSITY = 17
    PEDESTAL_ROTARY = 18  # rho I of the tube (rotary inertia per length)
    PEDESTAL_POLAR = 19
    EQ_TORSION = 20
    SDE_DAMPING_TIME = 21
    TOP_BODY = 22  # the element carrying the pedestal's upper plane
    I_PSI = 23  # coordinate of the luffing pin psi; -1 without a crane
    # drive limits (section 2.3 and the spec's [hoist], [slew], [luffing_winch])
    HOOK_ACC = 24
    HOOK_SPEED = 25
    SLEW_ACC = 26
    SLEW_SPEED = 27
    LUFF_ACC = 28
    LUFF_SPEED = 29
    MOTOR_NOMINAL = 30  # nominal hoist motor torque on the drum (N m)
    NO_LOAD_RATIO = 31
    MAX_TORQUE_RATIO = 32
    BRAKE_TORQUE = 33
    PSI_MIN = 34  # luffing end stops (rad)
    PSI_MAX = 35
    ROPE_MAX = 36  # the longest rope the drum can pay out (m): the lower hoist limit
    TWO_BLOCK = 37  # the hook's least distance below the boom-head sheave (m): the upper hoist limit
    LUFF_FALLS = 38  # luffing rope parts between frame apex and boom head
    LUFF_EF = 39  # E F of the luffing rope (N), the elastic law
    LUFF_ELASTIC = 40  # 1: luffing rope stiffness E F / L (like eq. 27), 0: the constant LUFF_STIFFNESS (paper)
    DECK_MU = 41  # Coulomb friction coefficient of the deck contact
    DECK_STICK_STIFFNESS = 42  # N/m, the tangential stick spring of the Coulomb law
    BOOM_ROOT = 43  # the boom's root element rfe(4,0), turned by the luffing pin psi (eq. 23); -1: no crane


class Point(IntEnum):
    DRUM = 0
    APEX = 1
    HEAD = 2
    PEDESTAL_TOP = 3
    LUFF_DRUM = 4  # the luffing rope's drum on the king frame


class Coord(IntEnum):
    """Offsets from ``n_struct`` in ``q``: ``q[n_struct + Coord.DRUM]`` is the hoist drum angle."""

    LOAD_X = 0
    LOAD_Y = 1
    LOAD_Z = 2
    DRUM = 3
    SLEW = 4
    LUFF = 5  # luffing winch haul-in


class Sim(IntEnum):
    LOAD_MASS = 0
    HOIST_L0 = 1  # unstretched hoist rope at drum angle 0 (the statics set it)
    LUFF_L0 = 2
    DECK_X = 3  # the deck origin, under the boom head of the undeformed crane at the start
    DECK_Y = 4
    BASE_MODE = 5  # a BaseMotion
    HOOK_CLEARANCE = 6  # the hook below the boom-head sheave, as the upper hoist limit switch last saw it
    HOIST_TORQUE_MODE = 7  # 1: torque-driven hoist, 0: kinematic
    LAST_STEP = 8  # the length of the last RK4 step (the internal step before the first): the outputs' drive values
    TIME = 9  # the time of the state y (s)
    SEA_TIME = 10  # the time data.sea_eta was computed for (nan: none yet); RK4's two midpoint stages share it
    SEA_HALF_STEP = 11  # half the RK4 step of the rollout's current row (nan outside): the sea's phase advance
    SEA_ROTATED_BY = 12  # the half step data.sea_rotation turns the phases by
    SEA_ROTATIONS = 13  # phase advances by rotation since the last exact sine and cosine
    # switched states of the brake and the deck friction, updated between steps (they go with the state)
    BRAKE_APPLIED = 14  # 1: the hoist's holding brake is applied (zero demand, the drum stopped once)
    ROPE_TORQUE = 15  # the hoist rope's torque on the drum at the end of the last step (N m): stick or slip
    DECK_STUCK = 16  # 1: the load touches the deck and the stick spring's anchor below is set
    DECK_ANCHOR_X = 17  # the stick spring's anchor on the deck, in the deck's frame (m)
    DECK_ANCHOR_Y = 18
    DECK_ANCHOR_Z = 19
    HOIST_TRIPPED = 20  # 1: the upper hoist limit switch has tripped and not yet reset (stepping.HOIST_RESET)


class Drive(IntEnum):
    ACC_DRUM = 0  # prescribed drum acceleration (when the drum is not dynamic)
    ACC_SLEW = 1
    ACC_LUFF = 2
    DRUM_DYNAMIC = 3  # 1: drum driven by the motor or braking torque, 0: prescribed
    MOTOR_ON = 4
    MOTOR_W0 = 5  # signed speed of zero motor torque
    MOTOR_SLOPE = 6
    MOTOR_LO = 7
    MOTOR_HI = 8
    BRAKE_TORQUE = 9  # constant braking torque while a released drum is being stopped


class Scal(IntEnum):
    HOIST_TENSION = 0
    HOIST_ELONGATION = 1
    HOIST_STIFFNESS = 2
    LUFF_TENSION = 3
    LUFF_ELONGATION = 4
    DECK_FORCE = 5
    PENETRATION = 6
    MOTOR_TORQUE = 7
    FALL_UX = 8  # unit vector of the falls, boom head to hook
    FALL_UY = 9
    FALL_UZ = 10
    LUFF_STIFFNESS = 11  # the luffing rope's stiffness of the evaluation (N/m)
    ROPE_TORQUE = 12  # the hoist rope's torque on the drum, -T r_6 (N m)
    DECK_STICK_X = 13  # the Coulomb (stick spring) part of the deck's tangential force on the load, in {0} (N)
    DECK_STICK_Y = 14
    DECK_STICK_Z = 15
    # the equivalent pedestal's l(1,0) and its derivatives at the evaluated state (section 4)
    EQ_L = 16  # l(1,0) (m)
    EQ_LX = 17  # d l(1,0) / d q for the two bending coordinates (m/rad)
    EQ_LY = 18
    EQ_LDOT = 19  # d l(1,0) / dt (m/s)
    EQ_LDD = 20  # d2 l(1,0) / dt2 at q'' = 0: the velocity-product part (m/s^2)
    EQ_POTENTIAL = 21  # V(phi), the integral of M dphi (J)


BaseMotion = IntEnum("BaseMotion", {name.upper(): i for i, name in enumerate(BY_NAME["base_motion"].choices)})

N_PAR, N_POINTS, N_TAIL, N_SIM, N_DRIVE, N_SCAL = len(Par), len(Point), len(Coord), len(Sim), len(Drive), len(Scal)

for _enum in (Par, Point, Coord, Sim, Drive, Scal):  # an index table is 0, 1, ..., n-1: no gap, no repeat
    assert [int(m) for m in _enum] == list(range(len(_enum))), _enum
assert {"NONE", "PAPER_EQ33", "PAPER_EQ38", "HARMONIC", "INPUT"} <= set(BaseMotion.__members__)
