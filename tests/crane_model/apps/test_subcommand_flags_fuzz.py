"""Fuzz every subcommand's flags (issue 23, "every subcommand's flags"): argument lists made of the
subcommand's own option strings, taken from the parser (a new option is fuzzed without a change
here), mixed with hostile values: numbers (0, -1, nan, inf, 1e308, 1e-300, '', '0x10', '1_000',
non-ASCII digits), paths (missing, a directory for a file, a file for a directory, /proc, /dev/zero,
a FIFO, a NUL byte), choices misspelled, flags repeated, flags without their value, unknown flags.

Properties, for every input: no exception escapes ``cli.main``; no ``Traceback`` on stderr; the exit
status is 0, 1 or 2; a status 2 comes with a ``crane-sim: error:`` line (ours, or argparse's
``crane-sim CMD: error:`` after its usage) that names a flag, the positional or the value given;
nothing hangs (every call runs under a SIGALRM watchdog of ``PER_INPUT_S``: a FIFO that blocks an
open fails the test, naming the input).

The long jobs must not run thousands of times, so the call where each has checked its input and
starts its long work is replaced by a recorder that raises ``Reached`` (caught here, counted as
accepted); the input that reached it is then checked against what the help promises
(``_check_accepted``: finite positive numbers where the help says so, an existing writable --out
directory, known names).  What is replaced, and why there:

- ``run``: ``crane_model.apps.cli.run_in_slices`` (the integration: spec, model, scenario, row count, the
  pictures' options, the --set values in ``build_simulator`` and the log in --out are checked and
  opened before it) and ``crane_model.apps.cli._open_live`` (the live view's server: the recorder checks its
  port and rate, no socket is opened).
- ``bench``: ``crane_model.apps.bench.run_scenario`` (the timed runs; every case's model is made first; the
  recorder refuses a t_end the real call would refuse at once, with ``plan_rows``),
  ``crane_model.apps.bench.run_sweep_bench`` (--sweep: starts Dask clusters), ``fmu.bench.build_fmu``
  (--fmu-start: builds an FMU, then starts hosts), ``ros2_node.bench.private_network`` (--node: checked
  --duration and --cases, about to start the node).
- ``paper``: ``crane_model.apps.paper.run_jobs`` (the cases; parts, --max-sdes, --workers, --spec and the
  --out directory are checked and made before it).
- ``verify``: ``run_checks`` as crane_model.apps.cli imports it (the checks; names and --out are checked first).
- ``build-fmu``: ``fmu.build._warm_kernels`` (the kernels compiled in a process of their own),
  ``fmu.native_build._kernels`` (the native kernels' compilation; a --cpu the real compile refuses at
  once is refused the same way), ``fmu.vessel_build.vessel_hash`` (the vessel FMU's build starts).
- ``replay``: ``rclpy.init`` (--republish: the log is read and checked before ROS starts),
  ``ros2_node.replay.plot_recording`` (--plot: matplotlib), ``ros2_node.replay.build_simulator``
  (--resimulate: the log is read and checked before the core re-runs); --recover runs for real.
- ``node``: ``ros2_node.node.main`` (rclpy.init and the node: no ROS starts in this process); what
  ``crane-sim node`` itself parses (-h/--help before --ros-args, and nothing else of its own but
  --lifecycle) is fuzzed in-process.

``sweep`` and ``operability`` are fuzzed by tests/crane_model/sea/test_input_fuzz.py
(test_fuzz_sweep_and_operability_flags); ``test_every_subcommand_is_fuzzed`` fails for a new
subcommand fuzzed nowhere.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shlex
import signal
import time
from pathlib import Path

import pytest
from fuzz_budget import examples, report
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crane_model.apps import cli

PER_INPUT_S = 20.0  # one input's bound: a refusal takes milliseconds, a first model load some seconds
FUZZED_HERE = ("run", "bench", "build-fmu", "replay", "node", "paper", "verify")
FUZZED_ELSEWHERE = ("sweep", "operability")  # tests/crane_model/sea/test_input_fuzz.py

NUMBERS = ["0", "-1", "nan", "inf", "-inf", "1e308", "1e-300", "", "0x10", "1_000", "\u0661\u0662", "\uff13",
           " 3 ", "2", "0.5", "1e3", "-0", "+5", "1e-9", "99999999999999999999", "True"]
WORDS = ["", "x", "K0W0J0", "K1W1J1", "K\uff11W1J1", "K0W0J0,", ",", "section3", "sectoin3", "gif", "gfi", "crane",
         "vessl", "host", "x86-64", "x86-64-v9", "beam_cantilever", "nope", "--", "-", "\x00", "a" * 300]


class Reached(Exception):  # noqa: N818  (not an error: the long work was reached)
    """Raised by a recorder where a command's long work starts."""


