"""The simulator: parameters, inputs, ``advance`` and whole runs.

A :class:`Simulator` owns one plain state ``(t, y)`` of a compiled
:class:`CraneModel`, the inputs held since the last call (zero-order hold)
and the scratch arrays.  ``advance`` splits an interval into RK4 steps no
longer than ``internal_step``; a step commits only when the new state is
finite, so a diverging run stops with :class:`StepError` and keeps the last
good state (and, for ``run``, the history so far).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import dynamics as D
from . import stepping as S
from .errors import InputError, StepError
from .integrators import rk4_stability_limit
from .kinematics import BASE_IN_SIZE, PAPER_EQ33, PAPER_EQ38, harmonics_array
from .model import POINT_APEX, POINT_DRUM, POINT_HEAD, CraneModel
from .signals import BY_NAME, INPUT_NAMES, INPUTS, OUTPUT_NAMES, PARAMETERS
from .statics import static_state

MODEL_PARAMETERS = ("discretization", "pedestal_model", "spec_file")  # fixed by compile_model
SIM_PARAMETERS = tuple(p.name for p in PARAMETERS if p.name not in MODEL_PARAMETERS)
DEFAULTS = {p.name: p.default for p in PARAMETERS}
STABILITY_MARGIN = 0.8  # internal_step = 0 picks this fraction of the stability limit


def check_value(name: str, value: Any) -> Any:
    """Validate one input or parameter against the signal table; returns the clean value."""
    sig = BY_NAME[name]
    if sig.kind == "string":
        if not isinstance(value, str) or (sig.choices and value not in sig.choices):
            raise InputError(f"`{name}`: not allowed, got {value!r}; expected {sig.expected()}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(f"`{name}`: not a number, got {value!r}; expected {sig.expected()} ({sig.unit})")
    value = float(value)
    if not math.isfinite(value) or not sig.minimum <= value <= sig.maximum:
        raise InputError(f"`{name}`: out of range, got {value!r}; expected {sig.expected()} ({sig.unit})")
    return value


def check_parameters(params: dict[str, Any]) -> dict[str, Any]:
    """All simulation parameters (defaults filled in), validated."""
    unknown = sorted(set(params) - set(SIM_PARAMETERS) - set(MODEL_PARAMETERS))
    if unknown:
        raise InputError(
            f"`{unknown[0]}`: unknown parameter, got {params[unknown[0]]!r}; "
            f"expected one of: {', '.join(SIM_PARAMETERS)}"
        )
    clean = {name: check_value(name, params.get(name, DEFAULTS[name])) for name in SIM_PARAMETERS}
    return clean


def check_inputs(inputs: dict[str, Any]) -> dict[str, float]:
    """Inputs by name, each finite and within its range (state untouched on error)."""
    clean = {}
    for name, value in inputs.items():
        if name not in INPUT_NAMES:
            raise InputError(f"`{name}`: unknown input, got {value!r}; expected one of: {', '.join(INPUT_NAMES)}")
        clean[name] = check_value(name, value)
    return clean


@dataclass(frozen=True)
class SimState:
    """A saved simulator state; ``Simulator.set_state`` restores it exactly."""

    t: float
    y: np.ndarray
    inputs: np.ndarray
    base_in: np.ndarray


class Simulator:
    """A crane simulation: the state, its inputs and the stepping.

    ``Simulator(model, load_mass=10000, load_start="deck", ...)`` takes any
    parameter of the signal table by name (``signals.PARAMETERS``), computes
    the static initial state (Newton, section 2.4) at ``start_time`` (s,
    default 0: the base and deck motions are evaluated there) and checks the
    RK4 step against the stability limit of the linearised model there.
    """

    def __init__(self, model: CraneModel, *, inputs: dict[str, float] | None = None, start_time: float = 0.0,
                 **params: Any):
        if isinstance(start_time, bool) or not isinstance(start_time, (int, float, np.floating, np.integer)) \
                or not math.isfinite(start_time):
            raise InputError(f"`start_time`: not a finite time, got {start_time!r}; expected a finite number (s)")
        self.model = model
        self.params = check_parameters(params)
        p = self.params
        spec = model.spec
        self._inputs = np.zeros(len(INPUT_NAMES))
        self._base_in = np.zeros(BASE_IN_SIZE)
        self.workspace = D.make_workspace(model.kernel)
        base_mode = {"none": D.BASE_NONE, "input": D.BASE_INPUT}.get(p["base_motion"], D.BASE_HARMONIC)
        base_harmonics = {
            "paper_eq33": PAPER_EQ33,
            "paper_eq38": PAPER_EQ38,
            "harmonic": harmonics_array(spec.base_motion.harmonics),
        }.get(p["base_motion"], np.zeros((0, 4)))
        sim = np.zeros(D.N_SIM)
        sim[D.S_LOAD_MASS] = p["load_mass"]
        sim[D.S_BASE_MODE] = base_mode
        sim[D.S_DECK_Z] = spec.deck.height
        sim[D.S_HOIST_L0] = sim[D.S_LUFF_L0] = 1e9  # slack until statics sets them
        self.run_data = D.RunData(
            sim=sim,
            base_harmonics=np.ascontiguousarray(base_harmonics, dtype=np.float64),
            deck_harmonics=harmonics_array(spec.deck_motion.harmonics),
            base_in=self._base_in,
        )
        hoist = spec.hoist
        nominal_torque = hoist.torque_margin * hoist.rated_load * spec.environment.gravity / spec.hoist_rope.reeving
        nominal_torque *= hoist.drum_radius
        cfg = np.zeros(S.N_CFG)
        cfg[S.G_HOIST_TORQUE_MODE] = 1.0 if p["hoist_drive"] == "torque" else 0.0
        cfg[S.G_HOOK_ACC] = hoist.acceleration_limit
        cfg[S.G_HOOK_SPEED] = hoist.speed_limit
        cfg[S.G_SLEW_ACC] = spec.slew.acceleration_limit
        cfg[S.G_SLEW_SPEED] = spec.slew.speed_limit
        cfg[S.G_LUFF_ACC] = spec.luffing_winch.acceleration_limit
        cfg[S.G_LUFF_SPEED] = spec.luffing_winch.speed_limit
        cfg[S.G_MOTOR_NOMINAL] = nominal_torque
        cfg[S.G_NO_LOAD_RATIO] = hoist.no_load_speed_ratio
        cfg[S.G_MAX_TORQUE_RATIO] = hoist.max_torque_ratio
        cfg[S.G_BRAKE_TORQUE] = hoist.brake_torque_ratio * nominal_torque
        cfg[S.G_I_PSI] = model.i_psi if model.structure == "crane" else -1
        self.cfg = cfg
        if inputs:
            self.set_inputs(**inputs)
        self._t = float(start_time)  # the static state is the one at the start time (base and deck phase)
        self._y = self._initial_state()
        self.stable_step = self._stability_limit()
        requested = p["internal_step"]
        if requested == 0.0:
            self.internal_step = STABILITY_MARGIN * min(self.stable_step, 0.01 / STABILITY_MARGIN)
        elif requested > self.stable_step:
            raise InputError(
                f"`internal_step`: too large for RK4 stability of {model.name}, got {requested!r}; "
                f"expected at most {self.stable_step:.4g} s (the largest stable step of the linearised "
                f"model at the static state), or 0 to let the simulator choose"
            )
        else:
            self.internal_step = requested
        self._initial = self.get_state()

    # --- set-up
    def _initial_state(self) -> np.ndarray:
        p = self.params
        self._load_base_inputs(self._t)
        # deck origin under the boom head of the undeformed crane
        y = np.zeros(2 * self.model.nq)
        if self.model.structure == "crane":
            y[self.model.i_psi] = p["initial_boom_angle"]
            y[self.model.i_slew] = p["initial_slew_angle"]
            D.evaluate(self.model.kernel, self.workspace, self.run_data, self._t, y, np.zeros(D.N_DRV),
                       np.empty_like(y))
            head = self.workspace.pt_pos[POINT_HEAD]
            self.run_data.sim[D.S_DECK_X] = head[0]
            self.run_data.sim[D.S_DECK_Y] = head[1]
        return static_state(
            self.model, self.workspace, self.run_data, self._t,
            load_start=p["load_start"], psi0=p["initial_boom_angle"], rope_slack=p["rope_slack"],
            hanging_length=p["hanging_rope_length"], slew0=p["initial_slew_angle"],
        )

    def linearize(self, eps: float = 1e-7) -> np.ndarray:
        """Jacobian d(y')/dy of the state equations at the current state, drives held."""
        y0 = self._y
        n = len(y0)
        jac = np.empty((n, n))
        drv = np.zeros(D.N_DRV)
        f0 = np.empty(n)
        f1 = np.empty(n)
        for j in range(n):
            step = eps * max(1.0, abs(y0[j]))
            yp = y0.copy()
            yp[j] += step
            D.evaluate(self.model.kernel, self.workspace, self.run_data, self._t, yp, drv, f1)
            ym = y0.copy()
            ym[j] -= step
            D.evaluate(self.model.kernel, self.workspace, self.run_data, self._t, ym, drv, f0)
            jac[:, j] = (f1 - f0) / (2 * step)
        return jac

    def _stability_limit(self) -> float:
        return rk4_stability_limit(np.linalg.eigvals(self.linearize()))

    # --- inputs
    def set_inputs(self, **inputs: float) -> None:
        """Hold new input values (validated first; nothing changes on error)."""
        clean = check_inputs(inputs)
        for name, value in clean.items():
            self._inputs[INPUT_NAMES.index(name)] = value

    def _load_base_inputs(self, t_ref: float) -> None:
        self._base_in[0] = t_ref
        # signals order is (pos, dot, ddot) per dof; base_in wants all positions, then rates, then accelerations
        vals = self._inputs[3:].reshape(6, 3)
        self._base_in[1:7] = vals[:, 0]
        self._base_in[7:13] = vals[:, 1]
        self._base_in[13:19] = vals[:, 2]

    # --- state
    @property
    def t(self) -> float:
        return self._t

    @property
    def y(self) -> np.ndarray:
        return self._y.copy()

    def get_state(self) -> SimState:
        return SimState(self._t, self._y.copy(), self._inputs.copy(), self._base_in.copy())

    def set_state(self, state: SimState) -> None:
        if state.y.shape != self._y.shape:
            raise InputError(
                f"`state`: wrong size for {self.model.name}, got {state.y.shape[0]}; expected {self._y.shape[0]}"
            )
        self._t = state.t
        self._y = state.y.copy()
        self._inputs[:] = state.inputs
        self._base_in[:] = state.base_in

    def reset(self) -> None:
        """Back to the static initial state."""
        self.set_state(self._initial)

    # --- stepping
    def _commands(self) -> np.ndarray:
        return self._inputs[:3].copy()

    def outputs(self) -> dict[str, float]:
        """Outputs of the signal table at the current state."""
        out = np.empty(S.N_OUT)
        S.outputs(self.model.kernel, self.workspace, self.run_data, self._t, self._y, self._commands(),
                  self.cfg, self.internal_step, out)
        values = dict(zip(OUTPUT_NAMES, out.tolist(), strict=True))
        values["load_on_deck"] = bool(values["load_on_deck"])
        return values

    def geometry(self) -> dict[str, np.ndarray]:
        """Where things are now, in {0}: ``elements`` (nb x 3) the origin of every rigid element
        (joint points, in chain order), ``element_parent`` (nb,), and the rope points ``drum``,
        ``apex``, ``head`` and ``hook`` (3 each).  For views such as the ROS node's markers."""
        self.outputs()  # evaluates the kinematics at the current state
        W = self.workspace
        return {
            "elements": W.pos.copy(),
            "element_parent": self.model.kernel.body_parent.copy(),
            "drum": W.pt_pos[POINT_DRUM].copy(),
            "apex": W.pt_pos[POINT_APEX].copy(),
            "head": W.pt_pos[POINT_HEAD].copy(),
            "hook": self._y[self.model.i_load : self.model.i_load + 3].copy(),
        }

    def _steps(self, t_end: float) -> tuple[int, float]:
        span = t_end - self._t
        n = max(1, math.ceil(span / self.internal_step * (1 - 1e-12)))
        return n, span / n

    def advance(self, t_end: float, *, rollback: bool = False, **inputs: float) -> dict[str, float]:
        """Advance to ``t_end`` with the given inputs held (others keep their values).

        On a :class:`StepError` the state is the last good one, or with
        ``rollback=True`` the one this call started from (an FMI master's
        discarded step).
        """
        if not (isinstance(t_end, (int, float)) and math.isfinite(t_end)) or t_end < self._t:
            raise InputError(
                f"`t_end`: not after the current time, got {t_end!r}; expected a finite time >= {self._t!r}"
            )
        self.set_inputs(**inputs)
        if t_end > self._t:
            n, h = self._steps(t_end)
            t0, y0 = self._t, self._y  # _integrate replaces self._y, never writes into it
            try:
                self._integrate(n, h, 0, np.zeros((1, 1 + S.N_OUT)))
            except StepError:
                if rollback:
                    self._t, self._y = t0, y0
                raise
        return self.outputs()

    def _integrate(self, n: int, h: float, rec_every: int, rec: np.ndarray, rec_start: int = 0) -> int:
        self._load_base_inputs(self._t)
        y = self._y.copy()
        status, done, rows = S.run_steps(self.model.kernel, self.workspace, self.run_data, self._t, y, h, n,
                                         self._commands(), self.cfg, rec_every, rec, rec_start)
        self._y = y
        self._t = self._t + done * h if done < n else self._t + n * h
        if status != S.OK:
            raise StepError(self._t, S.STATUS_TEXT[status], self.get_state())
        return rows

    def run(self, t_end: float, *, output_step: float = 0.01,
            schedule: list[tuple[float, dict[str, float]]] | None = None,
            progress: Callable[[float], None] | None = None,
            record_state: bool = False) -> dict[str, np.ndarray]:
        """Run to ``t_end`` recording every ``output_step``; returns ``{"time": ..., output: ...}``
        (and ``"state"``, rows of y = [q, q'], with ``record_state``).

        ``schedule`` lists ``(time, inputs)`` changes; each applies from its time on
        (times are rounded to the output grid).  On a :class:`StepError` the
        history so far is attached to the error as ``error.history``.
        """
        if output_step <= 0 or not math.isfinite(output_step):
            raise InputError(f"`output_step`: not positive, got {output_step!r}; expected a time > 0")
        per_row = max(1, math.ceil(output_step / self.internal_step * (1 - 1e-12)))
        h = output_step / per_row
        total_rows = max(0, round((t_end - self._t) / output_step))
        width = 1 + S.N_OUT + (len(self._y) if record_state else 0)
        rec = np.full((total_rows + 1, width), np.nan)
        rec[0, 0] = self._t
        rec[0, 1 : 1 + S.N_OUT] = list(self.outputs().values())
        if record_state:
            rec[0, 1 + S.N_OUT :] = self._y
        changes = sorted(schedule or [], key=lambda c: c[0])
        t_start = self._t
        row = 0
        chunk = max(1, round(1.0 / output_step))  # progress about every simulated second
        try:
            while row < total_rows:
                while changes and changes[0][0] <= t_start + row * output_step + 1e-12:
                    self.set_inputs(**changes.pop(0)[1])
                stop = total_rows
                if changes:
                    stop = min(stop, max(row + 1, math.ceil((changes[0][0] - t_start) / output_step - 1e-9)))
                stop = min(stop, row + chunk)
                n_rows = stop - row
                self._t = t_start + row * output_step  # keep the grid exact
                self._integrate(n_rows * per_row, h, per_row, rec, row + 1)
                row = stop
                self._t = t_start + row * output_step
                if progress is not None:
                    progress(self._t)
        except StepError as err:
            done = row + int(np.sum(np.isfinite(rec[row + 1 :, 0])))
            err.history = _history(rec[: done + 1])
            raise
        return _history(rec)


def warm_up(model: CraneModel) -> float:
    """Compile the kernels in this process, or load them from numba's on-disk cache, by one small
    run of ``model`` (statics, stability check, a step, outputs); returns the wall time it took.

    numba compiles a kernel on its first call, so without this the first run of a process carries
    the compilation (about 30 s from an empty cache) in its wall time.  The kernels' types do not
    depend on the discretization: one warm-up serves every model of the process."""
    start = time.perf_counter()
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    sim.advance(sim.t + sim.internal_step)  # the stepping kernel that run() uses too
    return time.perf_counter() - start


def _history(rec: np.ndarray) -> dict[str, np.ndarray]:
    hist = {"time": rec[:, 0].copy()}
    for i, name in enumerate(OUTPUT_NAMES):
        hist[name] = rec[:, 1 + i].copy()
    if rec.shape[1] > 1 + S.N_OUT:
        hist["state"] = rec[:, 1 + S.N_OUT :].copy()
    return hist


__all__ = ["Simulator", "SimState", "check_inputs", "check_parameters", "warm_up", "INPUTS"]
