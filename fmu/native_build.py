"""Build the native ``OffshoreCrane.fmu``: the core's kernels as object code, a C FMI 2.0 layer, no Python.

What goes in:

- ``modelDescription.xml``: the pythonfmu slave's own (``offshore_crane.OffshoreCrane.to_xml``, from
  the signal table ``crane_model/signals.py``), so names, value references, causalities, units and
  start values are those of the pythonfmu FMU by construction; only the generation tool, the guid
  and the capabilities differ (no execution tool needed, FMU state serialisable).
- ``binaries/linux64/OffshoreCrane.so``: ``native/fmi2_native.c`` linked with the object code of
  ``crane_model.api.native_entry``'s cfunc.  That object is compiled in a process of its own
  (``_OBJECT_SCRIPT``): numba compiles the cfunc and every kernel it calls (the core's own
  ``stepping.rollout``, ``stepping.outputs``, the set-up kernels of ``crane_model/kernels/init_kernels.py``)
  for the target CPU; we take the cfunc library's final LLVM module (every callee linked in),
  replace numba's C wrapper, whose error path calls into the Python C API, by a plain one (the
  kernels never raise: a failed call returns -1000), and let llvmlite emit position-independent
  object code.  ``cc`` links it with ``-Wl,--no-undefined``: the library needs libc and libm only.
- ``resources/models/<KxWyJz>-<pedestal model>.img``: the compiled models (``compile_model``, Python,
  at build time) of the built-in spec (or ``--spec``) for the discretizations asked for, both
  pedestal models, as flat images (``native_entry.case_image``).
- ``sources/``: the C layer and the generated variable table, for reference.

Target CPU (``cpu``): numba compiles for the host by default.  The default here is
``x86-64-v3`` (AVX2 and FMA: Intel Haswell 2013 and AMD Excavator 2015 on), which runs on any
x86-64 machine of the last decade and lets LLVM fuse multiply-adds as the host's JIT does; ``host``
is this machine's CPU (may not load elsewhere), ``x86-64`` the 2003 baseline (SSE2 only).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import uuid
import zipfile
from pathlib import Path
from xml.dom import minidom
from xml.etree.ElementTree import tostring

import crane_model
from crane_model.api import native_entry, setup_messages, simulate
from crane_model.api.build import model_for, spec_for
from crane_model.api.discretization import MAX_SDES, parse_discretization
from crane_model.api.files import written_whole
from crane_model.signals import BY_NAME, INPUT_NAMES, LIMIT_MESSAGES, OUTPUT_NAMES, OUTPUTS, PARAMETER_NAMES

# the pythonfmu slave (the `fmu` extra, which .build needs as well): the native FMU takes its model description,
# value references and constants, and its FMI 3.0 description
from . import offshore_crane
from .build import FMU_NAME, compile_library
from .build_cache import build_key, cached
from .description import fmi3_description

NATIVE_DIR = Path(__file__).resolve().parent / "native"
C_SOURCE = NATIVE_DIR / "fmi2_native.c"
C_SOURCE_FMI3 = NATIVE_DIR / "fmi3_native.c"  # includes C_SOURCE
C_HEADERS = (NATIVE_DIR / "fmi_machine.h", NATIVE_DIR / "sha256.h",  # C_SOURCE includes them;
             NATIVE_DIR / "live_instances.h")  # fmi_machine.h, live_instances.h
BINARY_DIR = {2: "binaries/linux64", 3: "binaries/x86_64-linux"}  # FMI 2.0's and FMI 3.0's platform names
DEFAULT_DISCRETIZATIONS = ("K0W0J0", "K1W1J1", "K3W3J3", "K5W5J5")  # the paper's section-3 cases
PEDESTAL_MODELS = ("rfem", "equivalent")
CPUS = ("x86-64-v3", "host", "x86-64")
DEFAULT_CPU = "x86-64-v3"
CPU_FEATURES = {"x86-64-v3": "", "x86-64": ""}  # the CPU name implies its features
GENERATION_TOOL = "offshore-crane-sim native (numba kernels compiled ahead of time)"
KERNEL_FAILED = -1000  # crane_kernel's answer when the kernel reported an error (never, as written)

# run in a fresh process: numba compiles for the CPU given in NUMBA_CPU_NAME
_OBJECT_SCRIPT = r"""
import json, re, sys
import llvmlite.binding as ll
from numba.core.registry import cpu_target
import crane_model
from crane_model.api import native_entry
from crane_model.api.build import model_for

