"""What every test that starts a ROS process shares: DDS confined to this machine.

Each ROS process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed ROS_DOMAIN_ID, and
inside a private network namespace (``unshare -n``, loopback only) where the machine allows it.
"""

from __future__ import annotations

from ros2_node.bench import private_network


def ros_env(domain_id: str, **extra: str) -> dict[str, str]:
    """This process's environment for a ROS process of the tests: discovery on this machine only, the
    test module's own ``ROS_DOMAIN_ID``, and ``extra`` (e.g. ``PYTHONPATH``)."""
    import os

    return {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": domain_id, **extra}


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
