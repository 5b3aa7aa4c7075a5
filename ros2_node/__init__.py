"""The ROS 2 adapter: the ``crane_sim`` node and its MCAP logs (no physics here)."""
