"""CDR encoding: ros2_node.cdr's generated encoders against mcap_ros2's dynamic encoder, and the time of
writing the log of the default ``crane-sim run`` (40 s of paper_section3, K1W1J1).

    PYTHONPATH=. python examples/bench_cdr.py [--before TREE] [--repeat N]

1. per message type, the messages the run log writes (built by the project's builders from a short
   simulated run's rows): the median encode time per message, ours and mcap_ros2's (the bytes are
   checked equal first);
2. the wall time of writing ``results.mcap`` of the default run: the run is simulated as ``crane-sim
   run`` does (``run_in_slices``), and the time spent in ``RunLog.write_rows`` / ``finish`` is summed,
   in a process importing this tree's ``ros2_node`` and, with ``--before TREE`` (e.g. /work/main), in
   one importing TREE's (the code before the change).

A benchmark, not a test: it prints figures and checks only that the bytes agree.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def _messages() -> dict[str, list[dict[str, Any]]]:
    """Messages of every type the run log writes, from the builders, over a short simulated run."""
    import crane_model as cm
    from crane_model.api.slices import run_in_slices
    from crane_model.signals import OUTPUT_NAMES
    from ros2_node.frames import element_ends, element_frames, frame_tree
    from ros2_node.mcap_log import diagnostics, frame_markers, joint_state, tf_message
    from ros2_node.std_messages import JOINT_STATE, WRENCH, base_wrench, joints_only, out_messages, stamp

    sim = cm.build_simulator({"discretization": "K1W1J1"})
    history, _ = run_in_slices(sim, 0.5, 0.05, [], record_state=True, keep_state=True)
    names, frames = list(sim.model.coordinate_names), element_frames(sim.model)
    out: dict[str, list[dict[str, Any]]] = {}
    for row, t in enumerate(history["time"]):
        t = float(t)
        y = history["state"][row]
        values = {n: history[n][row] for n in OUTPUT_NAMES}
        efforts = sim.joint_efforts(y, t)
        geo = sim.geometry(y, t)
        add = out.setdefault
        add("std_msgs/msg/Float64", []).extend({"data": float(values[n])} for n in OUTPUT_NAMES)
        add("rosgraph_msgs/msg/Clock", []).append({"clock": stamp(t)})
        add("geometry_msgs/msg/PointStamped", []).append(
            {"header": {"stamp": stamp(t), "frame_id": "world"},
             "point": {a: float(values[f"load_{a}"]) for a in "xyz"}})
        add(WRENCH, []).append(base_wrench(t, values))
        for _, type_name, message in out_messages(t, values):
            add(type_name, []).append(message)
        add(JOINT_STATE, []).append(joint_state(names, y, efforts, t))
        add(JOINT_STATE, []).append(joints_only(names, y, efforts, sim.drive_loads(y, t), values, t))
        add("tf2_msgs/msg/TFMessage", []).append(tf_message(frame_tree(geo, frames), t))
        add("visualization_msgs/msg/MarkerArray", []).append(
            frame_markers(geo, frames, element_ends(sim.model, geo), t))
        add("diagnostic_msgs/msg/DiagnosticArray", []).append(
            diagnostics(t, sim.model.name, 0, "running", {"sim_time": f"{t:.6f}", "late_updates": "0"}))
    return out


def _per_message(fn, messages: list[dict[str, Any]], repeat: int) -> float:
    """The median over ``repeat`` rounds of the time per message of encoding ``messages``, in s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for message in messages:
            fn(message)
        times.append((time.perf_counter() - start) / len(messages))
    return statistics.median(times)


def bench_types(repeat: int) -> None:
    from ros2_node import cdr
    from ros2_node.mcap_log import message_definition

    print(f"{'type':40s} {'ours us':>9s} {'mcap_ros2 us':>13s} {'speed-up':>9s}")
    for type_name, messages in sorted(_messages().items()):
        definition = message_definition(type_name)
        ours, theirs = cdr.encoder(type_name, definition), cdr.reference(type_name, definition)
        if any(ours(m) != theirs(m) for m in messages):
            raise SystemExit(f"{type_name}: the bytes differ from mcap_ros2's")
        t_ours = _per_message(ours, messages, repeat)
        t_theirs = _per_message(theirs, messages, max(1, repeat // 3))
        print(f"{type_name:40s} {t_ours * 1e6:9.2f} {t_theirs * 1e6:13.2f} {t_theirs / t_ours:8.1f}x")


def log_time() -> float:
    """Seconds spent writing results.mcap of the default run (simulated as crane-sim run does)."""
    from crane_model.api.build import build_simulator
    from crane_model.api.slices import run_in_slices
    from crane_model.apps.cli import SCENARIOS, _run_record
    from ros2_node.mcap_log import RunLog

    scenario = SCENARIOS["paper_section3"]
    sim = build_simulator({**scenario.params, "discretization": "K1W1J1", "pedestal_model": "rfem"})
    args = argparse.Namespace(scenario="paper_section3", output_step=0.01)
    record = _run_record(sim, args, {}, scenario.t_end)
    with tempfile.TemporaryDirectory() as tmp:
        log = RunLog(Path(tmp) / "results.mcap", record, sim)
        spent = [0.0]

        def write(rows, first):
            start = time.perf_counter()
            log.write_rows(rows, first)
            spent[0] += time.perf_counter() - start

        run_in_slices(sim, scenario.t_end, 0.01, list(scenario.schedule), on_slice=write,
                      record_state=True, keep_state=True)
        start = time.perf_counter()
        log.finish(True)
        spent[0] += time.perf_counter() - start
        print(f"{log.log.count} messages", file=sys.stderr)
    return spent[0]


def _log_time_in(tree: str) -> float:
    env = {**os.environ, "PYTHONPATH": tree}
    done = subprocess.run([sys.executable, __file__, "--log-only"], env=env, capture_output=True, text=True,
                          check=True)
    return float(done.stdout.split()[-1])


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="a tree with the code before (its ros2_node), e.g. /work/main")
    parser.add_argument("--repeat", type=int, default=15, help="timed rounds per type (default 15)")
    parser.add_argument("--log-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.log_only:  # the child process of _log_time_in: the figure on stdout
        print(f"{log_time():.3f}")
        return 0
    bench_types(args.repeat)
    here = str(Path(__file__).resolve().parents[1])
    print(f"writing results.mcap of the default run (40 s): {_log_time_in(here):.2f} s ({here})")
    if args.before:
        print(f"writing results.mcap of the default run (40 s): {_log_time_in(args.before):.2f} s "
              f"({args.before}, before)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
