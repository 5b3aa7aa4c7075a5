"""The crane's vessel in the time domain: a 6-DOF rigid hull with linear seakeeping, driven by a wave
realisation and by the crane's base wrench, giving the pedestal foot's motion (issue 15, part 5).

Model (linear seakeeping about the vessel's centre of gravity G, earth-fixed axes, small motions):

    (M + A_inf) x'' + B x' + C x = F_wave(t) + R(x_rot) W_crane - W_ballast

* x = (x, y, z of G; roll, pitch, yaw), the displacement from the static equilibrium. Vessel axes as
  docs/sea.md: x forward, y to port, z up, origin at midship in the still waterline; G at
  (0, 0, zg). Roll, pitch, yaw are taken as the Euler angles R = Rz(yaw) Ry(pitch) Rx(roll), the
  crane's base convention (crane_model.kernels.kinematics).
* M: the rigid hull's mass matrix about G, the displacement Delta = rho L B T on the diagonal and
  Delta k^2 for the three radii of gyration (the RAO table's body, crane_model.sea.hulls).
* A_inf: Capytaine's added mass at infinite frequency (6 x 6, data/<vessel>_radiation.toml).
* B: Capytaine's radiation damping of heave, roll and pitch at each one's undamped natural frequency
  sqrt(C_dd / (M + A_inf)_dd) (diagonal), plus the linear viscous roll damping of the RAO tables, the
  radiation file's ``viscous_damping`` (5 % of critical of the real roll inertia I44 + A44(omega_n),
  crane_model.sea.hulls), and the station keeping below.
* C: the box's hydrostatic restoring, rho g L B in heave, Delta g GM_T in roll, Delta g GM_L in
  pitch, GM = KB + BM - KG (the radiation file's hydrostatic_stiffness, which hulls.py writes from the
  same closed form). Surge,
  sway and yaw have no hydrostatic restoring: a station keeping (a DP system or a mooring) holds the
  vessel with a linear spring of natural period STATION_KEEPING_PERIOD and damping
  STATION_KEEPING_DAMPING of critical, far below the waves' frequencies.
* F_wave: there are only motion RAOs, so the excitation is the equivalent one,
  F(omega) = (C - omega^2 (M + A) + i omega B) RAO(omega) a (with x = Re(X exp(i omega t)), the
  RAO's phase lead, docs/sea.md), component by component of the wave realisation
  (crane_model.sea.waves.realise; JONSWAP with DNV's gamma). This model's own H(omega) is used, so
  without the crane the vessel moves exactly as the RAO table says (vessel_response), whatever A
  and B are; they shape only the response to the crane. The vessel starts on that steady motion
  (no start-up transient).
* W_crane: the crane's base wrench (the force and the moment about the pedestal foot that the crane
  exerts on the vessel) in the vessel's axes, as the crane gives it (base_force_local_*,
  base_torque_local_*), moved to G (moment + r_foot x force) and turned into earth axes by the hull's
  rotation R, so the crane's weight turns with the heel as it does (its destabilising moment comes
  from the crane). W_ballast: the crane's static wrench that the vessel is trimmed for (the ballast
  and the extra draught carry it: the hull floats level at x = 0 when W_crane = W_ballast), earth
  axes, constant. The extra draught the crane's weight needs (W / (rho g L B), 5 cm for the
  reference crane on crane_vessel, 0.6 % of the draught) is left out of the hydrostatics.

The foot's motion follows G rigidly, exactly in the angles: p = x_G + (R - I) r_foot, with
p' = x_G' + w x (R r), p'' = x_G'' + w' x (R r) + w x (w x (R r)), w and w' the angular velocity
and acceleration of the Euler rates (as the crane's base kinematics take them). The outputs are
named as the crane's base_* inputs: the foot's displacement in the crane's frame {0}, whose origin
is the foot's rest position and whose axes are the vessel's at rest.

Integration: classical RK4 with the wrench held over each communication step (zero-order hold, as a
co-simulation master gives it); the outputs are the state and the acceleration at the step's end.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from .vessel import DATA, load_raos, vessel_response
from .waves import Sea, realise

RHO = 1025.0
G = 9.81
STATION_KEEPING_PERIOD = 120.0  # s, surge, sway and yaw
STATION_KEEPING_DAMPING = 0.7  # of critical
BASE_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")  # the crane's base_* inputs (crane_model.signals)
WRENCH_INPUTS = (*(f"base_force_local_{a}" for a in "xyz"), *(f"base_torque_local_{a}" for a in "xyz"))
OUTPUT_NAMES = tuple(f"base_{d}{s}" for d in BASE_DOFS for s in ("", "_dot", "_ddot"))


@dataclass(frozen=True)
class VesselSpec:
    """A box hull carrying the crane: dimensions (m), the centre of gravity's height ``zg`` above the
    waterline (m), radii of gyration (m) about G, the pedestal foot in vessel axes (m), and the RAO
    table and radiation coefficients (built-in names, crane_model/sea/data)."""

    name: str
    length: float
    beam: float
    draught: float
    zg: float
    radii: tuple[float, float, float]
    foot: tuple[float, float, float]
    raos: str
    radiation: str

    @property
    def displacement(self) -> float:
        """Delta = rho L B T, kg."""
        return RHO * self.length * self.beam * self.draught

    @property
    def gm_t(self) -> float:
        """Transverse metacentric height KB + BM - KG of the box, m."""
        return self.draught / 2 + self.beam**2 / (12 * self.draught) - (self.draught + self.zg)

    @property
    def gm_l(self) -> float:
        """Longitudinal metacentric height, m."""
        return self.draught / 2 + self.length**2 / (12 * self.draught) - (self.draught + self.zg)


# the crane barge of crane_model.sea.hulls (its RAO table), the crane on its starboard side forward,
# the foot on the deck 4 m above the waterline (a 12 m deep hull)
VESSELS: dict[str, VesselSpec] = {
    "crane_vessel": VesselSpec("crane_vessel", 120.0, 40.0, 8.0, 4.0, (14.0, 30.0, 31.2), (30.0, -14.0, 4.0),
                               "crane_vessel", "crane_vessel_radiation.toml"),
}


def read_radiation(path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A_inf (6, 6), omega (F,), radiation damping (F, 6, 6) and the viscous damping (6, 6; zero when
    the file has none) from a radiation TOML (hulls.py writes it)."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    a_inf = np.array(data["added_mass_infinite"], dtype=float)
    omega = np.array([f["omega"] for f in data["frequency"]], dtype=float)
    damping = np.array([f["radiation_damping"] for f in data["frequency"]], dtype=float)
    viscous = np.array(data.get("viscous_damping", np.zeros((6, 6))), dtype=float)
    if a_inf.shape != (6, 6) or damping.shape != (omega.size, 6, 6) or viscous.shape != (6, 6):
        raise InputError(f"{path}: expected 6 x 6 matrices, got {a_inf.shape}, {damping.shape[1:]} and "
                         f"{viscous.shape}")
    return a_inf, omega, damping, viscous


@functools.cache
def built_in_radiation(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The radiation coefficients in data/``name``, read once per process (``vessel.built_in_raos``);
    read-only, as they are shared."""
    arrays = read_radiation(DATA / name)
    for a in arrays:
        a.flags.writeable = False
    return arrays