class Hang(BaseException):  # noqa: N818
    """The watchdog's alarm: the input did not end within PER_INPUT_S."""


@contextlib.contextmanager
def watchdog(seconds: float, argv: list[str]):
    def alarm(*_):
        raise Hang(f"no answer within {seconds:g} s: {argv!r}")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# --------------------------------------------------------------------------- the places and their values


@pytest.fixture(scope="module")
def places(tmp_path_factory) -> dict[str, str]:
    root = tmp_path_factory.mktemp("flags_fuzz")
    (root / "file.txt").write_text("a file where a directory is expected\n")
    (root / "bad.toml").write_text("[boom\nlength = 'x'\n")
    (root / "empty").write_bytes(b"")
    (root / "binary").write_bytes(bytes(range(256)) * 4)
    (root / "a_dir").mkdir()
    os.mkfifo(root / "fifo")
    readonly = root / "readonly"
    readonly.mkdir()
    readonly.chmod(0o555)
    spec = Path(__file__).resolve().parents[3] / "examples" / "specs" / "heaving_supply_vessel.toml"
    return {"file": str(root / "file.txt"), "bad_toml": str(root / "bad.toml"), "empty": str(root / "empty"),
            "binary": str(root / "binary"), "dir": str(root / "a_dir"), "fifo": str(root / "fifo"),
            "readonly": str(readonly), "new": str(root / "new" / "out"), "spec": str(spec), "root": str(root)}


def path_values(places: dict[str, str]) -> list[str]:
    return [places[k] for k in ("file", "bad_toml", "empty", "binary", "dir", "fifo", "readonly", "new", "spec")] + [
        "/no/such/file", "/proc/x", "/proc/self/mem", "/proc/self/status", "/dev/zero", "/dev/null", "", "\x00",
        "/", "relative/missing.toml"]


def option_kind(action: argparse.Action) -> str:
    """What kind of value an option takes: "flag" (none), "choice", "number", "path" or "word"."""
    if action.nargs == 0:
        return "flag"
    if action.choices is not None:
        return "choice"
    name = getattr(action.type, "__name__", "")
    if action.type in (int, float) or name in ("positive_float", "positive_int", "_finite_float", "parse"):
        return "number"
    if (action.metavar or "").upper() in ("DIR", "FILE", "FILE.MCAP", "OUT.MCAP") or action.dest in (
            "out", "spec", "file", "recovered"):
        return "path"
    return "word"


def misspelled(choice: object) -> list[str]:
    text = str(choice)
    return [text, text.upper(), text[:-1], text + "x", text[::-1], f" {text}"]


