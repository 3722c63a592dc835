"""The reward-machine text language: parser (lark) and printer.

See docs/dsl.md for the language. ``parse`` inverts ``to_dsl``:
``parse(to_dsl(m)) == m`` for every machine whose names the language can write.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import sympy
from lark import Lark, Token, Transformer, Tree
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedEOF, UnexpectedToken
from lark.lexer import PatternStr

from rewardmachines.errors import DSLError, RewardMachineError
from rewardmachines.formulas import Guard, to_text
from rewardmachines.machine import RewardMachine, Transition

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\([A-Za-z0-9_,]*\))?")
KEYWORDS = frozenset(
    {"name", "propositions", "states", "initial", "terminal", "accept", "assume", "else"}
    | {"true", "false"}
)
_PARSER: Lark | None = None

#: How an error names the tokens it expected: a keyword or a symbol by its spelling in
#: quotes (taken from the grammar), these by what they are.
_TOKEN_NAMES = {
    "IDENT": "a name",
    "STRING": "a quoted name",
    "NUMBER": "a number",
    "$END": "the end of the file",
}


def _parser() -> Lark:
    global _PARSER
    if _PARSER is None:
        grammar = resources.files("rewardmachines").joinpath("grammar.lark").read_text("utf-8")
        # Formulas are built while parsing (no tree for them), and positions come from
        # tokens, not propagated through every node: both matter for large machines.
        _PARSER = Lark(
            grammar,
            parser="lalr",
            maybe_placeholders=False,
            propagate_positions=False,
            start=["start", "formula"],
            transformer=_FormulaBuilder(),
        )
    return _PARSER


def read_machine_file(path: str | Path) -> str:
    """A machine file's text; a missing or unreadable file is a :class:`DSLError`."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DSLError("no such file", path=str(path)) from None
    except (OSError, UnicodeDecodeError) as error:
        raise DSLError(
            f"cannot read the file ({error.__class__.__name__}: {error})", path=str(path)
        ) from None


def load(path: str | Path) -> RewardMachine:
    """Read a machine from a file in the language."""
    return parse(read_machine_file(path), path=str(path))


def parse(text: str, *, path: str = "<string>") -> RewardMachine:
    """Parse reward-machine text; every problem is a :class:`DSLError` with its place."""
    tree, located = _parse_tree(text, path, "start")
    return _Builder(path, located).build(tree)


def parse_formula(text: str, *, path: str = "<string>") -> Guard:
    """Parse one formula in the language's syntax (``!``, ``&``, ``|``, ``->``, ``<->``)."""
    result, _located = _parse_tree(text, path, "formula")
    assert isinstance(result, _Formula)
    return result.expr


#: Deepest nesting of parentheses and negations read; deeper is a located error (it
#: would only cost time: a formula that deep is not written by hand).
MAX_NESTING = 100

_NESTING = re.compile(
    r'"(?:[^"\\\n]|\\.)*"|#[^\n]*|[A-Za-z_][A-Za-z0-9_]*(?:\([A-Za-z0-9_,]*\))?|[()!\n]'
)


def _check_nesting(text: str, located: Callable[[str, int | None, int | None], DSLError]) -> None:
    """Refuse absurd nesting before parsing, in one pass over the text."""
    if text.count("(") + text.count("!") <= MAX_NESTING:
        return
    depth, negations, line, line_start = 0, 0, 1, 0
    for match in _NESTING.finditer(text):
        token = match.group()
        if token == "\n":
            line, line_start = line + 1, match.end()
            continue
        if token == "(":
            depth += 1
        elif token == ")":
            depth = max(depth - 1, 0)
        elif token == "!":
            negations += 1
        else:
            negations = 0  # a name ends a run of negations
            continue
        if depth + negations > MAX_NESTING:
            raise located(
                f"formula nested too deeply (more than {MAX_NESTING} levels of "
                "parentheses and '!')",
                line,
                match.start() - line_start + 1,
            )


