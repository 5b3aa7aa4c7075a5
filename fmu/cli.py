"""What the FMI adapter adds to ``crane-sim`` (docs/adapters.md): the command ``build-fmu`` and the
FMU part of ``bench``, registered as entry points in pyproject.toml.

This module imports no more than the core's command line: pythonfmu and FMPy (the ``fmu`` extra)
are imported by the handlers, so ``crane-sim --help`` lists the commands without them and a
command run without them names the extra (``crane_model.apps.cli.main``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys

from crane_model.api.discretization import parse_discretization
from crane_model.api.files import check_out_dir
from crane_model.apps.cli import PROG, error
from crane_model.errors import CraneError


def add_build_fmu(sub) -> argparse.ArgumentParser:
    """``crane-sim build-fmu [--fmi-version 2|3] [--out DIR]`` (entry point ``crane_sim.commands``: ``build-fmu``)."""
    parser = sub.add_parser("build-fmu", help="write OffshoreCrane.fmu (FMI 2.0 co-simulation)",
                            description="Write OffshoreCrane.fmu (FMI 2.0 co-simulation, pythonfmu) with the core "
                                        "bundled inside, or with --fmi-version 3 OffshoreCrane-fmi3.fmu (FMI 3.0, "
                                        "the same slave and core); resources/requirements.txt lists what the "
                                        "host's Python needs.")
    parser.add_argument("--out", default=".", metavar="DIR", help="output directory (default: %(default)s)")
    parser.add_argument("--model", choices=("crane", "vessel"), default="crane",
                        help="crane: OffshoreCrane.fmu; vessel: Vessel.fmu, the crane's vessel (default: %(default)s)")
    parser.add_argument("--ssp", action="store_true",
                        help="with --model vessel: build both FMUs and write crane_on_vessel.ssp and "
                             "OspSystemStructure.xml (the crane coupled two-way to its vessel)")
    parser.add_argument("--native", action="store_true",
                        help="a native FMU: the core's kernels compiled to object code with a C FMI layer; its "
                             "binary needs neither Python nor numba (linux64)")
    parser.add_argument("--discretizations", default=None, metavar="LIST",
                        help="--native: the KxWyJz models the FMU carries, comma-separated, each with both pedestal "
                             "models (default: K0W0J0,K1W1J1,K3W3J3,K5W5J5)")
    parser.add_argument("--spec", default=None, metavar="FILE",
                        help="--native: the crane spec TOML compiled in (default: the built-in reference crane)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="2: OffshoreCrane.fmu (FMI 2.0); 3: OffshoreCrane-fmi3.fmu (FMI 3.0 co-simulation, the "
                             "same variables, slave and core; with --native the native FMU as FMI 3.0) "
                             "(default: %(default)s)")
    parser.add_argument("--no-cache", action="store_true",
                        help="build afresh, without the build cache (otherwise an FMU built of the same sources and "
                             "tools is copied from $CRANE_SIM_BUILD_CACHE, default ~/.cache/offshore-crane-sim/builds)")
    parser.add_argument("--cpu", default=None, metavar="CPU",
                        help="--native: the target CPU, x86-64-v3 (default; AVX2 and FMA), host or x86-64")
    parser.set_defaults(func=cmd_build_fmu)
    return parser


def cmd_build_fmu(args: argparse.Namespace) -> int:
    from .build import build_fmu  # pythonfmu: an ImportError names the `fmu` extra

    try:  # before any build: a bad --out is named at once, not after minutes of compiling
        check_out_dir(args.out, create=False)
    except CraneError as err:
        return error(f"build-fmu: {err}")
    for option, given in (("--discretizations", args.discretizations), ("--cpu", args.cpu)):
        if given is not None and not given.strip(" ,"):  # empty: not the default
            return error(f"build-fmu: `{option}`: empty, got {given!r}; expected a value (leave the option out "
                         f"for the default)")
    if args.ssp and args.model != "vessel":
        return error("build-fmu: --ssp builds the crane-on-vessel system: give --model vessel")
    native_only = {"--discretizations": args.discretizations, "--spec": args.spec, "--cpu": args.cpu}
    if not args.native and any(v is not None for v in native_only.values()):
        given = next(k for k, v in native_only.items() if v is not None)
        return error(f"build-fmu: `{given}` is an option of --native builds")
    if args.native and args.model != "crane":
        return error("build-fmu: --native builds the crane FMU: leave out --model vessel")
    if args.discretizations is not None:  # before any build, naming the flag (the core's names `discretization`)
        for text in (d.strip() for d in args.discretizations.split(",") if d.strip()):
            try:
                parse_discretization(text)
            except CraneError as err:
                return error(f"build-fmu: --discretizations {args.discretizations!r}: {err}")

    def log(msg: str) -> None:
        print(f"{PROG}: build-fmu: {msg}", file=sys.stderr)

    cache = {"use_cache": not args.no_cache, "log": log}
    try:
        if args.native:
            from . import native_build  # the pythonfmu slave's model description: the `fmu` extra

            path = native_build.build_native_fmu(
                args.out, spec_file=args.spec, fmi_version=args.fmi_version,
                cpu=native_build.DEFAULT_CPU if args.cpu is None else args.cpu,
                discretizations=tuple(d.strip() for d in args.discretizations.split(",") if d.strip())
                if args.discretizations else native_build.DEFAULT_DISCRETIZATIONS, **cache)
        elif args.fmi_version != 2 and args.model != "crane":
            return error("build-fmu: --fmi-version 3 builds the crane FMU: leave out --model vessel")
        elif args.model == "vessel":
            from .vessel_build import build_system, build_vessel_fmu  # pythonfmu: the `fmu` extra

            path = (build_system if args.ssp else build_vessel_fmu)(args.out, **cache)
        else:
            path = build_fmu(args.out, fmi_version=args.fmi_version, **cache)
    except (OSError, ValueError, RuntimeError) as err:  # RuntimeError: no C compiler, or it failed
        return error(f"build-fmu: {err}")
    except CraneError as err:  # a bad --spec or --discretizations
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
