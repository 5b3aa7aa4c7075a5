"""Build ``OffshoreCrane.fmu``: the pythonfmu slave with the core bundled inside.

The core goes into the FMU's resources as ``crane_core_<hash>/crane_model``
and the slave module as ``offshore_crane_<hash>.py``, where ``<hash>`` is a
digest of the bundled sources: two different builds never share module
names in one host process, and a host's own ``crane_model`` is never picked
up by mistake.  ``resources/requirements.txt`` names every runtime
dependency with the version bounds of ``pyproject.toml``.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import sys
import tempfile
from importlib import metadata
from pathlib import Path

import crane_model

from . import offshore_crane

FMU_NAME = f"{offshore_crane.MODEL_NAME}.fmu"
RUNTIME_DEPENDENCIES = ("numpy", "scipy", "numba")  # what the bundled core imports
FALLBACK_BOUNDS = {"numpy": "numpy>=1.26,<3", "scipy": "scipy>=1.11,<2", "numba": "numba>=0.59,<1"}
SCRIPT = Path(offshore_crane.__file__)
CORE = Path(crane_model.__file__).parent


def _core_files() -> list[Path]:
    return sorted(p for p in CORE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)


def build_hash() -> str:
    """Digest of everything bundled: the core's files and the slave script."""
    digest = hashlib.sha256()
    for path in [*_core_files(), SCRIPT]:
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
    return Path(built)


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