@st.composite
def arguments(draw, command: str, places: dict[str, str], positionals: bool = True) -> list[str]:
    """An argument list of ``command`` from its own parser's options and positionals."""
    parser = cli._build_parser()[1][command]
    options = [a for a in parser._actions if a.option_strings]
    positionals = [a for a in parser._actions if not a.option_strings and a.dest != "help"] if positionals else []
    paths = path_values(places)

    def value(action: argparse.Action) -> str:
        kind = option_kind(action)
        if kind == "choice":
            pool = [text for c in action.choices for text in misspelled(c)]
        else:
            pool = {"number": NUMBERS, "path": paths, "word": WORDS}[kind]
        return draw(st.one_of(st.sampled_from(pool), st.sampled_from(NUMBERS + WORDS + paths)))

    argv = [command]
    for _ in positionals:  # each given, or left out
        if draw(st.integers(0, 5)):
            argv.append(draw(st.sampled_from(paths)))
    for _ in range(draw(st.integers(0, 5))):
        action = draw(st.sampled_from(options))
        if "-h" in action.option_strings and draw(st.integers(0, 3)):
            continue  # --help now and then only: it answers before anything is checked
        flag = draw(st.sampled_from(action.option_strings))
        how = draw(st.integers(0, 9))
        if how == 0:  # without its value (at the end, or before the next flag)
            argv.append(flag)
        elif how == 1:  # repeated
            argv += [flag, *([value(action)] if action.nargs != 0 else []), flag,
                     *([value(action)] if action.nargs != 0 else [])]
        elif how == 2:  # joined with =, or abbreviated
            argv.append(f"{flag}={value(action)}" if action.nargs != 0 else flag[:4])
        else:
            argv += [flag] if action.nargs == 0 else [flag, value(action)]
    if draw(st.integers(0, 9)) == 0:
        argv.insert(draw(st.integers(1, len(argv))), draw(st.sampled_from(["--no-such", "-x", "--", "-", "--=1"])))
    return argv


# --------------------------------------------------------------------------- the properties


def names_the_input(line: str, argv: list[str], parser: argparse.ArgumentParser) -> bool:
    """Whether an error line names something of the input: an option string or its dest, a positional's
    metavar or dest, or a value given (argparse's "the following arguments are required" names them)."""
    names = set()
    for action in parser._actions:
        names.update(action.option_strings)
        names.add(action.dest)
        names.add(action.dest.replace("_", "-"))
        if action.metavar:
            names.add(str(action.metavar))
    given = [part for a in argv[1:] for part in a.split("=", 1)]
    names.update(part for part in given if len(part) > 1)
    names.update(repr(part) for part in given)  # a value quoted: got 'x'
    names.update(shlex.quote(part) for part in given if shlex.quote(part) != part)  # '' shows as ''
    return any(name and name in line for name in names) or any(line.endswith(f" {part}") for part in given if part)


def check_output(argv: list[str], status: object, err: str, parser: argparse.ArgumentParser) -> None:
    assert status in (0, 1, 2), (argv, status, err)
    assert "Traceback" not in err, (argv, err)
    if status == 2:
        lines = [line for line in err.splitlines() if line.startswith("crane-sim") and ": error: " in line]
        assert lines, (argv, err)  # ours: `crane-sim: error: ...`; argparse's: `crane-sim CMD: error: ...`
        assert names_the_input(lines[-1], argv, parser), (argv, lines[-1])


def _out_ok(path: str) -> bool:
    return Path(path).is_dir() and os.access(path, os.W_OK | os.X_OK)


