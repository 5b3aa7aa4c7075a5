"""Reading an MCAP log as far as it is intact, with bounded work.

A log cut short (a killed run or node: no summary, no footer, maybe half a
chunk at the end) is read record by record with mcap's streaming reader up to
the last whole record; what stopped the reading is kept in
:attr:`LogRead.damage`.  A file that is no MCAP at all, or whose records claim
absurd sizes, raises :class:`LogError` with a reason a user can act on.  Only
public mcap API is used: chunks are taken whole (``emit_chunks``) and opened
here, so a chunk claiming gigabytes is refused before anything is allocated.
"""

from __future__ import annotations

import io
import os
import stat
import struct
import zlib
from array import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from crane_model.api.files import is_regular

MAGIC = b"\x89MCAP0\r\n"
MAX_RECORD = 256 * 2**20  # bytes; our chunks are about 1 MiB, a metadata record (the spec) a few kB
MAX_CHUNK = 256 * 2**20  # bytes of one chunk once decompressed
MAX_DECOMPRESSED = 8 * 2**30  # bytes of all chunks together (a day of the node at 100 Hz is ~13 GiB)
MAX_LOG = 64 * 2**30  # bytes of a log file (compressed): the node logs some 2 GiB a day at 100 Hz
FLOAT64 = "std_msgs/msg/Float64"


class LogError(ValueError):
    """The file is not a log this tool can read; the message says why."""


@dataclass
class LogRead:
    """What could be read of a log.

    ``floats``: for every ``std_msgs/msg/Float64`` channel in CDR the log times (ns) and values;
    ``messages``: ``(channel id, log time in ns, CDR bytes)`` of the channels ``keep`` selected;
    ``intact``: read to the footer; ``damage``: why the reading stopped before it (None when intact).
    """

    path: Path
    size: int
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    floats: dict[str, tuple[array, array]] = field(default_factory=dict)
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    intact: bool = False
    damage: str | None = None
    good_bytes: int = 0  # the file up to the end of the last whole record read

    def schema_name(self, channel: Channel) -> str:
        schema = self.schemas.get(channel.schema_id)
        return schema.name if schema is not None else "(no schema)"


def _decode_float64(data: bytes) -> float | None:
    """The value of a CDR ``std_msgs/Float64`` (4 bytes of encapsulation header, then the double)."""
    if len(data) < 12 or data[0] != 0:
        return None
    if data[1] == 1:  # CDR little endian
        return struct.unpack_from("<d", data, 4)[0]
    if data[1] == 0:  # CDR big endian
        return struct.unpack_from(">d", data, 4)[0]
    return None


