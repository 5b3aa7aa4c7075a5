"""Issue 23, defect 12 (MCAP): the log of a SIGKILLed process has no summary, so indexed readers
(``mcap.reader.make_reader``) fail on it.  ``crane-sim replay --recover FILE OUT`` writes a complete,
indexed copy of what is intact (as the MCAP CLI's recover does)."""

from __future__ import annotations

import io

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from crane_model.apps.cli import main


@pytest.fixture(scope="module")
def run_log(tmp_path_factory) -> bytes:
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--discretization", "K0W0J0", "--t-end", "2.0",
                 "--out", str(out), "--no-progress", "--no-plots"]) == 0
    return (out / "results.mcap").read_bytes()


def _messages(data: bytes) -> list[tuple]:
    """Every message through mcap's indexed reader (the summary and the chunk and message indexes)."""
    reader = make_reader(io.BytesIO(data))
    return [(channel.topic, dict(channel.metadata), schema.name, m.log_time, m.publish_time, m.sequence, m.data)
            for schema, channel, m in reader.iter_messages(log_time_order=False)]


def _cut_mid_chunk(data: bytes) -> tuple[bytes, int]:
    """The log cut in the middle of a chunk past its first (a SIGKILL while a chunk was written), and the
    number of messages in the whole chunks before the cut."""
    chunks = sorted(make_reader(io.BytesIO(data)).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3, "the run log should have a chunk per slice"
    victim = chunks[len(chunks) // 2]
    cut = victim.chunk_start_offset + victim.chunk_length // 2
    whole = 0
    for c in chunks:
        if c.chunk_start_offset + c.chunk_length <= cut:
            whole += _messages_in(data[c.chunk_start_offset:c.chunk_start_offset + c.chunk_length])
    return data[:cut], whole


def _messages_in(chunk: bytes) -> int:
    """The messages of one chunk record, by mcap's streaming reader."""
    count = 0
    try:
        for record in StreamReader(io.BytesIO(chunk), skip_magic=True).records:
            count += isinstance(record, Message)
    except EndOfFile:  # a lone chunk: no footer after it
        pass
    return count


def _indexed_read_fails(data: bytes) -> bool:
    try:
        reader = make_reader(io.BytesIO(data))
        if reader.get_summary() is None:
            return True
        list(reader.iter_messages())
    except Exception:  # noqa: BLE001 - whatever mcap raises for a missing summary or footer
        return True
    return False


def test_defect_12_recover_makes_an_indexed_copy_of_a_killed_log(run_log, tmp_path, capsys):
    cut, whole = _cut_mid_chunk(run_log)
    killed = tmp_path / "killed.mcap"
    killed.write_bytes(cut)
    assert _indexed_read_fails(cut)  # what the issue reports
    out = tmp_path / "recovered.mcap"
    assert main(["replay", "--recover", str(killed), str(out)]) == 0
    said = capsys.readouterr().out
    assert f"recovered {whole} messages" in said and "the rest dropped" in said, said
    data = out.read_bytes()
    assert not _indexed_read_fails(data)
    original, recovered = _messages(run_log), _messages(data)
    assert len(recovered) == whole > 0
    assert recovered == original[:whole]  # same topics, channel metadata, schemas, times, sequence, bytes
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    source = make_reader(io.BytesIO(run_log))
    assert reader.get_header().profile == source.get_header().profile == "ros2"
    assert summary.statistics.message_count == whole
    assert summary.chunk_indexes and all(c.compression == "zstd" and c.message_index_offsets
                                         for c in summary.chunk_indexes)
    assert {(s.name, s.encoding, s.data) for s in summary.schemas.values()} <= \
        {(s.name, s.encoding, s.data) for s in source.get_summary().schemas.values()}
    assert [m.name for m in reader.iter_metadata()] == ["crane_sim"]  # the run record (the end was cut off)
    assert main(["replay", str(out), "--resimulate"]) == 1  # readable; says it is incomplete
    assert "incomplete" in capsys.readouterr().err


def test_recover_of_a_complete_log_copies_it_all(run_log, tmp_path, capsys):
    src = tmp_path / "whole.mcap"
    src.write_bytes(run_log)
    out = tmp_path / "copy.mcap"
    assert main(["replay", "--recover", str(src), str(out)]) == 0
    assert "the log was complete" in capsys.readouterr().out
    assert _messages(out.read_bytes()) == _messages(run_log)
    assert [m.name for m in make_reader(io.BytesIO(out.read_bytes())).iter_metadata()] == \
        [m.name for m in make_reader(io.BytesIO(run_log)).iter_metadata()]


@pytest.mark.parametrize("args, reason", [
    (["--recover", "{src}"], "--recover: no output file"),
    (["{src}", "{out}", "--plot"], "OUT.mcap is given with --recover only"),
    (["--recover", "{src}", "{src}"], "the output is the log itself"),
    (["--recover", "/dev/zero", "{out}"], "not a regular file"),
    (["{src}", "\x00", "--recover"], "not a usable path for the recovered log"),  # a ValueError (the long fuzz)
    (["{src}", " ", "--recover"], "not a usable path for the recovered log"),
])
def test_recover_refuses_bad_paths(run_log, tmp_path, capsys, args, reason):
    src = tmp_path / "log.mcap"
    src.write_bytes(run_log)
    argv = [a.format(src=src, out=tmp_path / "out.mcap") for a in args]
    assert main(["replay", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sim: error: replay: ") and reason in err and err.count("\n") == 1, err
    assert not (tmp_path / "out.mcap").exists()