def _finite_positive(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def _check_accepted(command: str, ns: argparse.Namespace, where: str, argv: list[str]) -> None:
    """What reached the long work is what the help promises."""
    for name, value in vars(ns).items():
        if isinstance(value, float):
            assert math.isfinite(value), (argv, name, value)
        if name in ("t_end", "output_step", "animation_fps", "animation_duration", "magnify", "duration",
                    "rate", "tolerance", "repeat", "max_sdes", "workers") and value is not None:
            assert _finite_positive(value), (argv, name, value)
        if name in ("wait_for_subscribers", "live_rate"):
            assert value >= 0, (argv, name, value)
    if command in ("paper", "verify", "build-fmu") or (command == "replay" and ns.plot):
        from crane_model.apps.sweep.run import check_out_dir

        check_out_dir(ns.out, create=False)  # checked before the long work (made by it, or before it)
    if command == "run" or where == "paper.run_jobs" or where == "verification.run_checks":
        assert _out_ok(ns.out), (argv, where, ns.out)  # made (and writable) before the long work
    if command == "build-fmu" and ns.native:
        assert ns.cpu is None or ns.cpu in _cpus(), (argv, ns.cpu)


def _cpus() -> tuple[str, ...]:
    from fmu.native_build import CPUS

    return tuple(CPUS)


class Recorder:
    """Stands in for a long job's first long call: counts where inputs arrived, then raises Reached."""

    def __init__(self):
        self.where: dict[str, int] = {}

    def stub(self, name: str, check=None):
        def reached(*args, **kwargs):
            if check is not None:
                check(*args, **kwargs)  # refuses what the real call refuses before its long work
            self.where[name] = self.where.get(name, 0) + 1
            raise Reached(name)

        return reached


def _stubs(command: str, monkeypatch, rec: Recorder) -> None:
    if command == "run":
        def live(sim, port, rate):
            assert isinstance(port, int) and 0 <= port <= 65535 and math.isfinite(rate) and rate >= 0, (port, rate)
            rec.where["_open_live"] = rec.where.get("_open_live", 0) + 1

        def slices(sim, total, output_step, *args, **kwargs):
            assert _finite_positive(total) and _finite_positive(output_step), (total, output_step)
            cli.plan_rows(sim.t, total, output_step)

        monkeypatch.setattr(cli, "run_in_slices", rec.stub("run_in_slices", slices))
        monkeypatch.setattr(cli, "_open_live", live)
    elif command == "bench":
        import crane_model.apps.bench as bench
        import fmu.bench
        import ros2_node.bench

        def scenario(model, name, t_end=None, **kwargs):
            cli.plan_rows(0.0, t_end, kwargs.get("output_step", 0.01))  # what sim.run refuses at once

        monkeypatch.setattr(bench, "run_scenario", rec.stub("bench.run_scenario", scenario))
        monkeypatch.setattr(bench, "run_sweep_bench", rec.stub("run_sweep_bench"))
        monkeypatch.setattr(fmu.bench, "build_fmu", rec.stub("fmu.bench.build_fmu"))
        monkeypatch.setattr(ros2_node.bench, "private_network", rec.stub("ros2_node.bench.private_network"))
    elif command == "paper":
        import crane_model.apps.paper as paper

        monkeypatch.setattr(paper, "run_jobs", rec.stub("paper.run_jobs"))
    elif command == "verify":
        monkeypatch.setattr(cli, "run_checks", rec.stub("verification.run_checks"))  # where verify finds it
    elif command == "build-fmu":
        import fmu.build
        import fmu.native_build
        import fmu.vessel_build

        def kernels(work, cpu, log, use_cache=True):
            if cpu not in fmu.native_build.CPUS:  # compile_kernels's first line, before any compiling
                fmu.native_build.compile_kernels(work, cpu, log)

        monkeypatch.setenv("CRANE_SIM_BUILD_CACHE", "off")  # every accepted input reaches a build, none a copy
        monkeypatch.setattr(fmu.build, "_warm_kernels", rec.stub("fmu.build._warm_kernels"))
        monkeypatch.setattr(fmu.native_build, "_kernels", rec.stub("fmu.native_build._kernels", kernels))
        monkeypatch.setattr(fmu.vessel_build, "vessel_hash", rec.stub("fmu.vessel_build.vessel_hash"))
    elif command == "replay":
        import rclpy

        import ros2_node.replay as replay

        monkeypatch.setattr(rclpy, "init", rec.stub("rclpy.init"))
        monkeypatch.setattr(replay, "plot_recording", rec.stub("replay.plot_recording"))
        monkeypatch.setattr(replay, "build_simulator", rec.stub("replay.build_simulator"))
    elif command == "node":
        import ros2_node.node as node

        monkeypatch.setattr(node, "main", rec.stub("ros2_node.node.main"))


def fuzz_command(command: str, argv_strategy, monkeypatch, capsys, n: int, tmp_dir: str,
                 extra_check=None) -> dict[str, int]:
    parser = cli._build_parser()[1][command]
    monkeypatch.chdir(tmp_dir)  # the default --out directories land here
    rec = Recorder()
    _stubs(command, monkeypatch, rec)
    counts = {"inputs": 0, "refused": 0, "accepted": 0, "ended_0": 0, "departs": 0}
    slowest = [0.0]

    @settings(max_examples=n, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(argv_strategy)
    def check(argv):
        capsys.readouterr()
        start = time.monotonic()
        reached = None
        with watchdog(PER_INPUT_S, argv):
            try:
                status = cli.main(argv)
            except Reached as where:
                status, reached = 0, str(where)
        slowest[0] = max(slowest[0], time.monotonic() - start)
        out, err = capsys.readouterr()
        counts["inputs"] += 1
        if reached is not None:
            counts["accepted"] += 1
            _check_accepted(command, parser.parse_args(argv[1:]) if command != "node" else argparse.Namespace(),
                            reached, argv)
        check_output(argv, status, err, parser)
        if reached is None:
            if status == 2:
                counts["refused"] += 1
            elif status == 1:
                counts["departs"] += 1
            elif status == 0:  # --help, or a --recover that wrote its copy
                counts["ended_0"] += 1
        if extra_check is not None:
            extra_check(argv, status, out, err, reached)

    check()
    counts["slowest_s"] = round(slowest[0], 3)
    counts.update({f"reached {k}": v for k, v in rec.where.items()})
    report(f"subcommand flags: {command}", **counts)
    return counts


# --------------------------------------------------------------------------- the tests


def test_every_subcommand_is_fuzzed():
    commands = set(cli._build_parser()[1])
    assert commands == set(FUZZED_HERE) | set(FUZZED_ELSEWHERE), commands


@pytest.mark.parametrize("command", ["run", "bench", "build-fmu", "paper", "verify"])
def test_fuzz_subcommand_flags(command, places, monkeypatch, capsys):
    counts = fuzz_command(command, arguments(command, places), monkeypatch, capsys, examples(30, long=10_000),
                          places["root"])
    assert counts["inputs"] and counts["refused"], counts


@pytest.fixture(scope="module")
def log_file(places) -> str:
    """A real log of ``crane-sim run`` (0.05 s; its PNG plots left out): what --republish, --plot and
    --resimulate accept, so the fuzz reaches their long work too."""
    out = Path(places["root"]) / "log"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cli, "plot_history", lambda *a, **k: [])
        status = cli.main(["run", "--t-end", "0.05", "--no-progress", "--no-animation", "--out", str(out)])
    assert status == 0 and (out / "results.mcap").is_file()
    return str(out / "results.mcap")


@st.composite
def replay_arguments(draw, places: dict[str, str], log: str) -> list[str]:
    if draw(st.booleans()):
        return draw(arguments("replay", places))
    # the real log as FILE.mcap and a mode, with fewer options
    mode = draw(st.sampled_from(["--republish", "--resimulate", "--plot", "--recover"]))
    argv = ["replay", log, mode] + (["recovered.mcap"] if mode == "--recover" and draw(st.integers(0, 3)) else [])
    options = draw(arguments("replay", places, positionals=False))[1:]
    return argv + options[:draw(st.integers(0, len(options)))]


def test_fuzz_replay_flags(places, log_file, monkeypatch, capsys):
    counts = fuzz_command("replay", replay_arguments(places, log_file), monkeypatch, capsys,
                          examples(50, long=10_000), places["root"])
    assert counts["inputs"] and counts["refused"] and counts["accepted"], counts


NODE_WORDS = ["-h", "--help", "--lifecycle", "--lifecyle", "--ros-args", "-p", "load_mass:=nan", "step_size:=1e-12",
              "lifecycle:=true", "--params-file", "--params-file", "--log-config-file", "/dev/zero", "-r", "__ns:=/x",
              "--", "-help", "--HELP", "", "\x00", "--enclave", "x"]


def _regular(name: str) -> bool:
    try:
        return Path(name).is_file()
    except ValueError:
        return False


def test_fuzz_node_arguments(places, monkeypatch, capsys):
    """``crane-sim node``'s own arguments (everything after --ros-args is rclpy's): -h/--help before
    --ros-args prints the help, starts nothing (``ros2_node.node.main``, replaced, is not called) and exits
    0; an argument before --ros-args that is not the node's own (a misspelled --lifecycle, which rclpy
    would ignore) is refused with status 2 naming it; otherwise ``node.main`` gets exactly the
    arguments."""
    from ros2_node.cli import NODE_OPTIONS

    def check(argv, status, out, err, reached):
        rest = argv[1:]
        ros = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
        own = rest[:ros]
        files = [rest[i + 1] for i in range(ros, len(rest) - 1) if rest[i] in ("--params-file", "--log-config-file")]
        if any(a not in NODE_OPTIONS for a in own):
            assert status == 2 and reached is None, (argv, status, err)
        elif "-h" not in own and "--help" not in own and any(not _regular(f) for f in files):
            assert status == 2 and reached is None and "not a regular file" in err, (argv, status, err)
        elif "-h" in own or "--help" in own:
            assert status == 0 and reached is None and out.startswith("usage: crane-sim node"), (argv, out)
        else:
            assert reached == "ros2_node.node.main", (argv, status, err)

    pool = st.sampled_from(NODE_WORDS + [places["fifo"], places["dir"], places["file"], places["spec"]])
    own = st.lists(st.sampled_from(["-h", "--help", "--lifecycle", "--lifecycle", "--lifecyle", "-help"]), max_size=2)
    # half the lists: the node's own options, --ros-args, then rclpy's; the rest any words in any order
    words = st.one_of(st.tuples(own, st.lists(pool, max_size=5)).map(lambda p: ["node", *p[0], "--ros-args", *p[1]]),
                      st.lists(pool, max_size=6).map(lambda w: ["node", *w]))
    counts = fuzz_command("node", words, monkeypatch, capsys, examples(80, long=10_000), places["root"], check)
    assert counts["refused"] and counts["ended_0"] and counts["accepted"], counts


# --------------------------------------------------------------------------- regression tests (issue 23)


@pytest.mark.parametrize("argv", [
    ["verify", "--out", ""], ["paper", "--out", ""], ["build-fmu", "--out", ""],
    ["build-fmu", "--fmi-version", "3", "--out", "/proc/x"], ["paper", "--out", "/proc/x"],
])
def test_flags_fuzz_out_refused_before_the_long_work(argv, places, monkeypatch, capsys):
    """An empty --out (Path("") is the working directory) was taken as "here"; ``paper --out /proc/x``
    ran every case before failing to write, ``build-fmu --fmi-version 3 --out /proc/x`` built the FMU
    first: each is now refused before any long work, naming --out."""
    rec = Recorder()
    command = argv[0]
    _stubs(command, monkeypatch, rec)
    monkeypatch.chdir(places["root"])
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "crane-sim: error:" in err and "--out" in err and not rec.where, err


@pytest.mark.parametrize("argv", [["build-fmu", "--native", "--cpu="],
                                  ["build-fmu", "--native", "--discretizations", ""],
                                  ["build-fmu", "--native", "--discretizations", ","]])
def test_flags_fuzz_empty_native_option_refused(argv, monkeypatch, capsys):
    """``build-fmu --native --cpu ''`` and ``--discretizations ''`` silently built the defaults."""
    rec = Recorder()
    _stubs("build-fmu", monkeypatch, rec)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert argv[2].partition("=")[0] in err and not rec.where, err


@pytest.mark.parametrize("argv", [["run", "--t-end", "\uff13"], ["bench", "--repeat", "\u0661\u0662"],
                                  ["replay", "x.mcap", "--plot", "--tolerance", "\uff11e-6"]])
def test_flags_fuzz_non_ascii_digits_refused(argv, capsys):
    """float() and int() read non-ASCII digits (``'\\uff13'`` as 3): a flag's number took them, as the
    discretization parser did (issue 23, defect 12)."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert f"argument {argv[-2]}" in err, err


@pytest.mark.parametrize("value", ["nan", "inf", "-1"])
def test_flags_fuzz_wait_for_subscribers_checked_at_parse(value, capsys):
    """``replay --wait-for-subscribers nan`` (type float) was accepted with --plot and --resimulate, and
    checked only by --republish."""
    assert cli.main(["replay", "x.mcap", "--plot", "--wait-for-subscribers", value]) == 2
    assert "argument --wait-for-subscribers" in capsys.readouterr().err


def test_flags_fuzz_node_misspelled_option_refused(monkeypatch, capsys):
    """``crane-sim node --lifecyle`` started a node that is not a lifecycle node (rclpy ignores arguments
    before --ros-args)."""
    rec = Recorder()
    _stubs("node", monkeypatch, rec)
    assert cli.main(["node", "--lifecyle"]) == 2
    assert "'--lifecyle'" in capsys.readouterr().err and not rec.where


@pytest.mark.parametrize("argv", [["paper", "--out=--"], ["paper", "--part=--"], ["run", "--scenario=--"],
                                  ["verify", "--check=--"], ["replay", "x.mcap", "--plot", "--out=--"]])
def test_flags_fuzz_double_dash_value_refused(argv, places, monkeypatch, capsys):
    """``--opt=--``: Python 3.11's argparse stores ``[]`` for it, and ``paper --out=--`` ended in a
    TypeError traceback (``paper --part=--`` too); now refused as ``--opt --`` is, naming the option."""
    rec = Recorder()
    _stubs(argv[0], monkeypatch, rec)
    monkeypatch.chdir(places["root"])
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    option = next(a for a in argv if a.endswith("=--")).partition("=")[0]
    assert f"argument {option}" in err and "Traceback" not in err and not rec.where, err


def test_long_fuzz_build_fmu_names_the_discretizations_flag(capsys, tmp_path):
    """The long campaign: ``build-fmu --native --discretizations=' 3 '`` was refused naming the core's
    `discretization`, not the flag given; now the flag, before any build."""
    assert cli.main(["build-fmu", "--native", "--discretizations= 3 ", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: build-fmu: --discretizations ' 3 ': ") and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_long_fuzz_replay_of_a_nul_path_is_one_error_line(capsys, tmp_path):
    """The long campaign: ``replay '\\x00' OUT --recover`` was a ValueError traceback (the regular-file
    check let the NUL byte through); now one line, the path quoted."""
    assert cli.main(["replay", "\x00", str(tmp_path / "out.mcap"), "--recover"]) == 2
    err = capsys.readouterr().err
    assert err == "crane-sim: error: replay: '\\x00': no such file; expected an MCAP log\n", err


def test_flags_fuzz_empty_stray_argument_named(capsys):
    """``crane-sim verify ''``: argparse said ``unrecognized arguments: `` (an empty argument joined with
    spaces shows as nothing); the arguments are quoted now."""
    assert cli.main(["verify", "--no-plots", ""]) == 2
    assert "unrecognized arguments: ''" in capsys.readouterr().err




def test_flags_fuzz_node_starts_refuse_bad_ros_args(places):
    """Real node starts (in the project's sandbox: a private network namespace, DDS on localhost, domain 64),
    a few: a bad -p value, a /dev/zero and a FIFO --params-file (rcl waited for the FIFO's writer without a
    word: now refused before rclpy starts), a misspelled --lifecycle. Each ends at once with status 2 and
    a line naming what is wrong, no traceback."""
    import sys

    from ros_sandbox import ros_env, run_sandboxed

    crane_sim = shlex.quote(str(Path(sys.executable).with_name("crane-sim")))
    cases = [("--ros-args -p load_mass:=nan", "load_mass"), ("--ros-args --params-file /dev/zero", "/dev/zero"),
             (f"--ros-args --params-file {shlex.quote(places['fifo'])}", "not a regular file"),
             ("--lifecyle --ros-args", "--lifecyle")]
    script = "".join(f"echo '=== {i}'; timeout -s TERM 30 {crane_sim} node {args} 2>&1; echo \"status=$?\"\n"
                     for i, (args, _) in enumerate(cases))
    root = str(Path(__file__).resolve().parents[3])
    env = ros_env("64", PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])))
    out = run_sandboxed(script, env, 150, "the node starts with bad --ros-args")
    parts = out.split("=== ")[1:]
    assert len(parts) == len(cases), out
    for part, (args, named) in zip(parts, cases, strict=True):
        assert "status=2" in part and "Traceback" not in part and named in part, (args, part)
    report("subcommand flags: node (real starts)", inputs=len(cases), refused=len(cases), accepted=0)
