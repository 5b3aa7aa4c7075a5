"""Fuzz ``crane-sim replay`` with damaged and foreign logs: every case ends with exit status 0, 1 or 2,
a ``crane-sim: error: replay: ...`` message for 2, no exception and no hang.

Cases: a good run log cut at any offset, with bytes flipped, random bytes, MCAP files of another
tool (JSON messages, other topics and schemas), odd metadata, and times shifted far away."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from fuzz_budget import examples
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import Writer

from crane_model.apps.cli import main

PER_CASE = 20.0  # s of wall time a case may take: more is a hang


class Log(bytes):
    def __repr__(self) -> str:  # Hypothesis prints a failing case's arguments: not 130 kB of them
        return f"<the good run log, {len(self)} bytes>"


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Log:
    out = tmp_path_factory.mktemp("good")
    assert main(["run", "--discretization", "K0W0J0", "--t-end", "0.3",
                 "--out", str(out), "--no-progress", "--no-plots"]) == 0
    return Log((out / "results.mcap").read_bytes())


def _replay(path: Path, capsys, mode: str = "--resimulate") -> tuple[int, str]:
    start = time.monotonic()
    code = main(["replay", str(path), mode, *(["--out", str(path.parent / "plots")] if mode == "--plot" else [])])
    elapsed = time.monotonic() - start
    captured = capsys.readouterr()
    assert elapsed < PER_CASE, f"replay took {elapsed:.1f} s"
    assert code in (0, 1, 2), code
    if code == 2:
        assert captured.err.startswith("crane-sim: error: replay: "), captured.err
        assert "Traceback" not in captured.err
        assert len(captured.err.strip()) > len("crane-sim: error: replay: ") + 10  # says what is wrong
    return code, captured.err


def _rewrite(data: bytes, path: Path, *, shift_ns: int = 0, metadata: dict[str, str] | None = None,
             encoding: str | None = None, drop: str = "") -> None:
    """The good log written again by mcap's writer, with times shifted, its metadata replaced or its
    channels' message encoding changed."""
    import io

    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="fuzz")
        schemas = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channels = {cid: writer.register_channel(c.topic, encoding or c.message_encoding, schemas[c.schema_id],
                                                 c.metadata) for cid, c in summary.channels.items()}
        if metadata is None:
            for record in reader.iter_metadata():
                writer.add_metadata(record.name, record.metadata)
        else:
            writer.add_metadata("crane_sim", metadata)
        for _, channel, message in reader.iter_messages(log_time_order=False):
            if channel.topic == drop:
                continue
            writer.add_message(channels[channel.id], message.log_time + shift_ns, message.data,
                               message.publish_time + shift_ns, message.sequence)
        writer.finish()


@settings(max_examples=examples(150, long=10_000))
@given(cut=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_logs(good, tmp_path, capsys, cut):
    path = tmp_path / "cut.mcap"
    kept = int(cut * len(good))
    path.write_bytes(good[:kept])
    code, err = _replay(path, capsys)
    if kept >= len(good) - 8:  # only the closing magic bytes lost: every record is there
        assert code == 0
    elif code != 2:
        assert code == 1 and "incomplete" in err  # a cut log is never within tolerance


@settings(max_examples=examples(150, long=10_000))
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(1, 255)), min_size=1,
                      max_size=8))
def test_logs_with_flipped_bytes(good, tmp_path, capsys, flips):
    data = bytearray(good)
    for where, mask in flips:
        data[int(where * len(data))] ^= mask
    path = tmp_path / "flipped.mcap"
    path.write_bytes(bytes(data))
    _replay(path, capsys)


@settings(max_examples=examples(60, long=10_000))
@given(data=st.binary(max_size=4096), magic=st.booleans())
def test_random_bytes(tmp_path, capsys, data, magic):
    path = tmp_path / "random.mcap"
    path.write_bytes((b"\x89MCAP0\r\n" if magic else b"") + data)
    code, err = _replay(path, capsys)
    assert code == 2


@settings(max_examples=examples(40, long=10_000))
@given(topic=st.sampled_from(["/crane_sim/load_z", "/crane_sim/hoist_speed_cmd", "/odom", "/clock"]),
       schema=st.sampled_from(["std_msgs/msg/Float64", "foo/msg/Bar", ""]),
       encoding=st.sampled_from(["json", "protobuf", "cdr", ""]),
       payload=st.binary(max_size=64), n=st.integers(0, 30))
def test_foreign_mcap_files(tmp_path, capsys, topic, schema, encoding, payload, n):
    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="another tool")
        sid = writer.register_schema(schema, "jsonschema", b"{}") if schema else 0
        cid = writer.register_channel(topic, encoding, sid)
        for i in range(n):
            writer.add_message(cid, i * 10_000_000, json.dumps({"data": i}).encode() if encoding == "json"
                               else payload, i * 10_000_000)
        writer.finish()
    assert _replay(path, capsys)[0] == 2


