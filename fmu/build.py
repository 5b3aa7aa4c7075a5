"""Build ``OffshoreCrane.fmu``: the pythonfmu slave with the core bundled inside.

The core goes into the FMU's resources as ``crane_core_<hash>/crane_model``,
the FMI layer the slave imports (``FMI_LAYER``: ``core``, ``units``,
``state_bytes``, ``bridge``) as ``crane_core_<hash>/fmu`` and the slave module
as ``offshore_crane_<hash>.py``, where ``<hash>`` is a digest of the bundled
sources: two different builds never share module names in one host process,
and a host's own ``crane_model`` or ``fmu`` is never picked up by mistake.
The slave module is the source's with its one import of the layer, ``from fmu
import ...``, pointed at the bundle's copy (``bundle_script``); the layer's
modules import each other relatively and ``core`` finds the core beside them.
``resources/requirements.txt`` names every runtime dependency with the
version bounds of ``pyproject.toml``.

The bundled core carries its numba cache: the build runs the slave once in a
process of its own (``_warm_kernels``), which compiles the kernels into
``__pycache__`` next to the bundled sources.  numba checks a cache against the
sources' modification times, which unzipping does not keep, so the build sets
every source's time to one stamp (``resources/crane_core_stamp.txt``) and the
slave sets them back before it imports the core.  A host that unzips the FMU
anew for every run (FMPy's ``simulate_fmu`` does) then loads the kernels in
seconds instead of compiling them for half a minute; on another CPU or numba
version numba finds the cache stale and compiles as before.

pythonfmu writes the model description and the Python side; its linux64
library is then replaced by ours, ``native/fmi2_python.c``, compiled here with
the system C compiler (``cc``, or ``$CC``) against the building Python's
headers.  That library enforces FMI 2.0's state machine and answers
``fmi2Error`` where pythonfmu 0.7's can only answer ``fmi2Fatal``, and it keeps
no Python reference twice (README, "The FMU").  The win64 binary stays
pythonfmu's.

``build_fmu(..., fmi_version=3)`` writes ``OffshoreCrane-fmi3.fmu`` (``fmu3_from``): the FMI 2.0 FMU's
resources, an FMI 3.0 model description from the same signal table (``description``) and our
FMI 3.0 library, ``native/fmi3_python.c``, compiled against the FMI 3.0 headers FMPy ships; both
libraries share ``native/fmi_python.h``.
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
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import crane_model
from crane_model.api.files import written_whole
from crane_model.signals import INPUTS, OUTPUTS, PARAMETERS

from . import core, offshore_crane
from .build_cache import build_key, bundled_core_files, cached
from .description import fmi3_description

FMU_NAME = f"{offshore_crane.MODEL_NAME}.fmu"
RUNTIME_DEPENDENCIES = ("numpy", "numba")  # what the bundled core imports
FALLBACK_BOUNDS = {"numpy": "numpy>=1.26,<3", "numba": "numba>=0.59,<1"}
SCRIPT = Path(offshore_crane.__file__)
# the FMI layer's modules the slaves import (offshore_crane.py, vessel.py), bundled as crane_core_<hash>/fmu
FMI_LAYER = tuple(Path(__file__).resolve().parent / name for name in ("core.py", "units.py", "state_bytes.py",
                                                                     "bridge.py"))
NATIVE = Path(__file__).resolve().parent / "native"
NATIVE_SOURCE = NATIVE / "fmi2_python.c"
NATIVE_SOURCE3 = NATIVE / "fmi3_python.c"
NATIVE_HEADER = NATIVE / "fmi_python.h"  # what both libraries share
MACHINE_HEADER = NATIVE / "fmi_machine.h"  # the state machine, the native FMU's too; fmi_python.h includes it
LIVE_HEADER = NATIVE / "live_instances.h"  # fmi_machine.h includes it
C_HEADERS = (NATIVE_HEADER, MACHINE_HEADER, LIVE_HEADER)  # the libraries' headers, shipped in sources/
FMU3_NAME = f"{offshore_crane.MODEL_NAME}-fmi3.fmu"
FMI3_PLATFORM = "x86_64-linux"  # FMI 3.0's name of the platform FMI 2.0 calls linux64
CORE = Path(crane_model.__file__).parent
PACKAGE_MARKER = "crane_core_package.txt"  # names the bundled package, for tools that look inside an FMU
LAYER_IMPORT = "from fmu import "  # the slave scripts' one import of the layer, which bundle_script points
SOURCE_STAMP = 1_700_000_000  # s since 1970: the bundled sources' modification time, which numba's cache checks


def _core_files() -> list[Path]:
    """The sources of the package ``bundle_core`` writes, ``crane_core_<hash>``: the core's and the FMI layer's."""
    return [*sorted(p for p in CORE.rglob("*") if p.is_file() and "__pycache__" not in p.parts), *FMI_LAYER]


def build_hash() -> str:
    """Digest of everything bundled: the core's files, the FMI layer, the slave script and our libraries' C."""
    digest = hashlib.sha256()
    for path in [*_core_files(), SCRIPT, NATIVE_SOURCE, NATIVE_SOURCE3, *C_HEADERS]:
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


def build_fmu(out_dir: str | Path = ".", fmi_version: int = 2, *, use_cache: bool = True,
              log: Callable[[str], None] | None = None) -> Path:
    """Write ``OffshoreCrane.fmu`` (FMI 2.0) or ``OffshoreCrane-fmi3.fmu`` (``fmi_version=3``, FMI 3.0) into
    ``out_dir``; returns its path. A build of the same sources and tools is copied from the build cache
    (fmu/build_cache.py) unless ``use_cache`` is False; ``log`` is told when it is. The vessel's FMU is
    fmu/vessel_build.py's."""
    if fmi_version not in (2, 3):
        raise ValueError(f"`fmi_version`: no such FMI version, got {fmi_version!r}; expected 2 or 3")
    if fmi_version == 3:  # made of the FMI 2.0 build: the same slave, core and numba cache
        with tempfile.TemporaryDirectory(prefix="offshore_crane_fmu3_") as tmp:
            return fmu3_from(build_fmu(tmp, use_cache=use_cache, log=log), Path(out_dir))
    return cached("crane", build_key("crane"), FMU_NAME, Path(out_dir), _build_crane_fmu, log, use_cache)


