"""What every test that starts a ROS process shares: DDS confined to this machine.

Each ROS process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed ROS_DOMAIN_ID, and
inside a private network namespace (``unshare -n``, loopback only) where the machine allows it.
"""

from __future__ import annotations

from ros2_node.bench import private_network


def domain(domain_id: str) -> str:
    """The test module's ``ROS_DOMAIN_ID`` on this pytest-xdist worker: the modules' own IDs (57-87) plus
    20 per worker, so that two workers never share a domain even where no private network namespace
    can be made (at most 227, under the 232 that DDS's port numbers allow)."""
    import os

    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw")
    return str(int(domain_id) + 20 * (int(worker) % 8 if worker.isdigit() else 0))


def ros_env(domain_id: str, **extra: str) -> dict[str, str]:
    """This process's environment for a ROS process of the tests: discovery on this machine only, the
    test module's own ``ROS_DOMAIN_ID`` (:func:`domain`), and ``extra`` (e.g. ``PYTHONPATH``)."""
    import os

    return {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": domain(domain_id), **extra}


def namespace_prefix() -> list[str]:
    """``["unshare", "-n"]`` where a private network namespace can be made here, else ``[]``
    (the probe that ``crane-sim bench --node`` makes too)."""
    return private_network()


def run_sandboxed(script: str, env: dict[str, str], timeout: float, what: str) -> str:
    """Run the shell ``script`` (which starts ROS processes) in the private network namespace, in a
    session of its own; its output (stdout and stderr). Past ``timeout`` s the whole session is killed
    and the test fails, naming ``what``."""
    import os
    import subprocess

    import pytest

    proc = subprocess.Popen([*namespace_prefix(), "sh", "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        out, _ = proc.communicate()
        pytest.fail(f"{what} did not finish in {timeout:g} s: {out[-2000:]}")
    return out
