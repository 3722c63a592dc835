"""Linear temporal logic over infinite words: formulas, their text, and their truth on
lassos.

Syntax (Spot's, with its binding strengths, loosest first): ``->`` and ``<->`` (right
to left), ``|``, ``xor``, ``&``, then ``U``, ``R``, ``W``, ``M`` (right to left), then
the prefix operators ``F`` (also ``<>``), ``G`` (also ``[]``), ``X`` and ``!``. Atoms are
names that begin with a lower-case letter or ``_`` (``a``, ``door_open``, ``p1``) or any
text in double quotes; ``true``/``1`` and ``false``/``0`` are the constants. So
``G F a & X b U c`` is ``(G (F a)) & ((X b) U c)``. An upper-case ``F``, ``G`` or ``X``
is always an operator (``GFa`` is ``G F a``); a binary operator needs a space or a
bracket before it (``aUb`` is one atom).

A letter of a word is the set of atoms true at that step; :func:`holds` decides a
formula on a :class:`~automata.words.Lasso` of such letters exactly.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Collection, Hashable, Iterable
from dataclasses import dataclass
from typing import Final, Literal

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from automata.errors import InvalidWordError, LTLSyntaxError
from automata.words import Lasso

UnaryOp = Literal["!", "X", "F", "G"]
BinaryOp = Literal["&", "|", "->", "<->", "xor", "U", "R", "W", "M"]


class LTL:
    """An LTL formula: :class:`Atom`, :class:`Constant`, :class:`Unary` or :class:`Binary`
    (immutable, compared and hashed by structure)."""

    __slots__ = ()

    def __str__(self) -> str:
        return format_ltl(self)

    def atoms(self) -> frozenset[str]:
        """The atoms the formula names."""
        if isinstance(self, Atom):
            return frozenset({self.name})
        if isinstance(self, Unary):
            return self.operand.atoms()
        if isinstance(self, Binary):
            return self.left.atoms() | self.right.atoms()
        return frozenset()

    def depth(self) -> int:
        """The nesting depth of operators (0 for an atom or a constant)."""
        if isinstance(self, Unary):
            return 1 + self.operand.depth()
        if isinstance(self, Binary):
            return 1 + max(self.left.depth(), self.right.depth())
        return 0


@dataclass(frozen=True, slots=True)
class Atom(LTL):
    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or '"' in self.name:
            raise LTLSyntaxError(f"an atom is a non-empty name without '\"', not {self.name!r}")


@dataclass(frozen=True, slots=True)
class Constant(LTL):
    value: bool


@dataclass(frozen=True, slots=True)
class Unary(LTL):
    op: UnaryOp
    operand: LTL

    def __post_init__(self) -> None:
        if self.op not in _UNARY:
            raise LTLSyntaxError(f"unknown unary operator {self.op!r}; use one of {_UNARY}")


@dataclass(frozen=True, slots=True)
class Binary(LTL):
    op: BinaryOp
    left: LTL
    right: LTL

    def __post_init__(self) -> None:
        if self.op not in _LEVEL:
            raise LTLSyntaxError(f"unknown binary operator {self.op!r}; use one of {tuple(_LEVEL)}")


TRUE: Final = Constant(True)
FALSE: Final = Constant(False)
_UNARY: Final = ("!", "X", "F", "G")
#: binding strength of each binary operator (higher binds tighter), and its direction
_LEVEL: Final = {"->": 1, "<->": 1, "|": 2, "xor": 3, "&": 4, "U": 5, "R": 5, "W": 5, "M": 5}
_RIGHT: Final = frozenset({"->", "<->", "U", "R", "W", "M"})
_UNARY_LEVEL: Final = 6

_GRAMMAR: Final = r"""
?start: equiv
?equiv: disj | disj EQUIV_OP equiv -> binary
?disj: xdisj | disj OR xdisj -> binary
?xdisj: conj | xdisj XOR conj -> binary
?conj: temporal | conj AND temporal -> binary
?temporal: unary | unary TEMPORAL_OP temporal -> binary
?unary: primary | UNARY_OP unary -> unary
?primary: ATOM -> atom
        | QUOTED -> quoted
        | TRUE -> true
        | FALSE -> false
        | "(" equiv ")"
