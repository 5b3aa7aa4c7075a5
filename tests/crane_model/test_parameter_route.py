"""The one path a parameter takes (docs/architecture.md, issue 24): from ``crane-sim run --set`` to the
compiled set-up, through each module once and only downwards.

The test follows the value itself: a profiler notes every call of a first-party Python function whose
arguments or locals hold it (the ``NAME=VALUE`` text, the float, a mapping or an array holding it), up to
the call that hands it to the compiled set-up; the path is the sequence of the modules of those calls.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterable
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from crane_model.apps.cli import main
from crane_model.kernels.init_kernels import N_SETUP, Setup

VALUE = 12345.678  # kg: no default, range end or constant of the crane has this value
ASSIGNMENT = f"load_mass={VALUE!r}"
FIRST_PARTY = ("crane_model", "fmu", "ros2_node")
HAND_OVER = ("crane_model.api.simulate", "_without_the_gil")  # the call that runs a compiled kernel


def _holds(obj: Any, depth: int = 0) -> bool:
    if isinstance(obj, str):
        return obj == ASSIGNMENT
    if isinstance(obj, float):
        return obj == VALUE
    if isinstance(obj, np.ndarray):
        return obj.dtype == np.float64 and obj.size < 1000 and bool((obj == VALUE).any())
    if depth >= 3:
        return False
    if isinstance(obj, dict):
        return any(_holds(k, depth + 1) or _holds(v, depth + 1) for k, v in obj.items())
    if isinstance(obj, (list, tuple)):
        return any(_holds(v, depth + 1) for v in obj)
    return False


def _modules_on_the_path(argv: list[str]) -> list[str]:
    """The first-party modules the value passes through, in order (consecutive calls in one module
    counted once), ending with the compiled kernel's module."""
    path: list[str] = []
    handed: list[np.ndarray] = []
    done = threading.Event()

    def note(module: str) -> None:
        if not path or path[-1] != module:
            path.append(module)

    def profile(frame: FrameType, event: str, _arg: Any) -> None:
        if done.is_set() or event != "call":
            return
        module = frame.f_globals.get("__name__", "")
        if not module.startswith(FIRST_PARTY) or not _holds(list(frame.f_locals.values())):
            return
        note(module)
        if (module, frame.f_code.co_name) == HAND_OVER:
            kernel = frame.f_locals["kernel"]
            note(kernel.py_func.__module__)  # a numba dispatcher: its Python function's module
            handed.extend(a for a in frame.f_locals["args"] if isinstance(a, np.ndarray) and a.shape == (N_SETUP,))
            done.set()

    sys.setprofile(profile)
    threading.setprofile(profile)
    try:
        assert main(argv) == 0
    finally:
        sys.setprofile(None)
        threading.setprofile(None)
    assert done.is_set(), f"the value never reached a compiled kernel; it went through {path}"
    assert len(handed) == 1 and handed[0][Setup.LOAD_MASS] == VALUE, "the set-up vector lacks the value in its slot"
    return path


def _re_entered(path: Iterable[str]) -> list[str]:
    seen: list[str] = []
    again = []
    for module in path:
        if module in seen:
            again.append(module)
        seen.append(module)
    return again


def test_a_parameter_goes_from_the_cli_to_the_kernel_through_each_module_once_and_downwards(tmp_path: Path):
    path = _modules_on_the_path(["run", "--set", ASSIGNMENT, "--t-end", "0.02", "--out", str(tmp_path),
                                 "--no-animation", "--no-progress"])
    assert _re_entered(path) == [], f"modules entered twice on the path {path}"
    assert path == ["crane_model.apps.cli", "crane_model.api.build", "crane_model.api.simulate",
                    "crane_model.kernels.init_kernels"], path
