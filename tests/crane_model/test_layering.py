"""The core imports no adapter, runs without the extras, and every command that needs an extra names it
(issue 12, layering and packaging); every file the documents and the code cite is in the repository."""

from __future__ import annotations

import ast
import fnmatch
import io
import os
import re
import subprocess
import sys
import textwrap
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("crane_model", "fmu", "ros2_node")
ADAPTERS = ("fmu", "ros2_node")
# the extras fmu, ros, plot, live
EXTRA_MODULES = ("pythonfmu", "fmpy", "libcosimpy", "rclpy", "mcap", "mcap_ros2", "matplotlib", "foxglove")
BLOCKED = (*EXTRA_MODULES, "scipy", *ADAPTERS)  # scipy: a dependency no more
BLOCKER = textwrap.dedent(f"""\
    import sys

    BLOCKED = frozenset({BLOCKED!r})


    class Blocker:
        \"\"\"As if no extra were installed: importing one of BLOCKED fails as a missing module does.\"\"\"

        def find_spec(self, name, path=None, target=None):
            if name.partition(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {{name!r}} (blocked by test_layering)", name=name)
            return None


    sys.meta_path.insert(0, Blocker())
    """)
CRANE_SIM = Path(sys.executable).with_name("crane-sim")


# --------------------------------------------------------------------------- without the extras


@pytest.fixture(scope="module")
def bare_env(tmp_path_factory) -> dict[str, str]:
    """An environment whose Python (and every Python it starts) finds none of BLOCKED: a
    sitecustomize module first on the path installs the blocker at start-up."""
    site = tmp_path_factory.mktemp("no_extras")
    (site / "sitecustomize.py").write_text(BLOCKER)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site), str(ROOT)])
    return env


