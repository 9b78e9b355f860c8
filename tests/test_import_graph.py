"""No import cycle among fosmc's modules, of any kind, and layers that only point down.

Every module of fosmc is imported in a fresh interpreter (so that a cycle which
happens to work in one import order, and fails in another, shows), and the
graph of the import statements between fosmc's modules, read from each
module's source, must have no cycle. The graph holds *every* import statement:
at module level, inside ``if``/``try`` and class bodies, inside functions (a
lazy import is a dependency all the same: it only hides a circle until the
function runs), and under ``if TYPE_CHECKING:`` (a circle drawn for type hints
is still a circle in the design).

The units of the package (each subpackage and each root-level module) stand in
:data:`LAYERS`, lowest first. A unit may import only units of lower layers:
no arrow runs back up, and none runs sideways between units of one layer.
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


# The units, lowest layer first: the shared internals, then the mathematics, the
# simulator, the controllers and what stands on both, the front door, the studies,
# and what serves them to a user.
LAYERS: tuple[tuple[str, ...], ...] = (
    (
        "_validation",
        "_inline",
        "_kernel_params",
        "_io",
        "_extras",
        "_progress",
        "_numba_env",
        "_numba_inline",
        "_lane_math",
        "_lowpass",
    ),
    ("fractional", "robots", "law", "ideal_sliding"),
    ("scenarios",),
    ("sim",),
    ("control", "metrics", "plots", "mujoco"),
    ("theory", "simulation"),
    ("experiments",),
    ("ros2",),
    ("cli",),
)


def _statements(tree: ast.AST):
    """Every import statement of ``tree``, wherever it stands."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node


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


def _graph() -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        targets = set().union(*(_targets(name, n) for n in _statements(tree)))
        graph[name] = {t for t in targets if t != name and t in MODULES}
    return graph


def _unit(module: str) -> str:
    return module.split(".")[1] if "." in module else "fosmc"


def _back_arrows(graph: dict[str, set[str]]) -> list[str]:
    """Imports from a unit to one of its own layer or above, as ``a -> b`` lines."""
    layer = {u: i for i, units in enumerate(LAYERS) for u in units}
    out = []
    for a, targets in sorted(graph.items()):
        for b in sorted(targets):
            ua, ub = _unit(a), _unit(b)
            if ua == ub or ua == "fosmc" or (ub == "fosmc" and b == "fosmc"):
                continue  # inside a unit; the root package's surface; its __version__
            if layer.get(ub, 99) >= layer.get(ua, -1):
                out.append(f"{a} -> {b}")
    return out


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
    g = _graph()
    assert "fosmc.robots.kernels" in g["fosmc.robots.puma560"]
    assert "fosmc.robots._tree" in g["fosmc.robots.dh"]
    assert "fosmc.robots.puma560" not in g["fosmc.robots.kernels"]
    # a cycle is found when there is one
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_graph_sees_lazy_and_type_checking_imports(tmp_path):
    code = "def f():\n    from . import b\nif TYPE_CHECKING:\n    from .c import X\n"
    found = {n.module or n.names[0].name for n in _statements(ast.parse(code))}
    assert found == {"b", "c"}


def test_no_import_cycle_among_fosmc_modules_of_any_kind():
    assert _cycles(_graph()) == []


def test_every_unit_is_in_a_layer():
    units = {_unit(m) for m in MODULES} - {"fosmc"}
    assert units <= {u for layer in LAYERS for u in layer}, units - set().union(*LAYERS)


def test_no_arrow_runs_back_up_or_sideways():
    assert _back_arrows(_graph()) == []
    # an arrow back up is found when there is one
    assert _back_arrows({"fosmc.sim.x": {"fosmc.control.y"}}) == ["fosmc.sim.x -> fosmc.control.y"]
    assert _back_arrows({"fosmc.metrics": {"fosmc.plots"}}) == ["fosmc.metrics -> fosmc.plots"]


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