def test_a_json_encoded_log_of_the_same_topics_is_refused(good, tmp_path, capsys):
    path = tmp_path / "json.mcap"
    _rewrite(good, path, encoding="json")
    code, err = _replay(path, capsys)
    assert code == 2 and "holds json messages" in err


JSONISH = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() | st.text(max_size=8),
                       lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner,
                                                                                  max_size=3), max_leaves=8)
KEYS = ["spec", "discretization", "pedestal_model", "parameters", "output_step", "applied_schedule", "resets",
        "complete", "planned_t_end", "t_end", "stopped", "schedule"]


@settings(max_examples=examples(120, long=10_000))
@given(changes=st.dictionaries(st.sampled_from(KEYS), st.one_of(JSONISH.map(json.dumps), st.text(max_size=10)),
                               max_size=4))
def test_odd_metadata(good, tmp_path, capsys, changes):
    meta = {record.name: record.metadata for record in make_reader(__import__("io").BytesIO(good)).iter_metadata()}
    merged = {**meta["crane_sim"], **meta.get("crane_sim_end", {}), **changes}
    path = tmp_path / "meta.mcap"
    _rewrite(good, path, metadata=merged)
    _replay(path, capsys)


@pytest.mark.parametrize("shift", [1e9, 0.2, 3.0, 1e10])
def test_times_shifted_far_away_are_refused_not_run(good, tmp_path, capsys, shift):
    """A log with its times shifted by 1e9 s ran the re-simulation out of memory."""
    path = tmp_path / "shifted.mcap"
    _rewrite(good, path, shift_ns=round(shift * 1e9))
    code, err = _replay(path, capsys)
    assert code == 2 and ("first row is at t" in err or "log time" in err)


def test_replay_of_a_directory_or_nothing(tmp_path, capsys):
    code, err = _replay(tmp_path, capsys)
    assert code == 2 and "not a regular file" in err and err.count("\n") == 1
    code, err = _replay(tmp_path / "none.mcap", capsys, "--plot")
    assert code == 2 and "no such file" in err and "none.mcap" in err


@pytest.mark.parametrize("content, reason", [
    (b"", "empty"),
    (b"\x89MCAP0\r\n\x01\x02", "the file is cut short"),  # mcap's indexed reader said "[Errno 22] Invalid argument"
    (b"PK\x03\x04 a zip file", "not an MCAP file"),
])
def test_short_or_foreign_files_say_what_is_wrong(tmp_path, capsys, content, reason):
    path = tmp_path / "short.mcap"
    path.write_bytes(content)
    code, err = _replay(path, capsys)
    assert code == 2 and reason in err and "Errno" not in err
    assert main(["replay", str(path), "--republish"]) == 2  # refused before ROS starts
    assert reason in capsys.readouterr().err


def test_a_log_of_other_topics_is_named_as_such(tmp_path, capsys):
    """A log without the outputs used to end in `replay: '/crane_sim/hoist_rope_force'` (a KeyError)."""
    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="another tool")
        sid = writer.register_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data\n")
        cid = writer.register_channel("/odom_z", "cdr", sid)
        writer.add_message(cid, 0, b"\x00\x01\x00\x00" + bytes(8), 0)
        writer.finish()
    code, err = _replay(path, capsys)
    assert code == 2 and "no outputs of crane-sim in this log" in err and "/crane_sim/hoist_rope_force" in err


def test_a_log_of_an_older_version_without_a_newer_output_is_replayed(good, tmp_path, capsys):
    """An output added since (the crane limits' luff_limit, hoist_limit) is not in older logs: the others
    are compared and plotted."""
    path = tmp_path / "older.mcap"
    _rewrite(good, path, drop="/crane_sim/energy_total")
    code, err = _replay(path, capsys)
    assert code == 0 and "the log has no energy_total" in err
    assert _replay(path, capsys, "--plot")[0] == 0


@settings(max_examples=examples(60, long=10_000))
@given(cut=st.floats(0.0, 1.0), flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True),
                                                         st.integers(1, 255)), max_size=4))
def test_recover_of_cut_and_flipped_logs(good, tmp_path, capsys, cut, flips):
    """``replay --recover`` of a damaged log: a copy that mcap's indexed reader reads whole, or one error."""
    import io

    data = bytearray(good[:int(cut * len(good))])
    for where, mask in flips:
        if data:
            data[int(where * len(data))] ^= mask
    path, out = tmp_path / "damaged.mcap", tmp_path / "recovered.mcap"
    path.write_bytes(bytes(data))
    out.unlink(missing_ok=True)
    start = time.monotonic()
    code = main(["replay", "--recover", str(path), str(out)])
    captured = capsys.readouterr()
    assert time.monotonic() - start < PER_CASE
    assert code in (0, 2) and "Traceback" not in captured.err
    if code == 2:
        assert captured.err.startswith("crane-sim: error: replay: ") and captured.err.count("\n") == 1
        assert not out.exists()
        return
    assert "recovered " in captured.out
    reader = make_reader(io.BytesIO(out.read_bytes()))
    assert reader.get_summary() is not None
    assert sum(1 for _ in reader.iter_messages()) == reader.get_summary().statistics.message_count
