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
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import CraneError, InputError, StepError
from ..kernels import dynamics as D
from ..kernels import init_kernels as IK
from ..kernels import stepping as S
from ..kernels.layout import Point, Scal, Sim
from ..signals import BY_NAME, INPUT_NAMES, INPUTS, OUTPUT_NAMES, PARAMETERS
from .discretization import parse_discretization
from .model import CraneModel
from .setup_messages import check_step_count, setup_error
from .spec import load_spec

MODEL_PARAMETERS = ("discretization", "pedestal_model", "spec_file")  # fixed by compile_model
SIM_PARAMETERS = tuple(p.name for p in PARAMETERS if p.name not in MODEL_PARAMETERS)
DEFAULTS = {p.name: p.default for p in PARAMETERS}
SLICE = 1.0  # s of simulated time per slice of a run with progress reports, slice hooks or a stop predicate
# |t| <= MAX_TIME: a 115-day run; beyond it the RK4 step count and the time grid lose meaning (at
# 1 ms steps 9.3e15 s overflowed the step counter and "advanced" without integrating anything)
MAX_TIME = 1.0e7
MIN_OUTPUT_STEP = 1.0e-6  # s: finer recording than this is no output step but a bug
MAX_RECORD_BYTES = 2 * 1024**3  # a run() history larger than this is refused before it is allocated
# MAX_STEPS_PER_RUN bounds the steps of one run or advance (issue 23, defect 2; the step's own floor is
# IK.MIN_INTERNAL_STEP): MAX_TIME at the paper's 1 ms (a 115-day run, as before).
MAX_STEPS_PER_RUN = 10_000_000_000
# a run with a stop predicate (crane-sim run) integrates at most this many RK4 steps between two
# looks at it (~0.1-0.3 s of wall time on one core), so SIGINT/SIGTERM stop it within 2 s whatever
# the step; the slices end on output rows, so the rows are the same as an unsliced run's
SLICE_STEPS = 20_000
# ... and refuses a sliced run whose one output row alone needs more steps than this (~1-2 s)
MAX_ROW_STEPS = 5 * SLICE_STEPS


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_time(name: str, value: Any) -> float:
    """A finite time within +-MAX_TIME (s), as float."""
    if not _is_number(value) or not math.isfinite(float(value)) or abs(float(value)) > MAX_TIME:
        raise InputError(f"`{name}`: not a usable time, got {value!r}; expected a finite number of seconds "
                         f"from {-MAX_TIME:g} to {MAX_TIME:g}")
    return float(value)


def check_value(name: str, value: Any) -> Any:
    """Validate one input or parameter against the signal table; returns the clean value."""
    sig = BY_NAME[name]
    if sig.kind == "string":
        if not isinstance(value, str) or (sig.choices and value not in sig.choices):
            raise InputError(f"`{name}`: not allowed, got {value!r}; expected {sig.expected()}")
        return value
    if not _is_number(value):
        raise InputError(f"`{name}`: not a number, got {value!r}; expected {sig.expected()} ({sig.unit})")
    value = float(value)
    if not math.isfinite(value) or not sig.minimum <= value <= sig.maximum:
        raise InputError(f"`{name}`: out of range, got {value!r}; expected {sig.expected()} ({sig.unit})")
    if name == "internal_step":
        check_step_count(value)
    return value


def check_parameters(params: dict[str, Any], model: CraneModel | None = None) -> dict[str, Any]:
    """All simulation parameters (defaults filled in), validated.

    A model parameter (``MODEL_PARAMETERS``) is fixed when the model is compiled: with ``model``
    given it is accepted when it names that model's value and refused otherwise, never ignored."""
    unknown = sorted(set(params) - set(SIM_PARAMETERS) - set(MODEL_PARAMETERS))
    if unknown:
        raise InputError(
            f"`{unknown[0]}`: unknown parameter, got {params[unknown[0]]!r}; "
            f"expected one of: {', '.join(SIM_PARAMETERS)}"
        )
    if model is not None:
        for name in MODEL_PARAMETERS:
            if name in params:
                _check_model_parameter(model, name, params[name])
    clean = {name: check_value(name, params.get(name, DEFAULTS[name])) for name in SIM_PARAMETERS}
    return clean


