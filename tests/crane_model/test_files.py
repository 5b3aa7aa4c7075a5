"""The guarded file reader refuses what would block, exhaust memory or raise a traceback, by name."""

from __future__ import annotations

import os
import time

import pytest

from crane_model.api.files import is_regular, read_bytes, read_text, read_toml
from crane_model.errors import InputError


def test_a_regular_file_within_the_limit_is_read(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text('x = 1\n[t]\ny = "é"\n', encoding="utf-8")
    assert read_bytes(path, what="sweep file", limit=100) == path.read_bytes()
    assert read_toml(path, what="sweep file", limit=100) == {"x": 1, "t": {"y": "é"}}
    assert is_regular(path) and not is_regular(tmp_path) and not is_regular(tmp_path / "missing")


def test_a_fifo_is_refused_at_once_without_a_writer(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    start = time.monotonic()
    with pytest.raises(InputError, match=r"`sweep file`: not a regular file.*fifo"):
        read_text(fifo, what="sweep file", limit=1000)
    assert time.monotonic() - start < 1.0  # not waiting for a writer


def test_a_device_and_a_directory_are_refused(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        read_bytes("/dev/zero", what="RAO file", limit=10**6)
    with pytest.raises(InputError, match="not a regular file"):
        read_bytes(tmp_path, what="RAO file", limit=10**6)
    with pytest.raises(InputError, match="cannot be read.*No such file"):
        read_bytes(tmp_path / "missing.csv", what="RAO file", limit=10**6)


def test_the_size_limit_names_the_size(tmp_path):
    path = tmp_path / "big.csv"
    path.write_bytes(b"1," * 600)
    with pytest.raises(InputError, match=r"too large.*1200 bytes; expected at most 1000 bytes"):
        read_bytes(path, what="scatter file", limit=1000)


def test_binary_and_mis_encoded_text_are_refused_by_name(tmp_path):
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"dof,omega\x00\x01\x02")
    with pytest.raises(InputError, match=r"`RAO file`: binary data.*NUL byte at offset 9"):
        read_text(binary, what="RAO file", limit=1000)
    latin = tmp_path / "latin.csv"
    latin.write_bytes("caf\xe9".encode("latin-1"))
    with pytest.raises(InputError, match=r"not UTF-8 text.*byte 3"):
        read_text(latin, what="RAO file", limit=1000)


def test_toml_too_deep_or_broken_is_refused(tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    with pytest.raises(InputError, match="nested too deep"):
        read_toml(deep, what="sweep file", limit=10**6)
    broken = tmp_path / "broken.toml"
    broken.write_text("x = = 1\n")
    with pytest.raises(InputError, match="not TOML"):
        read_toml(broken, what="sweep file", limit=10**6)
