"""Deterministic and nondeterministic omega-automata with any acceptance condition."""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Iterable, Iterator, Mapping
from functools import cached_property
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np

from automata import convert
from automata._base import (
    Model,
    collection,
    fresh_state,
    mapping,
    require_lasso,
    require_state,
    require_symbol,
    state_collection,
)
from automata._cycles import IntGraph, accepting_cycle, find_accepting_cycle
from automata._order import sort_key, text
from automata.acceptance import Buchi, Condition, Muller, Parity, legend_lines
from automata.determinise import Table, safra_table
from automata.errors import (
    ConversionError,
    InvalidArgumentError,
    InvalidConditionError,
    InvalidStateError,
    InvalidWordError,
)
from automata.words import Lasso, run_lasso

if TYPE_CHECKING:
    pass

State = Hashable
Symbol = Hashable

#: Largest strongly connected component whose sub-cycles are enumerated exactly.
MAX_ENUMERATED_SCC = 14


class _OmegaAutomaton(Model):
    states: frozenset[State]
    alphabet: frozenset[Symbol]
    condition: Condition

    def _identity(self) -> tuple[object, ...]:
        rows = _nonempty_rows(self.transitions)
        return (self.states, self.alphabet, self.initial_states(), self.condition, rows)

    def _hash_key(self) -> tuple[object, ...]:
        return (self.states, self.alphabet, self.initial_states(), self.condition)

    def _summary(self) -> str:
        return f"{len(self.states)} states, {len(self.alphabet)} symbols, {self.condition!r}"

    def _inputs(self) -> frozenset[Symbol]:
        return self.alphabet

    @cached_property
    def _drawn_priorities(self) -> dict[State, int]:
        # built once a diagram, not once a state: priority_map() copies the whole map
        return self.condition.priority_map() if isinstance(self.condition, Parity) else {}

    def _drawn_label(self, state: State) -> str:
        priority = self._drawn_priorities.get(state)
        return text(state) if priority is None else f"{text(state)} : {priority}"

    def _drawn_accepting(self) -> frozenset[State]:
        return self.condition.accepting if isinstance(self.condition, Buchi) else frozenset()

    def _drawn_legend(self) -> list[str]:
        return [] if isinstance(self.condition, Buchi) else legend_lines(self.condition)

    def _validate_condition(self) -> None:
        if not isinstance(self.condition, Condition):
            raise InvalidArgumentError(
                "condition must be a Condition (Buchi, Muller, Rabin, Streett, Parity, ...), "
                f"got {self.condition!r}"
            )
        unknown = self.condition.states() - self.states
        if unknown:
            # The first in the package's order, so that the message is the same in every run.
            q = min(unknown, key=sort_key)
            raise InvalidStateError(
                f"the {type(self.condition).__name__} condition names unknown state {q!r}"
            )
        if isinstance(self.condition, Parity):
            missing = self.states - self.condition.states()
            if missing:
                q = min(missing, key=sort_key)
                raise InvalidConditionError(f"state {q!r} has no parity priority")

    @cached_property
    def graph(self) -> nx.DiGraph[State]:
        """States as nodes; each edge carries one symbol that takes it (``symbol``)."""
        # Built in a sorted order so that witnesses do not depend on hash seeds.
        states = sorted(self.states, key=sort_key)
        g: nx.DiGraph[State] = nx.DiGraph()
        g.add_nodes_from(states)
        for q in states:
            for a in self._row_symbols(q):
                for r in self._successors(q, a):
                    if not g.has_edge(q, r):
                        g.add_edge(q, r, symbol=a)
        return g

    def _successors(self, state: State, symbol: Symbol) -> Iterable[State]:
        raise NotImplementedError

    def edges(self) -> Iterator[tuple[State, Symbol, State]]:
        raise NotImplementedError

    def initial_states(self) -> frozenset[State]:
        raise NotImplementedError

    def reachable_states(self) -> frozenset[State]:
        g, index = self._int_graph
        seen = g.reach(index[q] for q in self.initial_states())
        return frozenset(q for q, i in index.items() if seen[i])

    @cached_property
    def _symbols(self) -> list[Symbol]:
        return sorted(self.alphabet, key=sort_key)

    def _row_symbols(self, q: State) -> list[Symbol]:
        """The symbols ``q`` has transitions on, in the alphabet's sorted order."""
        row: Mapping[Symbol, object] = self.transitions.get(q, {})
        if len(self._symbols) <= 4 * len(row) + 8:
            return [a for a in self._symbols if a in row]
        return sorted(row, key=sort_key)

    @cached_property
    def _int_graph(self) -> tuple[IntGraph, dict[State, int]]:
        """The state graph on compressed sparse rows, built straight from the
        transitions (no networkx). States are numbered in a fixed order, so that
        witnesses do not depend on hash seeds: ascending for integer states (found with
        numpy), else by ``sort_key``."""
        integers = all(type(q) is int for q in self.states)
        if integers:
            order = np.sort(np.fromiter(self.states, dtype=np.int64, count=len(self.states)))
            states: list[State] = order.tolist()
        else:
            states = sorted(self.states, key=sort_key)
        index = {q: i for i, q in enumerate(states)}
        table: Mapping[State, Mapping[Symbol, object]] = self.transitions
        empty: Mapping[Symbol, object] = {}
        rows = [table.get(q, empty) for q in states]
        if isinstance(self, DeterministicOmegaAutomaton):
            symbols = self._symbols
            if len(symbols) <= 8:  # inline: a call per state would dominate
                targets: list[State] = [row[a] for row in rows for a in symbols if a in row]
            else:
                targets = [
                    row[a]
                    for q, row in zip(states, rows, strict=True)
                    for a in self._row_symbols(q)
                ]
            counts = [len(row) for row in rows]
        else:
            targets = []
            counts = []
            for q, row in zip(states, rows, strict=True):
                before = len(targets)
                for a in self._row_symbols(q):
                    targets.extend(sorted(row[a], key=sort_key))  # type: ignore[call-overload]
                counts.append(len(targets) - before)
        if integers:
            found = np.fromiter(targets, dtype=np.int64, count=len(targets))
            low = int(order[0]) if len(order) else 0
            if len(order) and int(order[-1]) - low < 4 * len(order):
                # a dense range: a lookup table, far faster than a binary search
                number = np.zeros(int(order[-1]) - low + 1, dtype=np.int64)
                number[order - low] = np.arange(len(order), dtype=np.int64)
                indices = number[found - low]
            else:
                indices = np.searchsorted(order, found).astype(np.int64)
        else:
            indices = np.fromiter(
                map(index.__getitem__, targets), dtype=np.int64, count=len(targets)
            )
        indptr = np.zeros(len(states) + 1, dtype=np.int64)
        np.cumsum(np.asarray(counts, dtype=np.int64), out=indptr[1:])
        ids = np.arange(len(states), dtype=np.int64)
        graph = IntGraph(states, indptr, indices, states, label_index=index, label_ids=ids)
        return graph, index

    def find_accepted(self) -> Lasso | None:
        """An accepted lasso, or ``None`` when the language is empty (SCC-based, linear
        in states plus transitions per Fin set the condition removes)."""
        g, index = self._int_graph
        sources = [index[q] for q in sorted(self.initial_states(), key=sort_key)]
        found = accepting_cycle(g, sources, self.condition)
        if found is None:
            return None
        path, cycle = found
        walk = [g.nodes[i] for i in (*path, *cycle, cycle[0])]
        symbols = [
            next(a for a in self._row_symbols(u) if v in self._successors(u, a))
            for u, v in itertools.pairwise(walk)
        ]
        return Lasso(symbols[: len(path)], symbols[len(path) :])

    def is_empty(self) -> bool:
        return self.find_accepted() is None

    def realizable_inf_sets(self) -> frozenset[frozenset[State]]:
        """Every set of states that is the inf-set of some run from an initial state.

        These are the reachable state sets that are strongly connected through their
        own transitions. Enumerated exactly per SCC; an SCC larger than
        ``MAX_ENUMERATED_SCC`` states raises :class:`ConversionError`.
        """
        g = self.graph.subgraph(self.reachable_states())
        found: set[frozenset[State]] = set()
        for component in nx.strongly_connected_components(g):
            members = sorted(component, key=sort_key)
            if len(members) > MAX_ENUMERATED_SCC:
                raise ConversionError(
                    f"an SCC of {len(members)} states is too large to enumerate its "
                    f"sub-cycles (limit {MAX_ENUMERATED_SCC}); convert to parity instead"
                )
            for size in range(1, len(members) + 1):
                for subset in itertools.combinations(members, size):
                    sub = g.subgraph(subset)
                    if size == 1:
                        if sub.has_edge(subset[0], subset[0]):
                            found.add(frozenset(subset))
                    elif nx.is_strongly_connected(sub):
                        found.add(frozenset(subset))
        return frozenset(found)