def _check_model_parameter(model: CraneModel, name: str, value: Any) -> None:
    if not isinstance(value, str):
        raise InputError(f"`{name}`: not a string, got {value!r}; expected {BY_NAME[name].expected()}")
    if name == "discretization":
        same = parse_discretization(value).name == model.discretization.name
        has = model.discretization.name
    elif name == "pedestal_model":
        same, has = value == model.pedestal_model, model.pedestal_model
    else:
        try:
            same = load_spec(value or None) == model.spec
        except (CraneError, OSError) as exc:
            raise InputError(f"`spec_file`: no usable crane spec, got {value!r}: {exc}") from exc
        has = "the spec it was compiled from"
    if not same:
        raise InputError(f"`{name}`: fixed when the model is compiled, got {value!r}; expected the model's "
                         f"{has!r} (compile another model with compile_model for another value)")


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
    hook_clearance: float = math.inf  # what the upper hoist limit switch last measured (m)
    last_step: float = math.nan  # the length of the last RK4 step (the outputs' drive values); nan: the internal step
    # the brake's, the deck friction's and the upper hoist limit's switched states (Sim.BRAKE_APPLIED ..
    # Sim.HOIST_TRIPPED); empty: brake released, no rope torque measured yet, no stick anchor, the upper limit
    # switch not latched (each is found again within a step)
    switches: tuple[float, ...] = ()


SWITCHES = slice(Sim.BRAKE_APPLIED, Sim.HOIST_TRIPPED + 1)  # the data's switched states a SimState carries
N_SWITCHES = Sim.HOIST_TRIPPED + 1 - Sim.BRAKE_APPLIED


def _switches(state: SimState) -> np.ndarray:
    """The switched states of ``state``, checked: 0 or N_SWITCHES finite numbers."""
    values = np.asarray(state.switches, dtype=np.float64) if len(state.switches) else np.zeros(N_SWITCHES)
    if values.shape != (N_SWITCHES,) or not np.all(np.isfinite(values)):
        raise InputError(f"`state.switches`: not the switched states of get_state, got {state.switches!r}; "
                         f"expected {N_SWITCHES} finite numbers or none")
    return values


# --- what the constructor needs besides the compiled set-up
@dataclass(frozen=True)
class StaticsResult:
    """What Newton's method did for the static initial state: the ``iterations`` taken and the
    largest ``residual`` left (accelerations, m/s^2 and rad/s^2; lengths, m)."""

    iterations: int
    residual: float


def state_rate(model: CraneModel, data: D.SimData, t: float, y: np.ndarray) -> np.ndarray:
    """y' at (t, y) with the drives at rest (drum held): the scratch of ``data`` evaluated there."""
    ydot = np.empty_like(y)
    data.drv[:] = 0.0
    D.evaluate(model.kernel, data, t, y, ydot)
    return ydot


def check_steps_per_run(duration: float, internal_step: float) -> None:
    """Refuse a run or an advance of ``duration`` s needing more than MAX_STEPS_PER_RUN RK4 steps."""
    if duration > MAX_STEPS_PER_RUN * internal_step:
        raise InputError(
            f"`t_end`: too far for internal_step = {internal_step!r} s, got a run of {duration:g} s; expected "
            f"at most {MAX_STEPS_PER_RUN * internal_step:g} s ({MAX_STEPS_PER_RUN:d} RK4 steps per run)")


def setup_code(name: str, value: Any) -> float:
    """The number the compiled set-up's ``setup`` vector holds for parameter ``name`` = ``value``: a
    number as it is, a string of choices as the index of its value among them, a free-form string 0."""
    sig = BY_NAME[name]
    if sig.kind != "string":
        return float(value)
    return float(sig.choices.index(value)) if sig.choices else 0.0


def setup_vector(params: dict[str, Any], start_time: float) -> np.ndarray:
    """The ``setup`` vector (``kernels.init_kernels.Setup``'s index space) of checked simulation
    parameters (:func:`check_parameters`; the model's own, fixed when it is compiled and absent
    there, are 0: the set-up reads none of them)."""
    v = np.zeros(IK.N_SETUP)
    for i, sig in enumerate(PARAMETERS):  # Setup is made from the table's order
        if sig.name in params:
            v[i] = setup_code(sig.name, params[sig.name])
    v[IK.Setup.START_TIME] = start_time
    return v


def _without_the_gil(kernel: Callable[..., Any], *args: Any) -> Any:
    """``kernel(*args)`` (compiled with nogil) in a thread of its own while this thread waits, so that a
    signal is taken here within a twentieth of a second however long the kernel runs (issue 23: every
    command and the node end within 2 s of SIGTERM; a fine discretization's set-up takes 10 s).  On an
    exception here (KeyboardInterrupt) the kernel finishes on its own in the background, on arrays that
    nothing reads any more, and the exception goes on."""
    answer: list[Any] = []
    worker = threading.Thread(target=lambda: answer.append(kernel(*args)), name="crane-setup", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.05)
    if not answer:
        raise CraneError(f"the compiled set-up {getattr(kernel, '__name__', kernel)} gave no answer")
    return answer[0]


