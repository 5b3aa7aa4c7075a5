"""The measuring side of ``crane-sim bench --node`` (:mod:`ros2_node.bench`): one process that starts
the node ``crane_sim`` as its child, drives it like a controller and records what arrives.

Run as ``python -m ros2_node.bench_listener CASE DURATION SETTLE`` inside the private network
namespace that :func:`ros2_node.bench.run_node_bench` makes; prints one JSON object on its last line.

What it records, from the first ``/clock`` message on plus ``SETTLE`` s (start-up left out), for
``DURATION`` s of wall time:

- per ``/clock`` and ``/crane_sim/joint_states`` message: the stamp (simulation time), the source
  time (the publisher's DDS write time, as rmw reports it in the message info: the node's own
  timing, free of transport and of this process's executor), the rmw's receive time (kept, not
  summarized) and the receive time in this process (``time.monotonic`` at the callback, what a
  subscriber sees);
- the node's CPU time (``utime + stime`` of ``/proc/PID/stat``, every thread of the process) and its
  main thread's, at the window's start and end, and this process's own;
- the node's ``late_updates`` from the last ``/diagnostics`` message, and the machine's load average
  at the window's start and end.

While it records it publishes ``hoist_speed_cmd = 0.7`` m/s every 0.1 s (a controller's rate), so
the node runs the paper's section-3 lift (its defaults) and handles commands as it would in use.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NS = "/crane_sim"
STARTUP_TIMEOUT = 240.0  # s: the node's start (numba cache load, or its cold compilation: over 120 s on a busy
# machine; statics; DDS discovery)
HOIST_SPEED = 0.7  # m/s: the section-3 lift's demand (crane_model.api.scenarios, paper_section3)
COMMAND_PERIOD = 0.1  # s between two commands (well inside the node's command_timeout of 0.5 s)
UPDATE_PERIOD = 0.01  # s: the node's update period, 100 Hz outputs
PHYSICS_STEP = 0.001  # s: the RK4 step


def proc_cpu(path: str) -> float:
    """CPU seconds (user + system) of a ``/proc/.../stat`` file: fields 14 and 15, after the command
    name in parentheses (which may itself hold spaces)."""
    fields = Path(path).read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def load_average() -> float:
    """The machine's 1-minute load average (``/proc/loadavg``): how busy the shared cores were."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def node_command(case: str) -> list[str]:
    """The node at real time with 1 ms physics and 100 Hz outputs (its other parameters: defaults)."""
    crane_sim = str(Path(sys.executable).with_name("crane-sim"))
    return [crane_sim, "node", "--ros-args", "-p", f"discretization:={case}", "-p", f"step_size:={PHYSICS_STEP}",
            "-p", f"update_period:={UPDATE_PERIOD}", "-p", "real_time_factor:=1.0", "-p", "publish_clock:=true"]


def main(argv: list[str]) -> int:
    case, duration, settle = argv[0], float(argv[1]), float(argv[2])
    # a fresh network namespace has its loopback down; outside one this fails harmlessly
    subprocess.run(["ip", "link", "set", "lo", "up"], capture_output=True, check=False)

    # the `ros` extra, in the listener process only: ros2_node.bench imports this module for its constants
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    began = time.monotonic()
    # the node's log to a file, not a pipe: a full pipe nobody reads would block the node
    node_log = tempfile.TemporaryFile("w+")
    node_proc = subprocess.Popen(node_command(case), stdout=node_log, stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node("crane_sim_bench")
    executor = SingleThreadedExecutor()  # added once: rclpy.spin_once adds and removes the node every call
    executor.add_node(node)
    recording = {"on": False}
    series: dict[str, list[list[float]]] = {"clock": [], "joint_states": []}
    late: dict[str, str] = {}
    first_clock: list[float] = []

    def record(name: str, header_stamp, info) -> None:
        now = time.monotonic()
        if not first_clock:
            first_clock.append(now)
        if recording["on"]:
            series[name].append([header_stamp.sec + header_stamp.nanosec * 1e-9,
                                 info["source_timestamp"] * 1e-9, info["received_timestamp"] * 1e-9, now])

    def on_diag(msg) -> None:
        for status in msg.status:
            late.update({kv.key: kv.value for kv in status.values if kv.key.startswith("late_updates")})

    # /clock is published best effort: a reliable subscription would not match it
    node.create_subscription(Clock, "/clock", lambda m, i: record("clock", m.clock, i),
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(JointState, f"{NS}/joint_states", lambda m, i: record("joint_states", m.header.stamp, i),
                             100)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    hoist = node.create_publisher(Float64, f"{NS}/hoist_speed_cmd", 10)
    result: dict = {"case": case, "duration": duration, "settle": settle}
    try:
        while not first_clock:
            if node_proc.poll() is not None:
                node_log.seek(0)
                raise RuntimeError(f"the node exited with status {node_proc.returncode}: {node_log.read()[-2000:]}")
            if time.monotonic() - began > STARTUP_TIMEOUT:
                raise RuntimeError(f"no /clock from the node within {STARTUP_TIMEOUT:g} s")
            executor.spin_once(timeout_sec=0.05)
        result["startup_s"] = first_clock[0] - began
        last_command = -1.0
        phases = ((settle, False), (duration, True))
        marks = {}
        for span, on in phases:
            if on:  # the window opens: CPU counters read now and at its end
                marks = {"wall": time.monotonic(), "node": proc_cpu(f"/proc/{node_proc.pid}/stat"),
                         "main": proc_cpu(f"/proc/{node_proc.pid}/task/{node_proc.pid}/stat"),
                         "self": proc_cpu("/proc/self/stat"), "load": load_average()}
            recording["on"] = on
            end = time.monotonic() + span
            while (now := time.monotonic()) < end:
                if now - last_command >= COMMAND_PERIOD:
                    hoist.publish(Float64(data=HOIST_SPEED))
                    last_command = now
                executor.spin_once(timeout_sec=min(0.005, max(0.0, end - now)))
                if node_proc.poll() is not None:
                    raise RuntimeError(f"the node exited during the run with status {node_proc.returncode}")
        recording["on"] = False
        wall = time.monotonic() - marks["wall"]
        result |= {"wall": wall,
                   "node_cpu": proc_cpu(f"/proc/{node_proc.pid}/stat") - marks["node"],
                   "node_main_cpu": proc_cpu(f"/proc/{node_proc.pid}/task/{node_proc.pid}/stat") - marks["main"],
                   "listener_cpu": proc_cpu("/proc/self/stat") - marks["self"],
                   "node_threads": len(os.listdir(f"/proc/{node_proc.pid}/task")),
                   "load": [marks["load"], load_average()],
                   "late_updates": late, "series": series}
    except RuntimeError as err:
        result["error"] = str(err)
    finally:
        if node_proc.poll() is None:
            node_proc.send_signal(signal.SIGTERM)
            try:
                node_proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                node_proc.kill()
                node_proc.wait()
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(result))
    return 0 if "error" not in result else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
