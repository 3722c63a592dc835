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
#: The simulator core: the cell, its files, policies, bound, environment and evaluation
#: (gantry-sim, which plays the experiments' seed streams of rl.seeds, is experiment code).
GANTRY_CORE = ("config", "cellfile", "cell", "policies", "bound", "optimum", "env", "evaluation")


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
    tree = ast.parse(path.read_text("utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("gantry."):
            found.add(node.module.split(".")[1])
    return found


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_flow_one_way(package: str) -> None:
    for path in sorted((ROOT / package).rglob("*.py")):
        wrong = imported_packages(path) & FORBIDDEN[package]
        assert not wrong, f"{path.relative_to(ROOT)} imports {sorted(wrong)}"


@pytest.mark.parametrize("module", GANTRY_CORE)
def test_the_simulator_core_imports_no_rl_or_reward_machines(module: str) -> None:
    # the module itself and every gantry module it reaches
    todo, seen = [module], set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = ROOT / "gantry" / f"{name}.py"
        wrong = imported_packages(path) & {"rl", "rewardmachines"}
        assert not wrong, f"gantry/{name}.py (reached from gantry.{module}) imports {wrong}"
        todo += sorted(gantry_modules_imported(path))


@pytest.mark.parametrize(("package", "root"), [("gantry", "GantryError"), ("rl", "RLError")])
def test_each_package_has_one_exception_root(package: str, root: str) -> None:
    import importlib
    import inspect

    base = getattr(importlib.import_module(package), root)
    for path in sorted((ROOT / package).glob("*.py")):
        if path.stem == "sim_entry":  # runs gantry-sim when imported
            continue
        module = importlib.import_module(f"{package}.{path.stem}")
        for name, value in vars(module).items():
            # the public ones: a private class may carry control flow inside a module
            own = inspect.isclass(value) and value.__module__ == module.__name__
            own = own and not name.startswith("_")
            if own and issubclass(value, Exception):
                assert issubclass(value, base), f"{package}.{path.stem}.{name} is no {root}"