class Simulator:
    """A crane simulation: the state, its inputs and the stepping.

    ``Simulator(model, load_mass=10000, load_start="deck", ...)`` takes any
    parameter of the signal table by name (``signals.PARAMETERS``), computes
    the static initial state (Newton, section 2.4) at ``start_time`` (s,
    default 0: the base and deck motions are evaluated there) and checks the
    RK4 step against the stability limit of the linearised model there: the
    compiled set-up (``kernels.init_kernels.setup_simulation``, the native
    FMU's too), whose refusals are raised in the words of
    ``api.setup_messages``.

    The model (constants) is shared and never changes; everything this simulation changes is in
    ``data`` (:class:`~crane_model.kernels.dynamics.SimData`), advanced by the compiled
    :func:`~crane_model.kernels.stepping.rollout`.  ``statics`` tells what Newton's method did.
    """

    def __init__(self, model: CraneModel, *, inputs: dict[str, float] | None = None, start_time: float = 0.0,
                 **params: Any):
        start_time = check_time("start_time", start_time)
        self.model = model
        self.params = check_parameters(params, model)
        self.data = D.make_data(model.kernel)
        # numba links the kernels' cached libraries by name as they are loaded, so which compiled copy
        # of the equations of motion a kernel ends up calling depends on the order a process first
        # called them in: a process that evaluated the model on its own (the node asks joint_efforts
        # before its first step) stepped otherwise than one that did not, in the last bits.  One
        # evaluation here, before the set-up and the stepping, loads them in one order in every
        # process: API = CLI = FMU = node, bit for bit (tests/test_one_behaviour.py).
        state_rate(model, self.data, float(start_time), self.data.y)
        if inputs:
            self.set_inputs(**inputs)
        n = 2 * model.nq
        info = np.zeros(IK.N_INFO)
        status = _without_the_gil(IK.setup_simulation, model.kernel, self.data,
                                  setup_vector(self.params, float(start_time)), np.zeros((n, n)),
                                  np.zeros(IK.work_size(model.nq, model.n_struct)), info)
        if status != IK.InitStatus.OK:
            raise setup_error(status, info, self.params, model.name, model.structure == "crane")
        self.statics = StaticsResult(int(info[IK.Info.ITERATIONS]), float(info[IK.Info.RESIDUAL]))
        self.stable_step = float(info[IK.Info.STABLE_STEP])
        self.internal_step = float(info[IK.Info.INTERNAL_STEP])
        self._info = info
        self._initial = self.get_state()

    def make_data(self) -> D.SimData:
        """A copy of this simulation's data (load, rope rest lengths from the statics, deck position,
        modes, state, scratch): the scratch for :func:`rollout` runs of this set-up, for instance
        several at once from one static state, while the simulator itself stays where it is."""
        return D.SimData(*(array.copy() for array in self.data))

    def set_internal_step(self, step: float) -> None:
        """Another RK4 step from now on (0: the simulator's choice), checked against the stability
        limit found at the static state; nothing changes on error."""
        step = check_value("internal_step", step)
        chosen = IK.choose_step(step, self.stable_step)
        if chosen < 0.0:
            raise setup_error(IK.InitStatus.STEP_TOO_LARGE, self._info, {**self.params, "internal_step": step},
                              self.model.name)
        self.internal_step = float(chosen)
        self.data.sim[Sim.LAST_STEP] = self.internal_step
        self._initial = replace(self._initial, last_step=self.internal_step)

    def linearize(self, eps: float = 1e-7) -> np.ndarray:
        """Jacobian d(y')/dy of the state equations at the current state, drives held."""
        y = self.data.y.copy()
        n = len(y)
        jac = np.empty((n, n))
        IK.linearization(self.model.kernel, self.data, self._t, y, jac, np.empty(n), np.empty(n), np.empty(n),
                         float(eps))
        state_rate(self.model, self.data, self._t, self.data.y)  # the scratch back at the state itself
        return jac

    # --- inputs
    def set_inputs(self, **inputs: float) -> None:
        """Hold new input values (validated first; nothing changes on error)."""
        clean = check_inputs(inputs)
        for name, value in clean.items():
            self.data.inputs[INPUT_NAMES.index(name)] = value

    # --- state
    @property
    def t(self) -> float:
        return float(self.data.sim[Sim.TIME])

    @property
    def _t(self) -> float:
        return float(self.data.sim[Sim.TIME])

    @_t.setter
    def _t(self, value: float) -> None:
        self.data.sim[Sim.TIME] = value  # the time is the data's, with the state

    @property
    def y(self) -> np.ndarray:
        return self.data.y.copy()

    def get_state(self) -> SimState:
        return SimState(self._t, self.data.y.copy(), self.data.inputs.copy(), self.data.base_in.copy(),
                        float(self.data.sim[Sim.HOOK_CLEARANCE]), float(self.data.sim[Sim.LAST_STEP]),
                        tuple(float(v) for v in self.data.sim[SWITCHES]))

    def set_state(self, state: SimState) -> None:
        """Restore a state of :meth:`get_state`: all of it, or (on InputError) nothing."""
        if not isinstance(state, SimState):
            raise InputError(f"`state`: not a SimState, got {type(state).__name__}; expected what get_state returns")
        t = check_time("state.t", state.t)
        data = self.data
        y = _state_array("state.y", state.y, data.y.shape[0], self.model.name)
        inputs = _state_array("state.inputs", state.inputs, data.inputs.shape[0], self.model.name)
        base_in = _state_array("state.base_in", state.base_in, data.base_in.shape[0], self.model.name)
        try:
            check_inputs(dict(zip(INPUT_NAMES, inputs.tolist(), strict=True)))  # each within its range
        except InputError as exc:
            raise InputError(f"`state.inputs`: {exc}") from exc
        clearance = state.hook_clearance
        if not _is_number(clearance) or math.isnan(clearance) or clearance < 0:
            raise InputError(f"`state.hook_clearance`: not a distance, got {clearance!r}; expected a number >= 0 "
                             f"(m, or inf)")
        last_step = state.last_step
        if not _is_number(last_step) or not (math.isnan(last_step) or 0 < last_step <= MAX_TIME):
            raise InputError(f"`state.last_step`: not a step length, got {last_step!r}; expected a time > 0 s "
                             f"(or nan)")
        switches = _switches(state)
        data.sim[Sim.HOOK_CLEARANCE] = clearance
        data.sim[Sim.LAST_STEP] = self.internal_step if math.isnan(last_step) else last_step
        data.sim[SWITCHES] = switches
        self._t = t
        data.y[:] = y
        data.inputs[:] = inputs
        data.base_in[:] = base_in

    def reset(self) -> None:
        """Back to the static initial state."""
        self.set_state(self._initial)

    # --- what the state means
    def outputs(self) -> dict[str, float]:
        """Outputs of the signal table at the current state."""
        out = np.empty(S.N_OUT)
        S.outputs(self.model.kernel, self.data, self._t, out)
        if not np.all(np.isfinite(out)):
            bad = [name for name, value in zip(OUTPUT_NAMES, out, strict=True) if not math.isfinite(value)]
            raise StepError(self._t, f"{S.STATUS_TEXT[S.OUTPUT_NOT_FINITE]}: {', '.join(bad)}", self.get_state())
        values = dict(zip(OUTPUT_NAMES, out.tolist(), strict=True))
        values["load_on_deck"] = bool(values["load_on_deck"])
        return values

    def _state_or_current(self, y: Any) -> np.ndarray:
        if y is None:
            return self.data.y.copy()
        return _state_array("y", y, self.data.y.shape[0], self.model.name)

    def _evaluated(self, y: Any, t: Any) -> np.ndarray:
        """The scratch of ``data`` evaluated at state ``y`` and time ``t`` (the current ones by default;
        drives at rest); the simulator's state is untouched."""
        y = self._state_or_current(y)
        state_rate(self.model, self.data, self._t if t is None else check_time("t", t), y)
        return y

    def steps_to(self, t_end: float) -> tuple[int, float]:
        """``(n, h)``: the RK4 steps an advance from ``t`` to ``t_end`` takes, ``n`` equal steps of ``h``
        s, as few as keep each within ``internal_step`` (what :meth:`advance` and :meth:`run` do)."""
        n, h = S.interval_steps(self.t, float(t_end), self.internal_step)
        return int(n), float(h)

    def geometry(self, y: Any = None, t: Any = None) -> dict[str, np.ndarray]:
        """Where things are at state ``y`` and time ``t`` (the current ones by default; the base and
        deck move with time), in {0}: ``elements`` (nb x 3) the origin of every rigid element (joint
        points, in chain order), ``element_parent`` (nb,), and the rope points ``drum``, ``apex``,
        ``head`` and ``hook`` (3 each); the orientations ``element_rotation`` (nb x 3 x 3, element
        axes in {0}), the crane base {A} (``base``: origin, ``base_rotation``) and the supply-vessel
        deck (``deck``: the deck point below the load's landing spot, ``deck_rotation``, z its normal).
        For views such as the ROS node's markers and the logs' ``/tf``; the simulator's state is left
        as it was."""
        y = self._evaluated(y, t)
        data = self.data
        return {
            "elements": data.pos.copy(),
            "element_rotation": data.R.copy(),
            "element_parent": self.model.kernel.body_parent.copy(),
            "base": data.frames[0, 0].copy(),
            "base_rotation": data.frame_R[0].copy(),
            "deck": data.frames[1, 0].copy(),
            "deck_rotation": data.frame_R[1].copy(),
            "drum": data.pt_pos[Point.DRUM].copy(),
            "apex": data.pt_pos[Point.APEX].copy(),
            "head": data.pt_pos[Point.HEAD].copy(),
            "hook": y[self.model.i_load : self.model.i_load + 3].copy(),
            "luff_drum": data.pt_pos[Point.LUFF_DRUM].copy(),  # the luffing rope: luff_drum -> apex -> head
        }

    def joint_efforts(self, y: Any = None, t: Any = None) -> np.ndarray:
        """Generalized force of each coordinate's spring at state ``y`` (the current state by default):
        the elastic moment ``-c q`` of every sde (eq. 14; for the equivalent pedestal with the stiffness
        of Table 1 at that state), 0 for psi, the load, the drum and the drives.  The simulator's state
        is left as it was."""
        y = self._evaluated(y, t)
        efforts = np.zeros(self.model.nq)
        ns = self.model.n_struct
        efforts[:ns] = -self.data.stiffness[:ns] * y[:ns]
        return efforts

    def drive_loads(self, y: Any = None, t: Any = None) -> dict[str, float]:
        """What the rope drives hold at state ``y`` and time ``t`` (the current ones by default):
        ``hoist_drum`` the hoist rope's torque on the drum reversed, T r (N m, eq. 30's F[drum]; the
        torque a held drum's brake or drive gives, the drum's own inertia torque J theta'' not in it),
        ``luffing_winch`` the luffing rope's tension (N), which the winch hauls against.  The
        simulator's state is left as it was."""
        self._evaluated(y, t)
        return {"hoist_drum": -float(self.data.scal[Scal.ROPE_TORQUE]),
                "luffing_winch": float(self.data.scal[Scal.LUFF_TENSION])}

    def mass_matrix(self, y: Any = None, t: Any = None) -> np.ndarray:
        """The structure's mass matrix A of eq. (32) (n_struct x n_struct) at state ``y`` and time ``t``
        (the current ones by default); the simulator's state is left as it was."""
        self._evaluated(y, t)
        ns = self.model.n_struct
        return self.data.A[:ns, :ns].copy()

    # --- stepping
    def advance(self, t_end: float, *, rollback: bool = False, **inputs: float) -> dict[str, float]:
        """Advance to ``t_end`` with the given inputs held (others keep their values).

        On a :class:`StepError` the state is the last good one, or with
        ``rollback=True`` the one this call started from (an FMI master's
        discarded step).
        """
        t_end = self._check_t_end(t_end)
        self.set_inputs(**inputs)
        # what a step changes: the state and the scalars (time, limit switch, last step)
        before = (self.data.y.copy(), self.data.sim.copy()) if rollback else None
        try:
            if t_end > self._t:
                self._rollout(np.array([self._t, t_end]), _NO_RECORD)
            return self.outputs()
        except StepError:
            if before is not None:
                self.data.y[:], self.data.sim[:] = before
            raise

    def _check_t_end(self, t_end: Any) -> float:
        t_end = check_time("t_end", t_end)
        if t_end < self._t:
            raise InputError(f"`t_end`: not after the current time, got {t_end!r}; expected a time >= {self._t!r}")
        check_steps_per_run(t_end - self._t, self.internal_step)
        return t_end

    def _rollout(self, grid: np.ndarray, rec: np.ndarray, change_row: np.ndarray = None,
                 change_inputs: np.ndarray = None) -> int:
        """The compiled rollout over ``grid`` from the current state; returns the rows done, or
        raises StepError at the last good state."""
        if change_row is None:
            change_row, change_inputs = _NO_CHANGE_ROW, self.data.inputs.reshape(1, -1)[:0]
        status, rows, t_good = S.rollout(self.model.kernel, self.data, grid, self.internal_step, change_row,
                                         change_inputs, rec)
        self._t = float(t_good)
        if status != S.OK:
            raise StepError(self._t, S.STATUS_TEXT[status], self.get_state())
        return rows

    def run(self, t_end: float, *, output_step: float = 0.01,
            schedule: list[tuple[float, dict[str, float]]] | None = None,
            progress: Callable[[float], None] | None = None,
            record_state: bool = False,
            on_slice: Callable[[dict[str, np.ndarray], int], None] | None = None,
            stop: Callable[[], bool] | None = None) -> dict[str, np.ndarray]:
        """Run to ``t_end`` recording every ``output_step``; returns ``{"time": ..., output: ...}``
        (and ``"state"``, rows of y = [q, q'], with ``record_state``).

        ``schedule`` lists ``(time, inputs)`` changes; each applies from its time on
        (times are rounded to the output grid).  On a :class:`StepError` the
        history so far is attached to the error as ``error.history``.  The rows are those of
        :meth:`advance` called at every output time ``t0 + k output_step``.

        With ``progress``, ``on_slice`` or ``stop`` the run goes in slices of ``SLICE`` s of
        simulated time and at most ``SLICE_STEPS`` RK4 steps (whole output rows: on the same grid, so
        the rows are the same; an output row of more than ``MAX_ROW_STEPS`` steps is refused, as it
        could not stop in time): after each slice
        ``progress(t)`` and ``on_slice(rows, first)`` (the slice's rows; ``first`` = 1 when its row 0
        repeats the previous slice's last row; on a StepError the rows computed), and before each
        ``stop()``, which ends the run early when true (the history then ends at that slice).
        """
        t_end = self._check_t_end(t_end)
        if not _is_number(output_step) or not MIN_OUTPUT_STEP <= output_step <= MAX_TIME:
            raise InputError(f"`output_step`: out of range, got {output_step!r}; expected a time from "
                             f"{MIN_OUTPUT_STEP:g} to {MAX_TIME:g} s")
        changes = _check_schedule(schedule)
        for name, hook in (("progress", progress), ("on_slice", on_slice), ("stop", stop)):
            if hook is not None and not callable(hook):
                raise InputError(f"`{name}`: not callable, got {hook!r}; expected a function")
        total_rows = max(0, round((t_end - self._t) / output_step))
        width = 1 + S.N_OUT + (len(self.data.y) if record_state else 0)
        if (total_rows + 1) * width * 8 > MAX_RECORD_BYTES:
            raise InputError(f"`output_step`: too fine for a run of {t_end - self._t:g} s, got {output_step!r}; "
                             f"expected at most {MAX_RECORD_BYTES // (width * 8):d} rows of history (a larger "
                             f"output step, or several shorter runs)")
        t_start = self._t
        grid = t_start + np.arange(total_rows + 1) * output_step
        change_row, change_inputs = self._changes(changes, t_start, output_step, total_rows)
        rec = np.full((total_rows + 1, width), np.nan)
        try:
            first = self.outputs()
        except StepError as err:
            err.history = _history(rec[:0])  # not even the first row is good
            raise
        rec[0, 0] = self._t
        rec[0, 1 : 1 + S.N_OUT] = list(first.values())
        if record_state:
            rec[0, 1 + S.N_OUT :] = self.data.y
        sliced = progress is not None or on_slice is not None or stop is not None
        chunk = max(1, round(SLICE / output_step)) if sliced else max(1, total_rows)
        if sliced:  # a slice is bounded in RK4 steps too, so stop() is asked often whatever the step
            row_steps = max(1, math.ceil(output_step / self.internal_step))
            if row_steps > MAX_ROW_STEPS:
                raise InputError(f"`output_step`: too long for internal_step = {self.internal_step!r} s, got "
                                 f"{output_step!r}; expected at most {MAX_ROW_STEPS * self.internal_step:g} s "
                                 f"({MAX_ROW_STEPS:d} RK4 steps per output row, so that a stop request is "
                                 f"answered within a second or two)")
            chunk = max(1, min(chunk, SLICE_STEPS // row_steps))
        row = 0
        if total_rows == 0 and on_slice is not None:
            on_slice(_history(rec), 0)
        try:
            while row < total_rows:
                if stop is not None and stop():
                    return _history(rec[: row + 1])
                end = min(total_rows, row + chunk)
                take = (change_row >= row) & (change_row < end)
                self._rollout(grid[row : end + 1], rec[row : end + 1], change_row[take] - row, change_inputs[take])
                self._t = float(grid[end])
                if on_slice is not None:
                    on_slice(_history(rec[row : end + 1]), 1 if row else 0)
                row = end
                if progress is not None:
                    progress(self._t)
        except StepError as err:
            done = row + int(np.sum(np.isfinite(rec[row + 1 :, 0])))
            if on_slice is not None and done > row - (0 if row else 1):
                on_slice(_history(rec[row : done + 1]), 1 if row else 0)
            err.history = _history(rec[: done + 1])
            raise
        return _history(rec)

    def _changes(self, changes: list[tuple[float, dict[str, float]]], t_start: float, output_step: float,
                 total_rows: int) -> tuple[np.ndarray, np.ndarray]:
        """Each change as (the row it applies from, every input's value from then on)."""
        rows, vectors = [], []
        held = self.data.inputs.copy()
        for when, values in changes:
            # a change applies from the first row starting at or after its time (within 1e-12 s)
            row = max(0, math.ceil((when - t_start - 1e-12) / output_step))
            while row > 0 and t_start + (row - 1) * output_step + 1e-12 >= when:
                row -= 1
            while t_start + row * output_step + 1e-12 < when:
                row += 1
            for name, value in values.items():
                held[INPUT_NAMES.index(name)] = value
            rows.append(min(row, total_rows))
            vectors.append(held.copy())
        if not rows:
            return _NO_CHANGE_ROW, held.reshape(1, -1)[:0]
        return np.array(rows, dtype=np.int64), np.array(vectors)


_NO_RECORD = np.zeros((1, 1 + S.N_OUT))
_NO_CHANGE_ROW = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True)
class RolloutResult:
    """What :func:`rollout` did: ``status`` (0 = every row done, else ``stepping.STATUS_TEXT``'s key),
    ``rows`` done, and ``t`` the time of the last good state (``data.y``)."""

    status: int
    rows: int
    t: float

    @property
    def ok(self) -> bool:
        return self.status == S.OK

    @property
    def reason(self) -> str:
        return S.STATUS_TEXT.get(self.status, "")


def rollout(model: CraneModel, data: D.SimData, state: SimState, grid: np.ndarray, commands: np.ndarray,
            out: np.ndarray, internal_step: float) -> RolloutResult:
    """Run ``state`` of ``model`` over the time ``grid`` (n + 1 increasing times) with the inputs of
    row r held over [grid[r], grid[r + 1]] into the caller's ``out``; stateless: every call starts
    from ``state``.  ``data`` carries the set-up of the simulation the state belongs to (load, rope
    rest lengths of its statics, deck position, modes) and is its scratch: a simulator's
    :meth:`Simulator.make_data` (one per thread), or its own ``data``, which the run then moves.

    ``commands`` is (n, len(INPUTS)): every input of every row, in the signal table's order (what
    ``check_inputs`` allows).  ``out`` is (n + 1, 1 + len(OUTPUTS)) or, to record the state too,
    (n + 1, 1 + len(OUTPUTS) + 2 nq): row r + 1 receives ``[grid[r + 1], outputs..., (y)]`` (row 0
    is the caller's; the rows not reached are left as they were).  The steps of a row are the fewest
    equal RK4 steps of at most ``internal_step``: exactly what :meth:`Simulator.advance` takes
    between the same two times, so a rollout and a sequence of advances agree to the bit.  One
    compiled call runs the whole grid.  The arrays are checked first; nothing runs on error."""
    if not isinstance(state, SimState):
        raise InputError(f"`state`: not a SimState, got {type(state).__name__}; expected Simulator.get_state()'s")
    grid = np.ascontiguousarray(grid, dtype=np.float64)
    if grid.ndim != 1 or len(grid) < 2 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0) \
            or np.max(np.abs(grid)) > MAX_TIME:
        raise InputError(f"`grid`: not an increasing time grid, got shape {grid.shape}; expected 2 or more finite "
                         f"increasing times within +-{MAX_TIME:g} s")
    n = len(grid) - 1
    commands = np.ascontiguousarray(commands, dtype=np.float64)
    if commands.shape != (n, len(INPUT_NAMES)):
        raise InputError(f"`commands`: wrong shape, got {commands.shape}; expected ({n}, {len(INPUT_NAMES)}): every "
                         f"input for each of the grid's {n} rows")
    low = np.array([BY_NAME[name].minimum for name in INPUT_NAMES])
    high = np.array([BY_NAME[name].maximum for name in INPUT_NAMES])
    bad = ~(np.isfinite(commands) & (commands >= low) & (commands <= high))
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        name = INPUT_NAMES[col]
        raise InputError(f"`commands[{row}, {col}]` ({name}): out of range, got {commands[row, col]!r}; expected "
                         f"{BY_NAME[name].expected()} ({BY_NAME[name].unit})")
    widths = (1 + S.N_OUT, 1 + S.N_OUT + 2 * model.nq)
    if not isinstance(out, np.ndarray) or out.dtype != np.float64 or out.ndim != 2 or out.shape[0] != n + 1 \
            or out.shape[1] not in widths or not out.flags.c_contiguous or not out.flags.writeable:
        raise InputError(f"`out`: not a writeable C-contiguous float64 array of shape ({n + 1}, {widths[0]}) or "
                         f"({n + 1}, {widths[1]}), got {getattr(out, 'shape', type(out).__name__)}")
    if not _is_number(internal_step) or not 0 < internal_step <= BY_NAME["internal_step"].maximum:
        raise InputError(f"`internal_step`: not a step, got {internal_step!r}; expected a time > 0 and at most "
                         f"{BY_NAME['internal_step'].maximum:g} s")
    if data.y.shape != state.y.shape or data.stiffness.shape != model.kernel.sde_stiffness.shape:
        raise InputError(f"`data`: not the data of {model.name}; expected a simulator's make_data() or its data")
    data.y[:] = state.y
    data.sim[Sim.TIME] = state.t
    data.sim[Sim.SEA_TIME] = math.nan  # the data may have served another model's sea
    data.inputs[:] = state.inputs
    data.base_in[:] = state.base_in
    data.sim[Sim.HOOK_CLEARANCE] = state.hook_clearance
    data.sim[Sim.LAST_STEP] = internal_step if math.isnan(state.last_step) else state.last_step
    data.sim[SWITCHES] = _switches(state)
    status, rows, t_good = S.rollout(model.kernel, data, grid, float(internal_step), np.arange(n, dtype=np.int64),
                                     commands, out)
    return RolloutResult(int(status), int(rows), float(t_good))