def _run(argv: list[str], env: dict[str, str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    command = [str(CRANE_SIM)] if CRANE_SIM.exists() else [sys.executable, "-m", "crane_model.apps.cli"]
    return subprocess.run([*command, *argv], capture_output=True, text=True, env=env, cwd=cwd, timeout=timeout)


def test_the_blocker_blocks(bare_env, tmp_path):
    code = textwrap.dedent(f"""\
        import importlib
        for name in {BLOCKED!r}:
            try:
                importlib.import_module(name)
            except ImportError:
                continue
            raise SystemExit(name + " imported")
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=bare_env, cwd=tmp_path,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_import_crane_model_needs_no_extra(bare_env, tmp_path):
    code = ("import crane_model as cm, crane_model.apps.cli\n"
            "sim = cm.Simulator(cm.compile_model(cm.load_spec(), 'K0W0J0'), load_start='hanging')\n"
            "print(cm.__file__, sim.advance(0.01)['load_z'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=bare_env, cwd=tmp_path,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(str(ROOT / "crane_model")), done.stdout  # this checkout's core


def test_run_needs_no_extra(bare_env, tmp_path):
    """``crane-sim run`` writes results.csv; the MCAP log (`ros`) and the plots (`plot`) are left out,
    each with one line naming the extra."""
    out = tmp_path / "out"
    done = _run(["run", "--discretization", "K0W0J0", "--t-end", "0.5", "--out", str(out), "--no-progress"],
                bare_env, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert (out / "results.csv").is_file() and (out / "results.csv-metadata.json").is_file()
    assert not (out / "results.mcap").exists() and not list(out.glob("*.png"))
    notes = [line for line in done.stderr.splitlines() if "extra" in line]
    assert len(notes) == 2, done.stderr
    assert "results.mcap" in notes[0] and "`ros` extra" in notes[0] and "offshore-crane-sim[ros]" in notes[0]
    assert "PNG plots" in notes[1] and "`plot` extra" in notes[1] and "offshore-crane-sim[plot]" in notes[1]
    assert "peak dynamic coefficient" in done.stdout and f"wrote: {out / 'results.csv'}" in done.stdout


@pytest.mark.parametrize("argv, extra", [
    (["build-fmu", "--out", "fmu_out"], "fmu"),
    (["node", "--ros-args", "-p", "load_mass:=8000"], "ros"),
    (["replay", "no_such.mcap", "--resimulate"], "ros"),
    (["paper", "--part", "section3", "--out", "paper_out"], "plot"),
])
def test_a_command_that_needs_a_missing_extra_names_it(argv, extra, bare_env, tmp_path):
    done = _run(argv, bare_env, tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.startswith(f"crane-sim: error: `crane-sim {argv[0]}` needs the `{extra}` extra"), done.stderr
    assert f"pip install 'offshore-crane-sim[{extra}]'" in done.stderr
    assert not list(tmp_path.iterdir())  # nothing written, nothing started


def test_help_lists_every_command_without_the_extras(bare_env, tmp_path):
    done = _run(["--help"], bare_env, tmp_path)
    assert done.returncode == 0, done.stderr
    for command in ("run", "bench", "paper", "verify", "build-fmu", "node", "replay"):
        assert re.search(rf"^\s+{command}\b", done.stdout, re.M), command
    assert "needs the `fmu` extra" in done.stdout and "needs the `ros` extra" in done.stdout


def test_verify_writes_its_report_without_the_plot_extra(bare_env, tmp_path):
    """``crane-sim verify`` needs no extra: the report is written, the plots are left out (said in the
    report and in one line on stderr naming the extra)."""
    out = tmp_path / "verification"
    done = _run(["verify", "--out", str(out), "--check", "rk4_order", "--check", "table1_reproduced"], bare_env,
                tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    text = (out / "report.md").read_text()
    assert "Plots left out: they need the `plot` extra" in text and not list(out.glob("*.png"))
    notes = [line for line in done.stderr.splitlines() if "extra" in line]
    assert len(notes) == 1 and "PNG plots" in notes[0] and "offshore-crane-sim[plot]" in notes[0], done.stderr
    assert "2/2 checks passed" in done.stdout


def test_bench_runs_the_core_part_without_the_extras(bare_env, tmp_path):
    argv = ["bench", "--cases", "K0W0J0", "--repeat", "1", "--t-end", "0.1"]
    done = _run([*argv, "--no-fmu"], bare_env, tmp_path)
    assert done.returncode == 0, done.stderr
    assert re.search(r"^K0W0J0\s+7\s", done.stdout, re.M), done.stdout
    done = _run(argv, bare_env, tmp_path)  # the core's table, then the FMU part names its extra
    assert done.returncode == 2 and re.search(r"^K0W0J0\s+7\s", done.stdout, re.M), done.stdout + done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("crane-sim: error: the FMU part of `crane-sim bench` (--no-fmu skips it) needs the "
                           "`fmu` extra") and "offshore-crane-sim[fmu]" in last, done.stderr
    assert "Traceback" not in done.stderr


# --------------------------------------------------------------------------- statically


def _imported_modules(tree: ast.AST) -> list[tuple[int, str]]:
    """Every absolute module an ``import``, ``from ... import`` or ``importlib.import_module("...")`` /
    ``__import__("...")`` with a literal name imports, with its line."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__"):
                found.append((node.lineno, node.args[0].value))
    return found


def _first_party_modules() -> dict[str, Path]:
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def import_graph() -> dict[str, dict[str, int]]:
    """module -> {first-party module it imports: line}, imports inside functions included; ``from pkg
    import name`` counts as importing ``pkg.name`` when that is a module, else ``pkg`` itself."""
    modules = _first_party_modules()
    graph: dict[str, dict[str, int]] = {name: {} for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    base = ".".join([*up, *([node.module] if node.module else [])])
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                           for alias in node.names]
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name:
                    graph[name].setdefault(target, node.lineno)
    return graph


def import_circles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while (w := stack.pop()) != v:
                component.append(w)
            if component:
                circles.append(sorted([v, *component]))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def test_the_circle_finder_finds_a_circle_through_an_import_inside_a_function():
    graph = {"a": {"b": 1}, "b": {"c": 3}, "c": {"a": 7}, "d": {"a": 2}}
    assert import_circles(graph) == [["a", "b", "c"]]
    assert import_circles({"a": {"b": 1}, "b": {}}) == []


def test_no_import_circle():
    """No two first-party modules import each other, directly or around a circle, counting the imports
    inside functions (which only hide a circle from Python's start-up)."""
    graph = import_graph()
    assert "crane_model.apps.sweep.run" in graph and "crane_model.apps.progress" in graph["crane_model.apps.sweep.run"]
    described = [[f"{m} imports {n} (line {graph[m][n]})" for m in circle for n in circle if n in graph[m]]
                 for circle in import_circles(graph)]
    assert described == []


GROUND = ("crane_model.signals", "crane_model.errors", "crane_model._version")  # the vocabulary: every layer's
# the applications an adapter may use (docs/architecture.md): crane-sim's messages and argument types for the
# command-line plug-ins, the results' plots for replay --plot
ADAPTER_APPS = {("fmu.cli", "crane_model.apps.cli"), ("ros2_node.cli", "crane_model.apps.cli"),
                ("ros2_node.replay", "crane_model.apps.report")}


def _layer_offences(graph: dict[str, dict[str, int]]) -> list[str]:
    """Every import against docs/architecture.md's layers: the ground floor imports only itself; the
    kernels only the kernels and the ground floor; the model API only itself, the kernels and the ground
    floor; the sea domain and the package's face the model API, the kernels, the ground floor and the sea,
    never an application; the adapters never the kernels, and an application only as ADAPTER_APPS says."""
    offences = []
    for module, imports in sorted(graph.items()):
        for target, line in sorted(imports.items()):
            if module in GROUND:
                ok = target in GROUND
            elif module.startswith("crane_model.kernels"):
                ok = target.startswith("crane_model.kernels") or target in GROUND
            elif module.startswith("crane_model.api"):
                ok = target.startswith(("crane_model.api", "crane_model.kernels")) or target in GROUND
            elif module.startswith("crane_model.sea") or module == "crane_model":
                ok = target.startswith(("crane_model.api", "crane_model.kernels", "crane_model.sea")) \
                    or target in GROUND
            elif module.partition(".")[0] in ADAPTERS:
                ok = not target.startswith("crane_model.kernels") and (
                    not target.startswith("crane_model.apps") or (module, target) in ADAPTER_APPS)
            else:
                ok = True
            if not ok:
                offences.append(f"{module} imports {target} (line {line})")
    return offences


def test_the_layer_check_finds_an_import_from_below():
    graph = {"crane_model.kernels.dynamics": {"crane_model.api.model": 67, "crane_model.signals": 68},
             "crane_model.signals": {"crane_model.api.spec": 3},
             "fmu.native_build": {"crane_model.kernels.layout": 9, "crane_model.api.native_entry": 10},
             "crane_model.api.simulate": {"crane_model.kernels.dynamics": 21, "crane_model.sea.waves": 30},
             "crane_model.sea.vessel": {"crane_model.apps.sweep.run": 5, "crane_model.api.files": 6},
             "crane_model.apps.cli": {"crane_model.sea.waves": 1, "crane_model.api.build": 2},
             "fmu.cli": {"crane_model.apps.cli": 15}, "fmu.bench": {"crane_model.apps.bench": 3}}
    assert _layer_offences(graph) == ["crane_model.api.simulate imports crane_model.sea.waves (line 30)",
                                      "crane_model.kernels.dynamics imports crane_model.api.model (line 67)",
                                      "crane_model.sea.vessel imports crane_model.apps.sweep.run (line 5)",
                                      "crane_model.signals imports crane_model.api.spec (line 3)",
                                      "fmu.bench imports crane_model.apps.bench (line 3)",
                                      "fmu.native_build imports crane_model.kernels.layout (line 9)"]


def test_layers_import_only_below():
    """The kernels, the model API and the sea domain import nothing above them, the vocabulary nothing at
    all, and the adapters reach the kernels only through the model API (counting imports inside
    functions)."""
    graph = import_graph()
    assert "crane_model.kernels.dynamics" in graph
    assert _layer_offences(graph) == []


def test_no_module_of_the_core_imports_an_adapter():
    offences = []
    for path in sorted((ROOT / "crane_model").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for line, module in _imported_modules(tree):
            if module.partition(".")[0] in ADAPTERS:
                offences.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert offences == []


# an extra's modules the core may import inside the function that needs them (plot, sweep, raos);
# scipy: the sweep's statistics (crane_model.apps.sweep.statistics: the Gumbel fit, Clopper-Pearson)
# psutil comes with distributed (the `sweep` extra): crane-sim sweep ends its workers with it on SIGTERM
LAZY_EXTRAS = {"matplotlib", "PIL", "dask", "distributed", "psutil", "pyarrow", "scipy", "xarray", "capytaine",
               "h5netcdf"}


def test_the_core_imports_inside_a_function_only_an_extra():
    """An import inside a function of the core is of an extra's module (LAZY_EXTRAS: a command runs without
    the extras it does not use) and nothing else: first-party and standard modules are imported at the
    top of the module, where the import graph is plain to see."""
    offences = []
    for path in sorted((ROOT / "crane_model").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for function in ast.walk(tree):
            if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(function):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom):
                    names = ["." * node.level + (node.module or "")]
                else:
                    continue
                for name in names:
                    if name.startswith(".") or name.partition(".")[0] not in LAZY_EXTRAS:
                        offences.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {name} in {function.name}")
    assert sorted(set(offences)) == []


def test_the_core_uses_no_module_outside_its_dependencies():
    """The core's third-party imports are numpy and numba (pyproject.toml's dependencies); an extra's
    modules (matplotlib for a plot, dask and pyarrow for a sweep, xarray for Capytaine's RAO files) only
    inside the function that needs them."""
    import tomllib

    stdlib = sys.stdlib_module_names
    allowed = {"numpy", "numba", "crane_model"}
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert sorted(re.split(r"[<>=!~ ;\[]", d, maxsplit=1)[0] for d in deps) == ["numba", "numpy"]
    offences = []
    for path in sorted((ROOT / "crane_model").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        top_level = {id(node) for node in tree.body}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.partition(".")[0]
                if top in stdlib or top in allowed:
                    continue
                if top in LAZY_EXTRAS and id(node) not in top_level:
                    continue
                offences.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {name}")
    assert offences == []


# --------------------------------------------------------------------------- imports inside functions (issue 24)

ALWAYS_THERE = {"numpy", "numba", "llvmlite"}  # the core's dependencies (llvmlite: numba's code generator)


def _is_import(node: ast.AST) -> bool:
    return isinstance(node, (ast.Import, ast.ImportFrom))


def _imports_at_import_time(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """The module's imports that run when it is imported: all but those inside a function."""
    found, todo = [], [tree]
    while todo:
        for child in ast.iter_child_nodes(todo.pop()):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            if _is_import(child):
                found.append(child)
            todo.append(child)
    return found


def _targets(node: ast.Import | ast.ImportFrom, name: str, path: Path, modules: dict[str, Path]) -> list[str]:
    """What ``node`` (in module ``name``) imports: a first-party module's name, or a top-level package's."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            package = name if path.name == "__init__.py" else name.rpartition(".")[0]
            up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
            base = ".".join([*up, *([node.module] if node.module else [])])
        names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
    targets = []
    for target in names:
        if target.partition(".")[0] in PACKAGES:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            targets.append(target)
        else:
            targets.append(target.partition(".")[0])
    return targets


def modules_needing_an_extra() -> set[str]:
    """The first-party modules that import, when imported, a module outside the standard library, numpy and
    numba, themselves or through a first-party module they import then."""
    modules = _first_party_modules()
    needs, edges = set(), {}
    for name, path in modules.items():
        edges[name] = set()
        for node in _imports_at_import_time(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            for target in _targets(node, name, path, modules):
                if target in modules:
                    edges[name].add(target)
                elif target not in sys.stdlib_module_names and target not in ALWAYS_THERE and target != "__future__":
                    needs.add(name)
    grew = True
    while grew:
        more = {name for name, targets in edges.items() if targets & needs} - needs
        needs |= more
        grew = bool(more)
    return needs


def _commented_imports(source: str, tree: ast.AST) -> set[int]:
    """The lines of the imports that carry a comment: on one of their lines, on the line above, or heading
    their run of imports (an import right below a commented import of the same run)."""
    comment_lines = {tok.start[0] for tok in tokenize.generate_tokens(io.StringIO(source).readline)
                     if tok.type == tokenize.COMMENT}
    lines = source.splitlines()
    commented = set()
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody", "handlers"):
            previous = None
            for statement in getattr(node, field, []) if isinstance(getattr(node, field, None), list) else []:
                if not _is_import(statement):
                    previous = None
                    continue
                span = set(range(statement.lineno, statement.end_lineno + 1))
                above = statement.lineno - 1
                if span & comment_lines or (above in comment_lines and lines[above - 1].lstrip().startswith("#")) \
                        or (previous is not None and previous.end_lineno == above and previous.lineno in commented):
                    commented.add(statement.lineno)
                previous = statement
    return commented


def test_an_import_inside_a_function_is_of_an_extra_and_says_why():
    """Inside a function, only a module of an extra is imported, or one of ours that needs an extra when it is
    imported (:func:`modules_needing_an_extra`), each with a comment on its line or above it (or heading its
    run of imports) saying which; the standard library, numpy, numba and our modules that need no extra are
    imported at the top of the module, where the import graph is plain to see (issue 24)."""
    modules = _first_party_modules()
    needs = modules_needing_an_extra()
    assert {"fmu.build", "ros2_node.node", "ros2_node.log_reader", "ros2_node.live"} <= needs
    assert not needs & {"crane_model", "crane_model.apps.cli", "fmu.cli", "ros2_node.cli", "ros2_node.bench"}
    offences = []
    for name, path in modules.items():
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source, str(path))
        commented = _commented_imports(source, tree)
        at_import = {id(node) for node in _imports_at_import_time(tree)}
        for node in ast.walk(tree):
            if not _is_import(node) or id(node) in at_import:
                continue
            where = f"{path.relative_to(ROOT)}:{node.lineno}"
            for target in _targets(node, name, path, modules):
                if target in modules and target not in needs:
                    offences.append(f"{where} imports {target}, which needs no extra, inside a function")
                elif target in sys.stdlib_module_names or target in ALWAYS_THERE:
                    offences.append(f"{where} imports {target}, always there, inside a function")
            if node.lineno not in commented:
                offences.append(f"{where}: an import inside a function without a comment saying why")
    assert offences == []


def test_no_adapter_is_imported_with_the_command_line():
    """``crane_model.apps.cli`` loads the adapters' command modules when it builds its parser, and those
    import none of their extras: ``--help`` works with any of them missing."""
    code = textwrap.dedent(f"""\
        import sys
        import crane_model.apps.cli as cli
        before = sorted(m for m in sys.modules if m.partition(".")[0] in {ADAPTERS!r})
        cli.build_parser()
        heavy = sorted(m for m in sys.modules if m.partition(".")[0] in {EXTRA_MODULES!r})
        print(before, heavy)
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.stdout.strip() == "[] []", done.stdout + done.stderr


def test_every_plugin_is_declared_with_its_extra_and_exists():
    """pyproject.toml's entry points (docs/adapters.md): every group crane-sim reads, every object callable,
    each with the one extra it needs; the extras as the README names them."""
    import importlib
    import tomllib
    from importlib.metadata import EntryPoint

    from crane_model.apps import cli

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    assert set(project["entry-points"]) == set(cli.GROUPS)
    for group, table in project["entry-points"].items():
        for name, value in table.items():
            ep = EntryPoint(name, value, group)
            assert len(ep.extras) == 1 and ep.extras[0] in extras, (group, name, value)
            assert callable(getattr(importlib.import_module(ep.module), ep.attr)), value
    assert set(extras) - {"raos"} == {"fmu", "ros", "plot", "sweep", "live", "all", "dev"}
    assert extras["all"] == ["offshore-crane-sim[fmu,ros,plot,sweep,live]"]
    assert set(cli.EXTRA_OF_MODULE.values()) <= set(extras)


# --------------------------------------------------------------------------- cited files

# a cited path: words joined by "/" (or a top-level UPPERCASE.md), not inside a longer path or a pattern
CITATION = re.compile(r"(?<![\w./~$<>@-])((?:\.\./)+[\w.-][\w./-]*|[A-Za-z_][\w.-]*/[\w./-]*|[A-Z][A-Z0-9_-]*\.md)"
                      r"(?![\w*<{\[/.-])")
REPOSITORY_DIRS = ("docs", "examples", "tests", *PACKAGES)
OUTSIDE = ("shared",)  # the maintainers' folder beside a checkout: a user has only the repository


def _citing_files() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "BENCHMARKS.md", *sorted((ROOT / "docs").rglob("*.md"))]
    for package in PACKAGES:
        files += sorted(p for p in (ROOT / package).rglob("*") if p.suffix in (".py", ".md", ".toml", ".c")
                        and "__pycache__" not in p.parts)
    return files


def cited_paths(path: Path) -> list[str]:
    """The repository paths ``path`` cites: ``docs/...``, ``examples/...``, ``crane_model/...`` and the
    like, ``../...`` and top-level ``NAME.md``, and anything under ``shared/``."""
    cited = []
    for match in CITATION.finditer(path.read_text(encoding="utf-8")):
        text = match.group(1).rstrip("./")
        first = text.partition("/")[0]
        if text.startswith("../") or first in REPOSITORY_DIRS + OUTSIDE or re.fullmatch(r"[A-Z][A-Z0-9_-]*\.md", text):
            cited.append(text)
    return cited


def _ignored_build_outputs() -> list[str]:
    """The .gitignore patterns of files a command writes inside the repository (those with a folder)."""
    lines = (ROOT / ".gitignore").read_text(encoding="utf-8").splitlines()
    return [line.strip() for line in lines if "/" in line.strip().rstrip("/") and not line.startswith("#")]


def _missing(path: Path, cited: str) -> str | None:
    """Why ``cited`` (in ``path``) is not a file of the repository, or None when it is."""
    if cited.startswith("../"):  # a relative link of a document: from the document's folder
        target = (path.parent / cited).resolve()
    else:
        target = (ROOT / cited).resolve()
    if cited.partition("/")[0] in OUTSIDE or not target.is_relative_to(ROOT):
        return f"{path.relative_to(ROOT)} cites {cited}, outside the repository"
    if "__pycache__" in target.parts:  # numba's cache, written at run time
        return None
    if any(fnmatch.fnmatch(cited, pattern) for pattern in _ignored_build_outputs()):
        return None  # a build output (examples/ssp/*.ssp: crane-sim build-fmu --model vessel --ssp)
    if not target.exists():
        return f"{path.relative_to(ROOT)} cites {cited}, which does not exist"
    return None


def test_the_citation_finder_finds_what_it_should(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text('"""See docs/interfaces.md, BENCHMARKS.md and ../shared/notes.md; not\n'
                      "crane_core_<hash>/crane_model, resources/requirements.txt, DIR/results.csv or\n"
                      'tests/crane_model/test_*.py."""\n'
                      "# examples/fmu/lift_with_fmpy.py: shared/paper.pdf (docs/paper/).\n")
    assert cited_paths(sample) == ["docs/interfaces.md", "BENCHMARKS.md", "../shared/notes.md",
                                   "examples/fmu/lift_with_fmpy.py", "shared/paper.pdf", "docs/paper"]
    readme, interfaces = ROOT / "README.md", ROOT / "docs" / "interfaces.md"
    assert _missing(readme, "docs/interfaces.md") is None and _missing(interfaces, "../crane_model/signals.py") is None
    assert _missing(readme, "docs/no_such.md") == "README.md cites docs/no_such.md, which does not exist"
    assert _missing(readme, "shared/paper/notes.md") == "README.md cites shared/paper/notes.md, outside the repository"
    assert _missing(interfaces, "../../shared/x.md") == \
        "docs/interfaces.md cites ../../shared/x.md, outside the repository"


def test_every_cited_file_is_in_the_repository():
    problems = [why for path in _citing_files() for cited in cited_paths(path)
                if (why := _missing(path, cited)) is not None]
    assert problems == []
