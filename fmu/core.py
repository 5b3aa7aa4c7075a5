"""Which ``crane_model`` the FMI layer runs on: this checkout's, or the copy a built FMU bundles (the bundle import).

A build (``fmu/build.py``, ``bundle_core``) copies the core and the FMI layer's modules (this one,
``units``, ``state_bytes``, ``bridge``) into one package named after the digest of every bundled source,
``crane_core_<hash>`` with ``crane_core_<hash>/crane_model`` and ``crane_core_<hash>/fmu``: two different
FMU builds loaded into one Python process then share no module, and a ``crane_model`` the host has
installed is never picked up by mistake.  This module finds the core of its own package:
``<bundle>.crane_model`` when it is ``<bundle>.fmu.core``, the installed ``crane_model`` when it is
``fmu.core`` (the source tree).  Before that import it gives the bundled sources back the modification
time the build compiled their numba cache at (``resources/crane_core_stamp.txt``), so that the cache the
FMU carries is used.  ``BUILD`` names the build; serialized FMU states carry it (``state_bytes``).
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

STAMP_MARKER = "crane_core_stamp.txt"  # the bundled sources' modification time, for numba's cache (build.py)
# the package a build bundled this module in ("crane_core_<hash>"); "" in the source tree, where it is fmu.core
BUNDLE = (__package__ or "").rpartition(".")[0]


def restore_source_times(bundle: Path, stamp_file: Path) -> None:
    """Give the bundled sources back the time the build compiled their numba cache at (unzipping set
    them to now), so the cache shipped in the FMU is used; where they cannot be set numba compiles."""
    try:
        stamp = int(stamp_file.read_text(encoding="utf-8").strip())
        for path in bundle.rglob("*.py"):
            if path.stat().st_mtime != stamp:
                os.utime(path, (stamp, stamp))
    except (OSError, ValueError):
        pass


def _import_core():
    if not BUNDLE:
        return importlib.import_module("crane_model")
    bundle = Path(__file__).resolve().parents[1]  # resources/crane_core_<hash>
    restore_source_times(bundle, bundle.parent / STAMP_MARKER)
    # numba's on-disk cache is safe here: the heap corruption once blamed on it was pythonfmu's (the
    # reference in offshore_crane.py); a host that keeps the FMU unzipped loads the kernels in seconds
    return importlib.import_module(f"{BUNDLE}.crane_model")


cm = _import_core()
signals = importlib.import_module(cm.__name__ + ".signals")
simulate = importlib.import_module(cm.__name__ + ".api.simulate")  # the step floor's check (bridge.set_real)
# the build this module belongs to: the bundle's package name carries the digest of every bundled source
# (build.build_hash), so a serialized state is restored only by an FMU running the same code
BUILD = BUNDLE or f"crane_model {cm.__version__}"
