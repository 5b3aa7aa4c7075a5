"""Fuzz of the node's parameter service with extreme steps (issue 23, the fuzz suite's node surface;
defect 2 was ``internal_step = 1e-9`` accepted, then a node that answered nothing after ``~/reset``).

A seeded generator makes ``examples(40, long=10_000)`` requests into the node's ``set_parameters`` and
``set_parameters_atomically``, interleaved with ``~/reset``: every parameter of the node
(ros2_node/node_parameters.py, the table ``crane-sim node --help`` prints) and unknown names, values of
every ROS parameter type and wrong types for each, extreme numbers, and step combinations that would make
one update need more than MAX_TICK_STEPS RK4 steps or an internal step under 1e-6 s.  The node runs as
its own process in the project's ROS sandbox (tests/ros_sandbox.py); tests/ros2_node/param_fuzz_client.py
sends the requests and records the answers.  Checked for every request: an answer within ANSWER_BOUND s;
a refusal with a reason naming the parameter; an accepted value of the descriptor's type, within its
range and read back as set; a refused one changing nothing; /clock advancing after every ``~/reset``; and
at the end the node ending within 2 s of SIGTERM with status 0 and an MCAP log the indexed reader opens.
"""

from __future__ import annotations

import json
import math
import os
import random
import sys
import time
from pathlib import Path

import pytest
from fuzz_budget import examples, report
from mcap.reader import make_reader
from rcl_interfaces.msg import ParameterType as T
from ros_sandbox import ros_env, run_sandboxed

from crane_model.signals import PARAMETERS
from ros2_node.node import MAX_TICK_STEPS
from ros2_node.node_parameters import NODE_PARAMETERS

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DOMAIN_ID = "63"
ENV = ros_env(DOMAIN_ID, PYTHONPATH=str(ROOT))
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
SIGNALS = {sig.name: sig for sig in (*PARAMETERS, *NODE_PARAMETERS)}
ANSWER_BOUND = 15.0  # s: the slowest answer allowed (a core change builds the simulator it gives: ~0.1-2 s)
SEED = int(os.environ.get("CRANE_FUZZ_SEED", "23"))
MIN_INTERNAL_STEP = 1e-6

# --- the generator
EXTREME = [0.0, -0.0, -1.0, 1e-300, -1e-300, 1e-9, 1e-6, 5e-7, 1e-3, 1e308, -1e308, 1.7976931348623157e308,
           5e-324, "nan", "inf", "-inf", 0.1, 1.0, 1000.0, 1e6, 65535.0, 0.5, 2.0]
HUGE_INTS = [0, 1, -1, 2**31, -2**31, 2**53 + 1, 2**63 - 1, -2**63, 10**18, 1000, 65536, 20000]
STEPS = [0.0, 1e-300, 1e-9, 5e-7, 9.99e-7, 1e-6, 1e-5, 1e-4, 1e-3, 0.01, 0.1, 0.2]
FACTORS = [0.0, 0.02, 0.5, 1.0, 10.0, 100.0, 1000.0, 1000.0001]
PERIODS = [0.001, 0.0009, 0.01, 0.1, 1.0, 1.5]
STRINGS = {
    "discretization": ["K0W0J0", "K1W1J1", "K2W1J1", "K1W2J2", "K3W3J3", "K10W10J10", "K41W0J0", "K9999999W1J1",
                       "K\uff11W1J1", "", "garbage", "K1W1J1 ", "k1w1j1", "K-1W1J1"],
    "pedestal_model": ["rfem", "equivalent", "RFEM", "", "none"],
    "spec_file": ["", "/nonexistent/spec.toml", "/dev/zero", "/proc/self/status", "/"],  # (a NUL ends a ROS string)
    "load_start": ["deck", "hanging", "air", ""],
    "base_motion": ["none", "paper_eq33", "paper_eq38", "harmonic", "input", "earthquake"],
    "hoist_drive": ["kinematic", "torque", "hydraulic"],
    "mcap_path": ["", "/tmp/other.mcap"],
    "velocity_controller_joints": ["slew,luffing,hoist", "hoist", "slew,slew", ""],
}
UNKNOWN = ["unknown", "load_masss", "", "x" * 300, "crane_sim.load_mass", "internal_step ", "Internal_Step",
           "qos_overrides./clock.publisher.depth", "step_size/", "use_sim_time2"]
