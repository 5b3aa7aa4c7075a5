"""The topic table (``ros2_node.topics``): the README holds what it generates, and a ``crane-sim run`` log has
exactly its topics, each with its message type (the log has the node's topics: ``RunLog``)."""

from __future__ import annotations

from pathlib import Path

from crane_model.apps.cli import main
from crane_model.signals import INPUT_NAMES, OUTPUT_NAMES
from ros2_node.log_reader import read_log
from ros2_node.topics import FLOAT64, TOPICS, resolved, topic_table_markdown

ROOT = Path(__file__).resolve().parents[2]


def test_readme_topic_table_is_the_generated_one():
    assert topic_table_markdown() in (ROOT / "README.md").read_text(encoding="utf-8")


def test_every_signal_has_its_topic_once():
    names = [t.name for t in TOPICS]
    assert len(names) == len(set(names))
    assert {t.name[2:] for t in TOPICS if t.direction == "in" and t.type == FLOAT64} == set(INPUT_NAMES)
    assert set(OUTPUT_NAMES) <= {t.name[2:] for t in TOPICS if t.direction == "out"}


def test_a_run_log_has_exactly_the_tables_topics(tmp_path):
    assert main(["run", "--discretization", "K0W0J0", "--t-end", "0.2",
                 "--out", str(tmp_path), "--no-progress", "--no-plots",
                 "--no-animation"]) == 0
    log = read_log(tmp_path / "results.mcap", keep=lambda _: False)
    in_log = {(ch.topic, log.schema_name(ch)) for ch in log.channels.values()}
    # the standard-message inputs (odometry, accel, the multi-array) are logged as the Float64 inputs they become
    in_table = {(resolved(t.name), t.type) for t in TOPICS if t.direction == "out" or t.type == FLOAT64}
    # a topic the log gained (or lost) needs its row in ros2_node.topics (or loses it)
    assert (sorted(in_log - in_table), sorted(in_table - in_log)) == ([], [])
