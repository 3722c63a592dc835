"""Reward machines for continuing tasks: ``Acc = F ∪ 𝓕``, the forwarding δ_f, a text
language, well-formedness checks and diagrams.

Names are imported on first use, so that the command-line tools answer ``--help``
without loading sympy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rewardmachines.checks import CheckReport, CheckResult, check
    from rewardmachines.dsl import load, parse, parse_formula, to_dsl
    from rewardmachines.errors import AssumeViolation, DSLError, RewardMachineError
    from rewardmachines.formulas import holds, simplified_label
    from rewardmachines.library import BUILTIN, builtin, builtin_path
    from rewardmachines.ltl import from_ltl
    from rewardmachines.machine import RewardMachine, Run, Step, Transition
    from rewardmachines.reference import load_reference, read_reference, write_reference
    from rewardmachines.words import format_valuation_word, parse_valuation_word

_WHERE = {
    "CheckReport": "rewardmachines.checks",
    "CheckResult": "rewardmachines.checks",
    "check": "rewardmachines.checks",
    "load": "rewardmachines.dsl",
    "parse": "rewardmachines.dsl",
    "parse_formula": "rewardmachines.dsl",
    "to_dsl": "rewardmachines.dsl",
    "AssumeViolation": "rewardmachines.errors",
    "DSLError": "rewardmachines.errors",
    "RewardMachineError": "rewardmachines.errors",
    "holds": "rewardmachines.formulas",
    "simplified_label": "rewardmachines.formulas",
    "BUILTIN": "rewardmachines.library",
    "builtin": "rewardmachines.library",
    "builtin_path": "rewardmachines.library",
    "from_ltl": "rewardmachines.ltl",
    "RewardMachine": "rewardmachines.machine",
    "Run": "rewardmachines.machine",
    "Step": "rewardmachines.machine",
    "Transition": "rewardmachines.machine",
    "load_reference": "rewardmachines.reference",
    "read_reference": "rewardmachines.reference",
    "write_reference": "rewardmachines.reference",
    "format_valuation_word": "rewardmachines.words",
    "parse_valuation_word": "rewardmachines.words",
}

__all__ = [
    "BUILTIN",
    "AssumeViolation",
    "CheckReport",
    "CheckResult",
    "DSLError",
    "RewardMachine",
    "RewardMachineError",
    "Run",
    "Step",
    "Transition",
    "builtin",
    "builtin_path",
    "check",
    "format_valuation_word",
    "from_ltl",
    "holds",
    "load",
    "load_reference",
    "parse",
    "parse_formula",
    "parse_valuation_word",
    "read_reference",
    "simplified_label",
    "to_dsl",
    "write_reference",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'rewardmachines' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
