"""Read and write the text format of the reference reward-machine code
(Toro Icarte et al.'s ``reward_machines``), with a real parser and no ``eval``.

The format: line 1 the initial state, line 2 a list of terminal states, then one
transition per line, ``(u1, u2, 'dnf formula', ConstantRewardFunction(r))``, where the
formula is a DNF over ``&``, ``|``, ``!`` and proposition names (or ``True``). ``#``
starts a comment. As in the reference loader, transitions out of terminal states are
ignored. States become the strings ``"0"``, ``"1"``, ...

Read as the reference code reads it: ``True`` and ``False`` are constants wherever they
stand in a formula, and of two lines with the same ``(u1, u2)`` the last one counts
(with a :class:`ReferenceFormatWarning` that names both lines).
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import sympy
from sympy.logic import boolalg

from rewardmachines.dsl import parse_formula, read_machine_file
from rewardmachines.errors import DSLError, RewardMachineError
from rewardmachines.formulas import propositions_of
from rewardmachines.machine import RewardMachine, Transition

_INT = re.compile(r"-?\d+")
_LIST = re.compile(r"\[\s*(-?\d+(\s*,\s*-?\d+)*)?\s*,?\s*\]")
_EDGE = re.compile(
    r"\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(?P<q>['\"])(?P<formula>.*?)(?P=q)\s*,\s*"
    r"(?P<fn>[A-Za-z_]\w*)\s*\((?P<args>[^()]*)\)\s*\)"
)
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
#: State numbers longer than this are refused (Python's int() stops at 4,300 digits).
MAX_STATE_DIGITS = 100


class ReferenceFormatWarning(UserWarning):
    """The file is read as the reference code reads it, which may not be what was meant."""


def _strip_comment(line: str) -> str:
    quote: str | None = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i].rstrip()
    return line.rstrip()


class _Lines:
    """The file's lines, for errors that point into them."""

    def __init__(self, text: str, path: str) -> None:
        # split at "\n" only, as line numbers are counted (see rewardmachines.dsl)
        self.raw = [line.removesuffix("\r") for line in text.split("\n")]
        numbered = [(i + 1, _strip_comment(line)) for i, line in enumerate(self.raw)]
        self.numbered = [(n, line.strip()) for n, line in numbered if line.strip()]
        self.path = path

    def fail(self, message: str, line: int, column: int = 1) -> DSLError:
        return DSLError(
            message, path=self.path, line=line, column=column, source_line=self.raw[line - 1]
        )

    def indent(self, line: int) -> int:
        return len(self.raw[line - 1]) - len(self.raw[line - 1].lstrip())

    def state_number(self, digits: str, line: int) -> int:
        if len(digits.lstrip("-")) > MAX_STATE_DIGITS:
            raise self.fail(
                f"a state number of {len(digits.lstrip('-'))} digits; at most "
                f"{MAX_STATE_DIGITS} are read",
                line,
                self.raw[line - 1].find(digits) + 1,
            )
        return int(digits)

    def edge(self, number: int, line: str) -> tuple[int, int, re.Match[str], float]:
        """An edge line's states, its match and its reward (checked)."""
        match = _EDGE.fullmatch(line)
        if match is None:
            raise self.fail("expected (u1, u2, 'formula', ConstantRewardFunction(r))", number)
        u1 = self.state_number(match.group(1), number)
        u2 = self.state_number(match.group(2), number)
        if match.group("fn") != "ConstantRewardFunction":
            raise self.fail(
                f"reward function {match.group('fn')}() is not supported "
                "(only ConstantRewardFunction)",
                number,
                match.start("fn") + 1 + self.indent(number),
            )
        args = match.group("args").strip()
        if not _NUMBER.fullmatch(args):
            raise self.fail(f"ConstantRewardFunction needs one number, not {args!r}", number)
        if not math.isfinite(float(args)):
            raise self.fail(f"the reward {args[:20]}... is too large for a float", number)
        return u1, u2, match, float(args)

    def guard(self, number: int, match: re.Match[str]) -> sympy.Basic:
        """The edge's formula; the reference code reads the atoms True and False as
        constants."""
        formula_text = match.group("formula").strip()
        try:
            guard = (
                sympy.true
                if formula_text == "True"
                else sympy.false
                if formula_text == "False"
                else parse_formula(formula_text, path=self.path)
            )
        except DSLError as error:
            offset = match.start("formula") + self.indent(number)
            raise self.fail(error.message, number, offset + (error.column or 1)) from None
        return guard.subs({sympy.Symbol("True"): sympy.true, sympy.Symbol("False"): sympy.false})