def bundle_core(folder: Path, tag: str) -> tuple[str, list[Path]]:
    """Copy the core and the FMI layer into ``folder`` as the package ``crane_core_<tag>`` (``crane_model``
    and ``fmu`` in it, fmu/core.py says why) with the markers beside it (the package's name, for tools that
    look inside an FMU; the sources' time stamp, which ``core`` restores; the requirements); returns the
    package's name and the project files to hand to pythonfmu's builder (the package first)."""
    package = f"crane_core_{tag}"
    bundle = folder / package
    bundle.mkdir()
    (bundle / "__init__.py").write_text(f'"""crane_model {crane_model.__version__} and its FMI layer, bundled for '
                                        'the FMU."""\n')
    for path in bundled_core_files():  # the build key's files exactly: the applications stay out
        target = bundle / "crane_model" / path
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(CORE / path, target)
    (bundle / "fmu").mkdir()
    (bundle / "fmu" / "__init__.py").write_text('"""The FMI layer the slave imports (fmu/build.py, FMI_LAYER)."""\n')
    for path in FMI_LAYER:
        shutil.copy2(path, bundle / "fmu" / path.name)
    files = [bundle]
    for name, text in ((PACKAGE_MARKER, package), (core.STAMP_MARKER, str(SOURCE_STAMP)),
                       ("requirements.txt", "\n".join(requirements()))):
        (folder / name).write_text(text + "\n", encoding="utf-8")
        files.append(folder / name)
    return package, files


def bundle_script(source: Path, target: Path, package: str) -> None:
    """Write the slave script ``source`` as ``target`` with its import of the FMI layer (``LAYER_IMPORT``, one
    line) pointed at the bundle's copy, ``package``.fmu (``bundle_core``): the rest of it is the same bytes."""
    lines = source.read_text(encoding="utf-8").splitlines(keepends=True)
    imports = [i for i, line in enumerate(lines) if line.startswith(LAYER_IMPORT)]
    if len(imports) != 1:
        raise RuntimeError(f"{source.name}: expected one line starting {LAYER_IMPORT!r}, found {len(imports)}")
    lines[imports[0]] = lines[imports[0]].replace(LAYER_IMPORT, f"from {package}.fmu import ", 1)
    target.write_text("".join(lines), encoding="utf-8")


