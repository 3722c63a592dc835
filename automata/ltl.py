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
import itertools
import re
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Final, Literal

import networkx as nx
from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from automata._base import reaching
from automata._order import sort_key
from automata.acceptance import And as AndF
from automata.acceptance import Buchi, Condition, EmersonLei, Inf, Parity
from automata.determinise import safra_table, weak_table
from automata.errors import ConversionError, InvalidWordError, LTLSyntaxError
from automata.omega import DeterministicOmegaAutomaton, NondeterministicOmegaAutomaton
from automata.reduce import reduce_table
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


# Formulas are dictionary keys over and over in the translations: each node hashes once.
@dataclass(frozen=True, slots=True)
class Atom(LTL):
    name: str
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or '"' in self.name:
            raise LTLSyntaxError(f"an atom is a non-empty name without '\"', not {self.name!r}")
        object.__setattr__(self, "_hash", hash(("atom", self.name)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Constant(LTL):
    value: bool
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("constant", self.value)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Unary(LTL):
    op: UnaryOp
    operand: LTL
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.op not in _UNARY:
            raise LTLSyntaxError(f"unknown unary operator {self.op!r}; use one of {_UNARY}")
        object.__setattr__(self, "_hash", hash((self.op, self.operand)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Binary(LTL):
    op: BinaryOp
    left: LTL
    right: LTL
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.op not in _LEVEL:
            raise LTLSyntaxError(f"unknown binary operator {self.op!r}; use one of {tuple(_LEVEL)}")
        object.__setattr__(self, "_hash", hash((self.op, self.left, self.right)))

    def __hash__(self) -> int:
        return self._hash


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
            new = [step(i, v) for i in range(n)]
            if new == v:
                break
            v = new
        return v


# ---------------------------------------------------------------------- to automata

#: The largest tableau :func:`to_buchi` builds (nodes); beyond it, a ConversionError.
MAX_TABLEAU_NODES = 20_000
#: The most atoms a translation takes: the alphabet is every set of them.
MAX_ATOMS = 10


def negation_normal_form(formula: LTL) -> LTL:
    """An equivalent formula over literals, constants, ``&``, ``|``, ``X``, ``U`` and
    ``R`` only, negations on atoms, constants folded (``F f = true U f``, ``G f = false
    R f``, ``f W g = g R (f | g)``, ``f M g = g U (f & g)``)."""
    return _nnf(formula, False)


def _nnf(f: LTL, negate: bool) -> LTL:
    if isinstance(f, Constant):
        return Constant(f.value != negate)
    if isinstance(f, Atom):
        return Unary("!", f) if negate else f
    if isinstance(f, Unary):
        if f.op == "!":
            return _nnf(f.operand, not negate)
        if f.op == "X":
            return _x(_nnf(f.operand, negate))
        if f.op == "F":  # F f = true U f; !F f = G !f = false R !f
            inner = _nnf(f.operand, negate)
            return _r(FALSE, inner) if negate else _u(TRUE, inner)
        inner = _nnf(f.operand, negate)  # G
        return _u(TRUE, inner) if negate else _r(FALSE, inner)
    assert isinstance(f, Binary)
    op, a, b = f.op, f.left, f.right
    if op == "&" or op == "|":
        both = (_nnf(a, negate), _nnf(b, negate))
        return _or(*both) if (op == "|") != negate else _and(*both)
    if op == "->":
        return _nnf(Binary("|", Unary("!", a), b), negate)
    if op in ("<->", "xor"):
        same = (op == "<->") != negate
        pos = _and(_nnf(a, False), _nnf(b, False))
        if same:
            return _or(pos, _and(_nnf(a, True), _nnf(b, True)))
        return _or(_and(_nnf(a, False), _nnf(b, True)), _and(_nnf(a, True), _nnf(b, False)))
    if op == "W":  # a W b = b R (a | b)
        return _nnf(Binary("R", b, Binary("|", a, b)), negate)
    if op == "M":  # a M b = b U (a & b)
        return _nnf(Binary("U", b, Binary("&", a, b)), negate)
    if op == "U":  # !(a U b) = !a R !b
        return _r(_nnf(a, True), _nnf(b, True)) if negate else _u(_nnf(a, False), _nnf(b, False))
    # R: !(a R b) = !a U !b
    return _u(_nnf(a, True), _nnf(b, True)) if negate else _r(_nnf(a, False), _nnf(b, False))


def _and(a: LTL, b: LTL) -> LTL:
    if a == FALSE or b == FALSE:
        return FALSE
    if a in (TRUE, b):
        return b
    return a if b == TRUE else Binary("&", a, b)


def _or(a: LTL, b: LTL) -> LTL:
    if a == TRUE or b == TRUE:
        return TRUE
    if a in (FALSE, b):
        return b
    return a if b == FALSE else Binary("|", a, b)


def _x(a: LTL) -> LTL:
    return a if isinstance(a, Constant) else Unary("X", a)


def _u(a: LTL, b: LTL) -> LTL:
    if isinstance(b, Constant) or a in (FALSE, b):
        return b  # a U true = true, a U false = false, false U b = b
    if isinstance(b, Binary) and b.op == "U" and b.left == TRUE and a == TRUE:
        return b  # F F b = F b
    return Binary("U", a, b)


def _r(a: LTL, b: LTL) -> LTL:
    if isinstance(b, Constant) or a in (TRUE, b):
        return b  # a R true = true, a R false = false, true R b = b
    if isinstance(b, Binary) and b.op == "R" and b.left == FALSE and a == FALSE:
        return b  # G G b = G b
    if a == FALSE and isinstance(b, Binary) and b.op == "U" and b.left == TRUE:
        return _recurrence(b.right)
    return Binary("R", a, b)


def _eventually(f: LTL) -> LTL | None:
    """``g`` where ``f`` is ``F g`` (``true U g``)."""
    return f.right if isinstance(f, Binary) and f.op == "U" and f.left == TRUE else None


def _recurrence(f: LTL) -> LTL:
    """``G F f``, with ``G F (g & F h) = G F g & G F h`` and ``G F X g = G F g`` (each
    side recurs: after any ``g`` a later ``h`` comes), so that chains of obligations
    under ``G F`` become separate recurrences."""
    if isinstance(f, Unary) and f.op == "X":
        return _recurrence(f.operand)
    if isinstance(f, Binary) and f.op == "&":
        for g, h in ((f.left, f.right), (f.right, f.left)):
            inner = _eventually(h)
            if inner is not None:
                return _and(_recurrence(g), _recurrence(inner))
    return Binary("R", FALSE, Binary("U", TRUE, f))


def to_buchi(
    formula: LTL | str, atoms: Iterable[str] | None = None
) -> NondeterministicOmegaAutomaton:
    """A generalised Büchi automaton for ``formula`` (the tableau of Gerth, Peled, Vardi
    and Wolper on its negation normal form), states that lead to no accepting cycle
    removed and bisimilar states merged. Letters are frozensets of ``atoms`` (default:
    the formula's); states are numbered; one ``Inf`` set per ``U`` subformula
    (``Buchi`` over every state but the initial one where there is none). Refuses more than
    :data:`MAX_ATOMS` atoms or :data:`MAX_TABLEAU_NODES` nodes."""
    if isinstance(formula, str):
        formula = parse_ltl(formula)
    names = frozenset(formula.atoms() if atoms is None else atoms)
    if not formula.atoms() <= names:
        missing = sorted(formula.atoms() - names)
        raise ConversionError(f"the formula names atoms outside the alphabet's: {missing}")
    if len(names) > MAX_ATOMS:
        raise ConversionError(
            f"{len(names)} atoms: the alphabet would have 2^{len(names)} letters "
            f"(at most {MAX_ATOMS} atoms)"
        )
    root = negation_normal_form(formula)
    nodes = _tableau(root)
    untils = sorted(
        {g for n in nodes for g in n.old if isinstance(g, Binary) and g.op == "U"}, key=str
    )
    letters = [
        frozenset(c)
        for k in range(len(names) + 1)
        for c in itertools.combinations(sorted(names), k)
    ]
    ids = range(1, len(nodes) + 1)
    allowed = {
        i: [x for x in letters if n.positive <= x and not (n.negative & x)]
        for i, n in zip(ids, nodes, strict=True)
    }
    graph: dict[int, set[int]] = {q: set() for q in (0, *ids)}
    for i, n in zip(ids, nodes, strict=True):
        for q in n.incoming:
            graph[q].add(i)
    sets = [
        frozenset(i for i, n in zip(ids, nodes, strict=True) if u not in n.old or u.right in n.old)
        for u in untils
    ]
    alive = _useful(graph, sets or [frozenset(ids)])
    transitions: dict[Hashable, dict[Hashable, set[Hashable]]] = {}
    for q in alive:
        row: dict[Hashable, set[Hashable]] = {}
        for r in graph[q]:
            if r in alive:
                for x in allowed[r]:
                    row.setdefault(x, set()).add(r)
        transitions[q] = row
    states = sorted(alive | {0})
    condition: Condition
    if sets:
        condition = EmersonLei(AndF(tuple(Inf(s & alive) for s in sets)))
    else:
        condition = Buchi(alive - {0})
    return _prune(
        _quotient(
            NondeterministicOmegaAutomaton(
                states=states,
                alphabet=letters,
                transitions=transitions,
                initial=[0],
                condition=condition,
            )
        )
    )


def to_parity(
    formula: LTL | str, atoms: Iterable[str] | None = None
) -> DeterministicOmegaAutomaton:
    """A deterministic min-even parity automaton for ``formula``: :func:`to_buchi`, then
    the breakpoint construction where that automaton is weak
    (:func:`automata.determinise.weak_table`), Safra-Piterman determinisation
    (:func:`automata.determinise.determinise`) where it is not, then
    :func:`automata.reduce.reduce_parity`. Complete, states ``0..k-1``, ``0`` initial."""
    buchi = to_buchi(formula, atoms)
    states, alphabet, transitions, priority = weak_table(buchi) or safra_table(buchi)
    symbols = sorted(alphabet, key=sort_key)
    index = {q: i for i, q in enumerate(states)}
    succ = [[index[transitions[q][a]] for a in symbols] for q in states]
    k, table, priorities = reduce_table(succ, [priority[q] for q in states])
    return DeterministicOmegaAutomaton(
        states=range(k),
        alphabet=alphabet,
        transitions={q: dict(zip(symbols, table[q], strict=True)) for q in range(k)},
        initial=0,
        condition=Parity(dict(enumerate(priorities)), order="min", kind="even"),
    )


@dataclass
class _Node:
    incoming: set[int]
    old: frozenset[LTL]
    next: frozenset[LTL]
    positive: frozenset[str] = frozenset()
    negative: frozenset[str] = frozenset()


def _tableau(root: LTL) -> list[_Node]:
    names: dict[LTL, str] = {}

    def name(f: LTL) -> str:  # printing is slow and the same subformulas come often
        if f not in names:
            names[f] = str(f)
        return names[f]

    nodes: list[_Node] = []
    index: dict[tuple[frozenset[LTL], frozenset[LTL]], int] = {}
    todo: list[tuple[set[int], frozenset[LTL], frozenset[LTL], frozenset[LTL]]] = [
        ({0}, frozenset({root}), frozenset(), frozenset())
    ]
    while todo:
        incoming, new, old, nxt = todo.pop()
        if not new:
            key = (old, nxt)
            if key in index:
                nodes[index[key] - 1].incoming |= incoming
                continue
            if len(nodes) >= MAX_TABLEAU_NODES:
                raise ConversionError(
                    f"the tableau passed {MAX_TABLEAU_NODES} nodes (formula of depth "
                    f"{root.depth()} in negation normal form)"
                )
            literals = [g for g in old if isinstance(g, Atom | Unary) and _literal(g)]
            node = _Node(
                set(incoming),
                old,
                nxt,
                frozenset(g.name for g in literals if isinstance(g, Atom)),
                frozenset(
                    g.operand.name
                    for g in literals
                    if isinstance(g, Unary) and isinstance(g.operand, Atom)
                ),
            )
            nodes.append(node)
            index[key] = len(nodes)
            todo.append(({len(nodes)}, nxt, frozenset(), frozenset()))
            continue
        eta = min(new, key=name)
        new = new - {eta}
        done = old | {eta}
        if isinstance(eta, Constant) or _literal(eta):
            if eta == FALSE or _complement(eta) in old:
                continue
            todo.append((incoming, new, done, nxt))
        elif isinstance(eta, Unary):  # X
            todo.append((incoming, new, done, nxt | {eta.operand}))
        else:
            assert isinstance(eta, Binary)
            a, b = eta.left, eta.right
            if eta.op == "&":
                todo.append((incoming, new | ({a, b} - old), done, nxt))
            elif eta.op == "|":
                todo.append((incoming, new | ({a} - old), done, nxt))
                todo.append((incoming, new | ({b} - old), done, nxt))
            elif eta.op == "U":  # b now, or a now and a U b next
                todo.append((incoming, new | ({a} - old), done, nxt | {eta}))
                todo.append((incoming, new | ({b} - old), done, nxt))
            else:  # R: b now and (a now, or a R b next)
                todo.append((incoming, new | ({b} - old), done, nxt | {eta}))
                todo.append((incoming, new | ({a, b} - old), done, nxt))
    return nodes


def _literal(f: LTL) -> bool:
    return isinstance(f, Atom) or (
        isinstance(f, Unary) and f.op == "!" and isinstance(f.operand, Atom)
    )


def _complement(f: LTL) -> LTL:
    if isinstance(f, Constant):
        return Constant(not f.value)
    return f.operand if isinstance(f, Unary) else Unary("!", f)


def _useful(graph: dict[int, set[int]], sets: list[frozenset[int]]) -> frozenset[int]:
    """The states reachable from 0 that reach a cycle meeting every set."""
    g: nx.DiGraph[int] = nx.DiGraph()
    g.add_nodes_from(graph)
    g.add_edges_from((q, r) for q, rs in graph.items() for r in rs)
    reach = nx.descendants(g, 0) | {0}
    good: set[int] = set()
    for component in nx.strongly_connected_components(g.subgraph(reach)):
        cyclic = len(component) > 1 or any(q in graph[q] for q in component)
        if cyclic and all(not s.isdisjoint(component) for s in sets):
            good |= component
    return frozenset(reaching(g, good) & reach)


def _quotient(automaton: NondeterministicOmegaAutomaton) -> NondeterministicOmegaAutomaton:
    """The automaton with bisimilar states merged: states in a block belong to the
    same acceptance sets and reach the same blocks on each letter, so that every run
    of the quotient is one of the original's with the same sets met."""
    condition = automaton.condition
    sets = (
        [condition.accepting]
        if isinstance(condition, Buchi)
        else [a.states for a in condition.expression.args]  # type: ignore[attr-defined]
    )
    states = sorted(automaton.states, key=repr)
    block = {q: (q in automaton.initial, tuple(q in s for s in sets)) for q in states}
    while True:
        signature = {
            q: (
                block[q],
                frozenset(
                    (a, block[r])
                    for a, targets in automaton.transitions.get(q, {}).items()
                    for r in targets
                ),
            )
            for q in states
        }
        names: dict[object, int] = {}
        refined = {q: names.setdefault(signature[q], len(names)) for q in states}
        if len(names) == len(set(block.values())):
            break
        block = refined  # type: ignore[assignment]
    final = {q: names[signature[q]] for q in states}
    transitions: dict[Hashable, dict[Hashable, set[Hashable]]] = {}
    for q, row in automaton.transitions.items():
        out = transitions.setdefault(final[q], {})
        for a, targets in row.items():
            out.setdefault(a, set()).update(final[r] for r in targets)
    merged = [frozenset(final[q] for q in s) for s in sets]
    new: Condition = (
        Buchi(merged[0])
        if isinstance(condition, Buchi)
        else EmersonLei(AndF(tuple(Inf(s) for s in merged)))
    )
    return NondeterministicOmegaAutomaton(
        states=set(final.values()),
        alphabet=automaton.alphabet,
        transitions=transitions,
        initial={final[q] for q in automaton.initial},
        condition=new,
    )


def _acceptance_sets(automaton: NondeterministicOmegaAutomaton) -> list[frozenset[Hashable]]:
    condition = automaton.condition
    if isinstance(condition, Buchi):
        return [condition.accepting]
    return [a.states for a in condition.expression.args]  # type: ignore[attr-defined]


def _prune(automaton: NondeterministicOmegaAutomaton) -> NondeterministicOmegaAutomaton:
    """The automaton without edges to a state that another successor on the same letter
    simulates (Somenzi and Bloem's "little brothers"): ``r`` directly simulates ``q``
    when ``r`` lies in every acceptance set ``q`` does and answers each step of ``q`` with
    a step to a state that simulates its target, so that every run through ``q`` has a
    run through ``r`` meeting at least the same sets; states no longer reached go."""
    sets = _acceptance_sets(automaton)
    states = sorted(automaton.states, key=repr)
    table = automaton.transitions
    symbols = sorted(automaton.alphabet, key=repr)
    member = {q: frozenset(i for i, x in enumerate(sets) if q in x) for q in states}
    sim = {(q, r) for q in states for r in states if member[q] <= member[r]}
    changed = True
    while changed:  # the greatest simulation: drop pairs until none fails
        changed = False
        for q, r in sorted(sim, key=repr):
            for a in symbols:
                answers: Iterable[Hashable] = table.get(r, {}).get(a, ())
                if any(
                    all((q2, r2) not in sim for r2 in answers) for q2 in table.get(q, {}).get(a, ())
                ):
                    sim.discard((q, r))
                    changed = True
                    break
    order = {q: i for i, q in enumerate(states)}

    def dominated(q: Hashable, others: Iterable[Hashable]) -> bool:
        # strictly below another, or equivalent to one that comes first
        return any(
            r != q and (q, r) in sim and ((r, q) not in sim or order[r] < order[q]) for r in others
        )

    initial = [q for q in automaton.initial if not dominated(q, automaton.initial)]
    pruned: dict[Hashable, dict[Hashable, set[Hashable]]] = {}
    for q, row in table.items():
        pruned[q] = {
            a: {r for r in targets if not dominated(r, targets)} for a, targets in row.items()
        }
    reached = set(initial)
    todo = list(initial)
    while todo:
        q = todo.pop()
        for targets in pruned.get(q, {}).values():
            for r in targets - reached:
                reached.add(r)
                todo.append(r)
    kept = [frozenset(x & reached) for x in sets]
    condition: Condition = (
        Buchi(kept[0])
        if isinstance(automaton.condition, Buchi)
        else EmersonLei(AndF(tuple(Inf(x) for x in kept)))
    )
    return NondeterministicOmegaAutomaton(
        states=reached,
        alphabet=automaton.alphabet,
        transitions={q: pruned[q] for q in reached if q in pruned},
        initial=initial,
        condition=condition,
    )
