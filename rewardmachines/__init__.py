"""Reward machines for continuing tasks: ``Acc = F ∪ 𝓕``, the forwarding δ_f, a text
language, well-formedness checks and diagrams."""

from rewardmachines.checks import CheckReport, CheckResult, check
from rewardmachines.dsl import load, parse, parse_formula, to_dsl
from rewardmachines.errors import AssumeViolation, DSLError, RewardMachineError
from rewardmachines.formulas import holds, simplified_label
from rewardmachines.library import BUILTIN, builtin, builtin_path, two_gripper_machine
from rewardmachines.machine import RewardMachine, Run, Step, Transition
from rewardmachines.reference import load_reference, read_reference, write_reference
from rewardmachines.words import format_valuation_word, parse_valuation_word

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
    "holds",
    "load",
    "load_reference",
    "parse",
    "parse_formula",
    "parse_valuation_word",
    "read_reference",
    "simplified_label",
    "to_dsl",
    "two_gripper_machine",
    "write_reference",
]