def build_with_bundle(out_dir: Path, source: Path, stem: str, tag: str, fmu_name: str, *,
                      prepare: Callable[[Path, Path, Path], None] | None = None,
                      carried: Callable[[Path, Path], dict[str, bytes]] | None = None,
                      integers: bool = False) -> Path:
    """Both Python FMUs' build: the slave script ``source`` as ``<stem>_<tag>.py`` beside the bundled core
    (``bundle_core``) in a temporary folder, ``prepare(folder, script, bundle)``, pythonfmu's builder,
    then our library in place of pythonfmu's with the files ``carried(folder, bundle)`` names
    (``replace_linux_library``; ``integers``: the slave answers Integer calls). Writes
    ``out_dir/fmu_name`` whole or not at all; returns its path."""
    from pythonfmu.builder import FmuBuilder  # the build tool, not needed at run time

    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"{stem}_fmu_") as tmp:
        folder = Path(tmp)
        script = folder / f"{stem}_{tag}.py"
        package, project_files = bundle_core(folder, tag)
        bundle_script(source, script, package)
        bundle = project_files[0]
        if prepare is not None:
            prepare(folder, script, bundle)
        target = out_dir / fmu_name
        with written_whole(target) as partial:  # the old FMU or the whole new one, never pythonfmu's half
            try:
                built = FmuBuilder.build_FMU(script, dest=partial, project_files=project_files,
                                             canGetAndSetFMUstate=True, canSerializeFMUstate=True)
            finally:
                forget_build_modules(folder, script.stem, package)
            extra = carried(folder, bundle) if carried is not None else {}
            replace_linux_library(Path(built), folder / "native", extra, integers=integers)
    return target


def _numba_cache(folder: Path, bundle: Path) -> dict[str, bytes]:
    """The bundled kernels' numba cache (``_warm_kernels`` compiled it): pythonfmu leaves every
    __pycache__ out, so it goes into the FMU with our library."""
    return {f"resources/{path.relative_to(folder).as_posix()}": path.read_bytes()
            for path in crane_model.cache_files(bundle / "crane_model")}


def _build_crane_fmu(out_dir: Path) -> Path:
    return build_with_bundle(out_dir, SCRIPT, "offshore_crane", build_hash(), FMU_NAME,
                             prepare=lambda folder, script, bundle: _warm_kernels(folder, script.stem, bundle),
                             carried=_numba_cache)


# run in a process of its own, from the build folder: what an FMU instance does first
_WARM_UP = """
import sys
sys.path.insert(0, sys.argv[1])
slave = __import__(sys.argv[2]).OffshoreCrane(instance_name="warm-up", resources=sys.argv[1], visible=False)
slave.setup_experiment(0.0, None, None)
slave._initialize()
for k in range(3):
    slave.step(0.01 * k, 0.01)
slave.get_real(slave._output_vrs)
slave._set_fmu_state(slave._get_fmu_state())
"""


# s of wall time the warm-up (numba compiling the bundled kernels, 1-3 min of one core) may take
WARM_UP_TIMEOUT = 900.0


def _warm_kernels(folder: Path, module: str, bundle: Path) -> None:
    """Compile the bundled core's kernels into its numba cache, with every source at ``SOURCE_STAMP``."""
    for path in bundle.rglob("*.py"):
        os.utime(path, (SOURCE_STAMP, SOURCE_STAMP))
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    try:
        run = subprocess.run([sys.executable, "-c", _WARM_UP, str(folder), module], cwd=folder, env=env,
                             capture_output=True, text=True, timeout=WARM_UP_TIMEOUT)
    except subprocess.TimeoutExpired:  # a loaded machine (issue 23, defect 10): a clear error, no traceback
        raise RuntimeError(
            f"compiling the FMU's kernels (the warm-up step, a Python process of its own) did not finish "
            f"within {WARM_UP_TIMEOUT:g} s; nothing was written. The machine is probably busy: retry when it "
            f"is less loaded (the compile takes 1-3 min of one core)") from None
    if run.returncode != 0:
        raise RuntimeError(f"compiling the FMU's kernels failed:\n{run.stderr[-3000:]}")
    for path in bundle.rglob("*.pyc"):  # the host's Python writes its own
        path.unlink()




def fmi_headers() -> str:
    """The ``-I`` of the standard's FMI headers, as FMPy ships them (the `fmu` extra)."""
    import fmpy  # the `fmu` extra's: only a build with a C compiler reads its headers

    return f"-I{Path(fmpy.__file__).parent / 'c-code'}"


def compile_library(what: str, out: Path, flags: list[str], inputs: list[str]) -> Path:
    """``out``, a shared library compiled with the system C compiler (``cc``, or ``$CC``) from ``inputs``
    with our warnings as errors and the FMI headers on the include path; RuntimeError saying what failed."""
    out.parent.mkdir(parents=True, exist_ok=True)
    compiler = os.environ.get("CC", "cc")
    command = [compiler, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-Wno-format-truncation",
               fmi_headers(), *flags, "-o", str(out), *inputs]
    try:
        run = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except FileNotFoundError as exc:
        raise RuntimeError(f"building {what} needs a C compiler: {compiler!r} not found (set CC)") from exc
    if run.returncode != 0:
        raise RuntimeError(f"compiling {what} failed:\n{' '.join(command)}\n{run.stderr}")
    return out


