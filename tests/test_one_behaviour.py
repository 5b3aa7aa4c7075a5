"""Issue 12, one behaviour everywhere: the same parameters and commands give the same outputs, bit
for bit, through the Python API, ``crane-sim run``, the FMU in FMPy and the ROS node.

The run is the ``paper_section3`` scenario (hoist_speed_cmd 0.7 from t = 0, the base heaving by
eq. (33)) with the rope slack cut to 0.05 m, so that within the few seconds simulated the rope goes
taut, the load lifts off (0.84 s), lands again on the deck and lifts off for good (3.07 s): the
contact and the slack rope are in the comparison, not only a free swing.

* API: ``build_simulator(PARAMS)`` and ``Simulator.advance`` to every t_k = k dt, the scenario's
  commands given at the rows where they change (the rule of ``Simulator.run``).
* CLI: ``crane-sim run`` with ``--set`` for the override; its rows are read back from
  ``results.mcap`` (float64 CDR, exact).  ``results.csv`` is written with ``%.10g``, ten
  significant digits, so it is no exact record: its cells are checked to be exactly the API's
  values printed that way.
* FMU: ``crane-sim build-fmu``, then FMPy's FMU2Slave in a process of its own
  (tests/one_behaviour_fmu.py) with ``doStep(t_k, t_{k+1} - t_k)``; t_k + (t_{k+1} - t_k) == t_{k+1}
  exactly on this grid (Sterbenz), which the test asserts, so the FMU's core advances over exactly
  the API's intervals.
* Node: ``crane-sim node`` with the same parameters as ``-p``, a client publishing the command
  (tests/one_behaviour_node_client.py), stopped by SIGINT; the API is then driven through the
  node's own steps, as read from its MCAP log, applying the logged command schedule where the
  node applied it, and must give the node's logged outputs.

Every output of the signal table (``OUTPUT_NAMES``) is compared with ``np.array_equal`` on float64
(and on the sign bits, so -0.0 != 0.0): a difference fails with the first output, time and values
that differ.  The ROS processes run with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, a fixed
ROS_DOMAIN_ID and, where it works, in a private network namespace (``unshare -n``), as in
tests/ros2_node/test_node.py; every subprocess is bounded in time and its process group killed on
failure.
"""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_sandbox import namespace_prefix, ros_env

from crane_model import SCENARIOS, build_simulator
from crane_model.signals import OUTPUT_NAMES

HERE = Path(__file__).resolve().parent
PYTHON = sys.executable
CRANE_SIM = str(Path(sys.executable).with_name("crane-sim"))
DOMAIN_ID = "73"  # not test_node.py's 57: the two may run at the same time on this machine
ENV = ros_env(DOMAIN_ID)

SCENARIO_NAME = "paper_section3"
SCENARIO = SCENARIOS[SCENARIO_NAME]
DISCRETIZATION = "K1W1J1"
OVERRIDES = {"rope_slack": 0.05}  # lift-off at 0.84 s (the scenario's 0.75 m: at 3.53 s)
PARAMS = {**SCENARIO.params, **OVERRIDES, "discretization": DISCRETIZATION}
SCHEDULE = list(SCENARIO.schedule)  # [(0.0, {"hoist_speed_cmd": 0.7})]
DT = 0.01
ROWS = 400  # rows after the first: 4 s
T_END = ROWS * DT
GRID = [k * DT for k in range(ROWS + 1)]  # t_k = k dt, as Simulator.run and crane-sim run make them
# the node runs in real time until the load has lifted off (1 to 4 s after the command reached it, by
# the base's heave phase then; the command takes a DDS discovery, up to ~3 s) and NODE_SECONDS more,
# NODE_MAX_SECONDS of simulated time at most
NODE_UNTIL = "load_on_deck=0"
NODE_SECONDS = 1.0
NODE_MAX_SECONDS = 15.0
CSV_FORMAT = "%.10g"  # crane_model.apps.report.write_csv's np.savetxt format
PREFIX = "/crane_sim/"


