"""The package's module-level imports form no cycle.

Every module of ``gridplan/`` (and ``kernels/``, installed as ``gridplan.kernels``) is parsed
with ``ast``; an edge A -> B is an import of gridplan module B that runs when A is imported
(module level, including top-level ``if`` / ``try`` blocks, but not ``if TYPE_CHECKING:``).
Imports inside functions do not count: they run later, when every module is loaded.
``from P import name`` is an import of module ``P.name`` where that is a module, else of ``P``.
A submodule's implicit import of its parent packages is not an edge (every submodule has it).
The stricter graph (``function_level=True``) counts every import statement, and also every
string constant that names a gridplan submodule (``"gridplan.x"``): the lazy imports (``importlib.import_module``
of a name in an ``_EXPORTS`` table, a package's ``__getattr__``) run later too.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"gridplan": ROOT / "gridplan", "gridplan.kernels": ROOT / "kernels"}


def module_files() -> dict[str, Path]:
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join([package, *parts])] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def module_level_imports(tree: ast.Module):
    """Import statements that run at import time (not in functions, classes' methods, or
    ``if TYPE_CHECKING:``)."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            stack.extend(node.orelse if _is_type_checking(node.test) else node.body + node.orelse)
        elif isinstance(node, (ast.Try, ast.With, ast.ClassDef)):
            for field in ("body", "orelse", "finalbody", "handlers"):
                for child in getattr(node, field, []):
                    stack.extend(child.body if isinstance(child, ast.ExceptHandler) else [child])


def import_graph(function_level: bool = False) -> dict[str, set[str]]:
    """Edges between gridplan modules; ``function_level=True`` counts every import statement,
    wherever it is (a stricter check than the test's)."""
    files = module_files()
    graph = {name: set() for name in files}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        tree = ast.parse(path.read_text(), str(path))
        nodes = ([n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
                 if function_level else module_level_imports(tree))
        for node in nodes:
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:  # relative: from the module's package, up level - 1
                    anchor = name.split(".") if is_package else name.split(".")[:-1]
                    anchor = anchor[: len(anchor) - (node.level - 1)]
                    base = ".".join(anchor + ([base] if base else []))
                # ``from P import m`` with P.m a module is ``import P.m``; else it needs P itself
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in files else base
                           for alias in node.names]
            graph[name] |= {t for t in targets if t in files and t != name}
        if function_level:  # lazy imports name their module as a string
            graph[name] |= {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
                            and isinstance(n.value, str) and "." in n.value and n.value in files
                            and n.value != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as [a, b, ..., a], or None."""
    state, path = {}, []

    def visit(node):
        state[node] = "open"
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node] = "done"
        path.pop()
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_graph_sees_the_pipeline():
    graph = import_graph()
    assert "gridplan.geodesic.matrix" in graph["gridplan.geodesic"]
    assert "gridplan.kernels.shadow" in graph["gridplan.certify"]


def test_cycle_finder():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "module-level import cycle: " + " -> ".join(cycle)


def _reaches(graph: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = set(), list(graph[start])
    while todo:
        node = todo.pop()
        if node == goal:
            return True
        if node not in seen:
            seen.add(node)
            todo.extend(graph[node])
    return False


def test_no_cycle_through_the_product_modules_even_inside_functions():
    """The plan's result types (gridplan.result) sit below the pipeline (plan) and beside the
    file formats (outputs): no import, wherever it is, leads from one of them back to itself.
    (The placement registry's lazy load of its built-in methods is a cycle by design.)"""
    graph = import_graph(function_level=True)
    for module in ("gridplan.plan", "gridplan.result", "gridplan.outputs", "gridplan.plot", "gridplan.cli"):
        assert not _reaches(graph, module, module), f"{module} imports itself through others"
    assert "gridplan.result" in graph["gridplan.plan"] and "gridplan.plan" not in graph["gridplan.outputs"]


def _fresh(code: str) -> str:
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_command_and_the_params_load_without_jax():
    """`gridplan --help`, argument errors and config checks answer without importing JAX."""
    out = _fresh("import sys, gridplan.cli, gridplan.params\n"
                 "gridplan.cli.build_parser()\n"
                 "gridplan.params.PlanParams.from_dict({'method': 'rds', 'som': {'gain0': 5}})\n"
                 "print('jax' in sys.modules, 'gridplan.plan' in sys.modules)")
    assert out == "False False"


def test_lazy_exports_keep_the_public_names():
    """`gridplan.plan` stays the function even after its submodule loads; every name of
    `gridplan.__all__` resolves; the moved params are the same classes at their old paths."""
    out = _fresh("import gridplan, gridplan.plan\n"
                 "from gridplan.plan import Plan, RobotRoute, RunRecord, SCHEMA, map_cleanup\n"
                 "from gridplan.placement.bp import BPParams\n"
                 "from gridplan.placement.prune import PruneOption\n"
                 "from gridplan.kernels.som import SOMParams\n"
                 "from gridplan.placement._place import check_coverage\n"
                 "assert callable(gridplan.plan) and gridplan.plan.__module__ == 'gridplan.plan'\n"
                 "assert all(getattr(gridplan, n) is not None for n in gridplan.__all__)\n"
                 "assert Plan is gridplan.Plan and BPParams is gridplan.BPParams and SOMParams is gridplan.SOMParams\n"
                 "print('ok')")
    assert out == "ok"


def test_top_level_private_modules_are_the_documented_shared_ones():
    """A stage's private helper lives inside its stage's package; the top level holds only the
    private modules that ARCHITECTURE.md names as shared by several packages."""
    import re

    on_disk = {p.name for p in (ROOT / "gridplan").glob("_*.py") if p.name != "__init__.py"}
    documented = set(re.findall(r"`gridplan/(_[a-z_]+\.py)`", (ROOT / "docs" / "ARCHITECTURE.md").read_text()))
    assert on_disk == documented
    users = {name: set() for name in on_disk}
    for module, edges in import_graph(function_level=True).items():
        for name in on_disk:
            if f"gridplan.{name[:-3]}" in edges:
                users[name].add(module)
    assert len(users["_lazy.py"]) >= 2 and users["_version.py"], users