def preload() -> None:
    """Read every built-in vessel's data now (an FMU slave does at import, while its files exist)."""
    for spec in VESSELS.values():
        built_in_radiation(spec.radiation)
        load_raos(spec.raos)


@dataclass
class VesselMatrices:
    """M, A_inf, B, C (6 x 6, SI, about G) of a vessel spec (module docstring)."""

    mass: np.ndarray
    added: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    natural_periods: dict[str, float] = field(default_factory=dict)

    @property
    def inertia(self) -> np.ndarray:
        return self.mass + self.added

    def transfer(self, omega: float) -> np.ndarray:
        """H(omega) = C - omega^2 (M + A) + i omega B: H X = F for x = Re(X exp(i omega t))."""
        return self.stiffness - omega**2 * self.inertia + 1j * omega * self.damping


def matrices(spec: VesselSpec) -> VesselMatrices:
    """The model's matrices of ``spec`` (module docstring)."""
    delta = spec.displacement
    mass = np.diag([delta, delta, delta, *(delta * k**2 for k in spec.radii)])
    a_inf, omega, radiation, viscous = built_in_radiation(spec.radiation)
    stiffness = np.zeros((6, 6))
    stiffness[2, 2] = RHO * G * spec.length * spec.beam
    stiffness[3, 3] = delta * G * spec.gm_t
    stiffness[4, 4] = delta * G * spec.gm_l
    inertia = mass + a_inf
    damping = np.zeros((6, 6))
    periods = {}
    for d, name in ((2, "heave"), (3, "roll"), (4, "pitch")):
        wn = math.sqrt(stiffness[d, d] / inertia[d, d])
        damping[d, d] = float(np.interp(wn, omega, radiation[:, d, d]))
        periods[name] = 2 * math.pi / wn
    damping += viscous  # the RAO table's viscous roll damping (hulls.viscous_damping)
    wk = 2 * math.pi / STATION_KEEPING_PERIOD
    for d in (0, 1, 5):
        stiffness[d, d] = inertia[d, d] * wk**2
        damping[d, d] = 2 * STATION_KEEPING_DAMPING * inertia[d, d] * wk
    return VesselMatrices(mass, a_inf, damping, stiffness, periods)


