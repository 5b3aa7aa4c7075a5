"""``crane-sim replay --recover FILE OUT``: a complete, indexed copy of a log that has no summary.

The log of a killed run or node ends without MCAP's summary and footer (maybe in the middle of a
chunk): streaming readers and ``crane-sim replay`` read it, but indexed readers
(``mcap.reader.make_reader(...).iter_messages()``, ``get_summary()``) do not.  This reads it with the
project's streaming reader (:func:`log_reader.iter_records`: up to the last whole record, the
incomplete tail dropped) and writes every record again with the project's writer settings
(``mcap_log.mcap_writer``: zstd chunks, chunk and message indexes, statistics, summary), as the MCAP
CLI's ``recover`` does: the same profile and library, schemas, channels with their metadata,
messages with their log and publish times and sequence numbers, metadata and attachments.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema

from .log_reader import LogError, LogRead, iter_records, open_log
from .mcap_log import mcap_writer


@dataclass
class Recovered:
    """What ``recover_log`` copied, and how far the source was intact."""

    source: LogRead
    out: Path
    messages: int = 0
    channels: int = 0
    schemas: int = 0
    metadata: int = 0
    attachments: int = 0
    orphans: int = 0  # messages before (or without) their channel: no reader can place them

    def summary(self) -> str:
        """One line for the user: how much was recovered, from how far into the file, and why it stopped."""
        src = self.source
        how = ("the log was complete" if src.intact else
               f"read up to byte {src.good_bytes} of {src.size}, the rest dropped: {src.damage}")
        orphans = f"; {self.orphans} messages without a channel dropped" if self.orphans else ""
        return (f"recovered {self.messages} messages on {self.channels} channels ({self.schemas} schemas, "
                f"{self.metadata} metadata records, {self.attachments} attachments) from {src.path} ({how}"
                f"{orphans}); wrote {self.out} with its summary and indexes")


def recover_log(source: str | os.PathLike, out: str | os.PathLike) -> Recovered:
    """Copy the readable part of ``source`` into a complete, indexed MCAP file ``out`` (see the module's
    docstring).  ``out`` appears only once complete (written beside it, then renamed); LogError for a
    source that is not an MCAP file or an ``out`` that is the source."""
    name = os.fspath(out)
    if not name.strip() or "\x00" in name:  # a NUL byte was a ValueError traceback (issue 23's flags fuzz)
        raise LogError(f"{name!r}: not a usable path for the recovered log; expected a file path, not empty, "
                       "without NUL bytes")
    source, out = Path(source), Path(out)
    if out.exists() and source.exists() and os.path.samefile(source, out):
        raise LogError(f"{out}: the output is the log itself; expected another path")
    if out.is_dir():
        raise LogError(f"{out}: a directory; expected the path of the recovered MCAP file")
    with open_log(source) as f:
        log = LogRead(source, os.fstat(f.fileno()).st_size)
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
        try:
            with os.fdopen(fd, "wb") as dst:
                result = _copy(iter_records(f, log), log, dst, out)
            os.replace(tmp, out)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    return result


def _copy(records, log: LogRead, dst, out: Path) -> Recovered:
    writer = mcap_writer(dst)
    started = False
    result = Recovered(log, out)
    schema_ids: dict[int, int] = {0: 0}  # 0: a channel without a schema
    channel_ids: dict[int, int] = {}
    for record in records:
        if isinstance(record, Header):
            if not started:
                writer.start(profile=record.profile, library=record.library)
                started = True
            continue
        if not started:  # no header first: not a log a writer closed or began in order; still copied
            writer.start(profile="", library="offshore-crane-sim recover")
            started = True
        if isinstance(record, Schema):
            if record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
                result.schemas += 1
        elif isinstance(record, Channel):
            if record.id not in channel_ids and record.schema_id in schema_ids:
                channel_ids[record.id] = writer.register_channel(record.topic, record.message_encoding,
                                                                 schema_ids[record.schema_id], dict(record.metadata))
                result.channels += 1
        elif isinstance(record, Message):
            channel = channel_ids.get(record.channel_id)
            if channel is None:
                result.orphans += 1
                continue
            writer.add_message(channel, log_time=record.log_time, data=record.data,
                               publish_time=record.publish_time, sequence=record.sequence)
            result.messages += 1
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, dict(record.metadata))
            result.metadata += 1
        elif isinstance(record, Attachment):
            writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
            result.attachments += 1
        # the source's indexes, statistics and summary are not copied: the writer makes them anew
    if not started:
        writer.start(profile="", library="offshore-crane-sim recover")
    writer.finish()
    return result


__all__ = ["Recovered", "recover_log"]
