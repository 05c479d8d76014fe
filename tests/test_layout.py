"""The layers of the project, checked on the import graph of the package files.

Lowest first: `reduced.contract` (what every model shares), the reduced model, its
analyses (`reduced.sweeps`, `reduced.phase`), its figures (`reduced.plotting`), the thin
film (which may use only the contract of `reduced`), and the application layer
`comparisons` (command line, comparisons, report). A module may import only modules of
its own layer or lower ones, the import graph has no cycle (an import inside a function
counts as much as one at the top), argparse lives in the command line only, and matplotlib
is imported only inside the functions of the model packages' plotting modules.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("reduced", "thinfilm", "comparisons")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_package(module: str) -> bool:
    return (ROOT / module.replace(".", "/") / "__init__.py").exists()


def _exists(module: str) -> bool:
    return _is_package(module) or (ROOT / (module.replace(".", "/") + ".py")).exists()


def _imported_names(module: str, path: Path):
    """(dotted name, the module it is imported from, line, inside a function) for every name a file imports.

    ``import a.b`` gives ``a.b`` from ``a.b``; ``from .m import x`` gives ``pkg.m.x`` from ``pkg.m``.
    """
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    functions = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    nested = {id(n) for f in functions for n in ast.walk(f) if n is not f}
    for node in ast.walk(tree):
        inside = id(node) in nested
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, alias.name, node.lineno, inside
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            for alias in node.names:
                yield f"{source}.{alias.name}", source, node.lineno, inside


def _imports(path: Path):
    """(imported module, line, inside a function) for every import of a file."""
    for name, source, line, inside in _imported_names(_module_name(path), path):
        # "from pkg import submodule" depends on the submodule, else on pkg itself
        yield (name if _exists(name) else source), line, inside


def _graph():
    graph = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            graph[_module_name(path)] = (path, list(_imports(path)))
    return graph


GRAPH = _graph()


def _layer(module: str) -> int:
    """The layer of a project module (higher layers build on lower ones)."""
    if module == "reduced.contract" or module.startswith("reduced.contract."):
        return 0
    if module.startswith("reduced.sweeps"):
        return 2
    if module == "reduced.phase":
        return 3
    if module == "reduced.plotting":
        return 4
    if module == "reduced":
        return 5
    if module.startswith("reduced."):
        return 1
    if module.startswith("thinfilm."):
        return 6
    if module == "thinfilm":
        return 7
    if module.startswith("comparisons.cli") or module.startswith("comparisons.scripts"):
        return 9
    return 8  # comparisons


def _project(name: str) -> bool:
    return name.split(".")[0] in PACKAGES


def test_the_graph_sees_every_package_file():
    assert len(GRAPH) > 40
    for name in ("reduced.contract", "reduced.simulate", "thinfilm.solver", "comparisons.cli"):
        assert name in GRAPH


def layer_violations(graph) -> list[str]:
    """Imports of a higher layer's module, as ``file:line module -> target``."""
    bad = []
    for module, (path, imports) in graph.items():
        for target, line, _ in imports:
            if _project(target) and _layer(target) > _layer(module):
                bad.append(f"{path}:{line} {module} -> {target}")
    return bad


def find_cycles(graph) -> list[str]:
    """Cycles of the project-internal import graph (depth-first search), as ``a -> b -> a``."""
    edges = {
        module: {t for t, _, _ in imports if _project(t) and t != module and t in graph}
        for module, (_, imports) in graph.items()
    }
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*stack[stack.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])
    return cycles


def test_a_lower_layer_never_imports_a_higher_one():
    assert layer_violations(GRAPH) == []


def test_the_import_graph_has_no_cycle():
    assert find_cycles(GRAPH) == []


def test_the_checks_catch_a_wrong_import_and_a_cycle():
    # a contract module importing the model, and two model modules importing each other
    graph = {
        "reduced.contract.scene": ("scene.py", [("reduced.simulate", 3, False)]),
        "reduced.simulate": ("simulate.py", [("reduced.deposit", 5, True)]),
        "reduced.deposit": ("deposit.py", [("reduced.simulate", 7, False)]),
    }
    assert layer_violations(graph) == ["scene.py:3 reduced.contract.scene -> reduced.simulate"]
    assert find_cycles(graph) == ["reduced.simulate -> reduced.deposit -> reduced.simulate"]


def test_the_thin_film_uses_only_the_contract_of_reduced():
    bad = []
    for module, (path, imports) in GRAPH.items():
        if not module.startswith("thinfilm"):
            continue
        for target, line, _ in imports:
            if target.split(".")[0] == "reduced" and not target.startswith("reduced.contract"):
                bad.append(f"{path.relative_to(ROOT)}:{line} -> {target}")
    assert bad == []


def private_reach_ins(modules) -> list[str]:
    """Imports of another package's underscore module or name, as ``file:line module -> target``.

    ``a.b._c`` (a module, or a name of the package ``a.b``) and ``a.b.m._c`` (a name of the
    module ``a.b.m``) belong to the package ``a.b``: only modules inside ``a.b`` may import
    them. Everything else goes through the package's public surface.
    """
    bad = []
    for module, path in modules:
        for target, _, line, _ in _imported_names(module, path):
            parts = target.split(".")
            if not _project(target):
                continue
            for i, part in enumerate(parts):
                if part.startswith("_") and not part.startswith("__"):
                    owner = ".".join(parts[:i])
                    owner = owner if _is_package(owner) else owner.rpartition(".")[0]
                    if not (module == owner or module.startswith(owner + ".")):
                        bad.append(f"{path}:{line} {module} -> {target}")
                    break
    return bad


def test_no_module_imports_another_packages_private_module_or_name():
    assert private_reach_ins((module, path) for module, (path, _) in GRAPH.items()) == []


def test_the_private_check_catches_a_reach_in(tmp_path):
    peer = tmp_path / "peer.py"
    peer.write_text("from reduced.kernel._machine import integrate\nfrom reduced.sweeps import _batch\n")
    own = tmp_path / "own.py"
    own.write_text("from reduced.kernel._machine import integrate\n")
    found = private_reach_ins([("comparisons.peer", peer), ("reduced.kernel.own", own)])
    assert found == [
        f"{peer}:1 comparisons.peer -> reduced.kernel._machine.integrate",
        f"{peer}:2 comparisons.peer -> reduced.sweeps._batch",
    ]


@pytest.mark.parametrize("package", ["reduced", "thinfilm"])
def test_model_packages_have_no_command_line_and_draw_in_one_module(package):
    bad = []
    for module, (path, imports) in GRAPH.items():
        if not module.startswith(package):
            continue
        for target, line, inside in imports:
            top = target.split(".")[0]
            if top == "argparse":
                bad.append(f"{path.relative_to(ROOT)}:{line} imports argparse")
            if top == "matplotlib" and (module != f"{package}.plotting" or not inside):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports matplotlib")
    assert bad == []


def test_importing_the_models_loads_no_plotting_library():
    code = "import sys, reduced, thinfilm; print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert result.stdout.strip() == "[]"
