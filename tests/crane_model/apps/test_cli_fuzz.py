"""Fuzz ``crane-sim`` in-process with generated argument lists: no exception escapes, the exit status
is 0, 1 or 2, and a status of 2 comes with a message on stderr.

``node`` and ``replay --republish`` start ROS and are left out here (DDS stays off this process); ``paper``,
``bench`` and ``build-fmu`` are long jobs. tests/crane_model/apps/test_subcommand_flags_fuzz.py fuzzes every
subcommand's flags, these included, with their long work (and ROS) replaced by recorders."""

from __future__ import annotations

from pathlib import Path

import pytest
from fuzz_budget import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_model.apps import cli

NUMBERS = st.sampled_from(["0.02", "0", "-1", "nan", "inf", "-inf", "1e12", "1e-300", "1e308", "abc", "", "0x10",
                           "1_000", " 3 ", "1e-5", "5e-3"])
NAMES = st.sampled_from(["load_mass", "rope_slack", "load_start", "base_motion", "hoist_drive", "internal_step",
                         "no_such", "", "discretization", "initial_boom_angle", "hanging_rope_length"])
VALUES = st.sampled_from(["8000", "hanging", "deck", "nan", "-5", "1e9", "", "=", "torque", "0", "1e-9", "harmonic"])


@st.composite
def run_args(draw, tmp: Path) -> list[str]:
    args = ["run", "--no-progress", "--out", draw(st.sampled_from([str(tmp / "out"), "/proc/no_such/out",
                                                                   str(tmp / "file.txt")]))]
    args += ["--t-end", draw(NUMBERS)]
    for option, values in (("--output-step", NUMBERS),
                           ("--discretization", st.sampled_from(["K0W0J0", "K1X", "K99W0J0", "", "k0w0j0"])),
                           ("--pedestal-model", st.sampled_from(["rfem", "equivalent", "stiff"])),
                           ("--scenario", st.sampled_from(["paper_section3", "hanging_still", "nope"])),
                           ("--spec", st.sampled_from([str(tmp / "bad.toml"), str(tmp), "/no/such.toml"]))):
        if draw(st.booleans()):
            args += [option, draw(values)]
    for _ in range(draw(st.integers(0, 2))):
        args += ["--set", f"{draw(NAMES)}={draw(VALUES)}"]
    return args


@st.composite
def replay_args(draw, tmp: Path) -> list[str]:
    args = ["replay", draw(st.sampled_from([str(tmp / "bad.toml"), str(tmp), "/no/such.mcap", str(tmp / "empty"),
                                            ""]))]
    args += [draw(st.sampled_from(["--resimulate", "--plot"]))]
    if draw(st.booleans()):
        args += ["--tolerance", draw(NUMBERS)]
    if draw(st.booleans()):
        args += ["--out", str(tmp / "plots")]
    return args


WORDS = st.sampled_from(["run", "replay", "--help", "--version", "-h", "--t-end", "--out", "--set", "x=1", "--",
                         "--resimulate", "--plot", "--republish", "bench", "paper", "build-fmu", "--no-such"])


@pytest.fixture(scope="module")
def tmp(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cli_fuzz")
    (path / "bad.toml").write_text("[boom\nlength = 'x'\n")
    (path / "file.txt").write_text("a file where a directory is expected\n")
    (path / "empty").write_bytes(b"")
    return path


def _check(argv: list[str], capsys) -> None:
    code = cli.main(argv)
    captured = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code)
    assert "Traceback" not in captured.err, (argv, captured.err)
    if code == 2:
        assert captured.err.strip(), argv
        assert captured.err.startswith(("crane-sim: error: ", "usage: ")) or "\ncrane-sim: error: " in captured.err \
            or "crane-sim: error:" in captured.err, (argv, captured.err)


@settings(max_examples=examples(60))
@given(data=st.data())
def test_run_with_generated_arguments(tmp, capsys, data):
    argv = data.draw(run_args(tmp))
    _check(argv, capsys)


@settings(max_examples=examples(80))
@given(data=st.data())
def test_replay_with_generated_arguments(tmp, capsys, data):
    _check(data.draw(replay_args(tmp)), capsys)


@settings(max_examples=examples(200))
@given(words=st.lists(st.one_of(WORDS, st.text(max_size=6)), max_size=6))
def test_any_words(tmp, capsys, words):
    if any(w in ("bench", "paper", "build-fmu", "--republish", "node") for w in words) or \
            (words[:1] == ["run"] and "--help" not in words and "-h" not in words):
        words = ["--no-such", *words]  # long jobs and ROS stay out; argparse refuses this at once
    _check(words, capsys)
