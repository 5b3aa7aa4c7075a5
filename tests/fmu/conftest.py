"""One FMU build per test session, and FMPy drivers that are always freed."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmpy import extract
from fmu_driver import Driver

from fmu.build import build_fmu


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory) -> Path:
    return build_fmu(tmp_path_factory.mktemp("fmu"))


@pytest.fixture(scope="session")
def unzipped_fmu(fmu_path, tmp_path_factory) -> str:
    """One extraction shared by the host processes of the tests: numba's cache next to the bundled
    core then serves them all, so only the first process compiles the kernels."""
    return extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("unzipped")))


@pytest.fixture
def driver(fmu_path):
    made: list[Driver] = []

    def make(name: str = "crane", **start: object) -> Driver:
        d = Driver(fmu_path, name, **start)
        made.append(d)
        return d

    yield make
    for d in made:
        d.close()