def read_reference(text: str, *, path: str = "<string>", name: str | None = None) -> RewardMachine:
    """Parse the reference format into an (episodic) :class:`RewardMachine`."""
    lines = _Lines(text, path)
    numbered = lines.numbered
    if len(numbered) < 2:
        raise DSLError(
            "expected the initial state and the list of terminal states", path=path, line=1
        )
    (first_no, first), (second_no, second) = numbered[0], numbered[1]
    if not _INT.fullmatch(first):
        raise lines.fail(f"the initial state must be an integer, not {first!r}", first_no)
    if not _LIST.fullmatch(second):
        raise lines.fail(
            f"expected a list of terminal states like [2, 3], not {second!r}", second_no
        )
    terminal = {lines.state_number(x, second_no) for x in _INT.findall(second)}
    initial = lines.state_number(first, first_no)
    mentioned: set[int] = {initial} | terminal
    transitions: list[Transition] = []
    line_of: dict[tuple[int, int], int] = {}
    for number, line in numbered[2:]:
        u1, u2, match, reward = lines.edge(number, line)
        mentioned |= {u1, u2}
        if u1 in terminal:
            continue  # the reference loader skips transitions out of terminal states
        guard = lines.guard(number, match)
        if (u1, u2) in line_of:
            warnings.warn(
                f"{path}:{number}: transition ({u1}, {u2}) is given again (first on line "
                f"{line_of[(u1, u2)]}); the reference code keeps the last one, and so does "
                "this reader",
                ReferenceFormatWarning,
                stacklevel=2,
            )
            transitions = [t for t in transitions if (t.source, t.target) != (str(u1), str(u2))]
        line_of[(u1, u2)] = number
        transitions.append(Transition(str(u1), str(u2), guard, reward))
    states = [str(u) for u in sorted(mentioned)]
    propositions: list[str] = sorted(set().union(*(propositions_of(t.guard) for t in transitions)))
    try:
        return RewardMachine(
            name=name,
            states=states,
            propositions=propositions,
            initial=str(initial),
            terminal={str(u) for u in terminal},
            transitions=transitions,
        )
    except RewardMachineError as error:
        raise DSLError(str(error), path=path) from None


def load_reference(path: str | Path) -> RewardMachine:
    return read_reference(read_machine_file(path), path=str(path))


def write_reference(machine: RewardMachine, *, drop_unsupported: bool = False) -> str:
    """The machine in the reference format, states numbered in declaration order.

    The format has no 𝓕, no δ_f and no ``assume``: such a machine raises
    :class:`RewardMachineError` unless ``drop_unsupported`` is set.
    """
    lost = []
    if machine.accepting:
        lost.append("the Muller table 𝓕")
    if machine.forwarding_transitions():
        lost.append("the forwarding δ_f")
    if machine.assume is not sympy.true:
        lost.append("the assume formula")
    if lost and not drop_unsupported:
        raise RewardMachineError(
            "the reference format cannot express "
            + " and ".join(lost)
            + " (pass drop_unsupported=True to leave them out)"
        )
    number = {u: i for i, u in enumerate(machine.states)}
    terminal = sorted(number[u] for u in machine.terminal)
    lines = [f"{number[machine.initial]} # initial state", f"{terminal} # terminal states"]
    # The reference code keeps one formula per (u1, u2): transitions between the same two
    # states become one line, which needs them to share their reward.
    pairs: dict[tuple[str, str], list[Transition]] = {}
    for t in machine.delta_u_transitions():
        pairs.setdefault((t.source, t.target), []).append(t)
    for (source, target), group in pairs.items():
        rewards = sorted({t.reward for t in group})
        if len(rewards) > 1:
            raise RewardMachineError(
                f"the transitions {source!r} -> {target!r} with rewards "
                + " and ".join(f"{r:g}" for r in rewards)
                + " cannot be written: the reference format has one formula and one "
                "reward per pair of states"
            )
        formula = _dnf_text(sympy.Or(*(t.guard for t in group)))
        if formula is None:
            continue  # a guard that never holds
        reward = int(rewards[0]) if rewards[0].is_integer() else rewards[0]
        lines.append(
            f"({number[source]},{number[target]},'{formula}',ConstantRewardFunction({reward}))"
        )
    return "\n".join(lines) + "\n"


def _dnf_text(guard: sympy.Basic) -> str | None:
    if guard is sympy.true:
        return "True"
    dnf = boolalg.to_dnf(guard, simplify=len(propositions_of(guard)) <= 8)
    if dnf is sympy.false:
        return None
    if dnf is sympy.true:
        return "True"
    for name in propositions_of(dnf):
        if not re.fullmatch(r"[A-Za-z_]\w*", name):
            raise RewardMachineError(
                f"proposition {name!r} cannot be written in the reference format"
            )
    terms = dnf.args if isinstance(dnf, boolalg.Or) else (dnf,)
    written = []
    for term in sorted(terms, key=sympy.default_sort_key):
        literals = term.args if isinstance(term, boolalg.And) else (term,)
        written.append(
            "&".join(
                f"!{lit.args[0]}" if isinstance(lit, boolalg.Not) else str(lit)
                for lit in sorted(literals, key=lambda x: str(x).lstrip("~"))
            )
        )
    return "|".join(written)
