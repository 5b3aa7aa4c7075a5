"""Build ``OffshoreCrane.fmu``: the pythonfmu slave with the core bundled inside.

The core goes into the FMU's resources as ``crane_core_<hash>/crane_model``
and the slave module as ``offshore_crane_<hash>.py``, where ``<hash>`` is a
digest of the bundled sources: two different builds never share module
names in one host process, and a host's own ``crane_model`` is never picked
up by mistake.  ``resources/requirements.txt`` names every runtime
dependency with the version bounds of ``pyproject.toml``.

pythonfmu writes the model description and the Python side; its linux64
library is then replaced by ours, ``native/fmi2_python.c``, compiled here with
the system C compiler (``cc``, or ``$CC``) against the building Python's
headers.  That library enforces FMI 2.0's state machine and answers
``fmi2Error`` where pythonfmu 0.7's can only answer ``fmi2Fatal``, and it keeps
no Python reference twice (README, "The FMU").  The win64 binary stays
pythonfmu's.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

import crane_model

from . import offshore_crane

FMU_NAME = f"{offshore_crane.MODEL_NAME}.fmu"
RUNTIME_DEPENDENCIES = ("numpy", "numba")  # what the bundled core imports
FALLBACK_BOUNDS = {"numpy": "numpy>=1.26,<3", "numba": "numba>=0.59,<1"}
SCRIPT = Path(offshore_crane.__file__)
NATIVE_SOURCE = Path(__file__).resolve().parent / "native" / "fmi2_python.c"
CORE = Path(crane_model.__file__).parent


def _core_files() -> list[Path]:
    return sorted(p for p in CORE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)


def build_hash() -> str:
    """Digest of everything bundled: the core's files and the slave script."""
    digest = hashlib.sha256()
    for path in [*_core_files(), SCRIPT, NATIVE_SOURCE]:
        digest.update(str(path.relative_to(path.parents[1])).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def requirements() -> list[str]:
    """Runtime requirements with version bounds, from the installed project's metadata."""
    try:
        declared = metadata.requires("offshore-crane-sim") or []
    except metadata.PackageNotFoundError:
        declared = []
    found = {}
    for req in declared:
        if "extra ==" in req:
            continue
        name = re.split(r"[<>=!~ ;\[]", req, maxsplit=1)[0].lower()
        if name in RUNTIME_DEPENDENCIES:
            found[name] = req.split(";")[0].replace(" ", "")
    return [found.get(name, FALLBACK_BOUNDS[name]) for name in RUNTIME_DEPENDENCIES]


def build_fmu(out_dir: str | Path = ".") -> Path:
    """Write ``OffshoreCrane.fmu`` into ``out_dir``; returns its path."""
    from pythonfmu.builder import FmuBuilder  # the build tool, not needed at run time

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tag = build_hash()
    package = f"crane_core_{tag}"
    with tempfile.TemporaryDirectory(prefix="offshore_crane_fmu_") as tmp:
        tmp = Path(tmp)
        script = tmp / f"offshore_crane_{tag}.py"
        shutil.copy2(SCRIPT, script)
        bundle = tmp / package
        bundle.mkdir()
        (bundle / "__init__.py").write_text(f'"""crane_model {crane_model.__version__}, bundled for the FMU."""\n')
        shutil.copytree(CORE, bundle / "crane_model", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
        marker = tmp / offshore_crane.PACKAGE_MARKER
        marker.write_text(package + "\n", encoding="utf-8")
        reqs = tmp / "requirements.txt"
        reqs.write_text("\n".join(requirements()) + "\n", encoding="utf-8")
        target = out_dir / FMU_NAME
        if target.exists():
            target.unlink()
        try:
            built = FmuBuilder.build_FMU(script, dest=target, project_files=[bundle, marker, reqs],
                                         canGetAndSetFMUstate=True)
        finally:
            _forget_build_modules(tmp, script.stem, package)
        _replace_linux_library(Path(built), tmp / "native")
    return Path(built)


def compile_native(guid: str, out: Path) -> Path:
    """Compile our FMI 2.0 library for this FMU's ``guid`` into ``out`` (a shared library)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    compiler = os.environ.get("CC", "cc")
    command = [compiler, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-Wno-format-truncation",
               "-fvisibility=hidden",
               f"-I{sysconfig.get_paths()['include']}", f'-DFMU_GUID="{guid}"', "-o", str(out), str(NATIVE_SOURCE)]
    try:
        run = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except FileNotFoundError as exc:
        raise RuntimeError(f"building the FMU needs a C compiler: {compiler!r} not found (set CC)") from exc
    if run.returncode != 0:
        raise RuntimeError(f"compiling {NATIVE_SOURCE.name} failed:\n{' '.join(command)}\n{run.stderr}")
    return out


def _replace_linux_library(fmu: Path, work: Path) -> None:
    """Put our library in place of pythonfmu's ``binaries/linux64`` one, and its source in ``sources/``."""
    with zipfile.ZipFile(fmu) as z:
        entries = [(info, z.read(info)) for info in z.infolist()]
    description = next(data for info, data in entries if info.filename == "modelDescription.xml").decode()
    guid = re.search(r'\bguid="([^"]+)"', description).group(1)
    identifier = re.search(r'<CoSimulation[^>]*\bmodelIdentifier="([^"]+)"', description).group(1)
    library = compile_native(guid, work / f"{identifier}.so")
    replaced = {f"binaries/linux64/{identifier}.so": library.read_bytes(),
                f"sources/{NATIVE_SOURCE.name}": NATIVE_SOURCE.read_bytes()}
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in entries:
            if info.filename not in replaced:
                z.writestr(info, data)
        for name, data in replaced.items():
            z.writestr(name, data)


def _forget_build_modules(folder: Path, module: str, package: str) -> None:
    """The builder imports the slave from the build folder; drop those modules so that an
    FMU loaded later in this process imports its own copy, not the deleted build folder's."""
    for name in list(sys.modules):
        if name == module or name == package or name.startswith(package + "."):
            del sys.modules[name]
    sys.path[:] = [p for p in sys.path if Path(p) != folder]


def variable_table_markdown() -> str:
    """The FMU's variables as a Markdown table, from the signal table (the README's FMU table)."""
    from crane_model.signals import INPUTS, OUTPUTS, PARAMETERS

    def cell(text: object) -> str:
        return str(text).replace("|", "\\|")

    def bounds(sig) -> str:
        if sig.kind == "string":
            return ", ".join(sig.choices) if sig.choices else "-"
        if sig.kind == "bool":
            return "-"
        lo = "" if sig.minimum == float("-inf") else f"{sig.minimum:g}"
        hi = "" if sig.maximum == float("inf") else f"{sig.maximum:g}"
        return f"{lo} .. {hi}" if (lo or hi) else "-"

    kinds = {"real": "Real", "bool": "Boolean", "string": "String"}
    lines = ["| name | causality | type | unit | start | range | meaning |", "|---|---|---|---|---|---|---|"]
    for causality, table in (("parameter", PARAMETERS), ("input", INPUTS), ("output", OUTPUTS)):
        for sig in table:
            if causality == "output":
                start = "-"
            else:
                start = f'"{sig.default}"' if sig.kind == "string" else f"{sig.default:g}"
            lines.append(f"| `{sig.name}` | {causality} | {kinds[sig.kind]} | {cell(sig.unit or '-')} | {cell(start)} "
                         f"| {cell(bounds(sig))} | {cell(sig.description)} |")
    return "\n".join(lines) + "\n"
