"""``crane-sim bench --node``: what the node ``crane_sim`` costs at real time.

Per case, one process (:mod:`ros2_node.bench_listener`) starts the node as its child, at real time
with 1 ms physics (``step_size``) and 100 Hz outputs (``update_period`` 0.01 s), drives the
section-3 lift (``hoist_speed_cmd`` 0.7 m/s every 0.1 s) and records every ``/clock`` and
``/crane_sim/joint_states`` message for ``duration`` s of wall time after the start-up and a settling
time.  Both run in a private network namespace with loopback only (``unshare -n``, where this machine
allows it), ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a fixed ``ROS_DOMAIN_ID``.

From the records (:func:`summarize`):

- **CPU**: the node process's ``utime + stime`` (every thread) over the window's wall time, as a
  share of one core;
- **jitter** of each topic: ``|interval - nominal|`` of consecutive messages, its median, 99th
  percentile and maximum, for three intervals: the source times (the node's DDS write times: the
  node's own timing), the receive times in the listener (what a subscriber sees: transport and its
  executor added) and the stamps (simulation time: each update advances by ``real_time_factor x
  update_period`` exactly, so the stamp intervals show lost messages, not timing);
- **missed periods**: updates the node's timer did not run (rcl skips a period it has overrun):
  the window's wall span over the period less the stamp span over the simulated step;
- **lost messages**: stamp gaps of more than one step (sent but not received);
- the achieved real-time factor (stamp span over source-time span);
- the CPU time per update (the node's CPU seconds over the updates the stamps count).

The target: under 25 % of one core at K1W1J1 (issue 16); K3W3J3 has none.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import crane_model as cm
from crane_model.errors import InputError

from .bench_listener import PHYSICS_STEP, STARTUP_TIMEOUT, UPDATE_PERIOD

__all__ = ["CPU_TARGETS", "DEFAULT_CASES", "DOMAIN_ID", "format_rows", "private_network", "run_node_bench", "summarize"]

DEFAULT_CASES: tuple[str, ...] = ("K1W1J1", "K3W3J3")
CPU_TARGETS: dict[str, float] = {"K1W1J1": 0.25}  # share of one core the node may use at real time
DOMAIN_ID = "88"  # the benchmark's own ROS domain: no test uses it
SETTLE = 2.0  # s after the first /clock left out of the window (timer and DDS settling, first commands)
SERIES = ("clock", "joint_states")
TOPICS = {"clock": "/clock", "joint_states": "/crane_sim/joint_states"}
INTERVALS = ("source", "receive", "stamp")  # the record's columns 1, 3 and 0 (bench_listener.record)


def private_network() -> list[str]:
    """``["unshare", "-n"]`` where a private network namespace (loopback only) can be made, else ``[]``."""
    if shutil.which("unshare") and shutil.which("ip"):
        probe = subprocess.run(["unshare", "-n", "true"], capture_output=True, timeout=10)
        if probe.returncode == 0:
            return ["unshare", "-n"]
    return []


def jitter(intervals: np.ndarray, nominal: float) -> dict[str, float]:
    """Median, 99th percentile and maximum of ``|interval - nominal|`` in s (NaN for no interval)."""
    dev = np.abs(np.asarray(intervals, dtype=float) - nominal)
    if dev.size == 0:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {"p50": float(np.percentile(dev, 50)), "p99": float(np.percentile(dev, 99)), "max": float(dev.max())}


def summarize(raw: dict[str, Any], period: float = UPDATE_PERIOD, rtf: float = 1.0) -> dict[str, Any]:
    """One benchmark row from the listener's record ``raw`` (see :mod:`ros2_node.bench_listener`)."""
    step = rtf * period  # simulated time per update
    row: dict[str, Any] = {"case": raw["case"], "wall": raw["wall"], "cpu": raw["node_cpu"] / raw["wall"],
                           "cpu_main": raw["node_main_cpu"] / raw["wall"],
                           "cpu_listener": raw["listener_cpu"] / raw["wall"], "threads": raw["node_threads"],
                           "startup": raw["startup_s"], "load": raw.get("load", [float("nan")] * 2),
                           "late_updates": int(raw["late_updates"].get("late_updates", -1))}
    for name in SERIES:
        rec = np.asarray(raw["series"][name], dtype=float).reshape(-1, 4)
        stamp, source, receive = rec[:, 0], rec[:, 1], rec[:, 3]
        steps = np.rint(np.diff(stamp) / step)
        out = {"messages": len(rec),
               "source": jitter(np.diff(source), period), "receive": jitter(np.diff(receive), period),
               "stamp": jitter(np.diff(stamp), step),
               "lost": int(np.sum(np.maximum(steps - 1, 0))),
               "missed": max(0, int(round((source[-1] - source[0]) / period - (stamp[-1] - stamp[0]) / step)))
               if len(rec) > 1 else 0,
               "rtf": float((stamp[-1] - stamp[0]) / (source[-1] - source[0])) if len(rec) > 1 else float("nan")}
        row[name] = out
    # CPU per update: the share of a core less the periods the timer skipped (on a busy machine the node
    # runs fewer updates, which lowers its share; this does not)
    js = np.asarray(raw["series"]["joint_states"], dtype=float).reshape(-1, 4)[:, 0]
    updates = round((js[-1] - js[0]) / step) if len(js) > 1 else 0
    row["cpu_per_update"] = raw["node_cpu"] / updates if updates else float("nan")
    target = CPU_TARGETS.get(row["case"])
    row["target"] = target
    row["status"] = "-" if target is None else ("PASS" if row["cpu"] < target else "FAIL")
    return row


