"""The package's layers: imports point down, never in a cycle.

The layer order is written once, here (README "Layout" explains it). A module
may import modules of its own layer or of layers below it; an import inside a
function is kept only to defer a costly import and says so in a comment.
"""

import ast
import sys
from pathlib import Path

import pytest

PACKAGE_DIR = Path(__file__).resolve().parents[1] / "shipcrane_drake"

# Lowest first. ``errors``, ``files``, ``schema`` and ``version`` (the user-input error
# family, atomic file writing, the dataclass/YAML field checker, the version) are the foundation
# every layer may use.
LAYERS = (
    ("errors", "files", "schema", "version", "lcmtypes"),  # lcmtypes: generated LCM messages, no imports
    ("model",),  # thesis parameters, kinematics, URDF, plant, friction curves, ship frames
    ("gains",),  # the joint-gains type, Tables B.1-B.3, gain files, design, loop analysis
    ("config",),  # DiagramConfig and its parts: plain data with checks of their own fields
    ("systems",),  # one Drake LeafSystem (or small Diagram) per block of the thesis
    ("checks",),  # cross-field checks of a configuration, the commands' kinematic replay
    ("diagram",),  # build_diagram, its wiring, logging, simulate, Graphviz export
    ("scenarios",),  # scenario schema, generators, checks, the one load path
    ("analysis",),  # friction extraction, feasibility, model summary, holding torques
    ("studies",),  # running a study, its metrics, quick mode
    ("engine",),  # many runs on Dask.distributed: the cluster, the task runner, the progress display
    ("sweeps",),  # sweep specs, designs, one point's run, the results table, the statistics
    ("tuning",),  # gains tune: tuning specs, parametrisations, the robust search, its stages on the engine
    ("viz",),  # Meshcat view and replays, teleop, plots
    ("report",),  # run files, the report's jobs, documents, findings, the fault study
    ("hil",),  # the controller and the arm as two processes over LCM: the messages
    ("cli",),  # the shipcrane command
)
# The package facade (``shipcrane_drake/__init__.py``) and ``__main__`` sit
# above every layer: they re-export and start the CLI.
TOP = ("", "__main__")


def module_name(path: Path, package_dir: Path) -> str:
    parts = list(path.relative_to(package_dir).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer_of(module: str, layers=LAYERS):
    head = module.split(".")[0]
    for rank, names in enumerate(layers):
        if head in names:
            return rank
    return None


def _resolve(node: ast.ImportFrom, module: str, is_package: bool, package: str) -> str:
    if not node.level:
        return node.module or ""
    base = [package] + (module.split(".") if module else [])
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def package_imports(package_dir: Path):
    """{module: [(imported module, line, inside a function, has a comment)]} of one package.

    Module names are relative to the package ("" is its ``__init__``).
    ``from package.sub import name`` counts as an import of ``package.sub.name``
    when that is a module, else of ``package.sub``.
    """
    package = package_dir.name
    sources = {module_name(p, package_dir): p for p in package_dir.rglob("*.py")}
    graph = {}
    for module, path in sources.items():
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        inner, commented = set(), set()
        for function in ast.walk(tree):
            if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
                inner.update(id(n) for n in ast.walk(function) if isinstance(n, (ast.Import, ast.ImportFrom)))
        for node in ast.walk(tree):  # a run of imports is commented as a whole
            for body in (getattr(node, name, None) for name in ("body", "orelse", "finalbody", "handlers")):
                if not isinstance(body, list):
                    continue
                run = []
                for statement in body + [None]:
                    if isinstance(statement, (ast.Import, ast.ImportFrom)):
                        run.append(statement)
                        continue
                    if run:
                        first = run[0].lineno
                        text = lines[first - 2: run[-1].end_lineno]
                        if any("#" in line for line in text) or (first > 1 and lines[first - 2].strip().startswith("#")):
                            commented.update(id(n) for n in run)
                    run = []
        edges = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(node, module, path.name == "__init__.py", package)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}"[len(package) + 1:] in sources else base
                           for a in node.names]
            else:
                continue
            says_why = id(node) in commented
            for target in targets:
                if target == package or target.startswith(package + "."):
                    edges.append((target[len(package) + 1:], node.lineno, id(node) in inner, says_why))
                elif id(node) in inner:
                    edges.append((None, node.lineno, True, says_why))  # a third-party import in a function
        graph[module] = edges
    return graph


def find_cycle(graph: dict):
    """One import cycle as a list of modules [a, b, ..., a], or None."""
    edges = {m: sorted({t for t, *_ in e if t is not None and t in graph}) for m, e in graph.items()}
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in edges[node]:
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for node in sorted(edges):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def upward_imports(graph: dict, layers=LAYERS) -> list[str]:
    problems = []
    for module, edges in sorted(graph.items()):
        if module in TOP:
            continue
        own = layer_of(module, layers)
        if own is None:
            problems.append(f"{module}: in no layer; add it to LAYERS")
            continue
        for target, line, _, _ in edges:
            if target is None or target in TOP:
                if target in TOP:
                    problems.append(f"{module}:{line} imports the package facade; import the module itself")
                continue
            rank = layer_of(target, layers)
            if rank is not None and rank > own:
                problems.append(f"{module}:{line} imports {target}, a layer above it")
    return problems


def uncommented_function_imports(graph: dict) -> list[str]:
    """Imports inside functions whose run of imports has no comment on or just above it."""
    return sorted({f"{module}:{line}" for module, edges in graph.items()
                   for target, line, inner, commented in edges if inner and not commented})


# --------------------------------------------------------------------------
# The package
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def graph():
    return package_imports(PACKAGE_DIR)


def test_every_module_is_in_a_layer(graph):
    assert not [m for m in graph if m not in TOP and layer_of(m) is None]


def test_no_import_cycles(graph):
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_imports_point_down_the_layers(graph):
    problems = upward_imports(graph)
    assert not problems, "\n".join(problems)


def test_imports_inside_functions_say_why(graph):
    problems = uncommented_function_imports(graph)
    assert not problems, "imports inside functions without a comment (why deferred?):\n" + "\n".join(problems)


# --------------------------------------------------------------------------
# The checker itself fails on what it must catch
# --------------------------------------------------------------------------
def _package(tmp_path, files: dict) -> Path:
    root = tmp_path / "pkg"
    for name, text in {"__init__.py": "", **files}.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


LOW_HIGH = (("low",), ("high",))


def test_checker_finds_a_cycle_through_a_function_import(tmp_path):
    root = _package(tmp_path, {
        "low/__init__.py": "", "low/a.py": "from pkg.low import b\n",
        "low/b.py": "def f():\n    from pkg.low.a import x  # deferred\n",
    })
    graph = package_imports(root)
    assert find_cycle(graph) in (["low.a", "low.b", "low.a"], ["low.b", "low.a", "low.b"])


def test_checker_finds_an_upward_import_and_an_uncommented_one(tmp_path):
    root = _package(tmp_path, {
        "low/__init__.py": "", "high/__init__.py": "",
        "low/a.py": "def f():\n    from ..high import b\n",
        "high/b.py": "from pkg.low import a\n",
    })
    graph = package_imports(root)
    assert upward_imports(graph, LOW_HIGH) == ["low.a:2 imports high.b, a layer above it"]
    assert uncommented_function_imports(graph) == ["low.a:2"]
    assert find_cycle(graph) is not None