def _parse_tree(
    text: str, path: str, start: str
) -> tuple[Any, Callable[[str, int | None, int | None], DSLError]]:
    # Lines as the parser counts them: split at "\n" only (str.splitlines also splits at
    # \x0b, \x0c, \x1c-\x1e, \x85, \u2028 and \u2029, which would shift the excerpt).
    lines = [line.removesuffix("\r") for line in text.split("\n")]
    if lines and lines[-1] == "":
        lines.pop()

    def located(message: str, line: int | None, column: int | None) -> DSLError:
        source = lines[line - 1] if line is not None and 0 < line <= len(lines) else None
        return DSLError(message, path=path, line=line, column=column, source_line=source)

    _check_nesting(text, located)
    try:
        tree = _parser().parse(text, start=start)
    except UnexpectedCharacters as error:
        pos = error.pos_in_stream or 0
        char = text[pos] if pos < len(text) else ""
        raise located(f"unexpected character {char!r}", error.line, error.column) from None
    except UnexpectedToken as error:
        token = error.token
        if token.type == "$END":
            line = len(lines) or 1
            raise located(
                f"the text ends too early; expected {_expected(error.expected)}",
                line,
                len(lines[-1]) + 1 if lines else 1,
            ) from None
        raise located(
            f"unexpected {token.value!r}; expected {_expected(error.expected)}",
            token.line,
            token.column,
        ) from None
    except UnexpectedEOF as error:
        raise located(
            f"the text ends too early; expected {_expected(error.expected)}", len(lines) or 1, 1
        ) from None
    except LarkError as error:  # pragma: no cover - other lark failures
        raise located(f"cannot parse: {error}", None, None) from None
    return tree, located


@functools.cache
def _spellings() -> dict[str, str]:
    """The grammar's keywords and symbols by terminal name, each as the text spells it."""
    return {
        t.name: f"'{t.pattern.value}'"
        for t in _parser().terminals
        if isinstance(t.pattern, PatternStr)
    }


def _token_name(name: str) -> str:
    return _TOKEN_NAMES.get(name) or _spellings().get(name) or name


def _expected(names: Iterable[object]) -> str:
    shown = sorted({_token_name(str(n)) for n in names})
    if len(shown) > 6:
        shown = [*shown[:6], "..."]
    return " or ".join(shown)


@dataclass
class _Declarations:
    """What a .rm file declares, with the tokens that errors point at."""

    name: str | None = None
    declared_props: list[str] | None = None
    declared_states: list[str] | None = None
    initial: tuple[str, Token] | None = None
    terminal: list[tuple[str, Token]] = field(default_factory=list)
    accepting: list[list[tuple[str, Token]]] = field(default_factory=list)
    assumes: list[_Formula] = field(default_factory=list)
    arrows: list[tuple[Tree[Token], bool]] = field(default_factory=list)


