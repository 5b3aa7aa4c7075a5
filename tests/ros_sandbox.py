"""What every test that starts a ROS process shares: DDS confined to this machine.

Each ROS process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a fixed ROS_DOMAIN_ID, and
inside a private network namespace (``unshare -n``, loopback only) where the machine allows it.
"""

from __future__ import annotations

from ros2_node.bench import private_network


def namespace_prefix() -> list[str]:
    """``["unshare", "-n"]`` where a private network namespace can be made here, else ``[]``
    (the probe that ``crane-sim bench --node`` makes too)."""
    return private_network()
