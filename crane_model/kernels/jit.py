"""The compile options every kernel shares (``@njit(**KERNEL)``), and the key of numba's on-disk cache."""

from __future__ import annotations

import os
from pathlib import Path

# numba's cache index pickles the kernels' argument types by class and module, and numba unpickles an
# index before it checks that it is stale: an index naming a class that was renamed or moved makes the
# next run fail (AttributeError: Can't get attribute ...). Bump the key with any such change: every
# process that imports the kernels then removes the package's old cache files before numba reads them.
CACHE_KEY = "3"  # 3: the kernels moved into crane_model/kernels (issue 24)
CACHE_KEY_FILE = "numba-cache-key"  # in the kernels' __pycache__, beside the index files (and in the FMU)

# Floating-point freedoms LLVM may take in the kernels: fused multiply-adds, reassociated sums,
# reciprocals and signless zeros (a 60 s K3W3J3 sea lift: 0.72 -> 0.59 s).  Not 'nnan' or 'ninf':
# a diverging run is caught by its NaN and inf, so those must stay what IEEE 754 says.
FASTMATH = frozenset({"contract", "reassoc", "arcp", "nsz"})

# _nrt=False: no kernel allocates (all scratch is in the data), so no reference counting
KERNEL = {"cache": True, "fastmath": set(FASTMATH), "error_model": "numpy", "_nrt": False}


PACKAGE = Path(__file__).resolve().parents[1]  # crane_model: every cache file of the package


def cache_files(package: Path = PACKAGE) -> list[Path]:
    """numba's cache of ``package`` (a copy of crane_model, as the FMU bundles it): the index and data
    files and the key they were written under."""
    return sorted(p for pattern in ("__pycache__/*.nb[ic]", f"__pycache__/{CACHE_KEY_FILE}")
                  for p in package.rglob(pattern))


def drop_stale_cache(package: Path = PACKAGE) -> None:
    """Remove numba's cache files of ``package`` unless they were written under :data:`CACHE_KEY`
    (a cache in $NUMBA_CACHE_DIR is the user's to manage)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    stamp = package / "kernels" / "__pycache__" / CACHE_KEY_FILE
    try:
        if stamp.read_text().strip() == CACHE_KEY:
            return  # the usual case: one small read per process
    except OSError:
        pass
    try:
        for path in package.rglob("__pycache__/*.nb[ic]"):
            path.unlink(missing_ok=True)  # numba takes a missing data file for a cache miss
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(CACHE_KEY + "\n")
    except OSError:
        pass  # a read-only install: numba then compiles in memory, as it does without a cache


drop_stale_cache()