def run_node_bench(cases: Sequence[str] = DEFAULT_CASES, duration: float = 20.0, *,
                   log: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Run the node at real time for ``duration`` s of wall time per case; one row per case
    (:func:`summarize`).  Raises RuntimeError when the node does not start or a run fails."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 1.0 <= duration <= 3600.0:
        raise InputError(f"`duration`: out of range, got {duration!r}; expected a number from 1 to 3600 s")
    for case in cases:
        cm.parse_discretization(case)  # every bad name refused before anything runs
    root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=DOMAIN_ID,
               PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])))
    prefix = private_network()
    # the start-up, the settling, the window, and the node's orderly stop (its log closed) with room to spare
    timeout = STARTUP_TIMEOUT + SETTLE + duration + 60.0
    rows = []
    for case in cases:
        if log is not None:
            log(f"--node: {case}: the node at real time for {duration:g} s "
                f"({'private network namespace' if prefix else 'no network namespace here: loopback discovery only'})")
        cmd = [*prefix, sys.executable, "-m", "ros2_node.bench_listener", case, repr(float(duration)), repr(SETTLE)]
        try:
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout,
                                  start_new_session=True)
        except subprocess.TimeoutExpired as err:
            raise RuntimeError(f"{case}: the node benchmark did not finish in {timeout:g} s") from err
        lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
        if not lines:
            raise RuntimeError(f"{case}: no result from the listener (exit {proc.returncode}): {proc.stderr[-2000:]}")
        raw = json.loads(lines[-1])
        if "error" in raw:
            raise RuntimeError(f"{case}: {raw['error']}")
        rows.append(summarize(raw))
    return rows


def format_rows(rows: Sequence[dict[str, Any]]) -> str:
    """The node benchmark as text: per case one summary line, then one jitter line per topic and interval."""
    out = [f"node crane_sim at real time: {PHYSICS_STEP * 1e3:g} ms RK4 step, outputs every "
           f"{UPDATE_PERIOD * 1e3:g} ms; CPU = utime + stime of the node process over wall time (1.00 = one core); "
           f"jitter = |interval - {UPDATE_PERIOD * 1e3:g} ms|; load: the machine's 1-minute load average at the "
           f"window's start and end ({os.cpu_count()} cores)"]
    head = (f"{'case':8} {'window [s]':>10} {'CPU [core]':>10} {'main thread':>11} {'per update [ms]':>15} "
            f"{'missed':>6} {'lost':>5} "
            f"{'late (node)':>11} {'RTF':>6} {'load':>9} {'target':>7} {'result':>6}")
    out += [head, "-" * len(head)]
    for r in rows:
        c = r["joint_states"]
        missed = max(r["clock"]["missed"], c["missed"])
        lost = r["clock"]["lost"] + c["lost"]
        target = "-" if r["target"] is None else f"< {r['target']:.2f}"
        out.append(f"{r['case']:8} {r['wall']:10.1f} {r['cpu']:10.3f} {r['cpu_main']:11.3f} "
                   f"{1e3 * r['cpu_per_update']:15.2f} {missed:6d} {lost:5d} "
                   f"{r['late_updates']:11d} {c['rtf']:6.3f} {r['load'][0]:4.1f}-{r['load'][1]:<4.1f} {target:>7} "
                   f"{r['status']:>6}")
    head = f"{'case':8} {'topic':24} {'interval':8} {'messages':>8} {'p50 [ms]':>9} {'p99 [ms]':>9} {'max [ms]':>9}"
    out += ["", head, "-" * len(head)]
    for r in rows:
        for name in SERIES:
            for kind in INTERVALS:
                j = r[name][kind]
                out.append(f"{r['case']:8} {TOPICS[name]:24} {kind:8} {r[name]['messages']:8d} "
                           f"{1e3 * j['p50']:9.3f} {1e3 * j['p99']:9.3f} {1e3 * j['max']:9.3f}")
    return "\n".join(out) + "\n"
