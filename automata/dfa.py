"""Deterministic finite automata over finite words."""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable, Mapping
from typing import TYPE_CHECKING

from automata._base import (
    Model,
    collection,
    fresh_state,
    mapping,
    require_state,
    require_symbol,
    require_word,
    state_collection,
)
from automata._order import sort_key
from automata.errors import InvalidStateError, InvalidSymbolError

if TYPE_CHECKING:
    pass

State = Hashable
Symbol = Hashable
Word = tuple[Symbol, ...]


class DFA(Model):
    """A DFA; ``transitions[q][a]`` is the successor, and a missing one rejects."""

    def __init__(
        self,
        *,
        states: Iterable[State],
        alphabet: Iterable[Symbol],
        transitions: Mapping[State, Mapping[Symbol, State]],
        initial: State,
        final: Iterable[State],
    ) -> None:
        self.states: frozenset[State] = collection(states, "states")
        self.alphabet: frozenset[Symbol] = collection(alphabet, "alphabet")
        self.initial = initial
        self.final: frozenset[State] = state_collection(final, self.states, "final")
        require_state(self.states, initial, "initial state")
        for q in self.final:
            require_state(self.states, q, "final state")
        table: dict[State, dict[Symbol, State]] = {}
        for q, row in mapping(transitions, "transitions").items():
            require_state(self.states, q, "transition source")
            for a, r in mapping(row, f"the transitions of {q!r}").items():
                require_symbol(self.alphabet, a, f"transition from {q!r}")
                require_state(self.states, r, f"transition {q!r} --{a!r}-->")
            if row:
                table[q] = dict(row)
        self.transitions: Mapping[State, Mapping[Symbol, State]] = table
        self._freeze()

    def _identity(self) -> tuple[object, ...]:
        return (self.states, self.alphabet, self.initial, self.final, self.transitions)

    def _hash_key(self) -> tuple[object, ...]:
        return (self.states, self.alphabet, self.initial, self.final)

    def _summary(self) -> str:
        return f"{len(self.states)} states, {len(self.alphabet)} symbols"

    def _inputs(self) -> frozenset[Symbol]:
        return self.alphabet

    def _drawn_accepting(self) -> frozenset[State]:
        return self.final

    # ------------------------------------------------------------------ running
    def step(self, state: State, symbol: Symbol) -> State | None:
        return self.transitions.get(state, {}).get(symbol)

    def run(self, word: Iterable[Symbol]) -> list[State] | None:
        """The states visited (``len(word) + 1`` of them), or ``None`` if the run dies."""
        symbols = tuple(word)
        require_word(self.alphabet, symbols)
        q: State | None = self.initial
        visited = [q]
        for a in symbols:
            q = self.step(q, a)
            if q is None:
                return None
            visited.append(q)
        return visited

    def accepts(self, word: Iterable[Symbol]) -> bool:
        run = self.run(word)
        return run is not None and run[-1] in self.final

    # ------------------------------------------------------------------ structure
    def complete(self, sink: State | None = None) -> DFA:
        """The same language with every transition defined (a rejecting sink is added)."""
        if self.is_complete():
            return self
        sink = fresh_state(self.states) if sink is None else sink
        if sink in self.states:
            raise InvalidStateError(f"sink state {sink!r} already exists")
        table = {q: dict(self.transitions.get(q, {})) for q in self.states | {sink}}
        for row in table.values():
            for a in self.alphabet:
                row.setdefault(a, sink)
        return DFA(
            states=self.states | {sink},
            alphabet=self.alphabet,
            transitions=table,
            initial=self.initial,
            final=self.final,
        )

    def reachable_states(self) -> frozenset[State]:
        seen = {self.initial}
        queue = deque([self.initial])
        while queue:
            for r in self.transitions.get(queue.popleft(), {}).values():
                if r not in seen:
                    seen.add(r)
                    queue.append(r)
        return frozenset(seen)

    def minimize(self) -> DFA:
        """The minimal complete DFA of the language (Hopcroft's algorithm).

        States of the result are frozensets of the original states (the blocks).
        """
        full = self.complete()
        live = full.reachable_states()
        inverse: dict[tuple[State, Symbol], set[State]] = {}
        for q in live:
            for a, r in full.transitions[q].items():
                inverse.setdefault((r, a), set()).add(q)
        final = frozenset(live & full.final)
        rest = frozenset(live - full.final)
        partition: set[frozenset[State]] = {b for b in (final, rest) if b}
        work: set[frozenset[State]] = {min((final, rest), key=len)} if final and rest else set()
        symbols = sorted(full.alphabet, key=sort_key)
        while work:
            splitter = work.pop()
            for a in symbols:
                predecessors = set().union(*(inverse.get((r, a), set()) for r in splitter))
                if not predecessors:
                    continue
                for block in list(partition):
                    inside = block & predecessors
                    outside = block - predecessors
                    if not inside or not outside:
                        continue
                    partition.remove(block)
                    partition |= {inside, outside}
                    if block in work:
                        work.remove(block)
                        work |= {inside, outside}
                    else:
                        work.add(min(inside, outside, key=len))
        block_of = {q: b for b in partition for q in b}
        return DFA(
            states=partition,
            alphabet=full.alphabet,
            transitions={
                b: {a: block_of[full.transitions[next(iter(b))][a]] for a in full.alphabet}
                for b in partition
            },
            initial=block_of[full.initial],
            final=[b for b in partition if b <= full.final],
        )

    def complement(self) -> DFA:
        full = self.complete()
        return DFA(
            states=full.states,
            alphabet=full.alphabet,
            transitions=full.transitions,
            initial=full.initial,
            final=full.states - full.final,
        )

    def _product(self, other: DFA, accept_both: bool) -> DFA:
        if self.alphabet != other.alphabet:
            extra = next(iter(self.alphabet ^ other.alphabet))
            raise InvalidSymbolError(
                f"product of DFAs over different alphabets (symbol {extra!r} is in only one)"
            )
        left, right = self.complete(), other.complete()
        start = (left.initial, right.initial)
        table: dict[State, dict[Symbol, State]] = {}
        queue = deque([start])
        seen = {start}
        while queue:
            p, q = node = queue.popleft()
            row: dict[Symbol, State] = {}
            for a in left.alphabet:
                succ = (left.transitions[p][a], right.transitions[q][a])
                row[a] = succ
                if succ not in seen:
                    seen.add(succ)
                    queue.append(succ)
            table[node] = row

        def accepting(node: tuple[State, State]) -> bool:
            a, b = node[0] in left.final, node[1] in right.final
            return (a and b) if accept_both else (a or b)

        return DFA(
            states=seen,
            alphabet=left.alphabet,
            transitions=table,
            initial=start,
            final=[n for n in seen if accepting(n)],
        )

    def intersection(self, other: DFA) -> DFA:
        return self._product(other, accept_both=True)

    def union(self, other: DFA) -> DFA:
        return self._product(other, accept_both=False)

    __and__ = intersection
    __or__ = union

    def difference(self, other: DFA) -> DFA:
        return self.intersection(other.complement())

    # ------------------------------------------------------------------ decisions
    def find_accepted(self) -> Word | None:
        """A shortest accepted word, or ``None`` when the language is empty."""
        parent: dict[State, tuple[State, Symbol] | None] = {self.initial: None}
        queue = deque([self.initial])
        symbols = sorted(self.alphabet, key=sort_key)
        while queue:
            q = queue.popleft()
            if q in self.final:
                word: list[Symbol] = []
                link = parent[q]
                while link is not None:
                    word.append(link[1])
                    link = parent[link[0]]
                return tuple(reversed(word))
            row = self.transitions.get(q, {})
            for a in symbols:
                r = row.get(a)
                if r is not None and r not in parent:
                    parent[r] = (q, a)
                    queue.append(r)
        return None

    def is_empty(self) -> bool:
        return self.find_accepted() is None

    def counterexample(self, other: DFA) -> Word | None:
        """A shortest word on which the two DFAs disagree, or ``None`` if equivalent."""
        return self.difference(other).union(other.difference(self)).find_accepted()

    def is_equivalent(self, other: DFA) -> bool:
        return self.counterexample(other) is None