# --------------------------------------------------------------------------- helpers


def _run(command: list[str], timeout: float, **kwargs) -> subprocess.CompletedProcess:
    """Run ``command`` in its own process group, bounded in time; the group is killed on timeout."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, **kwargs)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"{' '.join(command)[:200]} did not finish in {timeout} s:\n{out[-3000:]}")
    return subprocess.CompletedProcess(command, proc.returncode, out, "")


def _row(out: dict) -> list[float]:
    return [float(out[name]) for name in OUTPUT_NAMES]


def _change_rows(times: list[float], schedule: list[tuple[float, dict]]) -> dict[int, dict[str, float]]:
    """Each change on the row it applies from: the first row at or after its time (within 1e-12 s),
    Simulator.run's rule; several changes on one row are merged in order."""
    rows: dict[int, dict[str, float]] = {}
    for when, values in sorted(schedule, key=lambda c: c[0]):
        row = next(k for k, t in enumerate(times) if t + 1e-12 >= when)
        rows.setdefault(row, {}).update(values)
    return rows


def api_rows(times: list[float], changes: dict[int, dict[str, float]]) -> np.ndarray:
    """The API's outputs at ``times`` (rows x OUTPUT_NAMES): a simulator built from PARAMS at
    times[0], advanced to each time in turn with the changes of row k given on the advance from
    times[k]."""
    sim = build_simulator(PARAMS, start_time=times[0])
    rows = [_row(sim.outputs())]
    for k in range(len(times) - 1):
        assert sim.t == times[k], f"the simulator is at t = {sim.t!r}, not at {times[k]!r}"
        rows.append(_row(sim.advance(times[k + 1], **changes.get(k, {}))))
    return np.array(rows, dtype=np.float64)


def assert_bit_identical(what: str, times: list[float], expected: np.ndarray, got: np.ndarray) -> None:
    """Every output at every time equal as float64 (sign bits too); else the first difference in
    time, the first output in the signal table's order there, and how much else differs."""
    assert got.shape == expected.shape, f"{what}: {got.shape} rows x outputs, the API has {expected.shape}"
    equal = (expected == got) & (np.signbit(expected) == np.signbit(got))
    if equal.all():
        return
    rows, cols = np.nonzero(~equal)
    first = int(np.argmin(rows * expected.shape[1] + cols))
    r, c = int(rows[first]), int(cols[first])
    a, b = float(expected[r, c]), float(got[r, c])
    names = [OUTPUT_NAMES[i] for i in np.nonzero(~equal[r])[0]]
    pytest.fail(
        f"{what} is not bit-identical to the API: first `{OUTPUT_NAMES[c]}` at row {r}, t = {times[r]!r} s: "
        f"API {a!r} ({a.hex()}), {what} {b!r} ({b.hex()}), difference {b - a!r}; at that row also "
        f"{', '.join(names[1:]) or 'nothing else'}; {int((~equal).sum())} values differ in "
        f"{len(set(rows.tolist()))} of {expected.shape[0]} rows, outputs "
        f"{', '.join(OUTPUT_NAMES[i] for i in sorted(set(cols.tolist())))}", pytrace=False)


def read_mcap(path: Path) -> tuple[dict[str, tuple[list[int], list[float]]], dict[str, list[dict]]]:
    """A log as docs/interfaces.md describes it: for every std_msgs/Float64 topic its log times (ns)
    and values (CDR float64, exact), in file order; and every metadata record's values (JSON), by
    record name, in file order."""
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, bool]] = {}
    floats: dict[str, tuple[list[int], list[float]]] = {}
    metadata: dict[str, list[dict]] = {}
    with open(path, "rb") as f:
        for record in StreamReader(f).records:
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                is_float = record.message_encoding == "cdr" and schemas.get(record.schema_id) == "std_msgs/msg/Float64"
                channels[record.id] = (record.topic, is_float)
            elif isinstance(record, Message):
                topic, is_float = channels[record.channel_id]
                if is_float:
                    assert record.data[:2] == b"\x00\x01", f"{path}: {topic}: not little-endian CDR"
                    stamps, values = floats.setdefault(topic, ([], []))
                    stamps.append(record.log_time)
                    values.append(struct.unpack_from("<d", record.data, 4)[0])
            elif isinstance(record, Metadata):
                metadata.setdefault(record.name, []).append({k: json.loads(v) for k, v in record.metadata.items()})
    return floats, metadata


