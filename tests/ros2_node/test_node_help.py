"""Issue 23, defect 9: ``crane-sim node --help`` (and ``-h``) prints the node's help and exits 0; it never
starts the node, imports rclpy or joins a DDS domain."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from ros_sandbox import namespace_prefix, ros_env

ROOT = Path(__file__).resolve().parents[2]
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
ENV = ros_env("87", PYTHONPATH=str(ROOT))
# run crane-sim's main where importing rclpy fails: a help that reached rclpy (or node.py) fails too
NO_RCLPY = """
import sys
class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("rclpy", "rcl_interfaces") or name == "ros2_node.node":
            raise ImportError(f"{name} imported by --help")
sys.meta_path.insert(0, Refuse())
from crane_model.apps.cli import main
status = main(sys.argv[1:])
assert "rclpy" not in sys.modules
sys.exit(status)
"""


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_defect_9_node_help_prints_help_without_rclpy(flag):
    done = subprocess.run([*namespace_prefix(), sys.executable, "-c", NO_RCLPY, "node", flag], env=ENV,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    out = done.stdout
    assert out.startswith("usage: crane-sim node")
    assert "--ros-args -p name:=value" in out
    for line in ("load_mass                   [kg] default 10000; 1 .. 1e+06",
                 "real_time_factor            [-] default 1; 0 .. 1000; applies at once"):
        assert line in out
    assert "update_period               [s] default 0.01" in out


@pytest.mark.parametrize("args", [["node", "--help"], ["node", "-h"], ["node", "--lifecycle", "-h"]])
def test_defect_9_node_help_returns_at_once(args):
    """The installed command, as a user runs it: ends within a few seconds (the node would run until stopped)."""
    done = subprocess.run([*namespace_prefix(), CRANE_SIM, *args], env=ENV, capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 0 and "usage: crane-sim node" in done.stdout, done.stderr[-2000:]


def test_node_help_parameters_are_the_nodes():
    """node_parameters.py states node.py's parameters without rclpy: the two must agree."""
    from ros2_node import node, node_parameters

    assert node.NODE_PARAMETERS == node_parameters.NODE_PARAMETERS
    assert tuple(node.RUNTIME_PARAMETERS) == node_parameters.RUNTIME_PARAMETERS
    assert tuple(node.READ_ONLY_PARAMETERS) == node_parameters.READ_ONLY_PARAMETERS
    text = node_parameters.node_help()
    for sig in node.ALL_PARAMETERS:
        assert f"\n  {sig.name} " in text
