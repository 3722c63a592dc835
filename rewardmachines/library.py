"""The thesis's reward machines, shipped as DSL files. The gantry machine is the one
``gantry.rm.machine.cell_machine`` generates for the thesis's cell (a test checks that)."""

from __future__ import annotations

from importlib import resources

from rewardmachines.dsl import parse
from rewardmachines.machine import RewardMachine

#: Shipped machines: name -> file in ``rewardmachines/machines``.
BUILTIN = {
    "running-example-episodic": "running_example_episodic.rm",
    "running-example-continuing": "running_example_continuing.rm",
    "running-example": "running_example.rm",
    "gantry": "gantry_two_grippers.rm",
}


def builtin(name: str) -> RewardMachine:
    """One of the shipped machines (see :data:`BUILTIN`)."""
    if name not in BUILTIN:
        raise KeyError(f"no built-in machine {name!r}; choose from {', '.join(BUILTIN)}")
    return parse(builtin_text(name), path=f"<builtin {name}>")


def builtin_text(name: str) -> str:
    return resources.files("rewardmachines").joinpath("machines", BUILTIN[name]).read_text("utf-8")


def builtin_path(name: str) -> str:
    return str(resources.files("rewardmachines").joinpath("machines", BUILTIN[name]))
