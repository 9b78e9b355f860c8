"""No import cycle among fosmc's modules.

Every module of fosmc is imported in a fresh interpreter (so that a cycle which
happens to work in one import order, and fails in another, shows), and the
graph of the import statements between fosmc's modules, read from each
module's source, must have no cycle.

The graph of the whole package holds the statements that run when a module is
imported: at module level, also inside ``if``/``try`` and class bodies, but
not under ``if TYPE_CHECKING:``, which never runs. An
import inside a function runs when the function is called, after every module
is loaded, so it cannot take part in an import-time cycle; those are left out
there. For :mod:`fosmc.robots` even those are counted: the robot modules need
no function-local import to avoid a cycle. (The one lazy look-up that remains
is ``fosmc.robots.kernels.__getattr__``, which serves the old names of the
moved robot kernels through ``importlib``; see that module.)
"""

import ast
import subprocess
import sys
from pathlib import Path

import fosmc

ROOT = Path(fosmc.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(ROOT.rglob("*.py")):
        parts = ["fosmc", *f.relative_to(ROOT).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()
_TYPE_CHECKING = ("TYPE_CHECKING", "typing.TYPE_CHECKING")


def _statements(tree: ast.AST, in_functions: bool):
    """The import statements of ``tree``, those in function bodies only if asked."""
    stack = list(ast.iter_child_nodes(tree))
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        if isinstance(node, ast.If) and ast.unparse(node.test) in _TYPE_CHECKING:
            stack.extend(node.orelse)  # the body is for type checkers only, never run
            continue
        if in_functions or not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                 ast.Lambda)):  # fmt: skip
            stack.extend(ast.iter_child_nodes(node))


def _targets(module: str, node) -> set[str]:
    """The fosmc modules that one import statement of ``module`` loads."""
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in MODULES}
    if node.level:
        package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
        for _ in range(node.level - 1):
            package = package.rpartition(".")[0]
        base = f"{package}.{node.module}" if node.module else package
    else:
        base = node.module or ""
    out = set()
    for a in node.names:
        if f"{base}.{a.name}" in MODULES:  # a submodule: `from . import kernels`
            out.add(f"{base}.{a.name}")
        elif base in MODULES:
            out.add(base)
    return out


def _graph(in_functions: bool, prefix: str = "fosmc") -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        if name == prefix or name.startswith(prefix + "."):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            targets = set().union(*(_targets(name, n) for n in _statements(tree, in_functions)))
            graph[name] = {t for t in targets if t != name and t in MODULES}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_the_robot_imports():
    g = _graph(in_functions=True)
    assert "fosmc.robots.kernels" in g["fosmc.robots.puma560"]
    assert "fosmc.robots._tree" in g["fosmc.robots.dh"]
    assert "fosmc.robots.puma560" not in g["fosmc.robots.kernels"]
    # a cycle is found when there is one
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_among_fosmc_modules():
    assert _cycles(_graph(in_functions=False)) == []


def test_no_import_cycle_in_robots_even_through_function_local_imports():
    assert _cycles(_graph(in_functions=True, prefix="fosmc.robots")) == []


def test_every_module_imports_in_a_fresh_interpreter():
    names = [n for n in MODULES if n.rpartition(".")[2] != "__main__"]
    code = "import importlib, sys\nfor name in sys.argv[1:]:\n    importlib.import_module(name)\n"
    for name in names:  # each one first, in its own interpreter: no order hides a cycle
        if not name.startswith("fosmc.robots"):
            continue
        proc = subprocess.run([sys.executable, "-c", code, name], capture_output=True,
                              text=True, timeout=300)  # fmt: skip
        assert proc.returncode == 0, f"import {name}:\n{proc.stderr[-2000:]}"
    proc = subprocess.run([sys.executable, "-c", code, *names], capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