class _Builder:
    def __init__(
        self, path: str, located: Callable[[str, int | None, int | None], DSLError]
    ) -> None:
        self.path, self.located = path, located

    def error(self, message: str, token: Token) -> DSLError:
        return self.located(message, token.line, token.column)

    def build(self, tree: Tree[Token]) -> RewardMachine:
        d = self.declarations(tree)
        if d.initial is None:
            raise self.located("missing 'initial' declaration", 1, 1)
        initial, terminal, accepting, assumes = d.initial, d.terminal, d.accepting, d.assumes
        name = d.name
        states, propositions = self.names(d, initial)
        terminal_names = {s for s, _ in terminal}
        transitions = self.transitions(d.arrows, terminal_names)
        try:
            return RewardMachine(
                name=name,
                states=states,
                propositions=propositions,
                initial=initial[0],
                terminal=terminal_names,
                accepting=[[s for s, _ in group] for group in accepting],
                assume=sympy.And(*(a.expr for a in assumes)),  # And() is true
                transitions=transitions,
            )
        except RewardMachineError as error:
            raise DSLError(str(error), path=self.path) from None

    def declarations(self, tree: Tree[Token]) -> _Declarations:
        """The file's declarations and arrows, each declaration at most once."""
        d = _Declarations()
        seen_decl: dict[str, Token] = {}
        for item in tree.children:
            assert isinstance(item, Tree)
            kind = str(item.data)
            if kind in ("name_decl", "props_decl", "states_decl", "initial_decl"):
                first = item.children[0]  # the keyword
                assert isinstance(first, Token)
                if kind in seen_decl:
                    raise self.error(
                        f"'{kind.removesuffix('_decl').replace('props', 'propositions')}' is "
                        f"declared twice (first on line {seen_decl[kind].line})",
                        first,
                    )
                seen_decl[kind] = first
            if kind == "name_decl":
                d.name = _unquote(_tokens(item)[1])
            elif kind == "props_decl":
                d.declared_props = []
                for tok in _tokens(item)[1:]:
                    if str(tok) in d.declared_props:
                        raise self.error(f"proposition {str(tok)!r} is declared twice", tok)
                    d.declared_props.append(str(tok))
            elif kind == "states_decl":
                d.declared_states = []
                for state, tok in self.states(item):
                    if state in d.declared_states:
                        raise self.error(f"state {state!r} is declared twice", tok)
                    d.declared_states.append(state)
            elif kind == "initial_decl":
                d.initial = self.states(item)[0]
            elif kind == "terminal_decl":
                d.terminal.extend(self.states(item))
            elif kind == "accept_decl":
                for state_set in item.children:
                    assert isinstance(state_set, Tree)
                    d.accepting.append(self.states(state_set))
            elif kind == "assume_decl":
                d.assumes.append(item.children[1])  # type: ignore[arg-type]  # built formula
            else:
                d.arrows.append((item, kind == "forwarding"))
        return d

    def names(self, d: _Declarations, initial: tuple[str, Token]) -> tuple[list[str], list[str]]:
        """The states and propositions: declared, or else in order of first use."""
        declared_states, declared_props = d.declared_states, d.declared_props
        terminal, accepting, arrows, assumes = d.terminal, d.accepting, d.arrows, d.assumes
        state_uses: list[tuple[str, Token]] = [initial, *terminal]
        for group in accepting:
            state_uses.extend(group)
        for arrow, _ in arrows:
            state_uses.extend(self.states(arrow))  # its source and target
        states = declared_states if declared_states is not None else []
        for state, tok in state_uses:
            if state not in states:
                if declared_states is not None:
                    raise self.error(f"unknown state {state!r} (not in 'states')", tok)
                states.append(state)

        propositions = declared_props if declared_props is not None else []
        prop_tokens: list[Token] = []
        guards = [a.children[3] for a, _ in arrows]
        for formula in [*assumes, *guards]:
            if isinstance(formula, _Formula):  # not 'else'
                prop_tokens.extend(formula.props)
        for tok in prop_tokens:
            if str(tok) not in propositions:
                if declared_props is not None:
                    raise self.error(
                        f"unknown proposition {str(tok)!r} (not in 'propositions')", tok
                    )
                propositions.append(str(tok))
        return states, propositions

    def transitions(
        self, arrows: list[tuple[Tree[Token], bool]], terminal_names: set[str]
    ) -> list[Transition]:
        """The arrows as transitions (δ_u out of non-terminal states, δ_f out of
        terminal ones, at most one 'else' each)."""
        transitions: list[Transition] = []
        has_else: set[tuple[str, bool]] = set()
        for arrow, forwarding in arrows:
            (source, _), (target, _) = self.states(arrow)
            arrow_tok = arrow.children[1]
            assert isinstance(arrow_tok, Token)
            if forwarding and source not in terminal_names:
                raise self.error(
                    f"'~>' (forwarding, δ_f) must leave a terminal state; "
                    f"{source!r} is not terminal",
                    arrow_tok,
                )
            if not forwarding and source in terminal_names:
                raise self.error(
                    f"terminal state {source!r} has no δ_u transitions; "
                    "use '~>' for its forwarding (δ_f)",
                    arrow_tok,
                )
            guard_node = arrow.children[3]
            # 'else' is the one guard the parser leaves a token; the others are built
            otherwise = isinstance(guard_node, Token)
            if isinstance(guard_node, Token):
                if (source, forwarding) in has_else:
                    raise self.error(
                        f"state {source!r} already has an 'else' transition", guard_node
                    )
                has_else.add((source, forwarding))
            reward = 0.0
            if len(arrow.children) > 4:
                reward_node = arrow.children[4]
                assert isinstance(reward_node, Tree)
                reward_tok = reward_node.children[0]
                assert isinstance(reward_tok, Token)
                reward = float(reward_tok)
                if not math.isfinite(reward):
                    raise self.error(
                        f"reward {str(reward_tok)!r} is not a finite number", reward_tok
                    )
            guard = guard_node.expr if isinstance(guard_node, _Formula) else sympy.true
            transitions.append(
                Transition(
                    source, target, guard, reward, forwarding=forwarding, otherwise=otherwise
                )
            )
        return transitions

    def states(self, node: Tree[Token]) -> list[tuple[str, Token]]:
        found = []
        for tok in node.children:
            # a state is its name's token (the parser builds no node for it)
            if isinstance(tok, Token) and tok.type in ("IDENT", "STRING"):
                name = _unquote(tok) if tok.type == "STRING" else str(tok)
                if not name:
                    raise self.error("a state name cannot be empty", tok)
                found.append((name, tok))
        return found


def _tokens(tree: Tree[Token]) -> list[Token]:
    return [c for c in tree.children if isinstance(c, Token)]


class _Formula:
    """A formula as parsed: the sympy expression and its proposition tokens (for
    located errors)."""

    __slots__ = ("expr", "props")

    def __init__(self, expr: Guard, props: list[Token]) -> None:
        self.expr, self.props = expr, props


