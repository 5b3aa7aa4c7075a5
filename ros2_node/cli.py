"""What the ROS 2 adapter adds to ``crane-sim`` (docs/adapters.md): the commands ``node`` and
``replay`` and the MCAP log of ``crane-sim run`` (``results.mcap``), registered as entry points in
pyproject.toml.

This module imports none of the ``ros`` extra: rclpy, mcap and mcap-ros2-support are imported by the
handlers (with the modules of ours that need them), so ``crane-sim --help`` lists the commands without
them and a command run without them names the extra (``crane_model.apps.cli.main``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from crane_model.api.files import check_out_dir, is_regular
from crane_model.apps.cli import PROG, at_most, error, non_negative_float, positive_float
from crane_model.errors import CraneError

from . import bench  # the measuring side of `bench --node`: rclpy only in its listener process's main
from .node_parameters import node_help


def _least_rate(text: str) -> float:
    """A republish rate of at least 0.001 (1e-300 was taken: a 10 s log would have taken 1e301 s)."""
    value = positive_float(text)
    if value < 1e-3:
        raise argparse.ArgumentTypeError(f"not a republish rate: a number in [0.001, 1000], got {text!r}")
    return value


def add_node(sub) -> argparse.ArgumentParser:
    """``crane-sim node [--lifecycle] [--ros-args ...]`` (entry point ``crane_sim.commands``: ``node``); every
    argument after ``node`` goes to rclpy unparsed (``pass_through``)."""
    parser = sub.add_parser("node", help="start the ROS 2 node crane_sim (arguments after --ros-args go to ROS)",
                            description="Start the ROS 2 node crane_sim (--lifecycle: as a lifecycle node, "
                                        "unconfigured until configured and activated); everything from "
                                        "--ros-args on passes to rclpy (remapping, namespace, -p parameters, "
                                        "--params-file).")
    parser.set_defaults(func=cmd_node, pass_through=True)
    return parser


def help_requested(rest: list[str]) -> bool:
    """``-h`` or ``--help`` before ``--ros-args`` (after it every argument is rclpy's)."""
    ros = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
    return any(arg in ("-h", "--help") for arg in rest[:ros])


NODE_OPTIONS = ("-h", "--help", "--lifecycle")  # the node's own options; rclpy's come after --ros-args


def unknown_options(rest: list[str]) -> list[str]:
    """The arguments before ``--ros-args`` that are none of the node's own options (rclpy would ignore
    them: a misspelled ``--lifecyle`` would start a node that is not a lifecycle node)."""
    ros = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
    return [arg for arg in rest[:ros] if arg not in NODE_OPTIONS]


ROS_FILE_OPTIONS = ("--params-file", "--log-config-file")  # rcl opens and reads these


def unreadable_files(rest: list[str]) -> list[tuple[str, str]]:
    """``(option, file)`` for each file rcl would read (after ``--ros-args``) that is not a regular file: rcl
    opens a FIFO and waits for a writer without a word (issue 23, the FIFO of defect 8)."""
    ros = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
    bad = []
    for i in range(ros, len(rest) - 1):
        if rest[i] in ROS_FILE_OPTIONS:
            try:
                regular = is_regular(rest[i + 1])
            except ValueError:  # a NUL byte in the name
                regular = False
            if not regular:
                bad.append((rest[i], rest[i + 1]))
    return bad


def cmd_node(args: argparse.Namespace) -> int:
    rest = list(getattr(args, "rest", []))
    unknown = unknown_options(rest)
    if unknown:
        return error(f"node: unknown argument {unknown[0]!r} before --ros-args; expected {', '.join(NODE_OPTIONS)} "
                     f"(ROS arguments go after --ros-args, e.g. `{PROG} node --ros-args -p load_mass:=20000.0`)")
    bad = unreadable_files(rest) if not help_requested(rest) else []
    if bad:
        option, name = bad[0]
        return error(f"node: `{option}`: not a regular file (missing, a directory, a FIFO or a device), got "
                     f"{name!r}; expected a YAML file")
    if help_requested(rest):
        # answered here, before node.py (and with it rclpy) is imported: a request for help must not
        # start the node or join a DDS domain on the host's network (issue 23, defect 9)
        sys.stdout.write(node_help(PROG))
        return 0
    from . import node  # rclpy and the ROS 2 messages: an ImportError names the `ros` extra

    return node.main([PROG, *rest])


def add_replay(sub) -> argparse.ArgumentParser:
    """``crane-sim replay FILE.mcap (--republish | --resimulate | --plot)`` (entry point
    ``crane_sim.commands``: ``replay``)."""
    replay = sub.add_parser("replay", help="replay an MCAP log: republish, re-simulate or plot it",
                            description="Replay a log of crane-sim run or of the node: --republish publishes "
                                        "every recorded message on ROS 2 at the recorded timing (at once, "
                                        "printing the subscribers per topic); --resimulate re-runs the "
                                        "core from its commands and parameters and prints the largest deviation "
                                        "per output (exit 1 beyond the tolerance); --plot draws its outputs.")
    replay.add_argument("file", metavar="FILE.mcap")
    replay.add_argument("recovered", metavar="OUT.mcap", nargs="?", help="--recover: the complete copy to write")
    mode = replay.add_mutually_exclusive_group(required=True)
    mode.add_argument("--republish", action="store_true", help="publish the recorded topics (with the ROS node)")
    mode.add_argument("--resimulate", action="store_true", help="re-run the core and compare")
    mode.add_argument("--plot", action="store_true", help="PNG plots of the recorded outputs")
    mode.add_argument("--recover", action="store_true",
                      help="--recover FILE OUT: write OUT, a complete, indexed copy of FILE as far as it is "
                           "intact (a log of a killed process has no summary: indexed readers need one)")
    replay.add_argument("--rate", type=at_most(_least_rate, 1000.0, "a republish rate: a number in [0.001, 1000]"),
                        default=1.0, help="republish rate, 0.001..1000 (default: %(default)s)")
    replay.add_argument("--wait-for-subscribers", type=non_negative_float, default=0.0, metavar="S",
                        help="--republish first waits up to S s of wall time for a subscriber on every topic "
                             "(default: %(default)s: publish at once; the subscriber counts are printed)")
    replay.add_argument("--tolerance", type=positive_float, default=1e-6,
                        help="relative tolerance of --resimulate (default: %(default)s)")
    replay.add_argument("--out", default="replay", metavar="DIR", help="plot directory (default: %(default)s)")
    replay.set_defaults(func=cmd_replay)
    return replay


def cmd_replay(args: argparse.Namespace) -> int:
    # mcap reads the log (the `ros` extra); --resimulate needs no more, --republish rclpy, --plot matplotlib
    from . import replay
    from .log_reader import LogError

    if (args.recovered is not None) != args.recover:
        return error("replay: OUT.mcap is given with --recover only: `crane-sim replay --recover FILE OUT`"
                     if args.recovered is not None else
                     "replay: --recover: no output file; expected `crane-sim replay --recover FILE OUT`")
    try:
        if args.recover:
            from .log_recover import recover_log  # mcap (the `ros` extra)

            print(recover_log(args.file, args.recovered).summary())
            return 0
        if args.republish:
            counts = replay.republish(args.file, args.rate, args.wait_for_subscribers,
                                      announce=lambda subs: print(replay.subscriber_summary(subs), flush=True))
            print(f"republished {sum(counts.values())} messages on {len(counts)} topics")
            return 0
        if args.plot:
            check_out_dir(args.out, create=False)  # before the log is read
            rec = replay.read_recording(args.file)
            if not rec.complete:
                print(f"{PROG}: replay: {rec.status}", file=sys.stderr)
            paths = replay.plot_recording(rec, args.out)
            print("wrote: " + ", ".join(str(p) for p in paths))
            return 0
        result = replay.resimulate_log(args.file, args.tolerance, announce=lambda rows, span: print(
            f"{PROG}: replay: re-simulating {rows} rows ({span:.6g} s) of {args.file}", file=sys.stderr, flush=True))
    except OSError as err:
        where = err.filename if err.filename is not None else args.file
        return error(f"replay: {where}: {err.strerror or err}")
    except (LogError, CraneError) as err:
        return error(f"replay: {err}")
    deviations = result.deviations
    if result.recording.missing:
        print(f"{PROG}: replay: the log has no {', '.join(result.recording.missing)} (written by an older "
              f"version): not compared", file=sys.stderr)
    width = max(len(name) for name in deviations)
    print(f"largest deviation per output, re-simulated from {args.file} over {result.rows} rows "
          f"(tolerance {args.tolerance:g} relative):")
    for name, value in deviations.items():
        print(f"  {name:<{width}}  {value:.3g}")
    if not result.recording.complete:
        print(f"{PROG}: replay: {result.recording.status}", file=sys.stderr)
        part = "matches" if result.within else "departs from"
        print(f"{PROG}: replay: the part of the log present {part} the re-simulation, but the log is incomplete",
              file=sys.stderr)
        return 1
    if not result.within:
        print(f"{PROG}: replay: the re-simulation departs from the log beyond the tolerance", file=sys.stderr)
        return 1
    print("within tolerance")
    return 0


def open_run_log(out_dir: Path, record: Any, sim: Any):
    """The run log of ``crane-sim run`` (entry point ``crane_sim.run_logs``: ``mcap``):
    ``out_dir/results.mcap``, the node's topics, written slice by slice (:class:`ros2_node.mcap_log.RunLog`)
    from the run's record (``crane_model.api.run_record``) and its simulator."""
    from .mcap_log import RunLog  # mcap and mcap-ros2-support: an ImportError names the `ros` extra

    return RunLog(Path(out_dir) / "results.mcap", record, sim)


def bench_node(args: argparse.Namespace) -> int:
    """``crane-sim bench --node [--cases LIST] [--duration S]`` (entry point ``crane_sim.benchmarks``:
    ``node``): the node at real time per case, its CPU share and the jitter of its topics
    (:mod:`ros2_node.bench`); exit status 1 when a case misses its CPU target."""
    import rclpy  # noqa: F401  (the listener process's; missing, the `ros` extra is named before anything runs)

    cases = list(bench.DEFAULT_CASES) if args.cases is None else [c.strip() for c in args.cases.split(",") if c.strip()]
    if not cases:
        return error(f"`cases`: no case given, got {args.cases!r}; expected e.g. K1W1J1,K3W3J3")
    try:
        rows = bench.run_node_bench(cases, args.duration, log=lambda msg: print(f"{PROG}: bench: {msg}",
                                                                                 file=sys.stderr))
    except CraneError as err:
        return error(f"bench: {err}")
    except (OSError, RuntimeError) as err:  # the node did not start, or a run failed or hung
        return error(f"bench: node: {err}")
    print(bench.format_rows(rows), end="")
    return 0 if all(row["status"] != "FAIL" for row in rows) else 1
