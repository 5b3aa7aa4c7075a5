"""What the FMI adapter adds to ``crane-sim`` (docs/adapters.md): the command ``build-fmu`` and the
FMU part of ``bench``, registered as entry points in pyproject.toml.

This module imports no more than the core's command line: pythonfmu and FMPy (the ``fmu`` extra)
are imported by the handlers, so ``crane-sim --help`` lists the commands without them and a
command run without them names the extra (``crane_model.cli.main``).
"""

from __future__ import annotations

import argparse
import sys

from crane_model.cli import PROG, error


def add_build_fmu(sub) -> argparse.ArgumentParser:
    """``crane-sim build-fmu [--out DIR]`` (entry point ``crane_sim.commands``: ``build-fmu``)."""
    parser = sub.add_parser("build-fmu", help="write OffshoreCrane.fmu (FMI 2.0 co-simulation)",
                            description="Write OffshoreCrane.fmu (FMI 2.0 co-simulation, pythonfmu) with the core "
                                        "bundled inside; resources/requirements.txt lists what the host's Python "
                                        "needs.")
    parser.add_argument("--out", default=".", metavar="DIR", help="output directory (default: %(default)s)")
    parser.add_argument("--model", choices=("crane", "vessel"), default="crane",
                        help="crane: OffshoreCrane.fmu; vessel: Vessel.fmu, the crane's vessel (default: %(default)s)")
    parser.add_argument("--ssp", action="store_true",
                        help="with --model vessel: build both FMUs and write crane_on_vessel.ssp and "
                             "OspSystemStructure.xml (the crane coupled two-way to its vessel)")
    parser.set_defaults(func=cmd_build_fmu)
    return parser


def cmd_build_fmu(args: argparse.Namespace) -> int:
    from .build import build_fmu  # pythonfmu: an ImportError names the `fmu` extra

    if args.ssp and args.model != "vessel":
        return error("build-fmu: --ssp builds the crane-on-vessel system: give --model vessel")
    try:
        if args.ssp:
            from .vessel_build import build_system

            path = build_system(args.out)
        else:
            path = build_fmu(args.out, model=args.model)
    except (OSError, ValueError, RuntimeError) as err:  # RuntimeError: no C compiler, or it failed
        return error(f"build-fmu: {err}")
    print(f"wrote {path}")
    return 0


def bench_fmu(args: argparse.Namespace) -> int:
    """The FMU part of ``crane-sim bench`` (entry point ``crane_sim.benchmarks``: ``fmu``): FMPy
    co-simulation of the section-3 lift against the core, one row after the core's table."""
    from . import bench  # pythonfmu and FMPy: an ImportError names the `fmu` extra

    try:
        row = bench.run_fmu_bench(args.t_end, args.repeat,
                                  log=lambda msg: print(f"{PROG}: bench: {msg}", file=sys.stderr))
    except (OSError, RuntimeError) as err:  # a failed FMI call or host process; no C compiler
        return error(f"bench: FMU: {err}")
    print(bench.format_row(row), end="")
    return 0