RCLPY_OWN = ["use_sim_time"]  # declared by rclpy, also the node's to answer for


def _any_value(rnd: random.Random, name: str) -> tuple[int, object]:
    """One [type, value] for ``name``: mostly of its own type (in range, at the edges, extreme), else any
    other ROS type, NOT_SET, or a type number no ROS type has."""
    sig = SIGNALS.get(name)
    kind = sig.kind if sig is not None else rnd.choice(["real", "bool", "string"])
    r = rnd.random()
    if r < 0.55:  # its own type
        if kind == "real":
            if rnd.random() < 0.3:
                return T.PARAMETER_INTEGER, max(-2**63, min(2**63 - 1, rnd.choice(HUGE_INTS) * rnd.choice([1, -1])))
            if name in ("internal_step", "step_size") and rnd.random() < 0.6:
                return T.PARAMETER_DOUBLE, rnd.choice(STEPS)
            if name == "real_time_factor" and rnd.random() < 0.6:
                return T.PARAMETER_DOUBLE, rnd.choice(FACTORS)
            if name == "update_period" and rnd.random() < 0.6:
                return T.PARAMETER_DOUBLE, rnd.choice(PERIODS)
            if rnd.random() < 0.5:
                return T.PARAMETER_DOUBLE, rnd.choice(EXTREME)
            lo, hi = (max(sig.minimum, -1e6), min(sig.maximum, 1e6)) if sig is not None else (-1e6, 1e6)
            return T.PARAMETER_DOUBLE, rnd.choice([lo, hi, rnd.uniform(lo, hi), math.nextafter(hi, math.inf),
                                                   math.nextafter(lo, -math.inf)])
        if kind == "bool":
            return T.PARAMETER_BOOL, rnd.random() < 0.5
        return T.PARAMETER_STRING, rnd.choice(STRINGS.get(name, ["", "x", "0.5", "true"]))
    if r < 0.93:  # a wrong type (or, for a string, a number's text)
        type_ = rnd.choice([T.PARAMETER_BOOL, T.PARAMETER_INTEGER, T.PARAMETER_DOUBLE, T.PARAMETER_STRING,
                            T.PARAMETER_BYTE_ARRAY, T.PARAMETER_BOOL_ARRAY, T.PARAMETER_INTEGER_ARRAY,
                            T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_STRING_ARRAY])
        n = rnd.choice([0, 1, 3])
        return type_, {
            T.PARAMETER_BOOL: lambda: rnd.random() < 0.5,
            T.PARAMETER_INTEGER: lambda: rnd.choice(HUGE_INTS),
            T.PARAMETER_DOUBLE: lambda: rnd.choice(EXTREME),
            T.PARAMETER_STRING: lambda: rnd.choice(["0.001", "1e-9", "nan", "true", "", "K1W1J1", "0x10"]),
            T.PARAMETER_BYTE_ARRAY: lambda: [rnd.randrange(256) for _ in range(n)],
            T.PARAMETER_BOOL_ARRAY: lambda: [rnd.random() < 0.5 for _ in range(n)],
            T.PARAMETER_INTEGER_ARRAY: lambda: [rnd.choice(HUGE_INTS) for _ in range(n)],
            T.PARAMETER_DOUBLE_ARRAY: lambda: [rnd.choice(EXTREME) for _ in range(n)],
            T.PARAMETER_STRING_ARRAY: lambda: [rnd.choice(["a", "", "0.1"]) for _ in range(n)],
        }[type_]()
    if r < 0.97:
        return T.PARAMETER_NOT_SET, None
    return rnd.choice([10, 11, 42, 200, 255]), None  # no ROS parameter type has these numbers


def _step_combination(rnd: random.Random) -> list[list]:
    """internal_step (or step_size), real_time_factor and update_period together: many need more than
    MAX_TICK_STEPS RK4 steps in one update, or a step under 1e-6 s."""
    chosen = [[rnd.choice(["internal_step", "internal_step", "step_size"]), T.PARAMETER_DOUBLE, rnd.choice(STEPS)],
              ["real_time_factor", T.PARAMETER_DOUBLE, rnd.choice(FACTORS)],
              ["update_period", T.PARAMETER_DOUBLE, rnd.choice(PERIODS)]]
    return rnd.sample(chosen, rnd.choice([2, 3]))