def euler_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), vessel axes into earth axes."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def angular_motion(angles: np.ndarray, rates: np.ndarray, accels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angular velocity and acceleration (earth axes) of the Euler angles (roll, pitch, yaw) moving at
    ``rates`` and ``accels``: w = yaw' e_z + pitch' e2 + roll' e3 with e2 = Rz e_y, e3 = Rz Ry e_x."""
    _, pitch, yaw = angles
    roll_d, pitch_d, yaw_d = rates
    ez = np.array([0.0, 0.0, 1.0])
    e2 = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    e3 = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), -math.sin(pitch)])
    omega = yaw_d * ez + pitch_d * e2 + roll_d * e3
    e2_d = np.cross(yaw_d * ez, e2)
    e3_d = np.cross(yaw_d * ez + pitch_d * e2, e3)
    alpha = accels[2] * ez + accels[1] * e2 + accels[0] * e3 + pitch_d * e2_d + roll_d * e3_d
    return omega, alpha


class VesselMotion:
    """The vessel of ``spec`` in the sea state (hs m, tp s, heading rad: the waves travel toward it,
    counter-clockwise from the x axis of {0}; seed; n_components), from ``start_time`` s.

    ``ballast`` is the crane's static base wrench the vessel is trimmed for, in vessel axes at the
    foot (6,: force N, moment N m); ``internal_step`` the RK4 step (s); ``topside`` (mass, stiffness),
    two 6 x 6 matrices about G, lumps a rigid topside into the hull's M and C (the waves' excitation
    stays the hull's: the second formulation of the coupling tests). ``step(dt, wrench)`` advances
    by dt with the crane's wrench (vessel axes, at the foot) held; ``outputs()`` gives the foot motion
    under the crane's base_* input names."""

    def __init__(self, spec: VesselSpec | str = "crane_vessel", *, hs: float = 0.0, tp: float = 10.0,
                 heading: float = math.pi, seed: int = 1, n_components: int = 200, start_time: float = 0.0,
                 ballast: Any = None, internal_step: float = 0.01, topside: Any = None):
        if isinstance(spec, str):
            if spec not in VESSELS:
                raise InputError(f"`vessel`: got {spec!r}; expected one of {', '.join(VESSELS)}")
            spec = VESSELS[spec]
        if not (isinstance(internal_step, (int, float)) and 1e-4 <= internal_step <= 1.0):
            raise InputError(f"`internal_step`: got {internal_step!r}; expected 1e-4 <= internal_step <= 1 s")
        if not (isinstance(start_time, (int, float)) and math.isfinite(start_time)):
            raise InputError(f"`start_time`: got {start_time!r}; expected a finite time in s")
        self.spec = spec
        self.m = matrices(spec)
        hull = self.m
        self.r_foot = np.array(spec.foot, dtype=float) - np.array([0.0, 0.0, spec.zg])  # from G, vessel axes
        self.ballast = self._about_g(self._wrench(ballast, "ballast"))
        self.internal_step = float(internal_step)
        self.sea = Sea(hs=float(hs), tp=float(tp), heading=float(heading))
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"`seed`: got {seed!r}; expected a whole number >= 0")
        self.waves = realise(self.sea, 3600.0, int(n_components), int(seed))
        raos = load_raos(spec.raos)
        cog = np.array([0.0, 0.0, spec.zg])
        # G's position in {0} (origin at the foot's rest position): the waves' phases are referred there
        response = vessel_response(raos, self.waves, cog, location=(-self.r_foot[0], -self.r_foot[1]))
        self._motion = response[..., 1] - 1j * response[..., 0]  # (N, 6): x = Re(X exp(i(omega t + phi)))
        self._force = np.einsum("nij,nj->ni", np.array([hull.transfer(w) for w in self.waves.omega]),
                                self._motion)  # (N, 6) the equivalent excitation
        if topside is not None:
            extra_mass, extra_stiffness = (np.asarray(a, dtype=float) for a in topside)
            if extra_mass.shape != (6, 6) or extra_stiffness.shape != (6, 6):
                raise InputError(f"`topside`: expected two 6 x 6 matrices, got {extra_mass.shape}, "
                                 f"{extra_stiffness.shape}")
            self.m = VesselMatrices(hull.mass + extra_mass, hull.added, hull.damping, hull.stiffness + extra_stiffness,
                                    hull.natural_periods)
        self._inv = np.linalg.inv(self.m.inertia)
        self.t = float(start_time)
        pos, vel, _ = self.steady_motion(self.t)
        self.y = np.concatenate([pos, vel])
        self.wrench = self._wrench(ballast, "ballast")
        self._excitation_time, self._excitation_value = math.nan, np.zeros(6)
        self._acc = self._rhs(self.y, self._load(self.wrench), self._excitation_at(self.t))[6:]

    # --- the model
    @staticmethod
    def _wrench(value: Any, name: str) -> np.ndarray:
        w = np.zeros(6) if value is None else np.array(value, dtype=float).reshape(-1)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise InputError(f"`{name}`: expected 6 finite numbers (N, N m), got {value!r}")
        return w

    def _about_g(self, wrench: np.ndarray) -> np.ndarray:
        """A wrench at the foot (vessel axes) about G (vessel axes)."""
        return np.concatenate([wrench[:3], wrench[3:] + np.cross(self.r_foot, wrench[:3])])

    def _load(self, wrench: np.ndarray):
        return self._about_g(wrench)

    def excitation(self, t: float) -> np.ndarray:
        """F_wave(t) (6,), N and N m about G."""
        theta = self.waves.omega * t + self.waves.phase
        return np.real(np.exp(1j * theta) @ self._force)

    def steady_motion(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The vessel's motion without the crane (the RAO motion of G): position, rate, acceleration."""
        e = np.exp(1j * (self.waves.omega * t + self.waves.phase))
        iw = 1j * self.waves.omega
        return (np.real(e @ self._motion), np.real((iw * e) @ self._motion),
                np.real((iw**2 * e) @ self._motion))

    def _excitation_at(self, t: float) -> np.ndarray:
        """excitation(t), kept for the last time asked: a step starts where the last one ended."""
        if t != self._excitation_time:
            self._excitation_time, self._excitation_value = t, self.excitation(t)
        return self._excitation_value

    def _rhs(self, y: np.ndarray, wrench_g: np.ndarray, wave: np.ndarray) -> np.ndarray:
        """The state's derivative with the crane's wrench (about G, vessel axes) and the excitation."""
        x, v = y[:6], y[6:]
        rot = euler_rotation(*x[3:])
        crane = np.concatenate([rot @ wrench_g[:3], rot @ wrench_g[3:]])  # into earth axes
        force = wave - self.m.damping @ v - self.m.stiffness @ x + crane - self.ballast
        return np.concatenate([v, self._inv @ force])

    def step(self, dt: float, wrench: Any = None) -> None:
        """Advance by ``dt`` s with the crane's wrench (6,: vessel axes, at the foot) held (RK4)."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise InputError(f"`dt`: got {dt!r}; expected a finite step > 0 s")
        w = self.wrench if wrench is None else self._wrench(wrench, "wrench")
        wg = self._load(w)
        n = max(1, math.ceil(dt / self.internal_step - 1e-9))
        h = dt / n
        t, y = self.t, self.y
        f0 = self._excitation_at(t)
        for i in range(n):
            t1 = self.t + dt * (i + 1) / n
            fm, f1 = self.excitation(t + h / 2), self._excitation_at(t1)  # the two middle stages share one
            k1 = self._rhs(y, wg, f0)
            k2 = self._rhs(y + h / 2 * k1, wg, fm)
            k3 = self._rhs(y + h / 2 * k2, wg, fm)
            k4 = self._rhs(y + h * k3, wg, f1)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t, f0 = t1, f1
        if not np.all(np.isfinite(y)):
            raise InputError(f"the vessel's motion diverged at t = {t:.6g} s")
        self.t, self.y, self.wrench = t, y, w
        self._acc = self._rhs(y, wg, f1)[6:]

    # --- outputs
    def foot_motion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The foot's displacement in {0} and the angles (6,), their rates and accelerations."""
        x, v, a = self.y[:6], self.y[6:], self._acc
        rot = euler_rotation(*x[3:])
        arm = rot @ self.r_foot
        omega, alpha = angular_motion(x[3:], v[3:], a[3:])
        pos = np.concatenate([x[:3] + arm - self.r_foot, x[3:]])
        vel = np.concatenate([v[:3] + np.cross(omega, arm), v[3:]])
        acc = np.concatenate([a[:3] + np.cross(alpha, arm) + np.cross(omega, np.cross(omega, arm)), a[3:]])
        return pos, vel, acc

    def outputs(self) -> dict[str, float]:
        """The foot motion under the crane's base_* input names (m, rad and their rates)."""
        pos, vel, acc = self.foot_motion()
        out = {}
        for i, d in enumerate(BASE_DOFS):
            out[f"base_{d}"], out[f"base_{d}_dot"], out[f"base_{d}_ddot"] = float(pos[i]), float(vel[i]), \
                float(acc[i])
        return out

    def get_state(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        return self.t, self.y.copy(), self.wrench.copy(), self._acc.copy()

    def set_state(self, state: tuple[float, np.ndarray, np.ndarray, np.ndarray]) -> None:
        self.t, self.y, self.wrench, self._acc = state[0], state[1].copy(), state[2].copy(), state[3].copy()


def crane_wrench(outputs: dict[str, float]) -> np.ndarray:
    """The crane's base wrench in its base's (the vessel's) axes from its outputs (6,: N, N m)."""
    return np.array([float(outputs[name]) for name in WRENCH_INPUTS])


@dataclass
class CoupledRun:
    """What ``couple`` recorded at every communication point: ``t`` (n,), the vessel's outputs
    ``vessel`` (n, 18, OUTPUT_NAMES' order) and the crane's ``crane`` outputs named in ``crane_names``."""

    t: np.ndarray
    vessel: np.ndarray
    crane: np.ndarray
    crane_names: tuple[str, ...]

    def vessel_output(self, name: str) -> np.ndarray:
        return self.vessel[:, OUTPUT_NAMES.index(name)]

    def crane_output(self, name: str) -> np.ndarray:
        return self.crane[:, self.crane_names.index(name)]


def couple(sim: Any, vessel: VesselMotion, t_end: float, step: float, *, two_way: bool = True,
           commands: Any = None, crane_names: tuple[str, ...] = ("slew_angle", *WRENCH_INPUTS)) -> CoupledRun:
    """Run the crane simulator ``sim`` (base_motion = "input") on ``vessel`` to ``t_end`` s as a
    fixed-step co-simulation master does (libcosim's fixed-step algorithm): Jacobi, both advance over
    each communication ``step`` from the other's outputs at its start, held (zero-order hold, no
    extrapolation: the crane extrapolates its base with the acceleration it is given, kinematics).
    ``two_way`` False feeds the vessel its ballast (the crane's wrench it is trimmed for) instead of
    the crane's wrench: the one-way run. ``commands(t)`` gives the crane's command inputs at t."""
    if abs(sim.t - vessel.t) > 1e-9:
        raise InputError(f"the crane is at t = {sim.t!r} s and the vessel at {vessel.t!r} s; expected one time")
    n = int(round((t_end - sim.t) / step))
    times, rows_v, rows_c = [sim.t], [list(vessel.outputs().values())], []
    out = sim.outputs()
    rows_c.append([out[name] for name in crane_names])
    ballast = vessel.wrench.copy()
    for _ in range(n):
        t = sim.t
        inputs = vessel.outputs()
        if commands is not None:
            inputs.update(commands(t))
        wrench = crane_wrench(out) if two_way else ballast
        sim.set_inputs(**inputs)
        out = sim.advance(t + step)
        vessel.step(step, wrench)
        times.append(sim.t)
        rows_v.append(list(vessel.outputs().values()))
        rows_c.append([out[name] for name in crane_names])
    return CoupledRun(np.array(times), np.array(rows_v), np.array(rows_c), tuple(crane_names))
