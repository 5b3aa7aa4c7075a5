"""numba's cache key (crane_model/kernels/jit.py): cache files written under another key are removed before
numba reads their index, which would otherwise unpickle argument types that may no longer exist."""

from __future__ import annotations

from pathlib import Path

from crane_model.kernels import jit


def _package(tmp_path: Path) -> Path:
    package = tmp_path / "crane_model"
    for folder in (package / "kernels" / "__pycache__", package / "sea" / "__pycache__"):
        folder.mkdir(parents=True)
        (folder / "dynamics.evaluate-12.py311.nbi").write_bytes(b"an index naming a removed class")
        (folder / "dynamics.evaluate-12.py311.1.nbc").write_bytes(b"code")
        (folder / "dynamics.cpython-311.pyc").write_bytes(b"bytecode")
    return package


def test_cache_files_of_no_key_or_another_key_are_removed_and_the_key_written(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    package = _package(tmp_path)
    jit.drop_stale_cache(package)
    assert sorted(p.name for p in package.rglob("*") if p.is_file()) == [
        "dynamics.cpython-311.pyc", "dynamics.cpython-311.pyc", jit.CACHE_KEY_FILE]
    assert (package / "kernels" / "__pycache__" / jit.CACHE_KEY_FILE).read_text().strip() == jit.CACHE_KEY
    (package / "kernels" / "__pycache__" / jit.CACHE_KEY_FILE).write_text("an older key\n")
    (package / "kernels" / "__pycache__" / "x.nbi").write_bytes(b"old")
    jit.drop_stale_cache(package)
    assert not (package / "kernels" / "__pycache__" / "x.nbi").exists()


def test_cache_files_of_this_key_stay(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    package = _package(tmp_path)
    (package / "kernels" / "__pycache__" / jit.CACHE_KEY_FILE).write_text(jit.CACHE_KEY + "\n")
    jit.drop_stale_cache(package)
    assert len(list(package.rglob("*.nb[ic]"))) == 4


def test_a_numba_cache_dir_of_the_users_own_is_left_alone(tmp_path, monkeypatch):
    package = _package(tmp_path)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    jit.drop_stale_cache(package)
    assert len(list(package.rglob("*.nb[ic]"))) == 4

