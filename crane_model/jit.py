"""The compile options every kernel shares (``@njit(**KERNEL)``)."""

from __future__ import annotations

# Floating-point freedoms LLVM may take in the kernels: fused multiply-adds, reassociated sums,
# reciprocals and signless zeros (a 60 s K3W3J3 sea lift: 0.72 -> 0.59 s).  Not 'nnan' or 'ninf':
# a diverging run is caught by its NaN and inf, so those must stay what IEEE 754 says.
FASTMATH = frozenset({"contract", "reassoc", "arcp", "nsz"})

# _nrt=False: no kernel allocates (all scratch is in the data), so no reference counting
KERNEL = {"cache": True, "fastmath": set(FASTMATH), "error_model": "numpy", "_nrt": False}