class DeterministicOmegaAutomaton(_OmegaAutomaton):
    """A deterministic omega-automaton; missing transitions reject (the run dies).

    ``transitions[q][a]`` is the successor of ``q`` on ``a``.
    """

    def __init__(
        self,
        *,
        states: Iterable[State],
        alphabet: Iterable[Symbol],
        transitions: Mapping[State, Mapping[Symbol, State]],
        initial: State,
        condition: Condition,
    ) -> None:
        self.states = collection(states, "states")
        self.alphabet = collection(alphabet, "alphabet")
        self.initial = initial
        self.condition = condition
        require_state(self.states, initial, "initial state")
        table: dict[State, dict[Symbol, State]] = {}
        for q, row in mapping(transitions, "transitions").items():
            require_state(self.states, q, "transition source")
            for a, r in mapping(row, f"the transitions of {q!r}").items():
                require_symbol(self.alphabet, a, f"transition from {q!r}")
                require_state(self.states, r, f"transition {q!r} --{a!r}-->")
            table[q] = dict(row)
        self.transitions: Mapping[State, Mapping[Symbol, State]] = table
        self._validate_condition()
        self._freeze()

    def edges(self) -> Iterator[tuple[State, Symbol, State]]:
        for q, row in self.transitions.items():
            for a, r in row.items():
                yield q, a, r

    def initial_states(self) -> frozenset[State]:
        return frozenset({self.initial})

    def _successors(self, state: State, symbol: Symbol) -> Iterable[State]:
        r = self.transitions.get(state, {}).get(symbol)
        return () if r is None else (r,)

    def step(self, state: State, symbol: Symbol) -> State | None:
        return self.transitions.get(state, {}).get(symbol)

    def run(self, word: Lasso) -> Lasso | None:
        """The run on ``word`` as a lasso of states (state before each symbol), or
        ``None`` when a transition is missing."""
        _require_lasso_type(word)
        require_lasso(self.alphabet, word.prefix, word.cycle)
        return run_lasso(self.initial, self.step, word)

    def inf_set(self, word: Lasso) -> frozenset[State] | None:
        """The states the run on ``word`` visits infinitely often (``None``: no run)."""
        run = self.run(word)
        return None if run is None else run.infinity_set()

    def accepts(self, word: Lasso) -> bool:
        _require_lasso_type(word)
        inf = self.inf_set(word)
        return inf is not None and self.condition.accepts(inf)

    @classmethod
    def from_table(cls, table: Table) -> DeterministicOmegaAutomaton:
        """The min-even parity automaton of a :func:`automata.determinise.safra_table`
        or :func:`~automata.determinise.weak_table` result (its first state initial)."""
        states, alphabet, transitions, priority = table
        return cls(
            states=states,
            alphabet=alphabet,
            transitions=transitions,
            initial=states[0],
            condition=Parity(priority, order="min", kind="even"),
        )

    def with_condition(self, condition: Condition) -> DeterministicOmegaAutomaton:
        return DeterministicOmegaAutomaton(
            states=self.states,
            alphabet=self.alphabet,
            transitions=self.transitions,
            initial=self.initial,
            condition=condition,
        )

    def complete(self, sink: State | None = None) -> DeterministicOmegaAutomaton:
        """The same language with every transition defined, via a rejecting sink."""
        if self.is_complete():
            return self
        sink = fresh_state(self.states) if sink is None else sink
        if sink in self.states:
            raise InvalidStateError(f"sink state {sink!r} already exists")
        table = {q: dict(self.transitions.get(q, {})) for q in self.states}
        table[sink] = {}
        for row in table.values():
            for a in self.alphabet:
                row.setdefault(a, sink)
        return DeterministicOmegaAutomaton(
            states=self.states | {sink},
            alphabet=self.alphabet,
            transitions=table,
            initial=self.initial,
            condition=self.condition.with_rejecting_sink(sink),
        )

    def complement(self) -> DeterministicOmegaAutomaton:
        """The automaton of the complement language, by the dual condition.

        Muller stays Muller (the complement table over the realisable inf-sets); when
        those are too many to enumerate, the dual is an Emerson-Lei condition.
        """
        full = self.complete()
        if isinstance(full.condition, Muller):
            try:
                realizable = full.realizable_inf_sets()
            except ConversionError:
                return full.with_condition(full.condition.dual(full.states))
            return full.with_condition(Muller(realizable - full.condition.table))
        return full.with_condition(full.condition.dual(full.states))

    def to_nondeterministic(self) -> NondeterministicOmegaAutomaton:
        return NondeterministicOmegaAutomaton(
            states=self.states,
            alphabet=self.alphabet,
            transitions={
                q: {a: {r} for a, r in row.items()} for q, row in self.transitions.items()
            },
            initial={self.initial},
            condition=self.condition,
        )

    def rename_states(self, mapping: Mapping[State, State]) -> DeterministicOmegaAutomaton:
        """The same automaton with each state ``q`` called ``mapping[q]`` (injective)."""
        for q in sorted(self.states, key=sort_key):
            if q not in mapping:
                raise InvalidStateError(f"rename_states: the mapping gives no name for state {q!r}")
        if len(set(mapping[q] for q in self.states)) != len(self.states):
            raise InvalidStateError("state renaming must be injective")
        return DeterministicOmegaAutomaton(
            states=[mapping[q] for q in self.states],
            alphabet=self.alphabet,
            transitions={
                mapping[q]: {a: mapping[r] for a, r in row.items()}
                for q, row in self.transitions.items()
            },
            initial=mapping[self.initial],
            condition=self.condition.rename(mapping),
        )

    # Conversions live in automata.convert; these are the shortcuts.
    def to_muller(self) -> DeterministicOmegaAutomaton:
        return convert.to_muller(self)

    def to_parity(self, max_states: int | None = None) -> DeterministicOmegaAutomaton:
        """See :func:`automata.convert.to_parity` (``max_states``: the limit on a
        latest appearance record, default ``MAX_RECORD_STATES``)."""
        limit = convert.MAX_RECORD_STATES if max_states is None else max_states
        return convert.to_parity(self, limit)

    def to_rabin(self, max_states: int | None = None) -> DeterministicOmegaAutomaton:
        """See :func:`automata.convert.to_rabin` (``max_states``: the limit on a
        latest appearance record, default ``MAX_RECORD_STATES``)."""
        limit = convert.MAX_RECORD_STATES if max_states is None else max_states
        return convert.to_rabin(self, limit)

    def to_streett(self, max_states: int | None = None) -> DeterministicOmegaAutomaton:
        """See :func:`automata.convert.to_streett` (``max_states``: the limit on a
        latest appearance record, default ``MAX_RECORD_STATES``)."""
        limit = convert.MAX_RECORD_STATES if max_states is None else max_states
        return convert.to_streett(self, limit)


