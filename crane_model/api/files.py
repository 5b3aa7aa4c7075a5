"""One guarded reader for every file a user hands the project (spec, sweep, RAO, scatter and metocean
tables, logs): regular files only, a stated size limit, text that must be UTF-8 without NUL bytes,
TOML whose nesting cannot exhaust the interpreter's stack.

Why: a FIFO or a device (``/dev/zero``) as an input blocks a process or eats memory without bound, and
a binary file surfaces as a ``UnicodeDecodeError`` traceback instead of a message. Every refusal is an
:class:`~crane_model.errors.InputError` that names the file, what it was read as, what was found and
what was expected. Only the standard library.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["check_out_dir", "is_regular", "read_bytes", "read_text", "read_toml", "written_whole"]

NOT_OUTPUT = (Path("/proc"), Path("/sys"), Path("/dev"))  # pseudo file systems: never an output folder


def read_bytes(path: str | os.PathLike, *, what: str, limit: int) -> bytes:
    """The bytes of the regular file ``path`` of at most ``limit`` bytes; ``what`` names the file's role
    in messages (e.g. "sweep file")."""
    name = os.fspath(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except (OSError, ValueError) as err:  # ValueError: a NUL byte in the name
        raise InputError(f"`{what}`: cannot be read, got {name!r}; expected a readable file "
                         f"({getattr(err, 'strerror', None) or err})") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise InputError(f"`{what}`: not a regular file, got {name!r} ({stat.filemode(info.st_mode)}); "
                         f"expected a regular file (a FIFO or a device would block or never end)")
    with os.fdopen(fd, "rb") as file:
        if info.st_size > limit:
            raise InputError(f"`{what}`: too large, got {name!r} of {info.st_size} bytes; expected at most "
                             f"{limit} bytes")
        try:
            data = file.read(limit + 1)  # a file that grows while it is read is still bounded
        except OSError as err:
            raise InputError(f"`{what}`: cannot be read, got {name!r}; expected a readable file "
                             f"({err.strerror or type(err).__name__})") from None
    if len(data) > limit:
        raise InputError(f"`{what}`: too large, got {name!r} of more than {limit} bytes; expected at most "
                         f"{limit} bytes")
    return data


def read_text(path: str | os.PathLike, *, what: str, limit: int) -> str:
    """:func:`read_bytes` decoded as UTF-8 text (a NUL byte or an invalid sequence: not text)."""
    data = read_bytes(path, what=what, limit=limit)
    nul = data.find(b"\x00")
    if nul >= 0:
        raise InputError(f"`{what}`: binary data, got {os.fspath(path)!r} with a NUL byte at offset {nul}; "
                         f"expected UTF-8 text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"`{what}`: not UTF-8 text, got {os.fspath(path)!r} ({err.reason} at byte "
                         f"{err.start}); expected UTF-8 text") from None


def read_toml(path: str | os.PathLike, *, what: str, limit: int) -> dict[str, Any]:
    """:func:`read_text` parsed as TOML; a syntax error or nesting too deep for the parser is refused."""
    text = read_text(path, what=what, limit=limit)
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise InputError(f"`{what}`: nested too deep, got {os.fspath(path)!r}; expected tables and lists a "
                         f"few levels deep") from None
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"`{what}`: not TOML, got {os.fspath(path)!r}; expected a TOML file ({err})") from None


def is_regular(path: str | os.PathLike) -> bool:
    """True for an existing regular file (no FIFO, device or directory), without opening it."""
    try:
        return stat.S_ISREG(Path(path).stat().st_mode)
    except (OSError, ValueError):  # ValueError: a NUL byte in the name
        return False


@contextlib.contextmanager
def written_whole(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer the format from it work),
    moved onto ``path`` by ``os.replace`` when the block ends, removed when it raises: a reader sees the
    old file or the whole new one, never a part, whatever stops the writer (issue 23: a command ended
    by SIGTERM leaves what it had written readable)."""
    target = Path(path)
    temporary = target.with_name(f".{target.stem}.{os.getpid()}.partial{target.suffix}")
    try:
        yield temporary
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise


def check_out_dir(out_dir: str | os.PathLike, *, create: bool = True, inside: str = "") -> Path:
    """``out_dir`` ready for a command's results (``--out`` of every command): a directory (with
    ``create``, made with its parents when missing, and its folder ``inside`` too; without, the nearest
    existing ancestor must be a writable directory), writable, not a regular file, not under /proc, /sys
    or /dev; else :class:`InputError`. Returns the resolved path."""
    name = os.fspath(out_dir)
    expected = "a writable directory (created when missing)"
    if not name.strip():  # Path("") is the working directory: an empty --out is a mistake, not "here"
        raise InputError(f"`--out`: empty, got {name!r}; expected {expected}")
    try:
        path = Path(name).resolve()
    except (OSError, ValueError, RuntimeError) as err:
        raise InputError(f"`--out`: not a usable path, got {name!r} ({err}); expected {expected}") from None
    if any(path == root or root in path.parents for root in NOT_OUTPUT):
        raise InputError(f"`--out`: under a pseudo file system, got {name!r}; expected {expected} on a real "
                         f"file system (not under /proc, /sys or /dev)")
    existing = path
    try:
        while not existing.exists():
            existing = existing.parent
        is_dir = existing.is_dir()
    except (OSError, ValueError) as err:
        raise InputError(f"`--out`: not a usable path, got {name!r} ({err}); expected {expected}") from None
    if not is_dir:
        what = "not a directory" if existing == path else f"{str(existing)!r} is not a directory"
        raise InputError(f"`--out`: {what}, got {name!r}; expected {expected}")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"`--out`: not writable ({str(existing)!r}), got {name!r}; expected {expected}")
    if create:
        try:
            (path / inside).mkdir(parents=True, exist_ok=True)
        except (OSError, ValueError) as err:
            raise InputError(f"`--out`: cannot be created, got {name!r} "
                             f"({getattr(err, 'strerror', None) or err}); expected {expected}") from None
        if not os.access(path / inside, os.W_OK | os.X_OK):
            raise InputError(f"`--out`: not writable ({str(path / inside)!r}), got {name!r}; expected {expected}")
    return path
