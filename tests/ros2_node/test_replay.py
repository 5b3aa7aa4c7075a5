"""``crane-sim replay``: re-simulation of a log from its own commands and parameters, and plots."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from crane_model.apps.cli import main
from ros2_node.replay import resimulate, subscriber_summary


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--discretization", "K0W1J1", "--t-end", "1.5",
                 "--out", str(out), "--no-progress", "--no-plots",
                 "--set", "rope_slack=0.05", "--set", "load_mass=8000"]) == 0
    return out / "results.mcap"


def test_resimulate_reproduces_the_log_exactly(log, capsys):
    deviations, ok = resimulate(log)
    assert ok and max(deviations.values()) == 0.0  # the same code from the same inputs: bit for bit
    assert main(["replay", str(log), "--resimulate"]) == 0
    out = capsys.readouterr().out
    assert "largest deviation per output" in out and "dynamic_coefficient" in out and "within tolerance" in out


def _tampered_copy(log: Path, tmp_path: Path) -> Path:
    """The same log with every dynamic_coefficient shifted by 0.01."""
    import struct

    target = tmp_path / "tampered.mcap"
    with open(log, "rb") as f_in, open(target, "wb") as f_out:
        reader = make_reader(f_in)
        writer = Writer(f_out)
        header = reader.get_header()
        writer.start(profile=header.profile, library=header.library)
        summary = reader.get_summary()
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channel_ids = {cid: writer.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id], c.metadata)
                       for cid, c in summary.channels.items()}
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        for _, channel, message in reader.iter_messages(log_time_order=False):
            data = message.data
            if channel.topic == "/crane_sim/dynamic_coefficient":
                (value,) = struct.unpack_from("<d", data, 4)
                data = data[:4] + struct.pack("<d", value + 0.01)
            writer.add_message(channel_ids[channel.id], message.log_time, data, message.publish_time,
                               message.sequence)
        writer.finish()
    return target


def test_resimulate_flags_a_log_that_departs(log, tmp_path, capsys):
    tampered = _tampered_copy(log, tmp_path)
    deviations, ok = resimulate(tampered)
    assert not ok
    assert deviations["dynamic_coefficient"] == pytest.approx(0.01, rel=1e-9)
    assert deviations["load_z"] == 0.0
    assert main(["replay", str(tampered), "--resimulate"]) == 1
    assert "beyond the tolerance" in capsys.readouterr().err


def test_replay_plot_draws_the_log(log, tmp_path):
    assert main(["replay", str(log), "--plot", "--out", str(tmp_path / "plots")]) == 0
    for name in ("load_z.png", "dynamic_coefficient.png", "hoist_rope_force.png"):
        assert (tmp_path / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_replay_errors_are_clear(log, tmp_path, capsys):
    assert main(["replay", str(tmp_path / "missing.mcap"), "--resimulate"]) == 2
    assert "replay:" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.mcap"), "--republish"]) == 2
    assert "missing.mcap" in capsys.readouterr().err
    assert main(["replay", str(log), "--republish", "--wait-for-subscribers", "-1"]) == 2  # before any ROS
    assert "argument --wait-for-subscribers: not a finite number >= 0, got '-1'" in capsys.readouterr().err
    bare = tmp_path / "bare.mcap"
    shutil.copy(log, bare)
    assert main(["replay", str(bare), "--plot", "--out", str(tmp_path / "p")]) == 0


def test_subscriber_summary_groups_the_topics_by_count():
    topics = {f"/crane_sim/t{i}": 0 for i in range(8)} | {"/clock": 1, "/crane_sim/load_z": 2}
    line = subscriber_summary(topics)
    assert line.startswith("subscribers: 2 on /crane_sim/load_z; 1 on /clock; 0 on 8 topics")
    assert "--wait-for-subscribers S" in line
    assert subscriber_summary({"/a": 1, "/b": 1}) == "subscribers: 1 on all 2 topics"
    assert subscriber_summary({"/a": 0}).startswith("subscribers: 0 on /a (")
