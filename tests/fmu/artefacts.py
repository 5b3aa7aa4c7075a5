"""The FMUs the suite builds, with the arguments their fixtures use, so that the early build in the
background (``python tests/fmu/artefacts.py [python] [after-core]``, started by tests/conftest.py when
``make test`` runs on several workers) fills the build cache with exactly what the fixtures then copy."""

from __future__ import annotations

import signal
import sys
import tempfile
from pathlib import Path

NATIVE = {"discretizations": ("K1W1J1",), "cpu": "host"}  # tests/fmu/conftest.py's native and native3
CARRIED = ("K0W0J0", "K1W1J1", "K2W2J2", "K0W4J1")  # what tests/fmu/native_calls' imported tests initialize


def quiet(message: str) -> None:
    """The builds' progress, left out of the test output."""


def build_python(folder: Path) -> None:
    """The Python FMU: it compiles its own copy of the kernels (fmu/build.py's warm-up), so it is built
    while the suite's controller compiles the core's, one on each core."""
    from fmu.build import build_fmu

    build_fmu(folder / "crane")


def build_after_core(folder: Path) -> None:
    """The FMUs built after the core's kernels are compiled: the native kernels first, the longest
    compile, while the workers run the tests that need no FMU."""
    from fmu.native_build import build_native_fmu
    from fmu.vessel_build import build_vessel_fmu

    build_native_fmu(folder / "native", **NATIVE, log=quiet)
    build_native_fmu(folder / "native3", **NATIVE, fmi_version=3, log=quiet)
    build_native_fmu(folder / "native_calls", discretizations=CARRIED, cpu="host", log=quiet)
    build_vessel_fmu(folder / "vessel")


PARTS = {"python": build_python, "after-core": build_after_core}


def build_all(folder: Path) -> None:
    """Every FMU of the suite into ``folder`` (through the build cache)."""
    for part in PARTS.values():
        part(folder)


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # stopped with the run: the cache's temporaries go
    parts = sys.argv[1:] or list(PARTS)
    with tempfile.TemporaryDirectory(prefix="crane_fmu_prebuild_") as tmp:
        for part in parts:
            PARTS[part](Path(tmp))
    print(f"prebuilt the suite's FMUs: {', '.join(parts)}", file=sys.stderr)