def generate(n: int, seed: int) -> list[dict]:
    """n requests (sets and resets), the same for the same seed."""
    rnd = random.Random(seed)
    declared = list(SIGNALS)
    out = []
    for _ in range(n):
        if rnd.random() < 0.1:
            out.append({"op": "reset"})
            continue
        if rnd.random() < 0.25:
            params = _step_combination(rnd)
        else:
            params = []
            for _ in range(rnd.choice([1, 1, 1, 2, 3, 4])):
                r = rnd.random()
                name = rnd.choice(declared) if r < 0.85 else rnd.choice(UNKNOWN if r < 0.96 else RCLPY_OWN)
                params.append([name, *_any_value(rnd, name)])
        out.append({"op": "set", "atomic": len(params) > 1 and rnd.random() < 0.6 or rnd.random() < 0.1,
                    "params": params})
    return out


# --- running it
def _node_and_client(tmp_path: Path, requests: list[dict], timeout: float) -> dict:
    """The node (its own process, in the sandbox), the fuzz client, then SIGTERM: the client's results,
    the node's exit status, the wall time from SIGTERM to its end, and the node's log."""
    (tmp_path / "requests.json").write_text(json.dumps(requests))
    mcap, results, log = tmp_path / "node.mcap", tmp_path / "results.json", tmp_path / "node.log"
    node = f"{CRANE_SIM} node --ros-args -p load_start:=hanging -p mcap_path:={mcap}"
    stamp = f"{sys.executable} -c 'import time; print(time.monotonic())'"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {log} 2>&1 & NODE=$!; "
        f"timeout {timeout - 30:.0f} {sys.executable} {HERE / 'param_fuzz_client.py'} "
        f"{tmp_path / 'requests.json'} {results}; echo client_exit=$?; "
        "kill -0 $NODE 2>/dev/null && echo node_alive=1; "
        f"T0=$({stamp}); kill -TERM $NODE; wait $NODE; STATUS=$?; T1=$({stamp}); "
        "echo node_exit=$STATUS; echo stop=$T0,$T1"
    )
    out = run_sandboxed(script, ENV, timeout, "the parameter fuzz")
    t0, t1 = (float(x) for x in out.split("stop=")[1].split()[0].split(","))
    return {"results": json.loads(results.read_text()) if results.exists() else None, "out": out,
            "alive": "node_alive=1" in out, "exit": out.split("node_exit=")[1].split()[0],
            "stop": t1 - t0 - 0.05, "log": log.read_text() if log.exists() else "", "mcap": mcap}