def warm_up(model: CraneModel) -> float:
    """Compile the kernels in this process, or load them from numba's on-disk cache, by one small
    run of ``model`` (statics, stability check, a step, outputs); returns the wall time it took.

    numba compiles a kernel on its first call, so without this the first run of a process carries
    the compilation (about 30 s from an empty cache) in its wall time.  The kernels' types do not
    depend on the discretization: one warm-up serves every model of the process."""
    start = time.perf_counter()
    sim = Simulator(model, load_start="hanging", base_motion="none", hoist_drive="kinematic")
    sim.run(sim.t + 2 * sim.internal_step, output_step=sim.internal_step)  # the rollout, recording
    sim.advance(sim.t + sim.internal_step)  # and without recording
    return time.perf_counter() - start


def _state_array(name: str, value: Any, size: int, model_name: str) -> np.ndarray:
    """A copy of ``value`` as ``size`` finite float64 values, or InputError."""
    try:
        array = np.array(value, dtype=np.float64)  # a copy: the caller's array never becomes the state
    except (TypeError, ValueError) as exc:
        raise InputError(f"`{name}`: not numbers, got {type(value).__name__}; expected {size} finite "
                         f"floats ({exc})") from exc
    if array.shape != (size,):
        raise InputError(f"`{name}`: wrong shape for {model_name}, got {array.shape}; expected ({size},)")
    if not np.all(np.isfinite(array)):
        raise InputError(f"`{name}`: not finite at index {int(np.argmin(np.isfinite(array)))}; expected {size} "
                         f"finite values")
    return array


