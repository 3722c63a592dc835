"""Shared validation and formatting helpers for automata."""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Iterator, Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, TypeGuard

import networkx as nx

if TYPE_CHECKING:
    import graphviz

from automata._order import sort_key, text
from automata.errors import (
    AutomatonError,
    InvalidArgumentError,
    InvalidStateError,
    InvalidSymbolError,
)

State = Hashable
Symbol = Hashable


class Frozen:
    """Instances refuse attribute assignment once constructed, and their transition
    table is read-only (a :class:`types.MappingProxyType` of read-only rows), so that
    an automaton validated once stays valid."""

    _frozen: bool = False

    def __setattr__(self, name: str, value: Any) -> None:
        if self._frozen:
            raise AttributeError(f"{type(self).__name__} is immutable")
        object.__setattr__(self, name, value)

    def _freeze(self) -> None:
        table = self.__dict__.get("transitions")
        if isinstance(table, Mapping):
            object.__setattr__(self, "transitions", _read_only(table))
        object.__setattr__(self, "_frozen", True)

    # a mapping proxy does not pickle or copy: the state holds plain dicts
    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if isinstance(state.get("transitions"), Mapping):
            state["transitions"] = {q: dict(row) for q, row in state["transitions"].items()}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if isinstance(state.get("transitions"), Mapping):
            self.__dict__["transitions"] = _read_only(state["transitions"])


class Model(Frozen):
    """What every automaton model shares: equality on the fields that define it
    (:meth:`_identity`), a hash on a cheap part of them (:meth:`_hash_key`), a short
    repr, completeness of the transition table, and drawing (:mod:`automata.render`)."""

    states: frozenset[State]
    transitions: Mapping[State, Mapping[Symbol, Any]]
    initial: Any

    def _identity(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def _hash_key(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def _summary(self) -> str:
        raise NotImplementedError

    def _inputs(self) -> frozenset[Symbol]:
        """The symbols every state should have a transition on."""
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, type(self)):
            return NotImplemented
        return self._identity() == other._identity()

    def __hash__(self) -> int:
        return hash(self._hash_key())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._summary()})"

    def is_complete(self) -> bool:
        inputs = self._inputs()
        return all(a in self.transitions.get(q, {}) for q in self.states for a in inputs)

    def missing_transitions(self) -> list[tuple[State, Symbol]]:
        """Every ``(state, symbol)`` without a transition, in a stable order."""
        return [
            (q, a)
            for q in sorted(self.states, key=sort_key)
            for a in sorted(self._inputs(), key=sort_key)
            if a not in self.transitions.get(q, {})
        ]

    def to_graphviz(self) -> graphviz.Digraph:
        """The diagram as a :class:`graphviz.Digraph` (see :mod:`automata.render`)."""
        from automata.render import to_graphviz  # graphviz loads on first use

        return to_graphviz(self)

    def _repr_svg_(self) -> str | None:
        from automata.render import svg_or_none

        return svg_or_none(self)

    # What automata.render draws; a model overrides what it has more of.
    def _drawn_label(self, state: State) -> str:
        return text(state)

    def _drawn_accepting(self) -> frozenset[State]:
        return frozenset()

    def _drawn_initial(self) -> list[State]:
        return [self.initial]

    def _drawn_edges(self) -> Iterator[tuple[State, State, str]]:
        """(source, target, the symbol's text), a state's in the symbols' order."""
        for q in sorted(self.states, key=sort_key):
            row = self.transitions.get(q, {})
            for a in sorted(row, key=sort_key):
                for target in self._targets(row[a]):
                    yield q, target, self._edge_text(a, row[a])

    def _targets(self, value: Any) -> list[State]:
        return [value]

    def _edge_text(self, symbol: Symbol, value: Any) -> str:
        return text(symbol)

    def _drawn_legend(self) -> list[str]:
        return []


def _read_only(table: Mapping[Any, Mapping[Any, Any]]) -> Mapping[Any, Mapping[Any, Any]]:
    return MappingProxyType({q: MappingProxyType(dict(row)) for q, row in table.items()})


def reaching(graph: nx.DiGraph[Any], targets: Iterable[Hashable]) -> set[Any]:
    """The nodes of ``graph`` with a path (of length 0 or more) into ``targets``: one
    backward search from all of them at once."""
    found = set(targets)
    todo = list(found)
    while todo:
        for p in graph.predecessors(todo.pop()):
            if p not in found:
                found.add(p)
                todo.append(p)
    return found


def is_collection(value: object) -> TypeGuard[Iterable[Any]]:
    """Iterable, and not a string (a string is one name, not a collection of its
    characters)."""
    return isinstance(value, Iterable) and not isinstance(value, str | bytes)


def collection(
    value: object, where: str, error: type[AutomatonError] = InvalidArgumentError
) -> frozenset[Any]:
    """``value`` as a frozenset, or ``error`` naming ``where``."""
    if isinstance(value, frozenset):
        return value
    if not is_collection(value):
        raise error(f"{where} must be a collection, got {value!r}")
    try:
        return frozenset(value)
    except TypeError:
        raise error(f"{where}: every member must be hashable") from None


def state_collection(value: object, states: frozenset[State], where: str) -> frozenset[State]:
    """A collection of states; one state given where a collection is due is an error."""
    try:
        single = isinstance(value, Hashable) and value in states
    except TypeError:
        single = False
    if single:
        raise InvalidArgumentError(
            f"{where} must be a collection of states, got the single state {value!r}; "
            f"pass [{value!r}]"
        )
    return collection(value, where)


def mapping(value: object, where: str) -> Mapping[Any, Any]:
    if not isinstance(value, Mapping):
        raise InvalidArgumentError(f"{where} must be a mapping, got {type(value).__name__}")
    return value


def require_state(states: frozenset[State], state: State, where: str) -> None:
    if state not in states:
        raise InvalidStateError(f"{where}: unknown state {state!r}")


def require_symbol(alphabet: frozenset[Symbol], symbol: Symbol, where: str) -> None:
    if symbol not in alphabet:
        raise InvalidSymbolError(f"{where}: symbol {symbol!r} is not in the alphabet")


def require_word(alphabet: frozenset[Symbol], word: Iterable[Symbol]) -> None:
    for i, symbol in enumerate(word):
        require_symbol(alphabet, symbol, f"position {i} of the word")


def require_lasso(
    alphabet: frozenset[Symbol], prefix: Iterable[Symbol], cycle: Iterable[Symbol]
) -> None:
    for part, symbols in (("prefix", prefix), ("cycle", cycle)):
        for i, symbol in enumerate(symbols):
            require_symbol(alphabet, symbol, f"position {i} of the lasso's {part}")


def fresh_state(states: Iterable[State], base: str = "sink") -> str:
    """A state name not among ``states``."""
    taken = set(states)
    name, i = base, 0
    while name in taken:
        i += 1
        name = f"{base}{i}"
    return name
