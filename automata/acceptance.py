"""Acceptance conditions as immutable data, and Emerson-Lei formulas over Inf/Fin.

A condition judges the *inf-set* of a run: the set of states it visits infinitely often.
Every condition can be written as an Emerson-Lei formula (``formula()``), and every
condition has a dual that accepts exactly the inf-sets it rejects (``dual()``).
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal

from automata._base import collection, is_collection
from automata._order import set_text, sort_key
from automata.errors import InvalidConditionError

State = Hashable
StateSet = frozenset[State]
_SetMapT = Callable[[StateSet], StateSet]


def _fs(states: Iterable[State]) -> StateSet:
    return collection(states, "a set of states", InvalidConditionError)


def _pairs(
    pairs: Iterable[tuple[Iterable[State], Iterable[State]]], kind: str
) -> tuple[tuple[StateSet, StateSet], ...]:
    if not is_collection(pairs):
        raise InvalidConditionError(f"{kind} pairs must be a collection of pairs, got {pairs!r}")
    result = []
    for i, pair in enumerate(pairs):
        if not is_collection(pair):
            raise InvalidConditionError(
                f"{kind} pair {i} must be a pair of state sets, got {pair!r}"
            )
        parts = list(pair)
        if len(parts) != 2:
            raise InvalidConditionError(
                f"{kind} pair {i} must have two state sets, got {len(parts)}: {pair!r}"
            )
        result.append((_fs(parts[0]), _fs(parts[1])))
    return tuple(result)


def _describe(states: Iterable[State]) -> str:
    return "{" + ", ".join(sorted(map(repr, states))) + "}"


# --------------------------------------------------------------------------- formulas


class Formula(ABC):
    """An Emerson-Lei formula: a positive Boolean combination of Inf(S) and Fin(S)."""

    @abstractmethod
    def holds(self, inf_set: StateSet) -> bool:
        """Whether a run with this inf-set satisfies the formula."""

    @abstractmethod
    def negate(self) -> Formula:
        """The formula accepting exactly the complement (Inf and Fin swap)."""

    @abstractmethod
    def dnf(self) -> list[tuple[StateSet, tuple[StateSet, ...]]]:
        """Disjuncts ``(fin, infs)``: avoid ``fin`` forever, visit each of ``infs`` forever."""

    @abstractmethod
    def atoms(self) -> Iterator[StateSet]:
        """Every state set mentioned, in order of appearance."""

    def __and__(self, other: Formula) -> Formula:
        return And((self, other))

    def __or__(self, other: Formula) -> Formula:
        return Or((self, other))


@dataclass(frozen=True)
class Inf(Formula):
    """Some state of ``states`` is visited infinitely often."""

    states: StateSet

    def __init__(self, states: Iterable[State]) -> None:
        object.__setattr__(self, "states", _fs(states))

    def holds(self, inf_set: StateSet) -> bool:
        return not self.states.isdisjoint(inf_set)

    def negate(self) -> Formula:
        return Fin(self.states)

    def dnf(self) -> list[tuple[StateSet, tuple[StateSet, ...]]]:
        return [(frozenset(), (self.states,))]

    def atoms(self) -> Iterator[StateSet]:
        yield self.states

    def __repr__(self) -> str:
        return f"Inf({_describe(self.states)})"


@dataclass(frozen=True)
class Fin(Formula):
    """Every state of ``states`` is visited only finitely often."""

    states: StateSet

    def __init__(self, states: Iterable[State]) -> None:
        object.__setattr__(self, "states", _fs(states))

    def holds(self, inf_set: StateSet) -> bool:
        return self.states.isdisjoint(inf_set)

    def negate(self) -> Formula:
        return Inf(self.states)

    def dnf(self) -> list[tuple[StateSet, tuple[StateSet, ...]]]:
        return [(self.states, ())]

    def atoms(self) -> Iterator[StateSet]:
        yield self.states

    def __repr__(self) -> str:
        return f"Fin({_describe(self.states)})"


@dataclass(frozen=True)
class And(Formula):
    args: tuple[Formula, ...]

    def holds(self, inf_set: StateSet) -> bool:
        return all(a.holds(inf_set) for a in self.args)

    def negate(self) -> Formula:
        return Or(tuple(a.negate() for a in self.args))

    def dnf(self) -> list[tuple[StateSet, tuple[StateSet, ...]]]:
        result: list[tuple[StateSet, tuple[StateSet, ...]]] = [(frozenset(), ())]
        for arg in self.args:
            result = [
                (fin_a | fin_b, infs_a + infs_b)
                for fin_a, infs_a in result
                for fin_b, infs_b in arg.dnf()
            ]
        return result

    def atoms(self) -> Iterator[StateSet]:
        for a in self.args:
            yield from a.atoms()

    def __repr__(self) -> str:
        return "t" if not self.args else " & ".join(_wrap(a) for a in self.args)


@dataclass(frozen=True)
class Or(Formula):
    args: tuple[Formula, ...]

    def holds(self, inf_set: StateSet) -> bool:
        return any(a.holds(inf_set) for a in self.args)

    def negate(self) -> Formula:
        return And(tuple(a.negate() for a in self.args))

    def dnf(self) -> list[tuple[StateSet, tuple[StateSet, ...]]]:
        return [d for a in self.args for d in a.dnf()]

    def atoms(self) -> Iterator[StateSet]:
        for a in self.args:
            yield from a.atoms()

    def __repr__(self) -> str:
        return "f" if not self.args else " | ".join(_wrap(a) for a in self.args)


def _wrap(formula: Formula) -> str:
    return (
        f"({formula!r})"
        if isinstance(formula, And | Or) and len(formula.args) > 1
        else repr(formula)
    )


TRUE: Formula = And(())
FALSE: Formula = Or(())


# --------------------------------------------------------------------------- conditions


class Condition(ABC):
    """An acceptance condition over the states of an automaton."""

    @abstractmethod
    def accepts(self, inf_set: Iterable[State]) -> bool:
        """Whether a run whose inf-set is ``inf_set`` is accepting."""

    @abstractmethod
    def formula(self, universe: Iterable[State] = ()) -> Formula:
        """The condition as an Emerson-Lei formula over the states ``universe`` of the
        automaton (only Muller needs it: "exactly S" means "nothing outside S")."""

    @abstractmethod
    def dual(self, universe: Iterable[State] = ()) -> Condition:
        """The condition that accepts exactly the inf-sets (within ``universe``) that
        this one rejects."""

    @abstractmethod
    def states(self) -> StateSet:
        """Every state the condition mentions (validated against the automaton)."""

    @abstractmethod
    def with_rejecting_sink(self, sink: State) -> Condition:
        """The same condition on an automaton that has one more state ``sink``, such
        that a run that stays in ``sink`` is rejected and no other verdict changes."""

    def rename(self, mapping: Mapping[State, State]) -> Condition:
        """The condition with every state ``q`` replaced by ``mapping[q]``."""
        return self._rename(lambda s: frozenset(mapping[q] for q in s))

    @abstractmethod
    def _rename(self, f: _SetMapT) -> Condition: ...


@dataclass(frozen=True)
class Buchi(Condition):
    """Accepting iff some state of ``accepting`` is visited infinitely often."""

    accepting: StateSet

    def __init__(self, accepting: Iterable[State]) -> None:
        object.__setattr__(self, "accepting", _fs(accepting))

    def accepts(self, inf_set: Iterable[State]) -> bool:
        return not self.accepting.isdisjoint(inf_set)

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        return Inf(self.accepting)

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        return CoBuchi(self.accepting)

    def states(self) -> StateSet:
        return self.accepting

    def with_rejecting_sink(self, sink: State) -> Condition:
        return self

    def _rename(self, f: _SetMapT) -> Condition:
        return Buchi(f(self.accepting))


@dataclass(frozen=True)
class CoBuchi(Condition):
    """Accepting iff every state of ``rejecting`` is visited only finitely often."""

    rejecting: StateSet

    def __init__(self, rejecting: Iterable[State]) -> None:
        object.__setattr__(self, "rejecting", _fs(rejecting))

    def accepts(self, inf_set: Iterable[State]) -> bool:
        return self.rejecting.isdisjoint(inf_set)

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        return Fin(self.rejecting)

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        return Buchi(self.rejecting)

    def states(self) -> StateSet:
        return self.rejecting

    def with_rejecting_sink(self, sink: State) -> Condition:
        return CoBuchi(self.rejecting | {sink})

    def _rename(self, f: _SetMapT) -> Condition:
        return CoBuchi(f(self.rejecting))


@dataclass(frozen=True)
class Muller(Condition):
    """Accepting iff the inf-set is exactly one of the sets in ``table``."""

    table: frozenset[StateSet]

    def __init__(self, table: Iterable[Iterable[State]]) -> None:
        if not is_collection(table):
            raise InvalidConditionError(
                f"a Muller table must be a collection of sets, got {table!r}"
            )
        sets = frozenset(_fs(s) for s in table)
        if frozenset() in sets:
            raise InvalidConditionError(
                "a Muller table cannot hold the empty set: no infinite run has an empty inf-set"
            )
        object.__setattr__(self, "table", sets)

    def accepts(self, inf_set: Iterable[State]) -> bool:
        return _fs(inf_set) in self.table

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        everything = self.states() | _fs(universe)
        return Or(
            tuple(
                And((*(Inf({q}) for q in _stable(s)), Fin(everything - s)))
                for s in _stable_sets(self.table)
            )
        )

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        # An explicit complement table needs the automaton's realisable inf-sets, which
        # a bare condition does not know; automata build it (see complement()).
        return EmersonLei(self.formula(universe).negate(), muller_complement=self.table)

    def states(self) -> StateSet:
        return frozenset().union(*self.table) if self.table else frozenset()

    def with_rejecting_sink(self, sink: State) -> Condition:
        return self

    def _rename(self, f: _SetMapT) -> Condition:
        return Muller(f(s) for s in self.table)


@dataclass(frozen=True)
class Rabin(Condition):
    """Pairs ``(fin, inf)``: accepting iff for some pair, ``fin`` is visited finitely
    often and ``inf`` infinitely often."""

    pairs: tuple[tuple[StateSet, StateSet], ...]

    def __init__(self, pairs: Iterable[tuple[Iterable[State], Iterable[State]]]) -> None:
        object.__setattr__(self, "pairs", _pairs(pairs, "Rabin"))

    def accepts(self, inf_set: Iterable[State]) -> bool:
        inf = _fs(inf_set)
        return any(e.isdisjoint(inf) and not f.isdisjoint(inf) for e, f in self.pairs)

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        return Or(tuple(And((Fin(e), Inf(f))) for e, f in self.pairs))

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        # not (Fin(E) & Inf(F)) == Fin(F) | Inf(E): the Streett pair (F, E).
        return Streett((f, e) for e, f in self.pairs)

    def states(self) -> StateSet:
        return frozenset().union(*(e | f for e, f in self.pairs))

    def with_rejecting_sink(self, sink: State) -> Condition:
        return self

    def is_chain(self) -> bool:
        """Whether ``E1 ⊆ F1 ⊆ E2 ⊆ F2 ⊆ ...`` (the pairs in the order given)."""
        sets = [s for pair in self.pairs for s in pair]
        return all(a <= b for a, b in itertools.pairwise(sets))

    def _rename(self, f: _SetMapT) -> Condition:
        return Rabin((f(e), f(g)) for e, g in self.pairs)


@dataclass(frozen=True)
class Streett(Condition):
    """Pairs ``(request, response)``: accepting iff for every pair, if ``request`` is
    visited infinitely often then so is ``response``."""

    pairs: tuple[tuple[StateSet, StateSet], ...]

    def __init__(self, pairs: Iterable[tuple[Iterable[State], Iterable[State]]]) -> None:
        object.__setattr__(self, "pairs", _pairs(pairs, "Streett"))

    def accepts(self, inf_set: Iterable[State]) -> bool:
        inf = _fs(inf_set)
        return all(e.isdisjoint(inf) or not f.isdisjoint(inf) for e, f in self.pairs)

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        return And(tuple(Or((Fin(e), Inf(f))) for e, f in self.pairs))

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        return Rabin((f, e) for e, f in self.pairs)

    def states(self) -> StateSet:
        return frozenset().union(*(e | f for e, f in self.pairs))

    def with_rejecting_sink(self, sink: State) -> Condition:
        return Streett((*self.pairs, (frozenset({sink}), frozenset())))

    def is_chain(self) -> bool:
        """Whether the dual Rabin pairs form a chain: ``G1 ⊆ R1 ⊆ G2 ⊆ R2 ⊆ ...`` for
        pairs ``(R_i, G_i)`` in the order given."""
        sets = [s for request, response in self.pairs for s in (response, request)]
        return all(a <= b for a, b in itertools.pairwise(sets))

    def _rename(self, f: _SetMapT) -> Condition:
        return Streett((f(e), f(g)) for e, g in self.pairs)


ParityOrder = Literal["min", "max"]
ParityKind = Literal["even", "odd"]


@dataclass(frozen=True)
class Parity(Condition):
    """Each state has a priority; accepting iff the least (``order="min"``) or greatest
    (``order="max"``) priority seen infinitely often is even (``kind="even"``) or odd.

    States without a priority may be visited at will: they never decide the verdict,
    and a run that sees no priority infinitely often is rejected.
    """

    priorities: frozenset[tuple[State, int]]
    order: ParityOrder = "min"
    kind: ParityKind = "even"

    def __init__(
        self,
        priorities: Mapping[State, int],
        *,
        order: ParityOrder = "min",
        kind: ParityKind = "even",
    ) -> None:
        if order not in ("min", "max"):
            raise InvalidConditionError(f"parity order must be 'min' or 'max', not {order!r}")
        if kind not in ("even", "odd"):
            raise InvalidConditionError(f"parity kind must be 'even' or 'odd', not {kind!r}")
        if not isinstance(priorities, Mapping):
            raise InvalidConditionError(
                f"parity priorities must be a mapping from state to int, got "
                f"{type(priorities).__name__}"
            )
        for state, priority in priorities.items():
            if not isinstance(priority, int) or isinstance(priority, bool) or priority < 0:
                raise InvalidConditionError(
                    f"state {state!r}: priority must be a non-negative int, not {priority!r}"
                )
        object.__setattr__(self, "priorities", frozenset(priorities.items()))
        object.__setattr__(self, "order", order)
        object.__setattr__(self, "kind", kind)

    def priority_map(self) -> dict[State, int]:
        return dict(self.priorities)

    def priority(self, state: State) -> int | None:
        return self.priority_map().get(state)

    def accepts_priority(self, priority: int) -> bool:
        """Whether ``priority``, when decisive, accepts."""
        return self._is_good(priority)

    def _is_good(self, priority: int) -> bool:
        return priority % 2 == (0 if self.kind == "even" else 1)

    def decisive_priority(self, inf_set: Iterable[State]) -> int | None:
        prio = self.priority_map()
        seen = [prio[q] for q in inf_set if q in prio]
        if not seen:
            return None
        return min(seen) if self.order == "min" else max(seen)

    def accepts(self, inf_set: Iterable[State]) -> bool:
        p = self.decisive_priority(inf_set)
        return p is not None and self._is_good(p)

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        # One disjunct per good priority p: p infinitely often, every priority that
        # would outrank p only finitely often.
        prio = self.priority_map()
        by_priority: dict[int, set[State]] = {}
        for q, p in prio.items():
            by_priority.setdefault(p, set()).add(q)
        disjuncts: list[Formula] = []
        for p in sorted(by_priority):
            if not self._is_good(p):
                continue
            outranking = frozenset(
                q for q, r in prio.items() if (r < p if self.order == "min" else r > p)
            )
            parts: list[Formula] = [Inf(by_priority[p])]
            if outranking:
                parts.append(Fin(outranking))
            disjuncts.append(And(tuple(parts)) if len(parts) > 1 else parts[0])
        return Or(tuple(disjuncts))

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        return Parity(self.priority_map(), order=self.order, kind=_flip(self.kind))

    def states(self) -> StateSet:
        return frozenset(q for q, _ in self.priorities)

    def with_rejecting_sink(self, sink: State) -> Condition:
        prio = self.priority_map()
        values = list(prio.values()) or [0]
        bad_parity = 1 if self.kind == "even" else 0
        # The sink's priority only ever decides runs that stay in the sink.
        prio[sink] = (
            max(values) + 1 + (max(values) + 1 - bad_parity) % 2
            if self.order == "max"
            else bad_parity
        )
        return Parity(prio, order=self.order, kind=self.kind)

    def _rename(self, f: _SetMapT) -> Condition:
        return Parity(
            {next(iter(f(frozenset({q})))): p for q, p in self.priorities},
            order=self.order,
            kind=self.kind,
        )


def _flip(kind: ParityKind) -> ParityKind:
    return "odd" if kind == "even" else "even"


@dataclass(frozen=True)
class EmersonLei(Condition):
    """A condition given directly by an Emerson-Lei formula.

    ``muller_complement``, set by :meth:`Muller.dual`, records that the formula says
    "the inf-set is none of these sets" (on inf-sets within the states the formula
    names): the emptiness check then searches SCCs for a set outside the table
    (polynomial in the table) instead of branching on the formula's many Fin atoms,
    where the automaton's states are all named. It does not take part in equality.
    """

    expression: Formula
    muller_complement: frozenset[StateSet] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.expression, Formula):
            raise InvalidConditionError(
                f"EmersonLei takes a Formula (Inf, Fin, And, Or), got {self.expression!r}"
            )

    def accepts(self, inf_set: Iterable[State]) -> bool:
        return self.expression.holds(_fs(inf_set))

    def formula(self, universe: Iterable[State] = ()) -> Formula:
        return self.expression

    def dual(self, universe: Iterable[State] = ()) -> Condition:
        return EmersonLei(self.expression.negate())

    def states(self) -> StateSet:
        return frozenset().union(*self.expression.atoms())

    def with_rejecting_sink(self, sink: State) -> Condition:
        return EmersonLei(And((self.expression, Fin({sink}))))

    def _rename(self, f: _SetMapT) -> Condition:
        table = self.muller_complement
        return EmersonLei(
            _rename_formula(self.expression, f),
            None if table is None else frozenset(f(s) for s in table),
        )


def _rename_formula(formula: Formula, f: _SetMapT) -> Formula:
    if isinstance(formula, Inf):
        return Inf(f(formula.states))
    if isinstance(formula, Fin):
        return Fin(f(formula.states))
    if isinstance(formula, And):
        return And(tuple(_rename_formula(a, f) for a in formula.args))
    if isinstance(formula, Or):
        return Or(tuple(_rename_formula(a, f) for a in formula.args))
    raise TypeError(f"not an Emerson-Lei formula: {formula!r}")


def _stable(states: Iterable[State]) -> list[State]:
    return sorted(states, key=repr)


def _stable_sets(sets: Iterable[StateSet]) -> list[StateSet]:
    return sorted(sets, key=lambda s: (len(s), sorted(map(repr, s))))


def legend_lines(condition: Condition) -> list[str]:
    """How a diagram's legend spells ``condition`` out, line by line."""
    if isinstance(condition, Buchi):
        return ["Büchi: a double circle infinitely often"]
    if isinstance(condition, CoBuchi):
        return [f"co-Büchi: {set_text(condition.rejecting)} finitely often"]
    if isinstance(condition, Parity):
        return [f"parity {condition.order} {condition.kind}: state : priority"]
    if isinstance(condition, Muller):
        table = sorted(condition.table, key=lambda s: sorted(map(sort_key, s)))
        return ["Muller: the inf-set is one of"] + [f"  {set_text(s)}" for s in table]
    if isinstance(condition, Rabin | Streett):
        kind = type(condition).__name__
        shape = "(finitely often, infinitely often)" if kind == "Rabin" else "(if inf, then inf)"
        pairs = [f"  {set_text(e)}, {set_text(f)}" for e, f in condition.pairs]
        return [f"{kind} pairs {shape}", *pairs]
    return [f"acceptance: {condition.formula()!r}"]
