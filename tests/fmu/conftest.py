"""One FMU build per test session, and FMPy drivers that are always freed."""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import pytest
from artefacts import NATIVE, quiet
from fmpy import extract
from fmu_driver import Driver

from fmu.build import build_fmu, fmu3_from
from fmu.native_build import build_native_fmu
from fmu.vessel_build import build_vessel_fmu

MASTER = Path(__file__).with_name("native_master.c")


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


@pytest.fixture(scope="session")
def native(tmp_path_factory) -> dict:
    """The native FMU (FMI 2.0) for this machine's CPU, unzipped, with the C master compiled."""
    out = tmp_path_factory.mktemp("native_fmu")
    fmu = build_native_fmu(out, **NATIVE, log=quiet)
    root = out / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(root)
    description = (root / "modelDescription.xml").read_text()
    master = out / "native_master"
    subprocess.run(["cc", "-O2", "-Wall", "-Werror", "-o", str(master), str(MASTER), "-ldl"], check=True,
                   capture_output=True, timeout=120)
    return {
        "fmu": fmu, "root": root, "master": master, "so": root / "binaries" / "linux64" / "OffshoreCrane.so",
        "guid": re.search(r'guid="([^"]+)"', description).group(1),
        "vr": {n: int(v) for n, v in re.findall(r'name="([^"]+)" valueReference="(\d+)"', description)},
        "description": description,
    }


@pytest.fixture(scope="session")
def native3(tmp_path_factory) -> Path:
    return build_native_fmu(tmp_path_factory.mktemp("native_fmu3"), **NATIVE, fmi_version=3, log=quiet)


@pytest.fixture(scope="session")
def vessel_fmu(tmp_path_factory) -> Path:
    return build_vessel_fmu(tmp_path_factory.mktemp("vessel"))


@pytest.fixture(scope="session")
def fmu3_path(fmu_path, tmp_path_factory):
    """Made of the session's FMI 2.0 FMU, as ``build_fmu(..., fmi_version=3)`` makes it of a fresh one."""
    return fmu3_from(fmu_path, tmp_path_factory.mktemp("fmu3"))


@pytest.fixture(scope="session")
def unzipped_fmu3(fmu3_path, tmp_path_factory) -> str:
    return str(extract(str(fmu3_path), unzipdir=str(tmp_path_factory.mktemp("unzipped3"))))


_UNZIPPED: dict[str, str] = {}


@pytest.fixture
def unzipped(request, tmp_path_factory):
    """name -> the unzipped FMU: "python2", "python3" (the pythonfmu FMU in FMI 2.0 and 3.0), "native2",
    "native3", "vessel"; each built (the session fixtures above) and extracted once a worker, only when a
    test asks.

    The FMU a test's ``name`` parameter names is fetched here, in the test's set-up, so that its build
    (1-3 min of compiling the bundled core, or the wait for tests/fmu/artefacts.py's background build)
    shows in ``--durations`` as the set-up of the first test that needs it.  Fetched in the test's call,
    it made test_defect6_every_flipped_bit_of_a_serialized_state_is_refused[python2] read as 113-153 s of
    restores, which take tens of microseconds each."""

    def folder(name: str) -> str:
        if name not in _UNZIPPED:
            if name == "python2":
                _UNZIPPED[name] = request.getfixturevalue("unzipped_fmu")
            elif name == "python3":
                _UNZIPPED[name] = request.getfixturevalue("unzipped_fmu3")
            elif name == "native2":
                _UNZIPPED[name] = str(request.getfixturevalue("native")["root"])
            else:
                built = request.getfixturevalue("native3" if name == "native3" else "vessel_fmu")
                _UNZIPPED[name] = extract(str(built), unzipdir=str(tmp_path_factory.mktemp(name)))
        return _UNZIPPED[name]

    if "name" in request.fixturenames:
        folder(request.getfixturevalue("name"))
    return folder
