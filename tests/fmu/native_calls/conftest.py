"""The pythonfmu FMU's FMI-call tests (``tests/fmu/test_fmi_calls.py``, ``test_fuzz_calls.py``) run
again here against the native FMU: the same state machine, statuses, messages and rollback.  The
fixtures they use are overridden for this folder: ``fmu_path`` is a native build carrying the
discretizations those tests name (this machine's CPU, so the kernels come from numba's cache)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # fmu_driver, fmi_host, the test modules

from artefacts import CARRIED, quiet  # noqa: E402
from fmpy import extract  # noqa: E402

from fmu.native_build import build_native_fmu  # noqa: E402  (the model description is the pythonfmu slave's)


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory) -> Path:
    return build_native_fmu(tmp_path_factory.mktemp("native_calls"), discretizations=CARRIED, cpu="host",
                            log=quiet)


@pytest.fixture(scope="session")
def unzipped_fmu(fmu_path, tmp_path_factory) -> str:
    return extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("native_unzipped")))


# `driver` is tests/fmu/conftest.py's: a test here gets it with this directory's `fmu_path`
