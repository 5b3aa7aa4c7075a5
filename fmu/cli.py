"""What the FMI adapter adds to ``crane-sim`` (docs/adapters.md): the command ``build-fmu`` and the
FMU part of ``bench``, registered as entry points in pyproject.toml.

This module imports no more than the core's command line: pythonfmu and FMPy (the ``fmu`` extra)
are imported by the handlers, so ``crane-sim --help`` lists the commands without them and a
command run without them names the extra (``crane_model.cli.main``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys

from crane_model.cli import PROG, error


def add_build_fmu(sub) -> argparse.ArgumentParser:
    """``crane-sim build-fmu [--fmi-version 2|3] [--out DIR]`` (entry point ``crane_sim.commands``: ``build-fmu``)."""
    parser = sub.add_parser("build-fmu", help="write OffshoreCrane.fmu (FMI 2.0 co-simulation)",
                            description="Write OffshoreCrane.fmu (FMI 2.0 co-simulation, pythonfmu) with the core "
                                        "bundled inside, or with --fmi-version 3 OffshoreCrane-fmi3.fmu (FMI 3.0, "
                                        "the same slave and core); resources/requirements.txt lists what the "
                                        "host's Python needs.")
    parser.add_argument("--out", default=".", metavar="DIR", help="output directory (default: %(default)s)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="2: OffshoreCrane.fmu (FMI 2.0); 3: OffshoreCrane-fmi3.fmu (FMI 3.0 co-simulation, the "
                             "same variables, slave and core) (default: %(default)s)")
    parser.set_defaults(func=cmd_build_fmu)
    return parser


def cmd_build_fmu(args: argparse.Namespace) -> int:
    from .build import build_fmu  # pythonfmu: an ImportError names the `fmu` extra

    try:
        path = build_fmu(args.out, fmi_version=args.fmi_version)
    except (OSError, ValueError, RuntimeError) as err:  # RuntimeError: no C compiler, or it failed
        return error(f"build-fmu: {err}")
    print(f"wrote {path}")
    return 0


def bench_fmu(args: argparse.Namespace) -> int:
    """The FMU part of ``crane-sim bench`` (entry point ``crane_sim.benchmarks``: ``fmu``): FMPy
    co-simulation of the section-3 lift against the core, one row after the core's table; with
    ``--fmu-start N``, instead, N starts of the FMI 2.0 and the FMI 3.0 FMU, each in a fresh host process."""
    from . import bench  # pythonfmu and FMPy: an ImportError names the `fmu` extra

    if getattr(args, "fmu_start", None):  # `crane-sim bench --fmu-start [N]`: the start-up figures instead
        try:
            rows = bench.run_start_bench(args.fmu_start, log=lambda msg: print(f"{PROG}: bench: {msg}",
                                                                                  file=sys.stderr))
        except (OSError, RuntimeError, subprocess.TimeoutExpired) as err:  # a host that aborted, or hung
            return error(f"bench: FMU start: {err}")
        for row in rows:
            print(bench.format_start_row(row), end="")
        return 0 if all(row["status"] == "PASS" for row in rows) else 1
    try:
        row = bench.run_fmu_bench(args.t_end, args.repeat,
                                  log=lambda msg: print(f"{PROG}: bench: {msg}", file=sys.stderr))
    except (OSError, RuntimeError) as err:  # a failed FMI call or host process; no C compiler
        return error(f"bench: FMU: {err}")
    print(bench.format_row(row), end="")
    return 0