out, digest_file, KERNEL_FAILED = sys.argv[1], sys.argv[2], int(sys.argv[3])
model = model_for(crane_model.load_spec(), "K1W1J1")
entry = native_entry.make_entry(model)
ir = entry.inspect_llvm()
wrapper = entry.native_name
# numba's C wrapper: calls the native function and, on an error status, the Python C API
head = f'define i32 @{wrapper}(' if f'define i32 @{wrapper}(' in ir else f'define i32 @"{wrapper}"('
start = ir.index(head)
end = ir.index("\n}\n", start) + 3
body = ir[start:end]
native = re.search(r'call i32 @("?[^"(]+"?)\(ptr nonnull %\.\d+, ptr nonnull %excinfo', body).group(1)
ir = ir[:start] + ir[end:]
args = "i32 %op, ptr %mp, ptr %ms, ptr %dp, ptr %ds, ptr %args, ptr %work, ptr %info, ptr %mat"
ir += f'''
define i32 @crane_kernel({args}) {{
entry:
  %ret = alloca i32, align 4
  store i32 0, ptr %ret, align 4
  %exc = alloca ptr, align 8
  store ptr null, ptr %exc, align 8
  %st = call i32 @{native}(ptr %ret, ptr %exc, {args})
  %ok = icmp eq i32 %st, 0
  %v = load i32, ptr %ret, align 4
  %r = select i1 %ok, i32 %v, i32 {KERNEL_FAILED}
  ret i32 %r
}}
'''
module = ll.parse_assembly(ir)
module.verify()
triple, cpu, features = cpu_target.target_context.codegen().magic_tuple()
machine = ll.Target.from_triple(module.triple).create_target_machine(cpu=cpu, features=features, opt=3, reloc="pic",
                                                                     codemodel="default")
with open(out, "wb") as f:
    f.write(machine.emit_object(module))
with open(digest_file, "w") as f:
    json.dump({"digest": native_entry.layout_digest(model), "cpu": cpu, "features": features}, f)
