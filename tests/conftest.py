"""Fuzzing budget for the whole suite (Hypothesis).

``make test`` runs a few thousand generated cases in about a minute, the same ones every run
(derandomized, so CI is reproducible); ``CRANE_FUZZ=long make test`` runs ten times as many,
freshly random each time. Tests size themselves with ``fuzz_budget.examples(n)``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from fuzz_budget import LONG
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"

settings.register_profile("crane", deadline=None, derandomize=not LONG, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.load_profile("crane")


def pytest_configure(config) -> None:
    # Every FMU the suite builds (the fixtures, `crane-sim build-fmu` in process and in subprocesses, on
    # every xdist worker) goes through one build cache in the checkout: built once, copied after that, and
    # kept for the next run (`CRANE_SIM_BUILD_CACHE=off make test` builds everything afresh).
    os.environ.setdefault("CRANE_SIM_BUILD_CACHE", str(ROOT / ".pytest_cache" / "fmu-builds"))
    # pytest-xdist hands the files out in the order pytest_collection_modifyitems gives them
    # (tests/suite_markers.py, FIRST and rank), not by their number of tests
    config.option.loadscopereorder = False


def pytest_collection_modifyitems(config, items) -> None:
    """The markers and time bounds of tests/suite_markers.py. Under ``CRANE_FUZZ=long`` no bound: the
    long fuzzers run for up to an hour a test, and tests/fuzz_campaign.py bounds each surface itself."""
    import pytest
    from suite_markers import FILES, TESTS, THREAD_TIMEOUT, TIMEOUTS, rank

    tests = Path(__file__).resolve().parent

    def file_of(item) -> str:
        path = Path(str(item.fspath)).resolve()
        return path.relative_to(tests).as_posix() if tests in path.parents else ""

    items.sort(key=lambda item: rank(file_of(item)))  # stable: each file's tests stay together, in order
    for item in items:
        path = Path(str(item.fspath)).resolve()
        if tests not in path.parents:
            continue
        file = path.relative_to(tests).as_posix()
        test = f"{file}::{item.originalname}"
        for marker in (*FILES.get(file, ()), *TESTS.get(test, ())):
            item.add_marker(marker)
        if LONG:
            item.add_marker(pytest.mark.timeout(0), append=False)
        elif test in TIMEOUTS or file in TIMEOUTS or file in THREAD_TIMEOUT:
            seconds = TIMEOUTS.get(test, TIMEOUTS.get(file, config.getini("timeout")))
            method = "thread" if file in THREAD_TIMEOUT else "signal"
            item.add_marker(pytest.mark.timeout(float(seconds), method=method), append=False)


# The core's kernels compiled in one process, in the order an FMU's warm-up compiles its bundled copy
# (fmu/build.py): numba compiles a caller with the code of the callees it compiles with it, so a kernel
# compiled by one xdist worker while another's cached callees are loaded can differ in its last bits,
# and the FMU then no longer equals the core bit for bit (test_fmu, test_one_behaviour).
WARM_CORE = """
import crane_model as cm
from crane_model.api.simulate import warm_up
sim = cm.build_simulator({})
for k in range(3):
    sim.advance(sim.t + 0.01)
warm_up(sim.model)
"""


def pytest_sessionstart(session) -> None:
    """On several workers: the core's kernels first, in one process (WARM_CORE: seconds when numba's cache
    is warm). A whole run (``make test``) also builds every FMU of the suite into the build cache, in
    processes of their own (tests/fmu/artefacts.py): the Python FMU, which compiles its own copy of the
    kernels, beside WARM_CORE from the start; the rest once the core's kernels are compiled, while the
    workers run what needs no FMU. A fixture that needs an FMU before it is ready waits on the cache's lock
    and copies it."""
    config = session.config
    if LONG or hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    markexpr = config.getoption("markexpr", "") or ""
    whole = all(Path(arg).resolve() == TESTS for arg in config.args)
    prebuild = whole and "not fmu" not in markexpr and "not slow" not in markexpr
    config.crane_prebuild = []
    if prebuild:
        _prebuild(config, "python", env)
    subprocess.run([sys.executable, "-c", WARM_CORE], cwd=ROOT, env=env, check=True, timeout=1800)
    if prebuild:
        _prebuild(config, "after-core", env)


def _prebuild(config, part: str, env: dict[str, str]) -> None:
    log = ROOT / ".pytest_cache" / f"fmu-prebuild-{part}.log"
    log.parent.mkdir(exist_ok=True)
    with open(log, "w") as out:
        config.crane_prebuild.append(subprocess.Popen(
            [sys.executable, str(TESTS / "fmu" / "artefacts.py"), part], cwd=ROOT, stdout=out,
            stderr=subprocess.STDOUT, env=env, start_new_session=True))


def pytest_unconfigure(config) -> None:
    for proc in getattr(config, "crane_prebuild", []):
        if proc.poll() is None:  # the run ended first (a failure with -x, ^C): stop it
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=60)
