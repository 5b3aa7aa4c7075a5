"""A cache of built FMUs, keyed by everything a build reads, so that the same sources build once per machine.

A Python FMU's build compiles the bundled core's kernels (1-3 min of one core) and a native one compiles
them to object code: ``make demo``, ``crane-sim build-fmu`` run twice and the test suite would otherwise
repeat that for identical sources. :func:`cached` keeps each built FMU under a key that hashes the kind
of build and its arguments, every file of the core and of this adapter (the sources, the C layer, the
build scripts), and the tools the build used (Python, numpy, numba, llvmlite, pythonfmu, FMPy's FMI
headers, the C compiler, the host CPU numba compiles for). Any change to any of them is another key, so a
hit is the same bytes a fresh build of the same inputs would give, up to pythonfmu's build-time GUID.

Where: ``$CRANE_SIM_BUILD_CACHE``, else ``$XDG_CACHE_HOME/offshore-crane-sim/builds`` (``~/.cache/...``);
``CRANE_SIM_BUILD_CACHE=off`` or ``crane-sim build-fmu --no-cache`` builds afresh and stores nothing.
Concurrent builds of one key (two test workers, two shells) take a file lock: the first builds, the
others wait and copy. An entry is written whole (a temporary folder renamed into place), checked as a
zip before it is served, and the oldest entries of a kind beyond :data:`KEEP` are removed. A cache that
cannot be written (a read-only home) is not an error: the build runs as without one.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

import llvmlite.binding as llvm  # numba's code generator (numba's dependency, loaded with it)

import crane_model
from crane_model.api.files import written_whole

ENV = "CRANE_SIM_BUILD_CACHE"
KEEP = 6  # entries kept per kind: a few source versions (branches, bisecting) without growing forever
TOOLS = ("numpy", "numba", "llvmlite", "pythonfmu", "fmpy")  # their versions change what a build writes
ADAPTER = Path(__file__).resolve().parent
CORE = Path(crane_model.__file__).resolve().parent


def cache_dir() -> Path | None:
    """The cache's folder, or None when it is turned off."""
    configured = os.environ.get(ENV, "").strip()
    if configured.lower() == "off":
        return None
    if configured:
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or Path.home() / ".cache"
    return Path(base) / "offshore-crane-sim" / "builds"


# the applications (crane-sim's commands, sweeps, paper, verification, reports): no FMU carries or
# calls them, so an edit of a command or a report rebuilds no FMU (docs/architecture.md's layers)
NOT_BUNDLED = ("apps",)


def _files(root: Path) -> Iterator[Path]:
    return (p for p in sorted(root.rglob("*")) if p.is_file() and "__pycache__" not in p.parts
            and not (root == CORE and p.relative_to(root).parts[0] in NOT_BUNDLED))


def bundled_core_files() -> list[Path]:
    """The files of ``crane_model`` that an FMU carries or compiles (all but :data:`NOT_BUNDLED`), relative
    to the package's folder."""
    return [path.relative_to(CORE) for path in _files(CORE)]


def _compiler() -> str:
    compiler = os.environ.get("CC", "cc")
    try:
        run = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30)
        return f"{compiler}: {run.stdout.splitlines()[0] if run.stdout else run.returncode}"
    except (OSError, subprocess.SubprocessError):
        return f"{compiler}: not found"  # the build itself will say so


def _host_cpu() -> str:
    """The host's CPU and its features: numba's cache is valid for this CPU only."""
    return f"{llvm.get_host_cpu_name()} {llvm.get_host_cpu_features().flatten()}"


def build_key(kind: str, *arguments: object, adapter: tuple[str, ...] | None = None) -> str:
    """The digest of a build of ``kind`` with ``arguments``: every input named in the module docstring.
    ``adapter``: the adapter's files the build reads, when not all of them (the native kernels' object
    reads the core and fmu/native_build.py only, so an edit of the Python FMU does not recompile it)."""
    digest = hashlib.sha256()

    def add(text: str | bytes) -> None:
        data = text if isinstance(text, bytes) else text.encode()
        digest.update(len(data).to_bytes(8, "little"))
        digest.update(data)

    add(kind)
    for argument in arguments:
        add(repr(argument))
    for root in (CORE, ADAPTER):
        for path in _files(root):
            if root is ADAPTER and adapter is not None and path.relative_to(ADAPTER).as_posix() not in adapter:
                continue
            add(path.relative_to(root.parent).as_posix())
            add(path.read_bytes())
    add(sys.version)
    add(platform.machine())
    add(_host_cpu())
    add(_compiler())
    for tool in TOOLS:
        try:
            add(f"{tool} {metadata.version(tool)}")
        except metadata.PackageNotFoundError:
            add(f"{tool} absent")
    try:  # the FMU's requirements.txt comes from the project's metadata
        add("\n".join(metadata.requires("offshore-crane-sim") or []))
    except metadata.PackageNotFoundError:
        add("not installed")
    return digest.hexdigest()[:20]


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path, "a+b") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _valid(archive: Path, member: str) -> bool:
    try:
        with zipfile.ZipFile(archive) as z:
            return member in z.namelist()
    except (OSError, zipfile.BadZipFile):
        return False


def _copy_out(source: Path, target: Path) -> Path:
    with written_whole(target) as partial:
        shutil.copyfile(source, partial)
    return target


def _prune(root: Path, kind: str, keep: str) -> None:
    entries = sorted((p for p in root.glob(f"{kind}-*") if p.is_dir() and p.name != keep),
                     key=lambda p: p.stat().st_mtime, reverse=True)
    for entry in entries[KEEP - 1:]:
        lock = root / f"{entry.name}.lock"
        with open(lock, "a+b") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)  # in use: leave it for the next prune
            except BlockingIOError:
                continue
            shutil.rmtree(entry, ignore_errors=True)
            fcntl.flock(handle, fcntl.LOCK_UN)  # the lock file stays: another process may hold it open


def cached(kind: str, key: str, name: str, out_dir: Path, build: Callable[[Path], Path],
           log: Callable[[str], None] | None = None, use_cache: bool = True,
           member: str = "modelDescription.xml") -> Path:
    """``out_dir / name``: copied from the cache entry ``kind-key`` when there is one, else made by
    ``build(folder)`` (which writes ``folder / name`` and returns its path), stored, and copied out.
    ``name`` is a zip archive (an FMU, unless told otherwise) holding ``member``: an entry that is not
    is rebuilt."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    root = cache_dir() if use_cache else None
    if root is not None:
        try:
            root.mkdir(parents=True, exist_ok=True)
            lock = root / f"{kind}-{key}.lock"
            lock.touch()
        except OSError:
            root = None  # an unwritable cache: build as without one
    if root is None:
        return build(out_dir)
    entry = root / f"{kind}-{key}"
    with _locked(lock):
        if (entry / name).is_file() and _valid(entry / name, member):
            os.utime(entry)  # recently used: kept by the prune
            if log:
                log(f"{name} from the build cache ({entry}); --no-cache to build it afresh")
            return _copy_out(entry / name, out_dir / name)
        shutil.rmtree(entry, ignore_errors=True)  # absent, or not a whole FMU
        with tempfile.TemporaryDirectory(prefix=f".{kind}-", dir=root) as tmp:
            built = build(Path(tmp) / "fmu")
            staged = Path(tmp) / "entry"
            staged.mkdir()
            shutil.copyfile(built, staged / name)
            os.replace(staged, entry)
        _prune(root, kind, entry.name)
        return _copy_out(entry / name, out_dir / name)


__all__ = ["ENV", "NOT_BUNDLED", "build_key", "bundled_core_files", "cache_dir", "cached"]