def logged_rows(path: Path, floats: dict) -> tuple[list[int], np.ndarray]:
    """The log's outputs (rows x OUTPUT_NAMES) and their times in ns: every output topic at the same times."""
    missing = [name for name in OUTPUT_NAMES if PREFIX + name not in floats]
    assert not missing, f"{path}: no topic {PREFIX}<output> for {', '.join(missing)}"
    stamps = floats[PREFIX + OUTPUT_NAMES[0]][0]
    for name in OUTPUT_NAMES:
        assert floats[PREFIX + name][0] == stamps, f"{path}: {PREFIX}{name} is logged at other times than " \
                                                   f"{PREFIX}{OUTPUT_NAMES[0]}"
    return stamps, np.array([floats[PREFIX + name][1] for name in OUTPUT_NAMES], dtype=np.float64).T


def ns(t: float) -> int:
    """A simulation time as the logs stamp it (ros2_node.mcap_log: int(round(t * 1e9)))."""
    return int(round(t * 1e9))


# --------------------------------------------------------------------------- the four runs


@pytest.fixture(scope="module")
def fmu_host(tmp_path_factory):
    """Build the FMU and start its host process at once, so that it runs (and, the first time,
    compiles its bundled core's kernels) while the API, the CLI and the node run here."""
    tmp = tmp_path_factory.mktemp("fmu")
    try:
        built = _run([CRANE_SIM, "build-fmu", "--out", str(tmp)], timeout=300)
    except pytest.fail.Exception as err:  # the FMU's test fails with it, not the API's and the CLI's
        yield None, str(err)
        return
    if built.returncode != 0:
        yield None, f"crane-sim build-fmu failed (status {built.returncode}):\n{built.stdout[-3000:]}"
        return
    fmu = tmp / "OffshoreCrane.fmu"
    # unzipped into the session's temporary folder: the FMU's own copy of the core compiles there
    # (~30 s cold, in parallel with the other hosts) and goes with the folder
    program = {"fmu": str(fmu), "unzipdir": str(tmp / "unzipped"), "parameters": PARAMS, "times": GRID,
               "inputs": sorted(_change_rows(GRID, SCHEDULE).items())}
    (tmp / "program.json").write_text(json.dumps(program), encoding="utf-8")
    out = tmp / "fmu_rows.npz"
    proc = subprocess.Popen([PYTHON, str(HERE / "one_behaviour_fmu.py"), str(tmp / "program.json"), str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    yield proc, out
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()


@pytest.fixture(scope="module")
def api_grid(fmu_host) -> np.ndarray:
    return api_rows(GRID, _change_rows(GRID, SCHEDULE))


@pytest.fixture(scope="module")
def cli_run(api_grid, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli")
    sets = [arg for name, value in OVERRIDES.items() for arg in ("--set", f"{name}={value!r}")]
    run = _run([CRANE_SIM, "run", "--scenario", SCENARIO_NAME, "--discretization", DISCRETIZATION,
                "--t-end", repr(T_END), "--output-step", repr(DT), *sets, "--out", str(out), "--no-progress",
                "--no-plots"],
               timeout=300)
    assert run.returncode == 0, run.stdout[-3000:]
    return out


@pytest.fixture(scope="module")
def node_log(api_grid, tmp_path_factory) -> tuple[Path, dict, str]:
    """The node under the scenario's parameters and command, stopped by SIGINT NODE_SECONDS of
    simulated time after the lift-off; its MCAP log, the client's JSON and the node's output."""
    tmp = tmp_path_factory.mktemp("node")
    mcap = tmp / "node.mcap"
    ros_params = [arg for name, value in PARAMS.items()
                  for arg in ("-p", f"{name}:={value if isinstance(value, str) else repr(float(value))}")]
    assert len(SCHEDULE) == 1 and SCHEDULE[0][0] == 0.0, f"expected commands from t = 0 only, got {SCHEDULE}"
    commands = [f"{name}={value!r}" for name, value in SCHEDULE[0][1].items()]
    node = " ".join([CRANE_SIM, "node", "--ros-args", *ros_params, "-p", f"mcap_path:={mcap}"])
    script = (
        "ip link set lo up 2>/dev/null; "
        f"{node} > {tmp / 'node.log'} 2>&1 & NODE=$!; "
        f"timeout 120 {PYTHON} {HERE / 'one_behaviour_node_client.py'} $NODE {NODE_SECONDS} {NODE_UNTIL} "
        f"{NODE_MAX_SECONDS} "
        f"{' '.join(commands)}; STATUS=$?; "
        "kill -INT $NODE 2>/dev/null; wait $NODE; echo node_exit=$?; exit $STATUS"
    )
    done = _run([*namespace_prefix(), "sh", "-c", script], timeout=180, env=ENV)
    log = (tmp / "node.log").read_text(errors="replace") if (tmp / "node.log").exists() else ""
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    result = json.loads(lines[-1]) if lines else {"error": f"no result from the client: {done.stdout[-2000:]}"}
    if "error" in result or "node_exit=0" not in done.stdout or not mcap.exists():
        message = (f"the node did not run and exit cleanly on SIGINT: client {result}; "
                   f"{done.stdout.strip()[-500:]}\nnode output:\n{log[-3000:]}")
        pytest.fail(message, pytrace=False)
    return mcap, result, log


# --------------------------------------------------------------------------- the comparisons


def test_api_advance_at_each_grid_time_equals_simulator_run(api_grid):
    """The reference itself: the API's advances equal Simulator.run on the same grid and schedule."""
    sim = build_simulator(PARAMS)
    history = sim.run(T_END, output_step=DT, schedule=SCHEDULE)
    assert history["time"].tolist() == GRID
    run_rows = np.array([history[name] for name in OUTPUT_NAMES], dtype=np.float64).T
    assert_bit_identical("Simulator.run", GRID, api_grid, run_rows)
    on_deck = api_grid[:, OUTPUT_NAMES.index("load_on_deck")]
    assert on_deck[0] == 1.0 and on_deck[-1] == 0.0, "the load should lift off within the run"
    assert np.count_nonzero(np.diff(on_deck)) == 3, "lift-off, landing and lift-off again were expected"


def test_cli_run_log_is_bit_identical_to_the_api(cli_run, api_grid):
    path = cli_run / "results.mcap"
    floats, metadata = read_mcap(path)
    stamps, rows = logged_rows(path, floats)
    assert stamps == [ns(t) for t in GRID], f"{path}: rows at other times than k dt, k = 0..{ROWS}"
    meta = metadata["crane_sim"][0]
    assert meta["parameters"] == {**SCENARIO.params, **OVERRIDES, "discretization": DISCRETIZATION,
                                  "pedestal_model": "rfem", "internal_step": 0.001}  # the run record's
    assert metadata["crane_sim_end"][-1]["complete"] is True
    assert_bit_identical("crane-sim run (results.mcap)", GRID, api_grid, rows)


def test_cli_csv_holds_the_api_values_to_its_ten_digits(cli_run, api_grid):
    """results.csv is written with %.10g (crane_model.apps.report.write_csv): not a round-trip format,
    so not a bit-exact record; every cell must be the API's value printed that way."""
    lines = (cli_run / "results.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0].split(",") == ["time", *OUTPUT_NAMES]
    assert len(lines) == ROWS + 2
    for k, line in enumerate(lines[1:]):
        expected = [CSV_FORMAT % GRID[k], *(CSV_FORMAT % v for v in api_grid[k])]
        cells = line.split(",")
        if cells != expected:
            i = next(i for i, (a, b) in enumerate(zip(expected, cells, strict=True)) if a != b)
            name = "time" if i == 0 else OUTPUT_NAMES[i - 1]
            pytest.fail(f"results.csv row {k} (t = {GRID[k]!r} s), `{name}`: {cells[i]!r}, the API's value "
                        f"printed %.10g is {expected[i]!r}", pytrace=False)


def test_fmu_in_fmpy_is_bit_identical_to_the_api(fmu_host, api_grid):
    for k in range(ROWS):  # the FMU's core advances to t_k + h_k: exactly t_{k+1} on this grid
        assert GRID[k] + (GRID[k + 1] - GRID[k]) == GRID[k + 1], f"t_{k} + (t_{k + 1} - t_{k}) != t_{k + 1}"
    proc, out = fmu_host
    if proc is None:
        pytest.fail(out, pytrace=False)
    try:
        output, _ = proc.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        output, _ = proc.communicate()
        pytest.fail(f"the FMU host did not finish in time:\n{output[-3000:]}")
    assert proc.returncode == 0, f"the FMU host failed (status {proc.returncode}):\n{output[-3000:]}"
    with np.load(out) as data:
        names, values = data["names"].tolist(), data["values"]
    assert sorted(names) == sorted(OUTPUT_NAMES), f"the FMU's outputs {names} are not the signal table's"
    rows = values[:, [names.index(name) for name in OUTPUT_NAMES]]
    assert_bit_identical("the FMU in FMPy", GRID, api_grid, rows)


def test_node_log_is_bit_identical_to_the_api_driven_through_the_node_steps(node_log):
    path, client, _ = node_log
    floats, metadata = read_mcap(path)
    stamps, rows = logged_rows(path, floats)
    meta = {}
    for record in metadata.get("crane_sim", []) + metadata.get("crane_sim_applied", []):
        meta.update({k: v for k, v in record.items() if k != "commands"})
    applied = [(float(t), values) for record in metadata.get("crane_sim_applied", [])
               for t, values in record["commands"]]
    assert meta.get("complete") is True and not meta.get("resets"), f"{path}: not closed in order, or reset: {meta}"
    for name, value in PARAMS.items():  # the -p values reached the node as these very floats and strings
        assert meta["parameters"][name] == value, f"the node has {name} = {meta['parameters'][name]!r}"
    # The node advances each update by real_time_factor x update_period (metadata output_step) from
    # where it is: its times are that running sum (node.py _on_timer), which the log stamps only to the
    # ns.  The exact doubles are rebuilt here; the times the node logged its command changes at are
    # exact doubles (JSON) and must be among them, and every row's ns stamp must match.
    step = meta["output_step"]
    assert isinstance(step, float) and step > 0, f"{path}: output_step {step!r}: not a fixed step"
    times = [0.0]
    while len(times) < len(stamps):
        times.append(times[-1] + step)
    assert stamps == [ns(t) for t in times], f"{path}: the rows are not at the running sum of {step!r} s steps"
    where = {t: k for k, t in enumerate(times)}
    missing = [t for t, _ in applied if t not in where]
    assert not missing, f"{path}: commands applied at t = {missing} s, which are not among the rebuilt step times"
    changes: dict[int, dict[str, float]] = {}
    for t, values in applied:
        changes.setdefault(where[t], {}).update(values)
    hoist = [(t, v["hoist_speed_cmd"]) for t, v in applied if "hoist_speed_cmd" in v]
    command, value = next(iter(SCHEDULE[0][1].items()))
    assert any(v == value for _, v in hoist), f"the node never applied {command} = {value}: {hoist}"
    on_deck = rows[:, OUTPUT_NAMES.index("load_on_deck")]
    assert on_deck[0] == 1.0 and (on_deck == 0.0).any(), f"the load did not lift off in the node's run: {client}"
    assert_bit_identical("the node (its MCAP log)", times, api_rows(times, changes), rows)
