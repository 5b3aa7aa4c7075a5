"""One FMU build per test session, and FMPy drivers that are always freed."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmu_driver import Driver

from fmu.build import build_fmu


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory) -> Path:
    return build_fmu(tmp_path_factory.mktemp("fmu"))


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