def _stored(name: str, type_: int, value) -> list:
    """An integer sent to a real parameter is stored as a double (``ros2 param set ... 8000``)."""
    sig = SIGNALS.get(name)
    if sig is not None and sig.kind == "real" and type_ == T.PARAMETER_INTEGER:
        return [T.PARAMETER_DOUBLE, float(value)]
    return [type_, value]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_results(requests: list[dict], results: dict) -> dict:
    """Every answer against what the node must do; the counts.  AssertionError names the request."""
    assert results["error"] is None, f"the client stopped: {results['error']} after {len(results['requests'])} " \
                                     f"of {len(requests)} requests"
    assert len(results["requests"]) == len(requests)
    descriptors, before = results["descriptors"], results["start"]
    counts = {"requests": len(requests), "accepted": 0, "refused": 0, "resets": 0, "sets": 0, "max_answer_s": 0.0}
    for i, (req, got) in enumerate(zip(requests, results["requests"], strict=True)):
        where = f"request {i} {json.dumps(req)[:400]}: {json.dumps(got)[:600]}"
        counts["max_answer_s"] = max(counts["max_answer_s"], got["wall"])
        assert got["wall"] < ANSWER_BOUND, f"answered after {got['wall']:.1f} s, {where}"
        if req["op"] == "reset":
            counts["resets"] += 1
            assert got["publishing"], f"~/load_position's time stood still after ~/reset, {where}"
            assert got["clock"] or not got["publish_clock"], f"/clock stood still after ~/reset, {where}"
            assert got["success"] or got["message"].startswith("reset failed, state kept: "), where
            continue
        after = got["after"]
        expected = dict(before)
        params = req["params"]
        if req["atomic"]:
            (ok, reason), = got["results"]
            groups = [(params, ok, reason)]
        else:
            assert len(got["results"]) == len(params), where
            groups = [([p], ok, reason) for p, (ok, reason) in zip(params, got["results"], strict=True)]
        for group, ok, reason in groups:
            counts["sets"] += 1
            if not ok:
                counts["refused"] += 1
                names = [name for name, _, _ in group]
                assert reason.strip(), f"refused without a reason, {where}"
                assert any(f"`{name}`" in reason or (name and name in reason) for name in names), \
                    f"the reason names no parameter of the request, {where}"
                continue
            counts["accepted"] += 1
            for name, type_, value in group:
                assert name in descriptors, f"an unknown parameter {name!r} accepted, {where}"
                expected[name] = _stored(name, type_, value)
        for name, (type_, value) in after.items():  # accepted values: of their type, in range, as sent
            if expected[name] == before[name]:
                continue
            d = descriptors[name]
            if not d["dynamic_typing"]:
                assert type_ == d["type"], f"`{name}` accepted as type {type_}, declared {d['type']}, {where}"
            if type_ == T.PARAMETER_DOUBLE:
                assert _is_number(value) and math.isfinite(value), f"`{name}` accepted {value!r}, {where}"
                for lo, hi in d["range"]:
                    assert lo <= value <= hi, f"`{name}` accepted {value!r} outside {lo:g} .. {hi:g}, {where}"
                if name in ("internal_step", "step_size"):
                    assert value == 0.0 or value >= MIN_INTERNAL_STEP, f"`{name}` accepted {value!r}, {where}"
                if name == "real_time_factor":  # a positive factor under 0.001 froze the node's time
                    assert value == 0.0 or value >= 1e-3, f"`{name}` accepted {value!r}, {where}"
        assert after == expected, "read back: " + ", ".join(
            f"{n}: {before[n]} -> {after[n]}, expected {expected[n]}" for n in after if after[n] != expected[n]) \
            + f"; {where}"
        ticks = after["real_time_factor"][1] * after["update_period"][1]
        step = after["internal_step"][1]
        if step > 0 and after["step_size"][1] == SIGNALS["step_size"].default:
            assert ticks / step <= MAX_TICK_STEPS * (1 + 1e-9), f"a tick of {ticks / step:g} RK4 steps, {where}"
        before = after
    counts["max_answer_s"] = round(counts["max_answer_s"], 3)
    return counts


def test_node_parameter_service_fuzz(tmp_path):
    n = examples(40, long=10_000)
    requests = generate(n, SEED)
    print(f"parameter fuzz: {n} requests, seed {SEED} (CRANE_FUZZ_SEED)", file=sys.__stderr__)
    start = time.monotonic()
    run = _node_and_client(tmp_path, requests, timeout=300.0 + 0.5 * n)
    wall = time.monotonic() - start
    assert run["results"] is not None, run["out"][-3000:] + run["log"][-3000:]
    counts = check_results(requests, run["results"])
    assert run["alive"], f"the node ended before SIGTERM: {run['log'][-3000:]}"
    assert "Traceback" not in run["log"], run["log"][-5000:]
    assert run["exit"] == "0" and run["stop"] < 2.0, f"exit {run['exit']}, {run['stop']:.2f} s: {run['log'][-3000:]}"
    with open(run["mcap"], "rb") as f:
        assert make_reader(f).get_summary() is not None
    report("node parameter service", requests=counts["requests"], accepted=counts["accepted"],
           refused=counts["refused"], resets=counts["resets"], max_answer_s=counts["max_answer_s"],
           seed=SEED, wall_s=round(wall, 1), stop_s=round(run["stop"], 2), crashes=0)