def compile_native(guid: str, out: Path, fmi_version: int = 2, *, integers: bool = False) -> Path:
    """Compile our FMI 2.0 library for this FMU's ``guid`` into ``out`` (a shared library); with
    ``fmi_version=3`` the FMI 3.0 one, ``guid`` its instantiation token.  ``integers``: the FMU has Integer
    variables (the vessel), which the FMI 2.0 library's fmi2GetInteger/fmi2SetInteger then ask the bridge
    for; without, they answer themselves (the crane has none: any value reference is unknown)."""
    source = NATIVE_SOURCE if fmi_version == 2 else NATIVE_SOURCE3
    token = f'-DFMU_GUID="{guid}"' if fmi_version == 2 else f'-DFMU_TOKEN="{guid}"'
    flags = ["-fvisibility=hidden", f"-I{sysconfig.get_paths()['include']}", token]
    return compile_library(f"the FMU's library ({source.name})", out, flags + (["-DFMU_INTEGERS"] if integers else []),
                           [str(source)])


def replace_linux_library(fmu: Path, work: Path, extra: dict[str, bytes], *, integers: bool = False) -> None:
    """Put our library in place of pythonfmu's ``binaries/linux64`` one (``integers``: as ``compile_native``),
    its source in ``sources/`` and the ``extra`` files (name in the FMU -> content) in."""
    with zipfile.ZipFile(fmu) as z:
        entries = [(info, z.read(info)) for info in z.infolist()]
    description = next(data for info, data in entries if info.filename == "modelDescription.xml").decode()
    guid = re.search(r'\bguid="([^"]+)"', description).group(1)
    identifier = re.search(r'<CoSimulation[^>]*\bmodelIdentifier="([^"]+)"', description).group(1)
    library = compile_native(guid, work / f"{identifier}.so", integers=integers)
    replaced = {f"binaries/linux64/{identifier}.so": library.read_bytes(),
                **{f"sources/{path.name}": path.read_bytes() for path in (NATIVE_SOURCE, *C_HEADERS)},
                **extra}
    with written_whole(fmu) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in entries:
            if info.filename not in replaced:
                z.writestr(info, data)
        for name, data in replaced.items():
            z.writestr(name, data)


def fmu3_from(fmu2: Path, out_dir: Path) -> Path:
    """The FMI 3.0 FMU made of the FMI 2.0 one ``fmu2`` (built by ``build_fmu``): its resources (the same
    slave, core and numba cache), an FMI 3.0 model description from the same signal table, and our FMI 3.0
    library in place of the FMI 2.0 one; its instantiation token is ``fmu2``'s GUID."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu2) as z:
        entries = [(info.filename, z.read(info)) for info in z.infolist()]
        description2 = z.read("modelDescription.xml").decode()
    token = "{" + re.search(r'\bguid="([^"]+)"', description2).group(1).strip("{}") + "}"
    with tempfile.TemporaryDirectory(prefix="offshore_crane_fmu3_") as tmp:
        library = compile_native(token, Path(tmp) / f"{offshore_crane.MODEL_NAME}.so", fmi_version=3).read_bytes()
    added = {"modelDescription.xml": fmi3_description(token).encode(),
             f"binaries/{FMI3_PLATFORM}/{offshore_crane.MODEL_NAME}.so": library,
             **{f"sources/{path.name}": path.read_bytes() for path in (NATIVE_SOURCE3, *C_HEADERS)}}
    target = out_dir / FMU3_NAME
    with written_whole(target) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:  # the FMI 2.0 binaries and library source go: they are FMI 2.0's
            if name not in added and not name.startswith(("binaries/", "sources/")):
                z.writestr(name, data)
        for name, data in added.items():
            z.writestr(name, data)
    return target


def forget_build_modules(folder: Path, module: str, package: str) -> None:
    """The builder imports the slave from the build folder; drop those modules so that an
    FMU loaded later in this process imports its own copy, not the deleted build folder's."""
    for name in list(sys.modules):
        if name == module or name == package or name.startswith(package + "."):
            del sys.modules[name]
    sys.path[:] = [p for p in sys.path if Path(p) != folder]


def variable_table_markdown() -> str:
    """The FMU's variables as a Markdown table, from the signal table (the README's FMU table)."""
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