class NondeterministicOmegaAutomaton(_OmegaAutomaton):
    """A nondeterministic omega-automaton (Büchi is the usual condition).

    ``transitions[q][a]`` is the set of successors of ``q`` on ``a``; a word is
    accepted iff some run from some initial state satisfies the condition.
    """

    initial: frozenset[State]

    def __init__(
        self,
        *,
        states: Iterable[State],
        alphabet: Iterable[Symbol],
        transitions: Mapping[State, Mapping[Symbol, Iterable[State]]],
        initial: Iterable[State],
        condition: Condition,
    ) -> None:
        self.states = collection(states, "states")
        self.alphabet = collection(alphabet, "alphabet")
        self.initial = state_collection(initial, self.states, "initial")
        self.condition = condition
        for q in self.initial:
            require_state(self.states, q, "initial state")
        table: dict[State, dict[Symbol, frozenset[State]]] = {}
        for q, row in mapping(transitions, "transitions").items():
            require_state(self.states, q, "transition source")
            table[q] = {}
            for a, targets in mapping(row, f"the transitions of {q!r}").items():
                require_symbol(self.alphabet, a, f"transition from {q!r}")
                succ = state_collection(targets, self.states, f"the successors of {q!r} on {a!r}")
                for r in succ:
                    require_state(self.states, r, f"transition {q!r} --{a!r}-->")
                if succ:
                    table[q][a] = succ
        self.transitions: Mapping[State, Mapping[Symbol, frozenset[State]]] = table
        self._validate_condition()
        self._freeze()

    def edges(self) -> Iterator[tuple[State, Symbol, State]]:
        for q, row in self.transitions.items():
            for a, targets in row.items():
                for r in targets:
                    yield q, a, r

    def initial_states(self) -> frozenset[State]:
        return self.initial

    def _drawn_initial(self) -> list[State]:
        return sorted(self.initial, key=sort_key)

    def _targets(self, value: Any) -> list[State]:
        return sorted(value, key=sort_key)

    def _successors(self, state: State, symbol: Symbol) -> Iterable[State]:
        return sorted(self.transitions.get(state, {}).get(symbol, ()), key=sort_key)

    def is_deterministic(self) -> bool:
        return len(self.initial) == 1 and all(
            len(t) <= 1 for row in self.transitions.values() for t in row.values()
        )

    def determinised(self) -> DeterministicOmegaAutomaton:
        """Safra's construction (:mod:`automata.determinise`) for a Büchi or
        generalised Büchi condition, whether or not the automaton is deterministic."""
        return DeterministicOmegaAutomaton.from_table(safra_table(self))

    def to_deterministic(self) -> DeterministicOmegaAutomaton:
        """An equivalent deterministic automaton: the same one where it already is
        deterministic, else (for a Büchi or generalised Büchi condition) a min-even
        parity automaton of Safra trees (:func:`automata.determinise.determinise`)."""
        if not self.is_deterministic():
            return self.determinised()
        return DeterministicOmegaAutomaton(
            states=self.states,
            alphabet=self.alphabet,
            transitions={
                q: {a: next(iter(t)) for a, t in row.items()} for q, row in self.transitions.items()
            },
            initial=next(iter(self.initial)),
            condition=self.condition,
        )

    def accepts(self, word: Lasso) -> bool:
        """Decided on the product of the automaton with the lasso's positions."""
        _require_lasso_type(word)
        require_lasso(self.alphabet, word.prefix, word.cycle)
        n_prefix, n_cycle = len(word.prefix), len(word.cycle)

        def next_position(i: int) -> int:
            return i + 1 if i + 1 < n_prefix + n_cycle else n_prefix

        product: nx.DiGraph[Hashable] = nx.DiGraph()
        sources = [(q, 0) for q in self.initial]
        product.add_nodes_from(sources)
        stack = list(sources)
        while stack:
            q, i = node = stack.pop()
            for r in self.transitions.get(q, {}).get(word[i], ()):
                succ = (r, next_position(i))
                if succ not in product:
                    stack.append(succ)
                product.add_edge(node, succ)
        return find_accepting_cycle(product, sources, _first, self.condition) is not None


def _require_lasso_type(word: object) -> None:
    if not isinstance(word, Lasso):
        raise InvalidWordError(
            f"expected a Lasso (for example parse_lasso('a (b)^w')), got {type(word).__name__}"
        )


def _first(node: Hashable) -> Hashable:
    assert isinstance(node, tuple)
    first: Hashable = node[0]
    return first


def _nonempty_rows(
    table: Mapping[State, Mapping[Symbol, object]],
) -> dict[State, dict[Symbol, object]]:
    return {q: dict(row) for q, row in table.items() if row}