def _check_schedule(schedule: Any) -> list[tuple[float, dict[str, float]]]:
    """``[(time, {input: value, ...}), ...]`` validated whole before the run starts."""
    if schedule is None:
        return []
    if isinstance(schedule, (str, bytes, dict)) or not hasattr(schedule, "__iter__"):
        raise InputError(f"`schedule`: not a list, got {type(schedule).__name__}; expected a list of "
                         f"(time, {{input: value}}) pairs")
    clean = []
    for i, entry in enumerate(schedule):
        if isinstance(entry, (str, bytes)) or not hasattr(entry, "__len__") or len(entry) != 2 \
                or not isinstance(entry[1], dict):
            raise InputError(f"`schedule[{i}]`: not a (time, inputs) pair, got {entry!r}; expected "
                             f"(time in s, {{input name: value}})")
        clean.append((check_time(f"schedule[{i}] time", entry[0]), check_inputs(entry[1])))
    return sorted(clean, key=lambda c: c[0])


def _history(rec: np.ndarray) -> dict[str, np.ndarray]:
    hist = {"time": rec[:, 0].copy()}
    for i, name in enumerate(OUTPUT_NAMES):
        hist[name] = rec[:, 1 + i].copy()
    if rec.shape[1] > 1 + S.N_OUT:
        hist["state"] = rec[:, 1 + S.N_OUT :].copy()
    return hist


__all__ = ["INPUTS", "RolloutResult", "SimState", "Simulator", "StaticsResult", "check_inputs", "check_parameters",
           "check_step_count", "rollout", "state_rate", "warm_up"]
