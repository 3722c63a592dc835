"""Propositional guards: sympy Boolean formulas over the propositions P.

A *valuation* is the frozenset of propositions that are true. Guards are normalised to
the connectives the DSL can write (``!``, ``&``, ``|``, ``->``, ``<->``, true, false),
so that printing and parsing give back the same formula.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TypeAlias

import numpy as np
import sympy
from numpy.typing import NDArray
from sympy.logic import boolalg

from rewardmachines.errors import RewardMachineError

Valuation = frozenset[str]
Guard: TypeAlias = sympy.Basic

TRUE: Guard = sympy.true
FALSE: Guard = sympy.false

#: Above this many propositions, checks use a SAT solver instead of truth tables.
MAX_TRUTH_TABLE_PROPOSITIONS = 16


def proposition(name: str) -> sympy.Symbol:
    return sympy.Symbol(name)


def propositions_of(guard: Guard) -> frozenset[str]:
    return frozenset(str(s) for s in guard.free_symbols)


def normalise(guard: object) -> Guard:
    """``guard`` as a formula over !, &, |, ->, <-> (binary), true and false."""
    if isinstance(guard, bool):
        return sympy.true if guard else sympy.false
    if not isinstance(guard, sympy.Basic):
        raise RewardMachineError(f"a guard must be a sympy Boolean formula, not {guard!r}")
    if _is_normal(guard):
        return guard  # most guards (all the DSL's) already are: rebuilding costs sympy time
    return _normalise(guard)


_NORMAL = (boolalg.Not, boolalg.And, boolalg.Or, boolalg.Implies)


def _is_normal(expr: sympy.Basic) -> bool:
    stack = [expr]
    while stack:
        e = stack.pop()
        if e is sympy.true or e is sympy.false or isinstance(e, sympy.Symbol):
            continue
        if isinstance(e, _NORMAL) or (isinstance(e, boolalg.Equivalent) and len(e.args) == 2):
            stack.extend(e.args)
            continue
        return False
    return True


def _normalise(expr: sympy.Basic) -> Guard:
    if expr in (sympy.true, sympy.false) or isinstance(expr, sympy.Symbol):
        return expr
    args = [_normalise(a) for a in expr.args]
    if isinstance(expr, boolalg.Not):
        return sympy.Not(args[0])
    if isinstance(expr, boolalg.And):
        return sympy.And(*args)
    if isinstance(expr, boolalg.Or):
        return sympy.Or(*args)
    if isinstance(expr, boolalg.Implies):
        return sympy.Implies(*args)
    if isinstance(expr, boolalg.Equivalent):
        if len(args) == 2:
            return sympy.Equivalent(*args)
        return sympy.And(*(sympy.Equivalent(x, y) for x, y in itertools.pairwise(args)))
    if isinstance(expr, boolalg.Xor):
        result = args[0]
        for arg in args[1:]:
            result = sympy.Not(sympy.Equivalent(result, arg))
        return result
    if isinstance(expr, boolalg.Nand):
        return sympy.Not(sympy.And(*args))
    if isinstance(expr, boolalg.Nor):
        return sympy.Not(sympy.Or(*args))
    if isinstance(expr, boolalg.ITE):
        c, x, y = args
        return sympy.Or(sympy.And(c, x), sympy.And(sympy.Not(c), y))
    raise RewardMachineError(f"not a propositional formula: {expr} ({type(expr).__name__})")


def holds(guard: Guard, valuation: Valuation) -> bool:
    """Whether ``guard`` is true when exactly the propositions in ``valuation`` are."""
    return bool(_evaluate(guard, valuation))


def _evaluate(expr: sympy.Basic, valuation: Valuation) -> bool:
    if expr is sympy.true:
        return True
    if expr is sympy.false:
        return False
    if isinstance(expr, sympy.Symbol):
        return str(expr) in valuation
    if isinstance(expr, boolalg.Not):
        return not _evaluate(expr.args[0], valuation)
    if isinstance(expr, boolalg.And):
        return all(_evaluate(a, valuation) for a in expr.args)
    if isinstance(expr, boolalg.Or):
        return any(_evaluate(a, valuation) for a in expr.args)
    if isinstance(expr, boolalg.Implies):
        return (not _evaluate(expr.args[0], valuation)) or _evaluate(expr.args[1], valuation)
    if isinstance(expr, boolalg.Equivalent):
        values = {_evaluate(a, valuation) for a in expr.args}
        return len(values) == 1
    raise RewardMachineError(f"cannot evaluate {expr}")


# ------------------------------------------------------------------ valuation spaces


class ValuationSpace:
    """All valuations of ``propositions`` allowed by ``assume``, for exact checks.

    With few propositions every guard becomes a truth table over all valuations, packed
    eight to a byte (valuation ``code`` is bit ``code % 8`` of byte ``code // 8``; ``&``,
    ``|`` and ``~`` combine tables). With many, but an ``assume`` whose conjuncts fall
    into groups of few propositions each and allow few valuations in all (as "each
    gripper holds exactly one thing" does), the tables run over the allowed valuations
    only, enumerated group by group. Otherwise questions go to sympy's SAT solver.
    Either way ``witness`` returns a valuation satisfying a formula, or ``None``. The
    bits past the last valuation are never allowed (the assume table has them off).
    """

    def __init__(self, propositions: Sequence[str], assume: Guard) -> None:
        self.propositions = tuple(propositions)
        self.assume = assume
        n = len(self.propositions)
        self._models: _Models | None = None
        if n <= MAX_TRUTH_TABLE_PROPOSITIONS:
            codes = np.arange(2**n, dtype=np.int64)
            self._size = 2**n
            bits = {p: ((codes >> i) & 1).astype(bool) for i, p in enumerate(self.propositions)}
        else:
            self._models = _Models.of(self.propositions, assume)
            if self._models is not None:
                self._size = self._models.size
                bits = self._models.columns()
        self.tabulated = n <= MAX_TRUTH_TABLE_PROPOSITIONS or self._models is not None
        if self.tabulated:
            self._columns = {p: self._pack(b) for p, b in bits.items()}
            self._bytes = len(self._pack(np.zeros(self._size, dtype=bool)))
            self._assume_table = self.table(assume) & self._pack(np.ones(self._size, dtype=bool))

    @staticmethod
    def _pack(bits: NDArray[np.bool_]) -> NDArray[np.uint8]:
        return np.packbits(bits, bitorder="little")

    def table(self, guard: Guard) -> NDArray[np.uint8]:
        """The packed truth table of ``guard`` over every valuation (not restricted by
        assume)."""
        return self._table(guard)

    def _table(self, expr: sympy.Basic) -> NDArray[np.uint8]:
        if expr is sympy.true:
            return np.full(self._bytes, 255, dtype=np.uint8)
        if expr is sympy.false:
            return np.zeros(self._bytes, dtype=np.uint8)
        if isinstance(expr, sympy.Symbol):
            return self._columns[expr.name]
        parts = [self._table(a) for a in expr.args]
        result: NDArray[np.uint8]
        if isinstance(expr, boolalg.Not):
            result = ~parts[0]
        elif isinstance(expr, boolalg.And):
            result = np.bitwise_and.reduce(parts)
        elif isinstance(expr, boolalg.Or):
            result = np.bitwise_or.reduce(parts)
        elif isinstance(expr, boolalg.Implies):
            result = ~parts[0] | parts[1]
        elif isinstance(expr, boolalg.Equivalent):
            result = np.bitwise_and.reduce([~(p ^ parts[0]) for p in parts[1:]])
        else:
            raise RewardMachineError(f"cannot tabulate {expr}")
        return result

    def _valuation(self, code: int) -> Valuation:
        if self._models is not None:
            return self._models.valuation(code)
        return frozenset(p for i, p in enumerate(self.propositions) if code >> i & 1)

    def witness(self, guard: Guard) -> Valuation | None:
        """A valuation allowed by ``assume`` that satisfies ``guard``, or ``None``."""
        if self.tabulated:
            return self.witness_of_table(self.table(guard))
        model = sympy.satisfiable(sympy.And(self.assume, guard))
        if not model:
            return None
        return frozenset(str(s) for s, v in model.items() if v and str(s) in self.propositions)

    def witness_of_table(self, table: NDArray[np.uint8]) -> Valuation | None:
        """The allowed valuation of smallest code in ``table``, or ``None``."""
        allowed = self._assume_table & table
        hits = np.flatnonzero(allowed)
        if not hits.size:
            return None
        byte = int(allowed[hits[0]])
        return self._valuation(8 * int(hits[0]) + (byte & -byte).bit_length() - 1)

    def overlapping(self, tables: Sequence[NDArray[np.uint8]]) -> bool:
        """Whether some allowed valuation lies in two of ``tables``."""
        seen = np.zeros(self._bytes, dtype=np.uint8)
        twice = np.zeros(self._bytes, dtype=np.uint8)
        for t in tables:
            twice |= seen & t
            seen |= t
        return bool(np.any(twice & self._assume_table))

    def all(self) -> Iterator[Valuation]:
        """Every valuation allowed by ``assume`` (2^|P| of them at most)."""
        if self.tabulated:
            allowed = np.unpackbits(self._assume_table, bitorder="little")[: self._size]
            for code in np.flatnonzero(allowed):
                yield self._valuation(int(code))
            return
        for bits in itertools.product((False, True), repeat=len(self.propositions)):
            valuation = frozenset(p for p, b in zip(self.propositions, bits, strict=True) if b)
            if holds(self.assume, valuation):
                yield valuation


class _Models:
    """The valuations ``assume`` allows, as a product over groups of propositions that
    no conjunct of ``assume`` links (index ``i`` is decoded group by group)."""

    def __init__(self, groups: list[tuple[tuple[str, ...], list[Valuation]]]) -> None:
        self.groups = groups
        self.size = 1
        for _, models in groups:
            self.size *= len(models)

    @classmethod
    def of(cls, propositions: Sequence[str], assume: Guard) -> _Models | None:
        """The allowed valuations, or None where a group has more than
        MAX_TRUTH_TABLE_PROPOSITIONS propositions or there are over 2^16 of them."""
        conjuncts = list(assume.args) if isinstance(assume, boolalg.And) else [assume]
        group_of = {p: p for p in propositions}

        def find(p: str) -> str:
            while group_of[p] != p:
                group_of[p] = group_of[group_of[p]]
                p = group_of[p]
            return p

        for conjunct in conjuncts:
            names = sorted(propositions_of(conjunct))
            if any(name not in group_of for name in names):
                return None
            for other in names[1:]:
                group_of[find(other)] = find(names[0])
        members: dict[str, list[str]] = {}
        for p in propositions:
            members.setdefault(find(p), []).append(p)
        by_root: dict[str, list[sympy.Basic]] = {root: [] for root in members}
        for conjunct in conjuncts:
            names = sorted(propositions_of(conjunct))
            if names:
                by_root[find(names[0])].append(conjunct)
            elif conjunct is sympy.false:
                return cls([])
        groups: list[tuple[tuple[str, ...], list[Valuation]]] = []
        size = 1
        for root, props in members.items():
            if len(props) > MAX_TRUTH_TABLE_PROPOSITIONS:
                return None
            space = ValuationSpace(props, sympy.And(*by_root[root]))
            models = list(space.all())
            size *= len(models)
            if size > 2**MAX_TRUTH_TABLE_PROPOSITIONS:
                return None
            groups.append((tuple(props), models))
        return cls(groups)

    def columns(self) -> dict[str, NDArray[np.bool_]]:
        """Each proposition's value in every allowed valuation, in index order."""
        result: dict[str, NDArray[np.bool_]] = {}
        stride = self.size
        for props, models in self.groups:
            stride //= len(models)
            repeats = self.size // (stride * len(models))
            for p in props:
                values = np.array([p in m for m in models], dtype=bool)
                result[p] = np.tile(np.repeat(values, stride), repeats)
        return result

    def valuation(self, index: int) -> Valuation:
        chosen: set[str] = set()
        for _, models in reversed(self.groups):
            index, k = divmod(index, len(models))
            chosen |= models[k]
        return frozenset(chosen)


# ------------------------------------------------------------------ printing

_PRECEDENCE = {"equiv": 1, "implies": 2, "or": 3, "and": 4, "not": 5, "atom": 6}


def _kind(expr: sympy.Basic) -> str:
    if isinstance(expr, boolalg.Equivalent):
        return "equiv"
    if isinstance(expr, boolalg.Implies):
        return "implies"
    if isinstance(expr, boolalg.Or):
        return "or"
    if isinstance(expr, boolalg.And):
        return "and"
    if isinstance(expr, boolalg.Not):
        return "not"
    return "atom"


def to_text(guard: Guard, name: Callable[[str], str] | None = None) -> str:
    """The guard in DSL syntax; ``name`` writes a proposition (default: as is)."""
    writer = name or (lambda p: p)
    return _to_text(guard, 0, writer)


def _to_text(expr: sympy.Basic, needed: int, name: Callable[[str], str]) -> str:
    kind = _kind(expr)
    own = _PRECEDENCE[kind]
    if kind == "atom":
        if expr is sympy.true:
            text = "true"
        elif expr is sympy.false:
            text = "false"
        else:
            text = name(str(expr))
    elif kind == "not":
        text = "!" + _to_text(expr.args[0], own, name)
    elif kind == "implies":
        left, right = expr.args
        text = f"{_to_text(left, own + 1, name)} -> {_to_text(right, own, name)}"
    elif kind == "equiv":
        left, right = _ordered(expr.args)
        text = f"{_to_text(left, own + 1, name)} <-> {_to_text(right, own + 1, name)}"
    else:
        op = " & " if kind == "and" else " | "
        text = op.join(_to_text(a, own + 1, name) for a in _ordered(expr.args))
    return f"({text})" if own < needed else text


def _ordered(args: Iterable[sympy.Basic]) -> list[sympy.Basic]:
    return sorted(args, key=sympy.default_sort_key)


def simplified_label(guard: Guard) -> str:
    """The thesis's simplified form (6.2): each conjunction shows its non-negated
    propositions only, e.g. ``empty ∧ finished`` for ``empty ∧ ¬error ∧ finished``.

    A conjunction without positive literals is shown in full.
    """
    if guard is sympy.true:
        return "true"
    if guard is sympy.false:
        return "false"
    dnf = boolalg.to_dnf(guard, simplify=False)
    terms = dnf.args if isinstance(dnf, boolalg.Or) else (dnf,)
    shown = []
    for term in _ordered(terms):
        literals = term.args if isinstance(term, boolalg.And) else (term,)
        positive = sorted(str(x) for x in literals if isinstance(x, sympy.Symbol))
        shown.append(" ∧ ".join(positive) if positive else _unicode(term))
    return " ∨ ".join(dict.fromkeys(shown))


def _unicode(expr: sympy.Basic) -> str:
    return to_text(expr).replace("!", "¬").replace(" & ", " ∧ ").replace(" | ", " ∨ ")


def valuations(propositions: Sequence[str]) -> list[Valuation]:
    """All 2^|P| valuations, in binary order."""
    return [
        frozenset(p for p, b in zip(propositions, bits, strict=True) if b)
        for bits in itertools.product((False, True), repeat=len(propositions))
    ]