"""


def _c_string(text: str) -> str:
    return json.dumps(text)  # a JSON string is a valid C string literal for these texts (no \u beyond ASCII)


def _c_number(value: float) -> str:
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def setup_message_source() -> list[str]:
    """C lines of ``setup_message()``: the set-up's refusals in the words of crane_model/api/setup_messages.py,
    each template turned into one printf call whose cuts are filled as its ``render`` fills them (a given
    value by ``shortest``, a figure of ``info`` or a parameter by its format, the caller's words as text)."""
    context = {"model": "c->model", "case": "c->case_name", "load_start": "c->load_start",
               "rope_parameter": "c->rope_parameter", "rope_value": "c->rope_value"}
    assert set(context) == set(setup_messages.CONTEXT_FIELDS), "a field of the caller's the C layer cannot fill"
    lines = [
        "/* the shortest %g text of `value` that reads back as it, a whole number below 1e16 in full",
        " * (setup_messages.shortest: 1e-09, 0.5236, 10000) */",
        "static void shortest(char *out, size_t size, double value)",
        "{",
        "    for (int digits = 1; digits <= 17; digits++) {",
        "        snprintf(out, size, \"%.*g\", digits, value);",
        "        if (strtod(out, NULL) == value) break;",
        "    }",
        "    const char *e = strchr(out, 'e');",
        "    int exponent = e != NULL ? atoi(e + 1) : -1;",
        "    if (exponent >= 0 && exponent < 16) snprintf(out, size, \"%.*g\", exponent + 1, value);",
        "}",
        "typedef struct {",
        "    const char *model, *case_name, *load_start, *rope_parameter;  /* the caller's words */",
        "    double rope_value;",
        "    const double *params;  /* the real parameters by P_ index */",
        "    const double *info;    /* the set-up's figures by I_ index */",
        "} SetupContext;",
        "/* the set-up's message for `status` (crane_model/api/setup_messages.py SETUP_MESSAGES) */",
        "static void setup_message(char *out, size_t size, int status, const SetupContext *c)",
        "{",
        "    char given[4][32];",
        "    switch (status) {",
    ]
    for status, message in setup_messages.SETUP_MESSAGES.items():
        form, args, pieces, at = [], [], [], 0
        for match in setup_messages.FIELD.finditer(message.template):
            form.append(message.template[at : match.start()].replace("%", "%%"))
            name, spec = match.group(1), match.group(2) or ""
            if name in setup_messages.INFO_FIELDS:
                value = f"c->info[I_{name}]"
            elif name in PARAMETER_NAMES:
                value = f"c->params[P_{name.upper()}]"
            elif name == "rope_value":
                value = context[name]
            else:
                form.append("%s")
                args.append(context[name])
                at = match.end()
                continue
            if spec:
                form.append(f"%{spec}")
                args.append(value)
            else:  # a value the user gave, said as it reads back
                k = len(pieces)
                pieces.append(f"shortest(given[{k}], sizeof given[{k}], {value});")
                form.append("%s")
                args.append(f"given[{k}]")
            at = match.end()
        form.append(message.template[at:].replace("%", "%%"))
        if len(pieces) > 4:  # given[4]: the values a message repeats as the user wrote them
            raise ValueError(f"{status.name}: {len(pieces)} given values, setup_message() holds 4")
        lines += [f"    case INIT_{status.name}:", *(f"        {p}" for p in pieces),
                  f"        snprintf(out, size, {_c_string(''.join(form))}, {', '.join(args)});" if args else
                  f"        snprintf(out, size, \"%s\", {_c_string(''.join(form))});", "        return;"]
    lines += ["    default:",
              "        snprintf(out, size, \"static initial state (%s): the compiled set-up failed (status %d)\", "
              "c->model, status);",
              "    }", "}"]
    return lines


def variable_header(description_xml: str, digest: str, cases: list[str], spec_name: str) -> str:
    """``crane_variables.h``: the FMU's variables (value reference, kind, causality, range, start)
    from the model description and the signal table, and the constants the C layer shares with
    the kernels (indices of ``layout``, ``init_kernels``, ``native_entry``, ``stepping``)."""
    root = minidom.parseString(description_xml)
    rows = []
    vrs = []
    kinds = {"Real": "K_REAL", "Boolean": "K_BOOLEAN", "String": "K_STRING", "Integer": "K_INTEGER"}
    choice_lists = []
    for sv in root.getElementsByTagName("ScalarVariable"):
        name = sv.getAttribute("name")
        vr = int(sv.getAttribute("valueReference"))
        causality = sv.getAttribute("causality")
        typed = next(n for n in sv.childNodes if n.nodeType == n.ELEMENT_NODE)
        sig = BY_NAME[name]
        index = {"parameter": PARAMETER_NAMES, "input": INPUT_NAMES, "output": OUTPUT_NAMES}[causality].index(name)
        start = sig.default if sig.kind == "real" else (1.0 if sig.default is True else 0.0)
        start_string = sig.default if sig.kind == "string" else ""
        choices = "NULL"
        if sig.choices:
            choices = f"CHOICES_{len(choice_lists)}"
            choice_lists.append(f"static const char *const {choices}[] = {{{', '.join(map(_c_string, sig.choices))}}};")
        vrs.append(vr)
        rows.append(f"    {{{_c_string(name)}, {kinds[typed.tagName]}, C_{causality.upper()}, {index}, "
                    f"{_c_number(float(start) if sig.kind != 'string' else 0.0)}, {_c_string(str(start_string))}, "
                    f"{_c_number(sig.minimum)}, {_c_number(sig.maximum)}, {_c_string(sig.unit)}, {len(sig.choices)}, "
                    f"{choices}, {_c_string(sig.expected())}}},")
    order = sorted(range(len(vrs)), key=vrs.__getitem__)
    if [vrs[i] for i in order] != list(range(len(vrs))):
        raise ValueError("the model description's value references are not 0 .. n-1")
    rows = [rows[i] for i in order]
    feed = [1 if name in offshore_crane.FEEDTHROUGH else 0 for name in INPUT_NAMES]
    by_name = {sv.getAttribute("name"): int(sv.getAttribute("valueReference"))
               for sv in root.getElementsByTagName("ScalarVariable")}
    input_vr = [by_name[name] for name in INPUT_NAMES]
    limits = [f"    {{{OUTPUT_NAMES.index(name)}, {_c_number(value)}, {_c_string(text)}}},"
              for (name, value), text in LIMIT_MESSAGES.items()]
    status_text = native_entry.step_status_texts()
    constants = dict(native_entry.c_constants())
    lines = [
        "/* generated by fmu/native_build.py from crane_model/signals.py and the model description: do not edit */",
        "#pragma once",
        f"#define MODEL_NAME {_c_string(offshore_crane.MODEL_NAME)}",
        f"#define LAYOUT_DIGEST {_c_string(digest)}",
        f"#define IMAGE_VERSION {constants['IMAGE_VERSION']}",
        f"#define CARRIED_SPEC {_c_string(spec_name)}",
        f"#define CARRIED_CASES {_c_string(', '.join(cases))}",
        f"#define N_VARIABLES {len(rows)}",
        "#define TIME_VR N_VARIABLES  /* FMI 3.0's independent variable, after the signal table's */",
        f"#define N_PARAMS {len(PARAMETER_NAMES)}",
        f"#define N_INPUTS {len(INPUT_NAMES)}",
        f"#define N_OUTPUTS {len(OUTPUT_NAMES)}",
        *(f"#define {name} {value}" for name, value in constants.items()
          if name != "IMAGE_VERSION" and not name.startswith(("I_", "INIT_"))),
        f"#define MAX_SDES {MAX_SDES}",
        f"#define MAX_TIME {_c_number(simulate.MAX_TIME)}",
        f"#define MAX_SUBSTEPS {offshore_crane.MAX_SUBSTEPS}",
        f"#define MIN_INTERNAL_STEP {_c_number(setup_messages.MIN_INTERNAL_STEP)}",
        f"#define N_STEP_STATUS {len(status_text)}",
        *(f"#define P_{name.upper()} {i}" for i, name in enumerate(PARAMETER_NAMES)),
        *(f"#define {name} {value}" for name, value in constants.items() if name.startswith(("I_", "INIT_"))),
        "enum { K_REAL, K_BOOLEAN, K_STRING, K_INTEGER };",
        "enum { C_PARAMETER, C_INPUT, C_OUTPUT };",
        "typedef struct {",
        "    const char *name;",
        "    int kind, causality, index;",
        "    double start;",
        "    const char *start_string;",
        "    double min, max;",
        "    const char *unit;",
        "    int n_choices;",
        "    const char *const *choices;",
        "    const char *allowed;",
        "} Variable;",
        *choice_lists,
        "static const Variable VARIABLES[N_VARIABLES] = {",
        *rows,
        "};",
        f"static const int INPUT_VR[N_INPUTS] = {{{', '.join(map(str, input_vr))}}};",
        f"static const unsigned char FEEDTHROUGH[N_INPUTS] = {{{', '.join(map(str, feed))}}};",
        "typedef struct { int output; double value; const char *text; } LimitMessage;",
        f"#define N_LIMIT_MESSAGES {len(limits)}",
        "static const LimitMessage LIMIT_MESSAGES[N_LIMIT_MESSAGES] = {",
        *limits,
        "};",
        f"static const char *const STEP_STATUS_TEXT[N_STEP_STATUS] = {{{', '.join(map(_c_string, status_text))}}};",
        *setup_message_source(),
    ]
    assert len(OUTPUTS) == len(OUTPUT_NAMES)
    return "\n".join(lines) + "\n"


def model_description(guid: str) -> str:
    """The pythonfmu slave's model description (the same variables, value references and units),
    with this FMU's guid, generation tool and capabilities."""
    slave = offshore_crane.OffshoreCrane(instance_name="build", resources="", visible=False)
    root = slave.to_xml({"needsExecutionTool": "false", "canGetAndSetFMUstate": "true",
                         "canSerializeFMUstate": "true"})
    root.set("guid", guid)
    root.set("generationTool", GENERATION_TOOL)
    root.attrib.pop("generationDateAndTime", None)  # a build of the same sources gives the same file
    return minidom.parseString(tostring(root, encoding="unicode")).toprettyxml(indent="  ", encoding="UTF-8").decode()


def compile_kernels(work: Path, cpu: str = DEFAULT_CPU, log=print) -> tuple[Path, dict]:
    """The kernels' object code for ``cpu`` (module docstring), compiled in a process of its own."""
    if cpu not in CPUS:
        raise ValueError(f"`cpu`: not a target, got {cpu!r}; expected one of: {', '.join(CPUS)}")
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_DISABLE_JIT", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
    if cpu != "host":
        env["NUMBA_CPU_NAME"] = cpu
        env["NUMBA_CPU_FEATURES"] = CPU_FEATURES[cpu]
    obj = work / "crane_kernels.o"
    meta = work / "kernels.json"
    started = time.perf_counter()
    run = subprocess.run([sys.executable, "-c", _OBJECT_SCRIPT, str(obj), str(meta), str(KERNEL_FAILED)], env=env,
                         capture_output=True, text=True, timeout=1800)
    if run.returncode != 0:
        raise RuntimeError(f"compiling the kernels to object code failed:\n{run.stderr[-4000:]}")
    log(f"kernels compiled for {cpu} in {time.perf_counter() - started:.1f} s")
    return obj, json.loads(meta.read_text())


_COMPILED: dict[tuple[str, str], tuple[bytes, dict]] = {}  # (cpu, core sources digest) -> (object, meta)


def _core_digest() -> str:
    digest = hashlib.sha256()
    for path in sorted(Path(crane_model.__file__).parent.rglob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _kernels(work: Path, cpu: str, log, use_cache: bool = True) -> tuple[Path, dict]:
    """compile_kernels, once per process for the same CPU and core sources (an FMI 2.0 and an FMI 3.0
    build in a row share the object), and once per machine through the build cache (fmu/build_cache.py)."""
    key = (cpu, _core_digest())
    if key not in _COMPILED:
        def compile_into(folder: Path) -> Path:
            folder.mkdir(parents=True, exist_ok=True)
            obj, meta = compile_kernels(folder, cpu, log)
            with zipfile.ZipFile(folder / "kernels.zip", "w", zipfile.ZIP_DEFLATED) as z:
                z.write(obj, obj.name)
                z.writestr("kernels.json", json.dumps(meta))
            return folder / "kernels.zip"

        archive = cached("kernels", build_key("kernels", cpu, adapter=("native_build.py",)), "kernels.zip", work,
                         compile_into,
                         use_cache=use_cache, member="kernels.json")
        with zipfile.ZipFile(archive) as z:
            _COMPILED[key] = (z.read("crane_kernels.o"), json.loads(z.read("kernels.json")))
    obj = work / "crane_kernels.o"
    obj.write_bytes(_COMPILED[key][0])
    return obj, _COMPILED[key][1]


def link_library(work: Path, obj: Path, guid: str, fmi_version: int = 2) -> Path:
    """``OffshoreCrane.so``: the C layer and the kernels' object, only the fmi2 (or fmi3) functions exported."""
    exports = work / "exports.map"
    exports.write_text(f"{{ global: fmi{fmi_version}*; local: *; }};\n")
    source = C_SOURCE if fmi_version == 2 else C_SOURCE_FMI3
    return compile_library("the native FMU", work / "OffshoreCrane.so",
                           ["-std=c11", "-D_POSIX_C_SOURCE=200809L", f"-I{work}", f'-DFMU_GUID="{guid}"'],
                           [str(source), str(obj), f"-Wl,--version-script={exports}", "-Wl,--no-undefined", "-lm"])


def _parse_cases(discretizations: tuple[str, ...]) -> list[str]:
    names = []
    for text in discretizations:
        d = parse_discretization(text)
        for pedestal in PEDESTAL_MODELS:
            k = 1 if pedestal == "equivalent" else d.pedestal
            name = f"K{k}W{d.frame}J{d.boom}-{pedestal}"
            if name not in names:
                names.append(name)
    return names


def build_native_fmu(out_dir: str | Path = ".", *, discretizations: tuple[str, ...] = DEFAULT_DISCRETIZATIONS,
                     spec_file: str | None = None, cpu: str = DEFAULT_CPU, fmi_version: int = 2, log=print,
                     use_cache: bool = True) -> Path:
    """Write the native ``OffshoreCrane.fmu`` (FMI 2.0, or 3.0 with ``fmi_version=3``) into ``out_dir``;
    returns its path. A build of the same sources, tools, CPU, models and spec is copied from the build
    cache (fmu/build_cache.py) unless ``use_cache`` is False."""
    if fmi_version not in BINARY_DIR:
        raise ValueError(f"`fmi_version`: not an FMI version, got {fmi_version!r}; expected 2 or 3")
    if cpu not in CPUS:
        raise ValueError(f"`cpu`: not a target, got {cpu!r}; expected one of: {', '.join(CPUS)}")
    spec = spec_for(spec_file or "")  # a bad spec is named before any build or cache look-up
    spec_name = Path(spec_file).name if spec_file else "the built-in reference crane"
    cases = _parse_cases(tuple(discretizations))
    spec_bytes = Path(spec_file).read_bytes() if spec_file else b""
    key = build_key("native", fmi_version, cpu, cases, spec_name, hashlib.sha256(spec_bytes).hexdigest())
    return cached("native", key, FMU_NAME, Path(out_dir),
                  lambda folder: _build_native_fmu(folder, spec, spec_name, cases, cpu, fmi_version, log, use_cache),
                  log, use_cache)


def _build_native_fmu(out_dir: Path, spec, spec_name: str, cases: list[str], cpu: str, fmi_version: int,
                      log, use_cache: bool) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="offshore_crane_native_") as tmp:
        work = Path(tmp)
        obj, meta = _kernels(work, cpu, log, use_cache)
        images = {}
        for name in cases:
            disc_name, pedestal = name.split("-")
            model = model_for(spec, disc_name, pedestal)
            if native_entry.layout_digest(model) != meta["digest"]:
                raise RuntimeError("the compiled kernels and the model images disagree on the arrays' layout")
            images[f"resources/models/{name}.img"] = native_entry.case_image(model)
        digest = hashlib.sha256()
        for blob in (obj.read_bytes(), C_SOURCE.read_bytes(), C_SOURCE_FMI3.read_bytes(),
                     *(h.read_bytes() for h in C_HEADERS), *images.values(),
                     str(fmi_version).encode()):
            digest.update(hashlib.sha256(blob).digest())
        guid = str(uuid.UUID(digest.hexdigest()[:32]))
        description = model_description(guid)  # FMI 2.0's: the value references of both versions
        header = variable_header(description, meta["digest"], cases, spec_name)
        (work / "crane_variables.h").write_text(header)
        library = link_library(work, obj, guid, fmi_version)
        sources = {f"sources/{C_SOURCE.name}": C_SOURCE.read_bytes(),
                   **{f"sources/{h.name}": h.read_bytes() for h in C_HEADERS}}
        if fmi_version == 3:
            description = fmi3_description(guid, generation_tool=GENERATION_TOOL)
            sources[f"sources/{C_SOURCE_FMI3.name}"] = C_SOURCE_FMI3.read_bytes()
        target = out_dir / FMU_NAME
        if target.exists():
            target.unlink()
        files = {
            "modelDescription.xml": description.encode(),
            f"{BINARY_DIR[fmi_version]}/OffshoreCrane.so": library.read_bytes(),
            **sources,
            "sources/crane_variables.h": header.encode(),
            "resources/native.json": json.dumps({
                "crane_model": crane_model.__version__, "fmi_version": fmi_version, "cpu": meta["cpu"],
                "cases": cases, "spec": spec_name,
                "layout_digest": meta["digest"]}, indent=1).encode(),
            **images,
        }
        with written_whole(target) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in files.items():
                info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
                info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16  # unzip keeps the modes
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, data)
    log(f"native FMU built in {time.perf_counter() - started:.1f} s: {', '.join(cases)}")
    return target


__all__ = ["CPUS", "DEFAULT_CPU", "DEFAULT_DISCRETIZATIONS", "build_native_fmu", "compile_kernels", "link_library",
           "model_description", "variable_header"]