def _props(parts: Iterable[_Formula]) -> list[Token]:
    return [tok for part in parts for tok in part.props]


@functools.lru_cache(maxsize=4096)
def _symbol(name: str) -> sympy.Symbol:
    return sympy.Symbol(name)


@functools.lru_cache(maxsize=4096)
def _negated_symbol(name: str) -> Guard:
    # literals repeat across a machine's guards; sympy builds each anew otherwise
    return sympy.Not(_symbol(name))


class _FormulaBuilder(Transformer[Token, Any]):
    """Builds formulas bottom-up while the LALR parser reduces: no recursion, so any
    nesting the parser accepts is built."""

    def state(self, children: list[Token]) -> Token:
        return children[0]

    def prop(self, children: list[Token]) -> _Formula:
        return _Formula(_symbol(str(children[0])), [children[0]])

    def const_true(self, children: list[Token]) -> _Formula:
        return _Formula(sympy.true, [])

    def const_false(self, children: list[Token]) -> _Formula:
        return _Formula(sympy.false, [])

    def negation(self, children: list[Any]) -> _Formula:
        _, inner = children  # '!' and what it negates
        expr = inner.expr
        negated = _negated_symbol(expr.name) if isinstance(expr, sympy.Symbol) else sympy.Not(expr)
        return _Formula(negated, inner.props)

    def conj(self, children: list[_Formula]) -> _Formula:
        return _Formula(sympy.And(*(c.expr for c in children)), _props(children))

    def disj(self, children: list[_Formula]) -> _Formula:
        return _Formula(sympy.Or(*(c.expr for c in children)), _props(children))

    def implies(self, children: list[Any]) -> _Formula:
        left, right = children[0], children[-1]
        return _Formula(sympy.Implies(left.expr, right.expr), _props((left, right)))

    def equiv(self, children: list[Any]) -> _Formula:
        left, right = children[0], children[-1]
        return _Formula(sympy.Equivalent(left.expr, right.expr), _props((left, right)))


def _unquote(token: Token) -> str:
    return re.sub(r"\\(.)", r"\1", str(token)[1:-1])


# ====================================================================== printing


def write_name(name: str) -> str:
    """A state name as the language writes it: bare when it can be, else quoted."""
    if _IDENT.fullmatch(name) and name not in KEYWORDS:
        return name
    if "\n" in name:
        raise RewardMachineError(f"state name {name!r} cannot hold a line break")
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _write_proposition(name: str) -> str:
    if not _IDENT.fullmatch(name) or name in KEYWORDS:
        raise RewardMachineError(
            f"proposition {name!r} cannot be written in the language "
            "(letters, digits and '_', optionally followed by '(args)'; no keywords)"
        )
    return name


def _write_reward(reward: float) -> str:
    return str(int(reward)) if reward.is_integer() and abs(reward) < 1e15 else repr(reward)


def to_dsl(machine: RewardMachine) -> str:
    """The machine in the text language; :func:`parse` gives back an equal machine."""
    lines: list[str] = []
    if machine.name is not None:
        if "\n" in machine.name:
            raise RewardMachineError("a machine name cannot hold a line break")
        lines.append("name " + '"' + machine.name.replace("\\", "\\\\").replace('"', '\\"') + '"')
    if machine.propositions:
        # the guards and the assumption use only these, so they are refused here or never
        lines.append(
            "propositions " + ", ".join(_write_proposition(p) for p in machine.propositions)
        )
    lines.append("states " + ", ".join(write_name(u) for u in machine.states))
    lines.append("initial " + write_name(machine.initial))
    order = {u: i for i, u in enumerate(machine.states)}
    if machine.terminal:
        lines.append(
            "terminal "
            + ", ".join(write_name(u) for u in sorted(machine.terminal, key=lambda u: order[u]))
        )
    for group in sorted(machine.accepting, key=lambda g: sorted(order[u] for u in g)):
        lines.append(
            "accept {"
            + ", ".join(write_name(u) for u in sorted(group, key=lambda u: order[u]))
            + "}"
        )
    if machine.assume is not sympy.true:
        lines.append("assume " + to_text(machine.assume))
    lines.append("")
    for t in machine.transitions:
        arrow = "~>" if t.forwarding else "->"
        guard = "else" if t.otherwise else to_text(t.guard)
        reward = _write_reward(t.reward)
        lines.append(f"{write_name(t.source)} {arrow} {write_name(t.target)} : {guard} / {reward}")
    return "\n".join(lines) + "\n"