EQUIV_OP: "<->" | "->"
OR: "|" | "||"
XOR: "xor"
AND: "&" | "&&"
TEMPORAL_OP: /[URWM](?![A-Za-z0-9_])/
UNARY_OP: "!" | "[]" | "<>" | "X" | "F" | "G"
TRUE.2: /(true|1)(?![A-Za-z0-9_])/
FALSE.2: /(false|0)(?![A-Za-z0-9_])/
ATOM: /[a-z_][A-Za-z0-9_]*/
QUOTED: /"[^"]+"/
%import common.WS
%ignore WS
"""

_SPELLING: Final = {"||": "|", "&&": "&", "[]": "G", "<>": "F"}
_Step = Callable[[int, list[bool]], bool]


class _Build(Transformer[Token, LTL]):
    def binary(self, items: list[LTL | Token]) -> LTL:
        left, op, right = items
        assert isinstance(left, LTL) and isinstance(right, LTL) and isinstance(op, Token)
        return Binary(_SPELLING.get(str(op), str(op)), left, right)  # type: ignore[arg-type]

    def unary(self, items: list[LTL | Token]) -> LTL:
        op, operand = items
        assert isinstance(operand, LTL) and isinstance(op, Token)
        return Unary(_SPELLING.get(str(op), str(op)), operand)  # type: ignore[arg-type]

    def atom(self, items: list[Token]) -> LTL:
        return Atom(str(items[0]))

    def quoted(self, items: list[Token]) -> LTL:
        return Atom(str(items[0])[1:-1])

    def true(self, items: list[Token]) -> LTL:
        return TRUE

    def false(self, items: list[Token]) -> LTL:
        return FALSE


@functools.cache
def _parser() -> Lark:
    return Lark(_GRAMMAR, parser="lalr", maybe_placeholders=False)


def parse_ltl(text: str) -> LTL:
    """The formula ``text`` spells; :class:`~automata.errors.LTLSyntaxError` names the
    column where it goes wrong."""
    if not isinstance(text, str):
        raise LTLSyntaxError(f"an LTL formula is text, not {type(text).__name__}")
    if "\n" in text:
        raise LTLSyntaxError("an LTL formula is one line", column=text.index("\n") + 1)
    if not text.strip():
        raise LTLSyntaxError("the formula is empty", column=1)
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as error:
        raise LTLSyntaxError(_reason(error, text), column=_column(error, text)) from None
    result = _Build().transform(tree)
    assert isinstance(result, LTL)
    return result


def _column(error: UnexpectedInput, text: str) -> int:
    if isinstance(error, UnexpectedEOF):
        return len(text) + 1
    if isinstance(error, UnexpectedToken) and error.token.type == "$END":
        return len(text.rstrip()) + 1
    column = getattr(error, "column", None)
    return int(column) if isinstance(column, int) and column > 0 else len(text) + 1


def _reason(error: UnexpectedInput, text: str) -> str:
    if isinstance(error, UnexpectedCharacters):
        at = error.pos_in_stream if error.pos_in_stream is not None else len(text)
        char = text[at] if at < len(text) else ""
        if char.isupper():
            return (
                f"unexpected {char!r}: atoms begin with a lower-case letter or '_' (or are "
                'quoted: "Door"); F, G, X, U, R, W, M are operators'
            )
        return f"unexpected character {char!r}"
    if isinstance(error, UnexpectedToken):
        if error.token.type == "$END":
            return "the formula ends too early"
        return f"unexpected {str(error.token)!r}"
    return "the formula ends too early"


# ---------------------------------------------------------------------- printing

_PLAIN: Final = re.compile(r"[a-z_][A-Za-z0-9_]*")
_KEYWORDS: Final = frozenset({"true", "false", "xor"})


def format_ltl(formula: LTL) -> str:
    """Text that :func:`parse_ltl` reads back as ``formula``, with the fewest brackets."""
    return _format(formula, 0)


def _format(f: LTL, context: int) -> str:
    if isinstance(f, Atom):
        plain = _PLAIN.fullmatch(f.name) and f.name not in _KEYWORDS
        return f.name if plain else f'"{f.name}"'
    if isinstance(f, Constant):
        return "true" if f.value else "false"
    if isinstance(f, Unary):
        text = (
            f"{f.op}{_format(f.operand, _UNARY_LEVEL)}"
            if f.op == "!"
            else (f"{f.op} {_format(f.operand, _UNARY_LEVEL)}")
        )
        return f"({text})" if context > _UNARY_LEVEL else text
    assert isinstance(f, Binary)
    level = _LEVEL[f.op]
    right = f.op in _RIGHT
    left_text = _format(f.left, level + 1 if right else level)
    right_text = _format(f.right, level if right else level + 1)
    text = f"{left_text} {f.op} {right_text}"
    return f"({text})" if context > level else text


# ---------------------------------------------------------------------- semantics


def holds(formula: LTL | str, word: Lasso, position: int = 0) -> bool:
    """Whether ``formula`` holds on the lasso ``word`` from ``position`` on. Each letter
    is a collection of the atoms true at that step (a frozenset, a set, a tuple)."""
    if isinstance(formula, str):
        formula = parse_ltl(formula)
    if not isinstance(word, Lasso):
        raise InvalidWordError(f"holds needs a Lasso, not {type(word).__name__}")
    if position < 0:
        raise InvalidWordError(f"position must be non-negative, not {position}")
    letters = [_letter(x, i) for i, x in enumerate((*word.prefix, *word.cycle))]
    p, n = len(word.prefix), len(letters)
    after = [i + 1 if i + 1 < n else p for i in range(n)]
    values = _Evaluator(letters, after).value(formula)
    if position >= n:
        position = p + (position - p) % len(word.cycle)
    return values[position]


def _letter(symbol: Hashable, index: int) -> frozenset[str]:
    if isinstance(symbol, str) or not isinstance(symbol, Iterable):
        raise InvalidWordError(
            f"letter {index} of the lasso must be a set of atoms, not {symbol!r}"
        )
    atoms = frozenset(symbol)
    if not all(isinstance(a, str) for a in atoms):
        raise InvalidWordError(
            f"letter {index}: atoms are names (str), got {sorted(map(repr, atoms))}"
        )
    return atoms


class _Evaluator:
    """Truth values of subformulas at the lasso's ``n`` distinct positions; the
    position after ``i`` is ``after[i]`` (the last one loops back into the cycle)."""

    def __init__(self, letters: list[frozenset[str]], after: list[int]) -> None:
        self.letters, self.after = letters, after
        self.memo: dict[LTL, list[bool]] = {}

    def value(self, f: LTL) -> list[bool]:
        if f not in self.memo:
            self.memo[f] = self._compute(f)
        return self.memo[f]

    def _compute(self, f: LTL) -> list[bool]:
        n, after = len(self.letters), self.after
        if isinstance(f, Constant):
            return [f.value] * n
        if isinstance(f, Atom):
            return [f.name in letter for letter in self.letters]
        if isinstance(f, Unary):
            a = self.value(f.operand)
            if f.op == "!":
                return [not x for x in a]
            if f.op == "X":
                return [a[after[i]] for i in range(n)]
            if f.op == "F":
                return self._fix(lambda i, v: a[i] or v[after[i]], least=True)
            return self._fix(lambda i, v: a[i] and v[after[i]], least=False)  # G
        assert isinstance(f, Binary)
        a, b = self.value(f.left), self.value(f.right)
        if f.op == "&":
            return [x and y for x, y in zip(a, b, strict=True)]
        if f.op == "|":
            return [x or y for x, y in zip(a, b, strict=True)]
        if f.op == "->":
            return [not x or y for x, y in zip(a, b, strict=True)]
        if f.op == "<->":
            return [x == y for x, y in zip(a, b, strict=True)]
        if f.op == "xor":
            return [x != y for x, y in zip(a, b, strict=True)]
        if f.op == "U":  # b, or a now and a U b next: the least solution
            return self._fix(lambda i, v: b[i] or (a[i] and v[after[i]]), least=True)
        if f.op == "W":  # the same, the greatest solution (a forever also does)
            return self._fix(lambda i, v: b[i] or (a[i] and v[after[i]]), least=False)
        if f.op == "R":  # b until and including a step with a, or b forever
            return self._fix(lambda i, v: b[i] and (a[i] or v[after[i]]), least=False)
        return self._fix(lambda i, v: b[i] and (a[i] or v[after[i]]), least=True)  # M

    def _fix(self, step: _Step, least: bool) -> list[bool]:
        """The least (or greatest) solution of ``v[i] = step(i, v)`` over the positions:
        the iteration from all-false (all-true) is monotone and settles within n rounds."""
        n = len(self.letters)
        v = [not least] * n
        for _ in range(n + 1):
            new = [step(i, v) for i in reversed(range(n))][::-1]
            if new == v:
                break
            v = new
        return v


def atoms_of(formulas: Collection[LTL]) -> frozenset[str]:
    """The atoms named anywhere in ``formulas``."""
    return frozenset().union(*(f.atoms() for f in formulas))