def test_issue23_a_bad_type_number_is_refused_by_name_and_the_node_lives_on(tmp_path):
    """Found by this fuzz (issue 23: never swallow bad data, never die of it): a ParameterValue whose type
    number no ROS type has (255) raised ValueError inside rclpy's set_parameters service and ended the node
    with a traceback; rclpy's refusals of a wrong type or NOT_SET named no parameter."""
    requests = [{"op": "set", "atomic": True, "params": [["use_sim_time", 255, None]]},
                {"op": "set", "atomic": False, "params": [["load_mass", 200, None], ["load_mass", T.PARAMETER_DOUBLE,
                                                                                     20000.0]]},
                {"op": "set", "atomic": False, "params": [["load_mass", T.PARAMETER_STRING, "8000"]]},
                {"op": "set", "atomic": True, "params": [["rope_slack", T.PARAMETER_DOUBLE, 1.0],
                                                         ["internal_step", T.PARAMETER_NOT_SET, None]]},
                {"op": "reset"}]
    run = _node_and_client(tmp_path, requests, timeout=300.0)
    assert run["results"] is not None and run["results"]["error"] is None, run["out"][-2000:] + run["log"][-3000:]
    got = [r.get("results") for r in run["results"]["requests"]]
    assert got[0] == [[False, got[0][0][1]]] and got[0][0][1].startswith("`use_sim_time`: not a parameter value, "
                                                                         "got type number 255; expected one of 0")
    assert got[1][0][1].startswith("`load_mass`: not a parameter value, got type number 200")
    assert got[1][1] == [True, ""]
    assert got[2] == [[False, "`load_mass`: Wrong parameter type, expected 'Type.DOUBLE' got 'Type.STRING', got STRING "
                              "'8000'; expected a number from 1 to 1e+06 kg; an integer is taken as a float"]]
    assert got[3][0][0] is False and got[3][0][1].startswith("`internal_step`: Static parameter cannot be undeclared")
    check_results(requests, run["results"])  # and the refused ones changed nothing
    assert run["alive"] and "Traceback" not in run["log"], run["log"][-3000:]
    assert run["exit"] == "0" and run["stop"] < 2.0


def test_defect2_a_tick_of_costly_steps_ends_within_2s_of_sigterm(tmp_path):
    """Issue 23, defect 2 (the node stoppable whatever its parameters), found by this fuzz: MAX_TICK_STEPS
    counts RK4 steps, but a step's cost grows with the discretization (~0.4 ms at K10W10J10, ~15 ms at
    K40W40J40), so 20,000 accepted steps of 1 us made one update of ~8 s at K10W10J10 and ~36 s at K20W20J20
    in one compiled call, and SIGTERM waited for it (11.8 s here before the fix).  An update now runs in
    slices and stops after TICK_WALL s of wall time."""
    mcap, log = tmp_path / "node.mcap", tmp_path / "node.log"
    node = (f"{CRANE_SIM} node --ros-args -p load_start:=hanging -p discretization:=K20W20J20 -p internal_step:=1e-6 "
            f"-p real_time_factor:=0.02 -p update_period:=1.0 -p mcap_path:={mcap}")
    stamp = f"{sys.executable} -c 'import time; print(time.monotonic())'"
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {log} 2>&1 & NODE=$!; "
        f"for i in $(seq 600); do grep -q 'stepping every' {log} 2>/dev/null && break; sleep 0.2; done; sleep 4; "
        f"T0=$({stamp}); kill -TERM $NODE; wait $NODE; STATUS=$?; T1=$({stamp}); "
        "echo node_exit=$STATUS; echo stop=$T0,$T1"
    )
    out = run_sandboxed(script, ENV, 300.0, "the heavy-tick node")
    text = log.read_text() if log.exists() else ""
    t0, t1 = (float(x) for x in out.split("stop=")[1].split()[0].split(","))
    stop = t1 - t0 - 0.05
    print(f"K20W20J20 at 20,000 steps an update: ended {stop:.2f} s after SIGTERM", file=sys.__stderr__)
    assert "stepping every 1 s" in text, text[-3000:]
    assert out.split("node_exit=")[1].split()[0] == "0" and stop < 2.0, f"{stop:.2f} s: {text[-3000:]}"
    with open(mcap, "rb") as f:
        assert make_reader(f).get_summary() is not None


def test_long_fuzz_a_real_time_factor_too_small_to_advance_is_refused():
    """The long campaign (seed 23, request 2149) set real_time_factor = 5e-324: accepted, and after the next
    ~/reset the node's time stood still (t + 5e-324 x 0.01 s is t). A positive factor under 0.001 is now
    refused by name; 0 (as fast as the core goes) and 0.001 .. 1000 are taken."""
    import crane_model as cm
    from ros2_node.node import MIN_REAL_TIME_FACTOR, check_node_parameter

    for value in (5e-324, 1e-9, math.nextafter(MIN_REAL_TIME_FACTOR, 0.0)):
        with pytest.raises(cm.InputError, match=r"`real_time_factor`: too slow to advance, got .*expected 0 \(as fast"):
            check_node_parameter("real_time_factor", value)
    for value in (0.0, MIN_REAL_TIME_FACTOR, 1.0, 1000.0):
        assert check_node_parameter("real_time_factor", value) == value