def _open_chunk(chunk: Chunk, budget: int) -> bytes:
    """The chunk's records as bytes; at most ``min(MAX_CHUNK, budget)`` bytes are ever produced."""
    size = chunk.uncompressed_size
    if size > MAX_CHUNK:
        raise LogError(f"a chunk claims {size} bytes once decompressed, more than the {MAX_CHUNK} this reader "
                       f"accepts: the file is damaged or not a log of crane-sim")
    if size > budget:
        raise LogError(f"the chunks hold more than {MAX_DECOMPRESSED} bytes once decompressed; "
                       f"a log that large is refused")
    if chunk.compression == "zstd":
        import zstandard  # mcap's dependency (the `ros` extra), for a zstd chunk

        # a stream reader stops at `size + 1` bytes whatever the frame header claims
        with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data)) as stream:
            data = stream.read(size + 1)
    elif chunk.compression == "lz4":
        import lz4.frame  # mcap's dependency (the `ros` extra), for an lz4 chunk

        data = lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=size + 1)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise LogError(f"a chunk is compressed with {chunk.compression!r}; expected zstd, lz4 or none")
    if len(data) != size:
        raise ValueError(f"a chunk decompresses to {len(data)} bytes, its record says {size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("a chunk's CRC does not match its content")
    return data


def _chunk_records(data: bytes) -> list:
    records = []
    reader = StreamReader(io.BytesIO(data), skip_magic=True, record_size_limit=MAX_RECORD)
    try:
        for record in reader.records:
            records.append(record)
    except EndOfFile:
        pass  # a chunk's records end with its data: no footer inside
    return records


def _describe(err: BaseException, good: int, size: int) -> str:
    """Why the reading stopped at byte ``good`` of ``size``, in a user's words."""
    if isinstance(err, EndOfFile) and good == size:
        return "the file ends after a whole record, without MCAP's summary and footer: its writer did not close it"
    if isinstance(err, (EndOfFile, struct.error)) or good == size:
        return f"the file is cut short in the record at byte {good}"
    return f"the record at byte {good} is damaged ({type(err).__name__}: {str(err)[:120]})"


def open_log(path: str | os.PathLike, limit: int = MAX_LOG) -> io.BufferedReader:
    """``path`` opened for reading as a log: a regular file of at most ``limit`` bytes, else LogError.

    The checks of crane_model.api.files (a log is too large for its ``read_bytes``, so it is streamed):
    a FIFO would block ``open`` until a writer comes (issue 23, defect 8), a device such as /dev/zero
    never ends, a directory cannot be read.  ``is_regular`` refuses them before anything is opened;
    the file is then opened without blocking and checked again on its descriptor (it could have been
    replaced in between)."""
    name = os.fspath(path)
    shown = name if name.isprintable() and name.strip() else repr(name)  # a NUL, a newline: quoted
    if not is_regular(name):
        if not os.path.lexists(name):
            raise LogError(f"{shown}: no such file; expected an MCAP log")
        try:
            mode = stat.filemode(os.stat(name).st_mode)
        except OSError as err:
            raise LogError(f"{shown}: cannot be read ({err.strerror or type(err).__name__}); "
                           f"expected an MCAP log") from None
        raise LogError(f"{shown}: not a regular file ({mode}); expected an MCAP log file (a FIFO or a device "
                       f"would block or never end, a directory is no log)")
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as err:
        raise LogError(f"{shown}: cannot be read ({err.strerror or type(err).__name__}); expected a readable "
                       f"MCAP log") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise LogError(f"{shown}: not a regular file ({stat.filemode(info.st_mode)}); expected an MCAP log file")
    if info.st_size > limit:
        os.close(fd)
        raise LogError(f"{shown}: too large, {info.st_size} bytes; expected a log of at most {limit} bytes")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_log(path: str | os.PathLike, keep: Callable[[Channel], bool] | None = None) -> LogRead:
    """Read ``path`` as far as it is intact (see the module's docstring); raise :class:`LogError`
    for a file that is not an MCAP log at all."""
    path = Path(path)
    with open_log(path) as f:
        log = LogRead(path, os.fstat(f.fileno()).st_size)
        for item in iter_records(f, log):
            _take(log, item, keep)
    return log


def iter_records(f: io.BufferedReader, log: LogRead) -> Iterator:
    """Every record of the open log ``f`` (those inside chunks one by one, a chunk's records once the
    whole chunk is read) up to the last whole record; ``log``'s ``good_bytes``, ``intact`` and ``damage``
    say how far it went and why it stopped (:func:`read_log`, ``replay --recover``)."""
    head = f.read(len(MAGIC))
    if head != MAGIC:
        what = "empty" if not head else "too short" if len(head) < len(MAGIC) else "not an MCAP file"
        raise LogError(f"{log.path}: {what} (an MCAP file starts with the bytes 89 4D 43 41 50 30 0D 0A)")
    f.seek(0)
    budget = MAX_DECOMPRESSED
    records = iter(StreamReader(f, emit_chunks=True, record_size_limit=MAX_RECORD).records)
    while True:
        try:
            record = next(records)
            if isinstance(record, Chunk):
                data = _open_chunk(record, budget)
                budget -= len(data)
                inner = _chunk_records(data)
            else:
                inner = [record]
        except StopIteration:
            break
        except LogError:
            raise
        except Exception as err:  # noqa: BLE001 - mcap, struct, zstd, lz4 and str decoding each raise
            # their own kind on damaged bytes; whichever it is, the file is intact only up to here
            if not log.intact:  # bytes after a whole footer do not matter
                log.damage = _describe(err, log.good_bytes, log.size)
            break
        log.good_bytes = f.tell()
        yield from inner
        if isinstance(record, Footer):
            log.intact = True
    if not log.intact and log.damage is None:
        log.damage = "the file has no footer"


def _take(log: LogRead, record, keep: Callable[[Channel], bool] | None) -> None:
    if isinstance(record, Schema):
        log.schemas.setdefault(record.id, record)
    elif isinstance(record, Channel):
        log.channels.setdefault(record.id, record)
    elif isinstance(record, Metadata):
        log.metadata.append((record.name, dict(record.metadata)))
    elif isinstance(record, Message):
        channel = log.channels.get(record.channel_id)
        if channel is None:
            return  # a message before its channel: not readable, as in any MCAP reader
        if channel.message_encoding == "cdr" and log.schema_name(channel) == FLOAT64:
            value = _decode_float64(record.data)
            if value is not None:
                times, values = log.floats.setdefault(channel.topic, (array("Q"), array("d")))  # log_time: uint64
                times.append(record.log_time)
                values.append(value)
        if keep is not None and keep(channel):
            log.messages.append((record.channel_id, record.log_time, record.data))
    elif isinstance(record, DataEnd):
        pass


__all__ = ["LogError", "LogRead", "iter_records", "open_log", "read_log", "MAX_LOG", "MAX_CHUNK", "MAX_RECORD"]
