"""The build cache (fmu/build_cache.py): a build of the same inputs is a copy, any changed input is a new
build, a bad entry is rebuilt, concurrent builds of one key build once, and a cache that cannot be used
never stops a build."""

from __future__ import annotations

import threading
import time
import zipfile
from pathlib import Path

import pytest

from fmu import build_cache
from fmu.build import build_fmu


def _fake_build(calls: list[Path], name: str = "X.fmu", seconds: float = 0.0):
    def build(folder: Path) -> Path:
        calls.append(folder)
        time.sleep(seconds)
        folder.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(folder / name, "w") as z:
            z.writestr("modelDescription.xml", f"<build {len(calls)}/>")
        return folder / name

    return build


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    root = tmp_path / "cache"
    monkeypatch.setenv(build_cache.ENV, str(root))
    return root


def test_the_same_key_builds_once_and_copies_the_same_bytes(cache, tmp_path):
    calls: list[Path] = []
    first = build_cache.cached("kind", "k1", "X.fmu", tmp_path / "a", _fake_build(calls))
    logged: list[str] = []
    second = build_cache.cached("kind", "k1", "X.fmu", tmp_path / "b", _fake_build(calls), log=logged.append)
    assert len(calls) == 1
    assert first == tmp_path / "a" / "X.fmu" and second == tmp_path / "b" / "X.fmu"
    assert first.read_bytes() == second.read_bytes()
    assert "from the build cache" in logged[0] and "--no-cache" in logged[0]
    build_cache.cached("kind", "k2", "X.fmu", tmp_path / "c", _fake_build(calls))  # another key: a build
    assert len(calls) == 2


def test_off_and_no_cache_build_every_time_and_store_nothing(cache, tmp_path, monkeypatch):
    calls: list[Path] = []
    build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", _fake_build(calls), use_cache=False)
    build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", _fake_build(calls), use_cache=False)
    monkeypatch.setenv(build_cache.ENV, "off")
    build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", _fake_build(calls))
    assert len(calls) == 3 and not cache.exists()


def test_a_damaged_entry_is_rebuilt(cache, tmp_path):
    calls: list[Path] = []
    build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", _fake_build(calls))
    (cache / "kind-k" / "X.fmu").write_bytes(b"not a zip")  # a disk error, a hand edit
    out = build_cache.cached("kind", "k", "X.fmu", tmp_path / "b", _fake_build(calls))
    assert len(calls) == 2 and zipfile.is_zipfile(out)


def test_a_failed_build_leaves_no_entry(cache, tmp_path):
    def failing(folder: Path) -> Path:
        folder.mkdir(parents=True)
        (folder / "X.fmu").write_bytes(b"half")
        raise RuntimeError("compiling failed")

    with pytest.raises(RuntimeError, match="compiling failed"):
        build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", failing)
    assert not (cache / "kind-k").exists() and not (tmp_path / "a" / "X.fmu").exists()
    assert [p.name for p in cache.iterdir()] == ["kind-k.lock"]  # no half-built folder left behind


def test_concurrent_builds_of_one_key_build_once(cache, tmp_path):
    calls: list[Path] = []
    build = _fake_build(calls, seconds=0.5)
    outs: list[Path] = []
    threads = [threading.Thread(target=lambda i=i: outs.append(
        build_cache.cached("kind", "k", "X.fmu", tmp_path / f"o{i}", build))) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert len(calls) == 1 and len(outs) == 3
    assert len({p.read_bytes() for p in outs}) == 1


def test_an_unwritable_cache_is_not_an_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache's folder would go")
    monkeypatch.setenv(build_cache.ENV, str(blocker / "cache"))
    calls: list[Path] = []
    out = build_cache.cached("kind", "k", "X.fmu", tmp_path / "a", _fake_build(calls))
    assert len(calls) == 1 and zipfile.is_zipfile(out)


def test_old_entries_beyond_keep_are_pruned(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(build_cache, "KEEP", 2)
    calls: list[Path] = []
    for key in ("k1", "k2", "k3"):
        build_cache.cached("kind", key, "X.fmu", tmp_path / key, _fake_build(calls))
        time.sleep(0.02)  # distinct modification times
    build_cache.cached("other", "k1", "X.fmu", tmp_path / "other", _fake_build(calls))
    assert sorted(p.name for p in cache.iterdir() if p.is_dir()) == ["kind-k2", "kind-k3", "other-k1"]


def test_the_key_changes_with_every_input(tmp_path, monkeypatch):
    core = tmp_path / "crane_model"
    core.mkdir()
    (core / "dynamics.py").write_text("x = 1\n")
    (core / "__pycache__").mkdir()
    monkeypatch.setattr(build_cache, "CORE", core)
    base = build_cache.build_key("native", 2, "host")
    assert build_cache.build_key("native", 2, "host") == base  # deterministic
    assert build_cache.build_key("native", 3, "host") != base  # an argument
    assert build_cache.build_key("crane", 2, "host") != base  # the kind
    (core / "__pycache__" / "dynamics.nbi").write_bytes(b"cache")
    assert build_cache.build_key("native", 2, "host") == base  # numba's cache is not a source
    (core / "dynamics.py").write_text("x = 2\n")
    assert build_cache.build_key("native", 2, "host") != base  # a source
    (core / "dynamics.py").write_text("x = 1\n")
    (core / "apps").mkdir()
    (core / "apps" / "cli.py").write_text("c = 1\n")
    assert build_cache.build_key("native", 2, "host") == base  # an application: no FMU carries it
    assert build_cache.bundled_core_files() == [Path("dynamics.py")]
    adapter = tmp_path / "fmu"
    adapter.mkdir()
    (adapter / "native_build.py").write_text("a = 1\n")
    (adapter / "offshore_crane.py").write_text("b = 1\n")
    monkeypatch.setattr(build_cache, "ADAPTER", adapter)
    only = build_cache.build_key("kernels", "host", adapter=("native_build.py",))
    every = build_cache.build_key("native", 2, "host")
    (adapter / "offshore_crane.py").write_text("b = 2\n")  # not the kernels' object's
    assert build_cache.build_key("kernels", "host", adapter=("native_build.py",)) == only
    assert build_cache.build_key("native", 2, "host") != every
    (adapter / "native_build.py").write_text("a = 2\n")
    assert build_cache.build_key("kernels", "host", adapter=("native_build.py",)) != only
    monkeypatch.setattr(build_cache.metadata, "version", lambda tool: "0.0-other")
    assert build_cache.build_key("native", 2, "host") != every  # a tool's version


def test_a_second_build_of_the_same_sources_is_the_sessions_fmu(fmu_path, tmp_path):
    started = time.perf_counter()
    again = build_fmu(tmp_path)
    assert time.perf_counter() - started < 10.0  # a copy, not 1-3 min of compiling
    assert again.read_bytes() == Path(fmu_path).read_bytes()
