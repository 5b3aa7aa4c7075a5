"""The ``crane-sim`` command (docs/interfaces.md, "Command line").

A thin layer: argument parsing, a progress bar, files and a summary.  The
physics is in the core, the plots and CSV in :mod:`crane_model.apps.report`, the
benchmark in :mod:`crane_model.apps.bench`.  Errors the core raises on purpose
(:class:`crane_model.CraneError`) are printed as ``crane-sim: error: <message>``
and end the command with exit status 2.

The core's commands are ``run``, ``bench``, ``sweep``, ``operability``, ``paper`` and ``verify``.  The adapters add
theirs (``build-fmu``, ``node``, ``replay``), the MCAP log of ``run`` and the FMU part of ``bench`` as plug-ins: entry
points of the groups in :data:`GROUPS` (docs/adapters.md), loaded when the parser is built or the
part is used, never when this module is imported; the core imports no adapter.  A command that
needs an extra that is not installed says which one and exits with status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shlex
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from multiprocessing import resource_tracker
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..api.build import build_simulator, model_for
from ..api.discretization import parse_discretization
from ..api.files import check_out_dir  # the checks every command's --out has (empty, a NUL, /proc, a file)
from ..api.metrics import lift_off_time, limit_events
from ..api.run_record import RunRecord, make_record
from ..api.scenarios import SCENARIOS
from ..api.simulate import MODEL_PARAMETERS, warm_up
from ..api.slices import plan_rows, run_in_slices
from ..api.spec import load_spec
from ..errors import CraneError, InputError, StepError
from ..signals import DEFAULT_DISCRETIZATION, INPUT_NAMES
from . import bench as B
from .animation import ANIMATION_FORMATS, FPS, MAGNIFY, check_options, check_writer, lift_pictures
from .paper import PARTS, reproduce_paper
from .progress import Progress, WorkProgress
from .report import plot_history, write_csv
from .sweep import annual as A
from .sweep.case import check_lift_geometry
from .sweep.run import check_out_dir as sweep_out_dir
from .sweep.run import check_scheduler, run_sweep
from .sweep.sweep_file import expand_cases, load_sweep
from .verification import check_names, run_checks
from .verification.report import write_report

PROG = "crane-sim"
DISTRIBUTION = "offshore-crane-sim"
EXIT_ERROR = 2

# --------------------------------------------------------------------------- plug-ins and extras

COMMANDS = "crane_sim.commands"  # name = a command; the object: add(subparsers), which adds it
RUN_LOGS = "crane_sim.run_logs"  # the object: open(out_dir, metadata, schedule, model) -> a run log
BENCHMARKS = "crane_sim.benchmarks"  # the object: run(args) -> exit status, after the core's table
LIVE_VIEWS = "crane_sim.live_views"  # the object: open(sim, port, rate) -> a run log that serves the run live
GROUPS = (COMMANDS, RUN_LOGS, BENCHMARKS, LIVE_VIEWS)
# The extra that installs a module (by its top-level name): pyproject.toml's optional dependencies
EXTRA_OF_MODULE = {
    **dict.fromkeys(("fmu", "pythonfmu", "fmpy", "libcosimpy"), "fmu"),
    **dict.fromkeys(("ros2_node", "rclpy", "mcap", "mcap_ros2", "rosidl_runtime_py", "rpyutils"), "ros"),
    **dict.fromkeys(("matplotlib", "PIL"), "plot"),
    "foxglove": "live",
    **dict.fromkeys(("dask", "distributed", "pyarrow"), "sweep"),
}
ROS_MESSAGE_PACKAGES = ("_msgs", "_srvs", "_interfaces")  # std_msgs, std_srvs, rcl_interfaces, ...: `ros`


def extra_of(err: ImportError) -> str | None:
    """The extra that installs the module an ImportError misses, or None if it is none of theirs."""
    top = (err.name or "").partition(".")[0]
    if top in EXTRA_OF_MODULE:
        return EXTRA_OF_MODULE[top]
    return "ros" if top.endswith(ROS_MESSAGE_PACKAGES) else None


def install_hint(extra: str) -> str:
    hint = f"pip install '{DISTRIBUTION}[{extra}]'"
    return hint + " (the ROS 2 wheels exist for Linux only)" if extra == "ros" else hint


def needs_extra(what: str, extra: str, err: ImportError | None = None) -> int:
    """``crane-sim: error: <what> needs the `<extra>` extra (<what is missing>): pip install ...``; status 2."""
    missing = f" ({err})" if err is not None else ""
    return error(f"{what} needs the `{extra}` extra{missing}: {install_hint(extra)}")


@dataclass(frozen=True)
class Plugin:
    """A plug-in of a group: its name, its object (``module:attribute``) and the extra it comes with."""

    group: str
    name: str
    value: str
    extra: str | None = None

    def load(self) -> Any:
        return importlib_metadata.EntryPoint(self.name, self.value, self.group).load()


def plugins(group: str) -> list[Plugin]:
    """The plug-ins of ``group``: its installed entry points, each with the extra its entry point names
    (``name = "module:object [extra]"`` in pyproject.toml). An editable install made before an entry point
    was declared lacks it: ``pip install -e .`` again (make does when pyproject.toml changes)."""
    try:
        installed = list(importlib_metadata.entry_points(group=group))
    except Exception:  # a damaged metadata directory of some distribution: no plug-in, the core's commands stay
        installed = []
    found: dict[str, Plugin] = {}
    for ep in installed:
        if ep.name not in found:  # the first distribution on the path that declares a name has it
            found[ep.name] = Plugin(group, ep.name, ep.value, ep.extras[0] if ep.extras else None)
    return list(found.values())


def load_plugin(plugin: Plugin) -> tuple[Any, str | None, ImportError | None]:
    """``(object, None, None)``, or ``(None, extra, error)`` when it cannot be imported: ``extra`` is
    the one that installs the missing module, else the one a first-party plug-in comes with, else
    None.  A plug-in that cannot be imported never stops the other commands."""
    try:
        return plugin.load(), None, None
    except ImportError as err:
        return None, extra_of(err) or plugin.extra, err


def cannot_import(what: str, extra: str | None, err: ImportError) -> int:
    """The error of a part that cannot be imported: the extra to install, or the import error."""
    if extra is not None:
        return needs_extra(what, extra, err)
    return error(f"{what} cannot be imported: {err}")


# --------------------------------------------------------------------------- helpers


def error(message: str) -> int:
    """Print ``crane-sim: error: <message>`` on stderr; returns the exit status 2 (the adapters' too)."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return EXIT_ERROR


def note(message: str) -> None:
    """Print ``crane-sim: <message>`` on stderr: what a command leaves out, and why."""
    print(f"{PROG}: {message}", file=sys.stderr)


def _ascii(text: str) -> str:
    """``text`` for a number's conversion: ASCII only (Python's float() and int() also read non-ASCII
    digits, ``'\uff13'`` as 3: a flag's number is written in ASCII, issue 23's defect 12)."""
    if not text.isascii():
        raise ValueError(f"not ASCII: {text!r}")
    return text


def positive_float(text: str) -> float:
    try:
        value = float(_ascii(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(_ascii(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {text!r}")
    return value


def _checked(convert: Callable[[str], Any], ok: Callable[[Any], bool], expected: str) -> Callable[[str], Any]:
    """An argparse type: ``convert(text)`` when it converts and passes ``ok``; else the error says what
    was ``expected``."""
    def parse(text: str) -> Any:
        try:
            value = convert(_ascii(text))
        except ValueError:
            value = None
        if value is None or not ok(value):
            raise argparse.ArgumentTypeError(f"not {expected}, got {text!r}")
        return value

    return parse


_port = _checked(int, lambda v: 0 <= v <= 65535, "a port: an integer 0..65535 (0: any free)")
_rate = _checked(float, lambda v: math.isfinite(v) and v >= 0, "a real-time factor: a number >= 0")
non_negative_float = _checked(float, lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0")


def at_most(convert: Callable[[str], Any], high: float, expected: str) -> Callable[[str], Any]:
    """``convert`` (positive_float, positive_int) with an upper bound: a figure no run needs is refused
    at once, not after a start-up (``bench --repeat 1e9`` ran on)."""
    def parse(text: str) -> Any:
        value = convert(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"not {expected}, got {text!r}")
        return value

    return parse


_repeats = at_most(positive_int, 1000, "a number of timed runs: an integer 1..1000")
_bench_seconds = at_most(positive_float, 3600.0, "a time in s: a number in (0, 3600]")


def _assignment(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` -> ``(name, value)``; the value is a float when it parses as one, else a string."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        value: Any = float(_ascii(raw))
    except ValueError:
        value = raw  # a string: the signal table refuses it where a number is expected
    return name, value


def _write_results(history: dict[str, np.ndarray], out_dir: Path, label: str,
                   record: RunRecord | None = None, pictures: Callable[[], list[Path]] | None = None,
                   plots: bool = True) -> list[Path]:
    """Write everything ``run`` produces for one history (the plots when matplotlib is installed,
    and ``pictures()``: the still of peak eta and the animation); returns the paths.  The CSV's
    sidecar carries the run's ``record``."""
    paths = [write_csv(history, out_dir / "results.csv", record=record)]
    if not plots:
        return paths
    try:
        paths += plot_history({label: history}, out_dir)
        if pictures is not None:
            paths += pictures()
    except ImportError as err:
        if extra_of(err) != "plot":
            raise
        note(f"run: no PNG plots and no animation: they need the `plot` extra: {install_hint('plot')}")
    return paths


def _pictures(sim: Any, history: dict[str, np.ndarray], out_dir: Path, label: str,
              args: argparse.Namespace) -> Callable[[], list[Path]] | None:
    """``peak_eta.png`` and the animation of a run (crane_model.apps.animation), or None for a history
    without its states (a run that failed before its first row)."""
    if sim is None or "state" not in history or len(history["time"]) == 0:
        return None

    def write() -> list[Path]:

        return lift_pictures(sim, history, out_dir, label, animate=not args.no_animation, fps=args.animation_fps,
                             magnify=args.magnify, fmt=args.animation_format, duration=args.animation_duration)

    return write


def _check_pictures(args: argparse.Namespace) -> None:
    """The animation's options, refused before the run rather than after it."""

    check_options(args.animation_fps, args.magnify, args.animation_format)
    if not args.no_animation and not args.no_plots:
        try:
            check_writer(args.animation_format)
        except ImportError as err:
            if extra_of(err) != "plot":
                raise  # no `plot` extra: the run says so when it writes its results


def _summary(history: dict[str, np.ndarray], label: str, scenario: str, walls: dict[str, float]) -> str:
    """The run's figures; ``walls``: wall times of the model ``code`` (compiling or loading the kernels),
    the ``statics`` (static state and stability check) and the ``integration``, which alone sets the
    real-time factor."""
    t = history["time"]
    simulated = float(t[-1] - t[0])
    eta = np.asarray(history["dynamic_coefficient"])
    i_peak = int(np.nanargmax(eta))
    lift = lift_off_time(history)
    if math.isfinite(lift):
        lift_text = f"t = {lift:.3f} s"
    elif history["load_on_deck"][0] >= 0.5:
        lift_text = "not within the run (the load stays on the deck)"
    else:
        lift_text = "n/a (the load does not start on the deck)"
    wall = walls["integration"]
    rtf = simulated / wall if wall > 0 else math.inf
    return "\n".join([
        f"{label}, scenario {scenario}: {simulated:g} s simulated",
        f"  peak dynamic coefficient eta: {eta[i_peak]:.4f} at t = {t[i_peak]:.3f} s",
        f"  lift-off (load_on_deck goes to 0): {lift_text}",
        f"  final load z: {history['load_z'][-1]:.4f} m",
        f"  integration: {wall:.4g} s wall time, real-time factor {rtf:.1f}",
        f"  before it: model code {walls['code']:.2f} s (compiled, or loaded from numba's cache), "
        f"static state and stability check {walls['statics']:.3f} s",
        *(f"  warning: at t = {at:.3f} s {message}" for at, message in limit_events(history)),
    ])


# --------------------------------------------------------------------------- commands


class _Stop:
    """SIGINT and SIGTERM only set a flag while a run goes on: the run stops between two slices,
    and the log, the CSV and the plots of the part done are written in order (no traceback)."""

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self):
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Stop:

        if threading.current_thread() is threading.main_thread():  # signal handlers live there only
            for name in self.SIGNALS:
                number = getattr(signal, name)
                self._old[number] = signal.signal(number, self._on_signal)
        return self

    def _on_signal(self, number: int, _frame: Any) -> None:

        self.signal = signal.Signals(number).name

    def __exit__(self, *exc: object) -> None:

        for number, handler in self._old.items():
            signal.signal(number, handler)

    def __call__(self) -> bool:
        return self.signal is not None


def _quietly(call: Callable[..., Any], default: Any, **kwargs: Any) -> Any:
    """``call(**kwargs)``, or ``default`` for a process that is gone (psutil's errors)."""
    import psutil  # distributed's (the `sweep` extra); called by _end_children only, which has it

    try:
        return call(**kwargs)
    except psutil.Error:
        return default


class _EndAtOnce(_Stop):
    """SIGINT and SIGTERM end the command at once, its child processes first (a LocalCluster's, which
    a graceful shutdown would wait for: seconds, 6.5 s for ``bench --sweep`` at load 8), with one
    error line, ``what`` and ``note`` saying what stays, and status 2 (issue 23)."""

    def __init__(self, what: str, note: str = ""):
        super().__init__()
        self.what, self.note = what, note

    def _on_signal(self, number: int, _frame: Any) -> None:

        _end_children()
        sys.stdout.flush()
        print(f"{PROG}: error: {self.what}: interrupted by {signal.Signals(number).name}{self.note}",
              file=sys.stderr, flush=True)
        os._exit(EXIT_ERROR)  # no cluster shutdown to wait for: the workers are gone


def _end_sweep(out: str) -> _EndAtOnce:
    """A sweep's: every case file is whole (written to a temporary name, then renamed), so the part done
    stays, and the same command resumes from it."""
    return _EndAtOnce("sweep", f"; the cases finished are in {out}/cases, and the same command resumes from them")


class _Interrupted(BaseException):
    """Raised in the main thread by ``_EndCommand`` when SIGINT or SIGTERM arrives; a BaseException,
    like KeyboardInterrupt, so that no ``except Exception`` (a check's failure in verify) takes it."""


def _end_children() -> None:
    """Kill this process's child processes (and theirs): a pool's workers, a build's warm-up, a
    benchmark's node, which otherwise outlive a stopped command and go on computing."""
    try:
        import psutil  # distributed's (the `sweep` extra), imported when a signal ends the command
    except ImportError:  # the core's own install has no psutil, and starts no processes
        return

    tracker = getattr(resource_tracker._resource_tracker, "_pid", None)  # ends by itself, cleaning up

    def descendants() -> list[psutil.Process]:
        return [c for c in _quietly(psutil.Process().children, [], recursive=True) if c.pid != tracker]

    # all stopped first, so that none (a Dask nanny) starts another, and again until no new one turns up:
    # a process a nanny was forking when it was stopped is listed only now, and were its parent killed
    # first it would be an orphan writing a traceback (a spawn's EOFError) into the command's stderr
    stopped: set[int] = set()
    for _ in range(10):
        fresh = [c for c in descendants() if c.pid not in stopped]
        if not fresh:
            break
        for child in fresh:
            stopped.add(child.pid)
            with contextlib.suppress(psutil.Error):
                child.suspend()
    children = descendants()
    for child in children:
        with contextlib.suppress(psutil.Error):
            child.kill()
    # waited for, not reaped: their owners (multiprocessing, subprocess) reap them, and a child reaped
    # here would look alive to them for ever (a ProcessPoolExecutor's shutdown then spins)
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline and any(_quietly(c.status, psutil.STATUS_ZOMBIE) != psutil.STATUS_ZOMBIE
                                              for c in children):
        time.sleep(0.01)


class _EndCommand(_Stop):
    """SIGINT and SIGTERM end any command that does not stop by itself (paper, verify, bench,
    build-fmu, replay, operability) within a second: its child processes killed first, then
    ``_Interrupted`` raised in the main thread, so files being written are closed by their ``with``
    blocks and ``main`` says what stopped it, with status 2 (issue 23: every command stoppable).
    ``run`` and ``sweep`` put their own handlers inside this one while they work."""

    def _on_signal(self, number: int, _frame: Any) -> None:

        self.signal = signal.Signals(number).name
        _end_children()
        raise _Interrupted(self.signal)


def cmd_run(args: argparse.Namespace) -> int:
    overrides = dict(args.set or [])
    fixed = sorted(set(overrides) & set(MODEL_PARAMETERS))
    if fixed:
        option = {"spec_file": "--spec", "discretization": "--discretization", "pedestal_model": "--pedestal-model"}
        return error(f"`{fixed[0]}`: fixed when the model is compiled, got --set {fixed[0]}=...; "
                     f"expected the option {option[fixed[0]]}")
    try:
        check_out_dir(args.out, create=False)
    except CraneError as err:
        return error(str(err))
    out_dir = Path(args.out)
    with _Stop() as stop:
        return _run(args, overrides, out_dir, stop)


def _run(args: argparse.Namespace, overrides: dict[str, Any], out_dir: Path, stop: _Stop) -> int:
    log = sim = None
    record: RunRecord | None = None
    history: dict[str, np.ndarray] | None = None
    failure: str | None = None
    try:
        spec = load_spec(args.spec)
        model = model_for(spec, args.discretization, args.pedestal_model)
        if args.scenario not in SCENARIOS:
            raise InputError(f"`scenario`: unknown scenario, got {args.scenario!r}; expected one of: "
                             f"{', '.join(SCENARIOS)}")
        scenario = SCENARIOS[args.scenario]
        total = scenario.t_end if args.t_end is None else args.t_end
        plan_rows(0.0, total, args.output_step)  # a run too long to hold is refused before it starts
        _check_pictures(args)
        print(f"{PROG}: {model.name} ({model.nq} coordinates), scenario {args.scenario}: model code "
              f"(compiled on a machine's first run, ~30 s, then loaded from numba's cache)", file=sys.stderr)
        walls = {"code": warm_up(model)}
        start = time.perf_counter()
        params = {**scenario.params, **overrides, "discretization": args.discretization,
                  "pedestal_model": args.pedestal_model}
        sim = build_simulator(params, spec=spec)
        walls["statics"] = time.perf_counter() - start
        if stop():
            return error(f"interrupted by {stop.signal} before the run started; nothing written")
        live = _open_live(sim, args.live_port, args.live_rate) if args.live else None
        record = _run_record(sim, args, overrides, total)
        log = _open_log(out_dir, record, sim)
        if live is not None:
            log.logs.append(live)
        progress = None if args.no_progress else Progress(total)
        writing = [0.0]

        def write_slice(rows: dict[str, np.ndarray], first: int) -> None:
            # the log is written between slices: its time is kept out of the real-time factor
            begin = time.perf_counter()
            log.write_rows(rows, first)
            writing[0] += time.perf_counter() - begin

        start = time.perf_counter()
        try:
            history, reached = run_in_slices(
                sim, total, args.output_step, list(scenario.schedule), on_slice=write_slice,
                progress=progress, stop=stop, record_state=True, keep_state=True)
        finally:
            if progress is not None:
                progress.finish()
        walls["integration"] = time.perf_counter() - start - writing[0]
        if not reached:
            failure = f"interrupted by {stop.signal} at t = {sim.t:.6g} s of {total:g} s"
    except StepError as err:
        history, failure = err.history, str(err)
    except (CraneError, OSError) as err:
        if log is not None:  # e.g. a disk that filled up: the log says it is incomplete, if it still can
            _finish_quietly(log, str(err))
        if isinstance(err, CraneError):
            return error(str(err))
        return error(f"cannot write the results to {str(out_dir)!r}: {err.strerror or err}")
    except BaseException:
        if log is not None:  # a bug: the log says the run is incomplete, the traceback shows
            _finish_quietly(log, "stopped by an unexpected error")
        raise
    plots = not args.no_plots
    pictures = None if history is None or not plots else _pictures(sim, history, out_dir, model.name, args)
    if failure is not None:
        # a signal asks the process to end (within 2 s, issue 23): the log and the CSV are written, the
        # plots and the animation (seconds of matplotlib) are left to `crane-sim replay --plot`
        return _partial(history, out_dir, model.name, log, failure, record, pictures,
                        plots=plots and stop.signal is None, interrupted=stop.signal is not None)
    try:
        paths = _write_results(history, out_dir, model.name, record, pictures, plots=plots)
        paths += log.finish(True)
    except OSError as err:
        return error(f"cannot write the results to {str(out_dir)!r}: {err.strerror or err}")
    print(_summary(history, model.name, args.scenario, walls))
    print("  wrote: " + ", ".join(str(p) for p in paths))
    return 0


def _finish_quietly(log: Any, reason: str) -> None:
    try:
        log.finish(False, reason)
    except OSError:
        pass  # the error that got us here is the one to report


def _partial(history: dict[str, np.ndarray] | None, out_dir: Path, label: str, log: Any, failure: str,
             record: RunRecord | None = None, pictures: Callable[[], list[Path]] | None = None,
             plots: bool = True, interrupted: bool = False) -> int:
    """A run that stopped early: its log says so, the CSV (and with ``plots`` the plots) of the part
    done are written; ``interrupted``: by a signal, which leaves the plots out."""
    paths = []
    try:
        if log is not None:
            paths += log.finish(False, failure)
        if history is not None and len(history["time"]) > 0:
            paths = _write_results(history, out_dir, label, record, pictures, plots) + paths
            if interrupted:
                note(f"run: interrupted: no PNG plots and no animation (`{PROG} replay {out_dir / 'results.mcap'} "
                     f"--plot --out DIR` draws the plots from the log)")
    except OSError as io_err:
        print(f"{PROG}: could not write the partial results: {io_err.strerror or io_err}", file=sys.stderr)
    else:
        if history is not None and len(history["time"]) > 0:
            print(f"{PROG}: partial results up to t = {history['time'][-1]:.6g} s written to "
                  f"{', '.join(str(p) for p in paths)}", file=sys.stderr)
    return error(failure)


class RunLogs:
    """The run logs of the writers installed (``crane_sim.run_logs``: the ``ros`` extra's
    ``results.mcap``), written as one; none at all when no writer is installed."""

    def __init__(self, logs: list[Any]):
        self.logs = logs

    def write_rows(self, rows: dict[str, np.ndarray], first: int) -> None:
        for log in self.logs:
            log.write_rows(rows, first)

    def finish(self, complete: bool, stopped: str | None = None) -> list[Path]:
        """Close every log (``stopped``: why the run ended early); returns their paths."""
        paths, failure = [], None
        for log in self.logs:
            try:
                path = log.finish(complete, stopped)
                if path is not None:  # a live view writes no file
                    paths.append(path)
            except OSError as err:
                failure = failure or err
        if failure is not None:
            raise failure
        return paths


def _run_record(sim: Any, args: argparse.Namespace, overrides: dict, total: float) -> RunRecord:
    """What repeats the run (``replay --resimulate``): the record the log and the CSV's sidecar carry."""
    scenario = SCENARIOS[args.scenario]
    schedule = [(0.0, {name: 0.0 for name in INPUT_NAMES})] + [(t, dict(v)) for t, v in scenario.schedule]
    return make_record("crane-sim run", sim, {**scenario.params, **overrides}, t_start=sim.t, planned_t_end=total,
                       output_step=args.output_step, commands=schedule, scenario=args.scenario)


def _open_live(sim: Any, port: int, rate: float) -> Any:
    """The live view of ``run --live`` (``crane_sim.live_views``: the Foxglove WebSocket server of the
    ``live`` extra); asked for, so a missing extra is an error, not a note."""
    plugin = plugins(LIVE_VIEWS)[0]
    open_view, extra, err = load_plugin(plugin)
    if open_view is None:
        hint = f": {install_hint(extra)}" if extra else ""
        raise InputError(f"`--live`: the live view cannot be imported ({err}){hint}")
    return open_view(sim, port, rate)


def _open_log(out_dir: Path, record: RunRecord, sim: Any) -> RunLogs:
    """The run's logs (``results.mcap``), opened before the run with its record."""
    logs = []
    for plugin in plugins(RUN_LOGS):
        open_log, extra, err = load_plugin(plugin)
        try:
            if open_log is not None:
                logs.append(open_log(out_dir, record, sim))
                continue
        except ImportError as import_err:
            extra, err = extra_of(import_err), import_err
            if extra is None:
                raise  # not a missing extra: a bug, with its traceback
        what = "results.mcap" if plugin.name == "mcap" else f"the {plugin.name} log"
        if extra is not None:
            note(f"run: no {what}: it needs the `{extra}` extra: {install_hint(extra)}")
        else:
            note(f"run: no {what}: {err}")
    return RunLogs(logs)


def cmd_bench(args: argparse.Namespace) -> int:
    if args.sweep:
        with _EndAtOnce("bench", "; it writes nothing"):
            return B.run_sweep_bench(log=lambda msg: print(f"{PROG}: bench: {msg}", file=sys.stderr))
    if args.fmu_start:  # the FMU adapter's start-up figures only (bench_fmu reads the option)
        for plugin in plugins(BENCHMARKS):
            if plugin.name == "fmu":
                return _bench_part(plugin, args)
        return error("bench: --fmu-start: the FMU adapter is not installed")
    if args.node:  # the ROS adapter's node at real time only (bench_node reads --cases and --duration)
        for plugin in plugins(BENCHMARKS):
            if plugin.name == "node":
                return _bench_part(plugin, args)
        return error("bench: --node: the ROS 2 adapter is not installed")
    given = ",".join(B.DEFAULT_CASES) if args.cases is None else args.cases
    cases = [c.strip() for c in given.split(",") if c.strip()]
    if not cases:
        return error(f"`cases`: no case given, got {args.cases!r}; expected e.g. K0W0J0,K1W1J1,K3W3J3")

    for case in cases:  # before any start-up, naming the flag (the core's message named `discretization`)
        try:
            parse_discretization(case)
        except CraneError as err:
            return error(f"bench: --cases {args.cases!r}: {err}")
    try:
        rows = B.run_core_bench(cases, args.t_end, args.repeat,
                                log=lambda msg: print(f"{PROG}: bench: {msg}", file=sys.stderr))
    except CraneError as err:
        return error(str(err))
    print(f"scenario {B.SCENARIO}, {args.t_end:g} s simulated; median of {args.repeat} timed run(s) after one "
          f"warm-up; a run is one whole run_scenario call (statics, stability check, RK4, outputs every 0.01 s)")
    print(B.format_table(rows), end="")
    for plugin in plugins(BENCHMARKS):  # the adapters' parts: the FMU in FMPy against the core
        if (plugin.name == "fmu" and args.no_fmu) or plugin.name == "node":  # the node's: with --node only
            continue
        status = _bench_part(plugin, args)
        if status:
            return status
    return 0


def _bench_part(plugin: Plugin, args: argparse.Namespace) -> int:
    """One adapter's part of ``bench``, after the core's table; a missing extra it needs is named."""
    run, extra, err = load_plugin(plugin)
    try:
        if run is not None:
            return run(args)
    except ImportError as import_err:
        extra, err = extra_of(import_err), import_err
        if extra is None:
            raise  # not a missing extra: a bug, with its traceback
    if plugin.name == "fmu":
        return cannot_import(f"the FMU part of `{PROG} bench` (--no-fmu skips it)", extra, err)
    return cannot_import(f"the {plugin.name} part of `{PROG} bench`", extra, err)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``crane-sim sweep``: all its input is checked before any case runs (the file with its RAO tables and
    crane spec, every problem named; the lift geometry; ``--out``; the scheduler's address and that it
    answers), each problem one error line with status 2; the `sweep` extra is asked for before the runs."""
    try:
        check_out_dir(args.out, create=False)  # the quick checks first: an answer in milliseconds
        if args.scheduler is not None:
            check_scheduler(args.scheduler)
        sweep = load_sweep(args.sweep_file)
        cases = expand_cases(sweep)
        check_lift_geometry(sweep)  # the crane reaches the deck the vessels give, under the boom head
        out = sweep_out_dir(args.out)  # created (with its cases/) only for a sweep that will run
    except CraneError as err:
        return error(str(err))
    import pyarrow  # noqa: F401  (the `sweep` extra)

    if args.workers != 0:
        import distributed  # noqa: F401  (the `sweep` extra: the workers' cluster, asked for before any case)
    try:
        with _end_sweep(args.out):
            result = run_sweep(cases, out, scheduler=args.scheduler, workers=args.workers,
                               serial=args.workers == 0, progress=None if args.no_progress else True, sweep=sweep)
    except CraneError as err:  # another sweep holds --out
        return error(str(err))
    print(f"{PROG}: sweep: {len(result['rows'])} cases, {result['ran']} run now, {result['skipped']} already in "
          f"{args.out}; {result['wall']:.1f} s wall; {args.out}/cases.parquet, operability.csv, report.md",
          file=sys.stderr)
    return 0


_workers = _checked(int, lambda v: 0 <= v <= 4096, "a number of worker processes: an integer 0..4096 "
                    "(0: in this process, without Dask)")


def _finite_float(text: str) -> float:
    try:
        value = float(_ascii(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def cmd_operability(args: argparse.Namespace) -> int:
    """``crane-sim operability DIR --scatter FILE [--metocean FILE --duration H --contingency H]``: the
    percentage of time a lift is operable at a site (DIR/annual.csv, printed) and weather windows per month
    (DIR/windows.csv), from DIR/operability.csv (crane_model.apps.sweep.annual states the rules)."""

    out = Path(args.dir)
    window_args = (args.metocean, args.duration, args.contingency)
    if any(a is not None for a in window_args) and not all(a is not None for a in window_args):
        return error("`--metocean`, `--duration` and `--contingency` go together; give all three")
    window_only = {"--alpha": args.alpha, "--heading": args.heading, "--load-mass": args.load_mass,
                   "--hook-speed": args.hook_speed, "--control": args.control, "--max-gap": args.max_gap}
    stray = [name for name, value in window_only.items() if value is not None]
    if stray and args.metocean is None:
        return error(f"{', '.join(f'`{n}`' for n in stray)}: for the weather windows only; give `--metocean`, "
                     f"`--duration` and `--contingency` too")
    try:
        panel_list = A.panels(A.load_cells(out / "operability.csv"))
        scatter = A.load_scatter(args.scatter)
        rows = A.annual_operability(panel_list, scatter)
        windows = None
        if args.metocean is not None:
            series = A.load_metocean(args.metocean)
            selected = A.select_panels(panel_list, args.heading, args.load_mass, args.hook_speed, args.control)
            op_lim = A.operational_limits(selected, series, use_series_heading=args.heading is None)
            windows = A.weather_windows(series, op_lim, args.duration, args.contingency, alpha=args.alpha,
                                        max_gap_h=args.max_gap)
    except CraneError as err:
        return error(str(err))
    try:
        columns = A.annual_columns(rows)
        A.write_csv(rows, out / "annual.csv", columns)
        if windows is not None:
            A.write_csv(windows.rows, out / "windows.csv", A.WINDOW_COLUMNS)
    except OSError as err:
        return error(f"cannot write into {str(out)!r}: {err.strerror or err}")
    print(f"# percentage of time operable; scatter {args.scatter} ({len(scatter.hs)} bins, "
          f"{scatter.weight_column} summing to {scatter.source_sum:g}, normalised to 1)")
    print(f"# rule: {A.MAPPING_RULE}")
    print(",".join(columns))
    for row in rows:
        print(",".join(A.format_value(row[c]) for c in columns))
    if windows is not None:
        alpha = (f"--alpha {args.alpha:g}" if args.alpha is not None else f"alpha from {A.ALPHA_SOURCE}")
        print(f"# weather windows: T_R = T_POP + T_C = {args.duration:g} + {args.contingency:g} = {windows.t_r:g} h; "
              f"OP_WF = alpha x OP_LIM, {alpha}; gaps longer than {windows.max_gap_h:g} h are not workable; "
              f"a wait past the series' end is censored (mean_wait_h = inf; mean_wait_h_lower a lower bound)")
        for line in windows.notes:
            print(f"# note: {line}")
        print(",".join(A.WINDOW_COLUMNS))
        for row in windows.rows:
            print(",".join(A.format_value(row[c]) for c in A.WINDOW_COLUMNS))
    print(f"{PROG}: operability: {out / 'annual.csv'}" + (f", {out / 'windows.csv'}" if windows else ""),
          file=sys.stderr)
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    import matplotlib  # noqa: F401  (the `plot` extra: asked for before the runs, not after them)

    try:  # before the runs: a bad --out named at once, not after them
        check_out_dir(args.out, create=False)
    except CraneError as err:
        return error(str(err))
    parts = args.part or list(PARTS)
    progress = None if args.no_progress else WorkProgress()
    print(f"{PROG}: paper: {', '.join(parts)} into {args.out} (the first run on a machine also compiles "
          f"the model code, ~45 s)", file=sys.stderr)
    try:
        result = reproduce_paper(args.out, parts=parts, max_sdes=args.max_sdes, workers=args.workers,
                                 spec=load_spec(args.spec), progress=progress)
    except CraneError as err:
        return error(str(err))
    except OSError as err:
        return error(f"cannot write the report into {args.out!r}: {err}")
    except BrokenProcessPool as err:  # a worker died (killed, out of memory): say so, no traceback
        return error(f"paper: a worker process stopped unexpectedly ({err}); try --workers 1")
    finally:
        if progress is not None:
            progress.finish()
    failed = [r for r in result.results if r.error]
    print(f"{len(result.results)} runs in {result.wall:.1f} s on {result.workers} process(es); "
          f"report: {result.out_dir / 'report.md'}")
    for r in failed:
        print(f"{PROG}: paper: {r.job.discretization} ({r.job.scenario}) stopped: {r.error}", file=sys.stderr)
    return EXIT_ERROR if failed else 0


def cmd_verify(args: argparse.Namespace) -> int:
    """``crane-sim verify``: every physics check (or those of ``--check``), DIR/report.md and its plots;
    status 0 when all pass, 1 when one fails (each failing check named on stderr)."""

    try:
        names = check_names(args.check)
    except CraneError as err:
        return error(str(err))
    try:  # before the checks run, not after
        check_out_dir(args.out, create=False)
        Path(args.out).mkdir(parents=True, exist_ok=True)
    except (CraneError, OSError) as err:
        return error(f"cannot write the report into {args.out!r}: {err}")
    print(f"{PROG}: verify: {len(names)} checks into {args.out} (the first run on a machine also compiles the "
          f"model code, a few minutes)", file=sys.stderr)
    start = time.perf_counter()

    def progress(done: int, total: int, result: Any) -> None:
        if not args.no_progress:
            print(f"{PROG}: verify: [{done}/{total}] {result.name}: {result.verdict} ({result.wall:.1f} s)",
                  file=sys.stderr)

    results = run_checks(names, progress)
    wall = time.perf_counter() - start
    try:
        paths, drawn = write_report(results, args.out, wall, plots=not args.no_plots)
    except OSError as err:
        return error(f"cannot write the report into {args.out!r}: {err}")
    if not drawn and not args.no_plots and any(r.figures for r in results):
        note(f"verify: no PNG plots: they need the `plot` extra: {install_hint('plot')}")
    failed = [r for r in results if not r.passed]
    print(f"{len(results) - len(failed)}/{len(results)} checks passed in {wall:.1f} s; report: {paths[0]}")
    for r in failed:
        print(f"{PROG}: verify: {r.name} failed: measured {r.measured}; tolerance {r.tolerance}", file=sys.stderr)
    return 1 if failed else 0


# --------------------------------------------------------------------------- parser


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``crane-sim``: the core's commands and the adapters' (``crane_sim.commands``)."""
    return _build_parser()[0]


class _Parser(argparse.ArgumentParser):
    """argparse's parser; the arguments it does not know are quoted in its error (argparse joins them
    with spaces: an empty argument showed as nothing, ``unrecognized arguments: ``)."""

    def parse_args(self, args=None, namespace=None):  # noqa: ANN001, ANN201  (argparse's signature)

        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(shlex.quote(a) for a in extras)}")
        return parsed


def _build_parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    """The parser and the parser of each command by name."""
    parser = _Parser(
        prog=PROG, description="Offshore pedestal crane simulator (MRFEM).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = sub.add_parser("run", help="run a scenario; write results.csv, PNG plots and an animation",
                         description="Run a scenario; write DIR/results.csv (time, then every output), PNG plots, "
                                     "DIR/peak_eta.png (the crane at the moment of peak eta) and DIR/lift.gif (an "
                                     "animation of the crane, side and top views).")
    run.add_argument("--spec", metavar="FILE", default=None,
                     help="crane spec TOML merged over the built-in reference crane (default: the reference crane)")
    run.add_argument("--discretization", default=DEFAULT_DISCRETIZATION, metavar="KxWyJz",
                     help="sdes in pedestal, frame, boom; 0 = rigid (default: %(default)s)")
    run.add_argument("--pedestal-model", default="rfem", metavar="{rfem,equivalent}",
                     help="classical RFEM pedestal or the section-4 equivalent one (default: %(default)s)")
    run.add_argument("--scenario", default="paper_section3",
                     help=f"one of: {', '.join(SCENARIOS)} (default: %(default)s)")
    run.add_argument("--t-end", type=positive_float, default=None, metavar="S",
                     help="simulated duration in s (default: the scenario's)")
    run.add_argument("--output-step", type=positive_float, default=0.01, metavar="S",
                     help="interval of the recorded rows in s (default: %(default)s)")
    run.add_argument("--out", default="out", metavar="DIR", help="output directory (default: %(default)s)")
    run.add_argument("--set", action="append", type=_assignment, metavar="NAME=VALUE",
                     help="a simulation parameter of the signal table, e.g. --set load_mass=8000 (repeatable)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    run.add_argument("--no-animation", action="store_true",
                     help="no lift.gif (the still peak_eta.png is written with the plots all the same)")
    run.add_argument("--no-plots", action="store_true",
                     help="no PNG plots, no peak_eta.png and no animation: results.csv and results.mcap only "
                          "(seconds of matplotlib saved; `crane-sim replay DIR/results.mcap --plot` draws them later)")
    run.add_argument("--animation-fps", type=positive_float, default=FPS, metavar="N",
                     help="frames per simulated second of the animation, played at the speed of simulated time "
                          "(default: %(default)g; at most 50; at most 1200 frames, fewer per second for a long run)")
    run.add_argument("--animation-duration", type=positive_float, default=None, metavar="S",
                     help="animate the first S s of the run only (default: the whole run)")
    run.add_argument("--animation-format", choices=ANIMATION_FORMATS, default="gif",
                     help="gif (Pillow, comes with matplotlib) or mp4 (needs ffmpeg) (default: %(default)s)")
    run.add_argument("--magnify", type=positive_float, default=MAGNIFY, metavar="K",
                     help="deflections of the structure drawn K times their size in the pictures "
                          "(default: %(default)g)")
    run.add_argument("--live", action="store_true",
                     help="serve the run over Foxglove's WebSocket protocol on 127.0.0.1 as it goes, paced to "
                          "real time (needs the `live` extra; layout docs/foxglove/crane-live.json)")
    run.add_argument("--live-port", type=_port, default=8765, metavar="N",
                     help="port of the live view (default: %(default)s; 0: any free port, printed)")
    run.add_argument("--live-rate", type=_rate, default=1.0, metavar="R",
                     help="real-time factor of the live view (default: %(default)s; 0: as fast as the run goes)")
    run.set_defaults(func=cmd_run)

    bench = sub.add_parser("bench", help="core speed benchmarks (BENCHMARKS.md)",
                           description="Time the paper's section-3 lift per discretization: one warm-up run, "
                                       "then REPEAT timed runs; report the median and the real-time factor.")
    bench.add_argument("--repeat", type=_repeats, default=5, help="timed runs per case (default: %(default)s)")
    bench.add_argument("--t-end", type=_bench_seconds, default=40.0, metavar="S",
                       help="simulated duration per run in s (default: %(default)s)")
    bench.add_argument("--cases", default=None, metavar="LIST",
                       help=f"comma-separated discretizations (default: {','.join(B.DEFAULT_CASES)}; "
                            f"with --node K1W1J1,K3W3J3)")
    bench.add_argument("--no-fmu", action="store_true",
                       help="skip the FMU benchmark (FMPy co-simulation against the core)")
    bench.add_argument("--fmu-start", type=_repeats, nargs="?", const=10, default=None, metavar="N",
                       help="instead: N (default 10) starts of the FMU (FMI 2.0, then 3.0), each in a fresh FMPy "
                            "host process that unzips it anew: instantiate, initialize and first step timed, exit "
                            "status checked")
    bench.add_argument("--sweep", action="store_true",
                       help="instead: lifts per second on Dask, 1 and 2 local workers and a scheduler with 2 "
                            "worker processes over TCP (needs the `sweep` extra)")
    bench.add_argument("--node", action="store_true",
                       help="instead: the ROS 2 node at real time (1 ms physics, 100 Hz outputs) per case for "
                            "--duration s: its CPU share, the jitter of /clock and of the output stamps, missed "
                            "periods (needs the `ros` extra)")
    bench.add_argument("--duration", type=_bench_seconds, default=20.0, metavar="S",
                       help="--node: wall seconds measured per case (default: %(default)s)")
    bench.set_defaults(func=cmd_bench)

    sweep = sub.add_parser("sweep", help="lifts over a grid of sea states on Dask; the operability table",
                           description="Run every case of SWEEP.toml (docs/sweep.md) on Dask, one Parquet file "
                                       "per finished case in DIR/cases (rerun with the same --out: only the "
                                       "missing cases); then DIR/cases.parquet, cases.csv, operability.csv, "
                                       "operability.png and report.md.")
    sweep.add_argument("sweep_file", metavar="SWEEP.toml", help="the sweep file")
    sweep.add_argument("--out", required=True, metavar="DIR", help="output directory (resumes what is in it)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster)")
    sweep.add_argument("--workers", type=_workers, default=None, metavar="N",
                       help="worker processes of the local cluster (default: every core; 0: in this process, "
                            "without Dask)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sweep.set_defaults(func=cmd_sweep)

    op = sub.add_parser("operability", help="the percentage of time a lift is operable at a site, and weather "
                                            "windows per month, from a sweep's operability.csv",
                        description="From DIR/operability.csv (crane-sim sweep) and a site's Hs-Tp scatter "
                                    "diagram: DIR/annual.csv, the percentage of time operable per heading, load "
                                    "and hook speed (printed). With a metocean series: DIR/windows.csv, per "
                                    "month the probability that a weather window of T_R = duration + "
                                    "contingency opens and the mean wait, with DNV-ST-N001's alpha factor "
                                    "(docs/sea.md).")
    op.add_argument("dir", metavar="DIR", help="a sweep's output directory (holds operability.csv)")
    op.add_argument("--scatter", required=True, metavar="FILE",
                    help="CSV: hs, tp, probability (or count), one row per bin at its centre; or the name of "
                         "a shipped table: iacs_rec34_north_atlantic (docs/sea.md)")
    op.add_argument("--metocean", metavar="FILE", default=None,
                    help="CSV time series: time (ISO 8601 UTC or hours since 1970-01-01Z), hs, tp[, heading_deg]")
    op.add_argument("--duration", type=positive_float, default=None, metavar="H",
                    help="planned operation period T_POP in hours")
    op.add_argument("--contingency", type=_finite_float, default=None, metavar="H",
                    help="contingency time T_C in hours (T_R = T_POP + T_C)")
    op.add_argument("--alpha", type=positive_float, default=None, metavar="A",
                    help="alpha factor for every limit instead of DNV-ST-N001's table (0 < A <= 1)")
    op.add_argument("--heading", type=_finite_float, default=None, metavar="DEG",
                    help="windows for this swept heading (default: the series' heading_deg, else the most "
                         "restrictive swept heading)")
    op.add_argument("--load-mass", type=positive_float, default=None, metavar="KG",
                    help="windows for this swept load (required when the sweep has several)")
    op.add_argument("--hook-speed", type=positive_float, default=None, metavar="M/S",
                    help="windows for this swept hook speed (required when the sweep has several)")
    op.add_argument("--control", default=None, metavar="NAME",
                    help="windows for this controller of the sweep's `control` column (required when it has "
                         "several)")
    op.add_argument("--max-gap", type=positive_float, default=None, metavar="H",
                    help="longest step between samples that still counts as observed (default 1.5 x the "
                         "median step); a longer gap is not workable")
    op.set_defaults(func=cmd_operability)

    for plugin in plugins(COMMANDS):
        add, extra, err = load_plugin(plugin)
        if add is not None:
            add(sub)
        else:  # its adapter cannot be imported (an extra is not installed): the command says why
            needs = f"needs the `{extra}` extra: pip install '{DISTRIBUTION}[{extra}]'" if extra else f"({err})"
            stub = sub.add_parser(plugin.name, help=needs, add_help=False)
            stub.set_defaults(func=_cannot_import(plugin.name, extra, err), pass_through=True)

    paper = sub.add_parser("paper", help="reproduce the paper's section 3 and 4 cases, figures and tables",
                           description="Redo the paper's numerical experiments: section 3 (Figs. 7-9), section 4 "
                                       "(Table 1, Fig. 13, computation times) and a convergence study; writes PNG "
                                       "figures, CSV tables, the histories (data/) and report.md into DIR.")
    paper.add_argument("--out", default="paper", metavar="DIR", help="output directory (default: %(default)s)")
    paper.add_argument("--part", action="append", choices=("section3", "section4", "convergence"),
                       help="only this part (repeatable; default: all three)")
    paper.add_argument("--max-sdes", type=positive_int, default=10, metavar="N",
                       help="largest number of sdes in the convergence study (default: %(default)s)")
    paper.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help="processes to run the cases on (default: every available core)")
    paper.add_argument("--spec", metavar="FILE", default=None,
                       help="crane spec TOML merged over the built-in reference crane (default: the reference crane)")
    paper.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    paper.set_defaults(func=cmd_paper)

    verify = sub.add_parser("verify", help="run every physics check against its independent reference; "
                                           "write report.md",
                            description="Run the physics checks (beam theory, spring-mass, pendulum, modes, energy "
                                        "and momentum balance, the second formulation, Table 1, the RK4 order) and "
                                        "write DIR/report.md with each check's reference, tolerance, measured "
                                        "figures and verdict, and PNG plots (the `plot` extra). Exit status 0 when "
                                        "every check passes, 1 otherwise.")
    verify.add_argument("--out", default="verification", metavar="DIR",
                        help="output directory (default: %(default)s)")
    verify.add_argument("--check", action="append", metavar="NAME",
                        help="only this check (repeatable; default: all; the names are in report.md)")
    verify.add_argument("--no-plots", action="store_true", help="no PNG plots, even with matplotlib installed")
    verify.add_argument("--no-progress", action="store_true", help="no line per check on stderr")
    verify.set_defaults(func=cmd_verify)
    return parser, sub.choices


def _cannot_import(command: str, extra: str | None, err: ImportError) -> Callable[[argparse.Namespace], int]:
    def handler(args: argparse.Namespace) -> int:
        return cannot_import(f"`{PROG} {command}`", extra, err)

    return handler


def _one_value_each(command: argparse.ArgumentParser | None, args: argparse.Namespace) -> None:
    """Refuse ``--opt=--`` as argparse does ``--opt --``: Python 3.11's argparse drops a value ``--``
    and stores ``[]`` for an option of one value (``paper --out=--`` then ended in a TypeError
    traceback), ``[[]]`` for a repeatable one."""
    for action in command._actions if command is not None else ():
        if not action.option_strings or action.nargs not in (None, "?"):
            continue
        value = getattr(args, action.dest, None)
        values = value if isinstance(action, argparse._AppendAction) and isinstance(value, list) else [value]
        if any(isinstance(v, list) for v in values):
            command.error(f"argument {'/'.join(action.option_strings)}: expected one argument, got '--' (the end "
                          f"of the options, not a value)")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``crane-sim``; returns the exit status (0 ok, 1 a replay that departs, 2 error).

    A command whose parser sets ``pass_through`` (``node``: rclpy parses what follows it) gets the
    rest of the arguments unparsed as ``args.rest``.  A command that needs a module of an extra that
    is not installed says which extra, with status 2."""
    parser, commands = _build_parser()
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        command = commands.get(argv[0]) if argv else None
        if command is not None and command.get_default("pass_through"):
            args = argparse.Namespace(command=argv[0], rest=argv[1:], func=command.get_default("func"),
                                      pass_through=True)
        else:
            args = parser.parse_args(argv)
            _one_value_each(command, args)
    except SystemExit as exc:  # --help, --version or a usage error: argparse has printed it
        if exc.code is None:
            return 0
        return exc.code if isinstance(exc.code, int) else EXIT_ERROR
    if getattr(args, "pass_through", False):  # the node: rclpy handles its signals
        return _call(args)
    try:
        with _EndCommand():
            return _call(args)
    except _Interrupted as stopped:
        sys.stdout.flush()
        return error(f"{args.command}: interrupted by {stopped}; files it had finished are whole, the rest "
                     "was not written")


def _call(args: argparse.Namespace) -> int:
    try:
        return args.func(args)
    except ImportError as err:
        extra = extra_of(err)
        if extra is None:
            raise  # not a missing extra: a bug, with its traceback
        return needs_extra(f"`{PROG} {args.command}`", extra, err)


if __name__ == "__main__":
    sys.exit(main())
