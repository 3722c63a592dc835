"""Imports flow one way: automata <- rewardmachines <- rl <- the gantry experiments, and
the gantry simulator core imports no RL or reward-machine code (read from the sources,
lazy imports inside functions included)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PACKAGES = ("automata", "rewardmachines", "rl", "gantry")
FORBIDDEN = {
    "automata": {"rewardmachines", "rl", "gantry"},
    "rewardmachines": {"rl", "gantry"},
    "rl": {"gantry"},
}
#: gantry's layers, by folder, lowest first: a module imports gantry modules of its own
#: layer or a lower one (and the package root's ``gantry.errors``), never a higher one.
GANTRY_LAYERS = ("sim", "rm", "experiments", "cli")
#: what each layer may not import besides (the simulator core: no learning, no machines)
LAYER_FORBIDDEN = {"sim": {"rl", "rewardmachines"}, "rm": {"rl"}}


def gantry_module(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text("utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module.split(".")[0])
    return names


def gantry_modules_imported(path: Path) -> set[str]:
    """The gantry modules ``path`` imports (lazy imports inside functions included)."""
    tree = ast.parse(path.read_text("utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("gantry."):
            found.add(node.module)
            # "from gantry.sim import optimum": a module of that package
            for alias in node.names:
                if (ROOT / node.module.replace(".", "/") / f"{alias.name}.py").exists():
                    found.add(f"{node.module}.{alias.name}")
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("gantry.")}
    return found


def layer_of(module: str) -> int:
    parts = module.split(".")
    return GANTRY_LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in GANTRY_LAYERS else -1


GANTRY_FILES = sorted((ROOT / "gantry").rglob("*.py"))


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_flow_one_way(package: str) -> None:
    for path in sorted((ROOT / package).rglob("*.py")):
        wrong = imported_packages(path) & FORBIDDEN[package]
        assert not wrong, f"{path.relative_to(ROOT)} imports {sorted(wrong)}"


@pytest.mark.parametrize("path", GANTRY_FILES, ids=lambda p: gantry_module(p))
def test_gantry_imports_its_layers_downwards(path: Path) -> None:
    module = gantry_module(path)
    own = layer_of(module)
    for other in sorted(gantry_modules_imported(path)):
        if other == "gantry.errors" or module == "gantry":  # the root: errors, public API
            continue
        assert layer_of(other) <= own, f"{module} (layer {own}) imports {other}, above it"
    if own >= 0:
        wrong = imported_packages(path) & LAYER_FORBIDDEN.get(GANTRY_LAYERS[own], set())
        assert not wrong, f"{module} imports {sorted(wrong)}"


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_circle_inside_a_package(package: str) -> None:
    """No circle of imports, not even through the imports inside functions
    (``TYPE_CHECKING`` blocks aside)."""
    import networkx as nx

    graph = nx.DiGraph()
    for path in sorted((ROOT / package).rglob("*.py")):
        module = gantry_module(path)
        graph.add_node(module)
        for other in _imports_within(path, package, lazy=True):
            if other not in (module, package):
                graph.add_edge(module, other)
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, f"{package}: import circles {cycles}"


def _imports_within(path: Path, package: str, lazy: bool) -> set[str]:
    """The modules of ``package`` that ``path`` imports: at load time, or with ``lazy``
    inside functions too (``if TYPE_CHECKING:`` blocks never)."""
    tree = ast.parse(path.read_text("utf-8"))
    nodes: list[ast.AST] = []
    todo: list[ast.AST] = [tree]
    while todo:
        node = todo.pop()
        nodes.append(node)
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            if not lazy and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            todo.append(child)
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            if node.module.split(".")[0] != package:
                continue
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                if (ROOT / candidate.replace(".", "/")).with_suffix(".py").exists():
                    found.add(candidate)
                else:
                    found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == package}
    return found


@pytest.mark.parametrize(("package", "root"), [("gantry", "GantryError"), ("rl", "RLError")])
def test_each_package_has_one_exception_root(package: str, root: str) -> None:
    import importlib
    import inspect

    base = getattr(importlib.import_module(package), root)
    for path in sorted((ROOT / package).rglob("*.py")):
        if path.stem == "sim_entry":  # runs gantry-sim when imported
            continue
        module = importlib.import_module(gantry_module(path))
        for name, value in vars(module).items():
            # the public ones: a private class may carry control flow inside a module
            own = inspect.isclass(value) and value.__module__ == module.__name__
            own = own and not name.startswith("_")
            if own and issubclass(value, Exception):
                assert issubclass(value, base), f"{package}.{path.stem}.{name} is no {root}"


#: The longest a function of the packages may be (docs/architecture.md).
MAX_FUNCTION_LINES = 80


@pytest.mark.parametrize("package", PACKAGES)
def test_no_function_is_longer_than_a_screen(package: str) -> None:
    long = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long.append(f"{gantry_module(path)}.{node.name}: {length} lines")
    assert not long, long
