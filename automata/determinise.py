"""Büchi to deterministic parity: Safra trees with Piterman's compact names.

A state of the result is a Safra tree: nodes named 1..k, each with a set of states of the
Büchi automaton (its label), the root's label the ordinary subset construction, every
child's label a subset of its parent's, siblings disjoint. Names are ordered by age (a
node's name is larger than its parent's and its older siblings'). On a symbol:

1. every node whose label meets F gets a new youngest child labelled by that part;
2. every label goes through the transition relation;
3. a state already in an older sibling's label leaves a younger node (and its subtree);
4. empty nodes go;
5. a node whose label is the union of its children's loses its children and flashes;
6. names are compacted to 1..k' keeping their order.

With f the smallest name that flashed and e the smallest name of an old node that went
(in 3-5), the step has priority ``2f`` if ``f < e`` and ``2e - 1`` otherwise (``2n + 1``
when neither happens): min-even parity, a word is accepted iff the smallest priority
seen infinitely often is even (Piterman, LMCS 2007). Priorities sit on steps; a state of
the result is a tree with the priority of the step that entered it.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import networkx as nx

from automata._order import sort_key
from automata.acceptance import And, Buchi, EmersonLei, Inf
from automata.errors import ConversionError

if TYPE_CHECKING:  # the automata come in; results are made by their classes
    from automata.omega import DeterministicOmegaAutomaton, NondeterministicOmegaAutomaton

State = Hashable
Symbol = Hashable

#: Largest result built; determinisation is exponential in the worst case.
MAX_DETERMINISED_STATES = 100_000


@dataclass(frozen=True)
class SafraNode:
    """A node of a Safra tree; a tree is its root."""

    name: int
    label: frozenset[State]
    children: tuple[SafraNode, ...] = ()
    # trees are dictionary keys over and over: hash each once
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.name, self.label, self.children)))

    def __hash__(self) -> int:
        return self._hash

    def __str__(self) -> str:
        members = ",".join(str(q) for q in sorted(self.label, key=sort_key))
        inner = "".join(" " + str(c) for c in self.children)
        return f"[{self.name}:{{{members}}}{inner}]"


class _Node:
    __slots__ = ("children", "flash", "label", "name")

    def __init__(self, name: int, label: set[State], children: list[_Node]) -> None:
        self.name, self.label, self.children, self.flash = name, label, children, False


def _thaw(node: SafraNode) -> _Node:
    return _Node(node.name, set(node.label), [_thaw(c) for c in node.children])


def _freeze(node: _Node, rename: Mapping[int, int]) -> SafraNode:
    return SafraNode(
        rename[node.name], frozenset(node.label), tuple(_freeze(c, rename) for c in node.children)
    )


def _names(node: _Node) -> list[int]:
    return [node.name] + [n for c in node.children for n in _names(c)]


def _step(
    tree: SafraNode | None,
    symbol: Symbol,
    successors: Mapping[State, Mapping[Symbol, frozenset[State]]],
    accepting: frozenset[State],
    n: int,
) -> tuple[SafraNode | None, int]:
    neutral = 2 * n + 1
    if tree is None:
        return None, neutral
    root = _thaw(tree)
    old = set(_names(root))
    removed: list[int] = []
    _branch(root, accepting, max(old) + 1)
    _advance(root, successors, symbol)
    _merge(root)
    if not root.label:
        return None, 1  # the rejecting sink; an odd priority that outranks all others
    _prune(root, removed)
    _collapse(root, removed)
    f = min(_flashed(root), default=None)
    e = min((m for m in removed if m in old), default=None)
    if f is not None and (e is None or f < e):
        priority = 2 * f
    elif e is not None:
        priority = 2 * e - 1
    else:
        priority = neutral
    rename = {m: i + 1 for i, m in enumerate(sorted(_names(root)))}
    return _freeze(root, rename), priority


# Safra's steps on a thawed tree, in the order _step takes them.


def _branch(node: _Node, accepting: frozenset[State], fresh: int) -> int:
    """A new youngest child with the accepting part of each label; the next free name."""
    for c in node.children:
        fresh = _branch(c, accepting, fresh)
    part = node.label & accepting
    if part:
        node.children.append(_Node(fresh, set(part), []))
        fresh += 1
    return fresh


def _advance(
    node: _Node, successors: Mapping[State, Mapping[Symbol, frozenset[State]]], symbol: Symbol
) -> None:
    node.label = {r for q in node.label for r in successors.get(q, {}).get(symbol, ())}
    for c in node.children:
        _advance(c, successors, symbol)


def _restrict(node: _Node, allowed: set[State]) -> None:
    node.label &= allowed
    for c in node.children:
        _restrict(c, node.label)


def _merge(node: _Node) -> None:
    """A state stays only in the oldest sibling that holds it."""
    seen: set[State] = set()
    for c in node.children:
        _restrict(c, c.label - seen)
        seen |= c.label
        _merge(c)


def _prune(node: _Node, removed: list[int]) -> None:
    kept = []
    for c in node.children:
        if c.label:
            _prune(c, removed)
            kept.append(c)
        else:
            removed.extend(_names(c))
    node.children = kept


def _collapse(node: _Node, removed: list[int]) -> None:
    """Where the children's labels cover the parent's, they go and the parent flashes."""
    if node.children and set().union(*(c.label for c in node.children)) == node.label:
        for c in node.children:
            removed.extend(_names(c))
        node.children = []
        node.flash = True
        return
    for c in node.children:
        _collapse(c, removed)


def _flashed(node: _Node) -> list[int]:
    return ([node.name] if node.flash else []) + [m for c in node.children for m in _flashed(c)]


def degeneralise(automaton: NondeterministicOmegaAutomaton) -> NondeterministicOmegaAutomaton:
    """A generalised Büchi automaton (an Emerson-Lei condition ``Inf(S1) & ... & Inf(Sk)``)
    as a Büchi automaton with states ``(q, i)``: ``i`` counts the sets met in turn.

    An accepting run stays in one strongly connected part from some step on, so the
    count runs per part, over the sets that do not hold all of it (a set that holds a
    part is met on every cycle in it), and starts afresh on entering a part; a part that
    misses a set, and a state on no cycle, need no count (``i`` is 0). A set that holds
    another is met whenever the other is, and goes first. Only reachable states are
    built."""
    condition = automaton.condition
    if isinstance(condition, Buchi):
        return automaton
    found = _generalised_sets(condition)
    if found is None:
        raise ConversionError(
            "determinisation takes a Büchi or generalised Büchi condition "
            f"(Inf(S1) & ... & Inf(Sk)), not {type(condition).__name__}"
        )
    # Inf over nothing is 'true': every infinite run accepts
    unique = sorted(set(found) or {automaton.states}, key=lambda x: sorted(map(repr, x)))
    sets = [x for x in unique if not any(y < x for y in unique)]
    graph: nx.DiGraph[State] = nx.DiGraph()
    graph.add_nodes_from(automaton.states)
    graph.add_edges_from(
        (q, r) for q, row in automaton.transitions.items() for rs in row.values() for r in rs
    )
    part: dict[State, int] = {}
    needed: list[list[frozenset[State]] | None] = []  # per part; None: it never accepts
    for n, members in enumerate(nx.strongly_connected_components(graph)):
        q = next(iter(members))
        cyclic = len(members) > 1 or graph.has_edge(q, q)
        for q in members:
            part[q] = n
        if not cyclic or any(members.isdisjoint(x) for x in sets):
            needed.append(None)
        else:
            needed.append([x for x in sets if not members <= x])

    def counter(q: State, i: int, r: State) -> int:
        own = needed[part[q]]
        if part[r] != part[q] or not own:
            return 0
        return (i + 1) % len(own) if q in own[i] else i

    def accepting(q: State, i: int) -> bool:
        own = needed[part[q]]
        return own is not None and (not own or (i == len(own) - 1 and q in own[i]))

    start: list[tuple[State, int]] = [(q, 0) for q in automaton.initial]
    states: dict[tuple[State, int], None] = dict.fromkeys(start)
    transitions: dict[State, dict[Symbol, set[State]]] = {}
    todo: list[tuple[State, int]] = list(start)
    while todo:
        q, i = todo.pop()
        row = transitions[q, i] = {}
        for a, targets in automaton.transitions.get(q, {}).items():
            pairs = {(r, counter(q, i, r)) for r in targets}
            row[a] = set(pairs)
            for target in pairs - states.keys():
                states[target] = None
                todo.append(target)
    return type(automaton)(
        states=states,
        alphabet=automaton.alphabet,
        transitions=transitions,
        initial=start,
        condition=Buchi(q for q in states if accepting(*q)),
    )


def _generalised_sets(condition: object) -> list[frozenset[State]] | None:
    if not isinstance(condition, EmersonLei):
        return None
    formula = condition.expression
    atoms = formula.args if isinstance(formula, And) else (formula,)
    if not all(isinstance(a, Inf) for a in atoms):
        return None
    return [a.states for a in atoms if isinstance(a, Inf)]


def determinise(automaton: NondeterministicOmegaAutomaton) -> DeterministicOmegaAutomaton:
    """An equivalent deterministic parity automaton (min even) of a (generalised) Büchi
    automaton. Its states are pairs ``(tree, priority)``: a :class:`SafraNode` tree
    (``None``: no run is left) and the priority of the step that entered it (the
    automaton's :meth:`~automata.omega.NondeterministicOmegaAutomaton.determinised`)."""
    return automaton.determinised()


Table = tuple[list[State], frozenset[Symbol], dict[State, dict[Symbol, State]], dict[State, int]]


def safra_table(automaton: NondeterministicOmegaAutomaton) -> Table:
    """The Safra construction's states (the initial one first), alphabet, transitions
    and priorities."""
    buchi = degeneralise(automaton)
    assert isinstance(buchi.condition, Buchi)
    accepting = buchi.condition.accepting
    n = max(len(buchi.states), 1)
    neutral = 2 * n + 1
    symbols = sorted(buchi.alphabet, key=sort_key)
    # letters that move every Büchi state alike move every tree alike: step one of each
    order = sorted(buchi.states, key=sort_key)
    delegate: dict[tuple[frozenset[State], ...], Symbol] = {}
    same = {
        a: delegate.setdefault(
            tuple(frozenset(buchi.transitions.get(q, {}).get(a, ())) for q in order), a
        )
        for a in symbols
    }
    start_tree = SafraNode(1, frozenset(buchi.initial)) if buchi.initial else None
    start = (start_tree, neutral)
    transitions: dict[State, dict[Symbol, State]] = {}
    cache: dict[tuple[SafraNode | None, Symbol], tuple[SafraNode | None, int]] = {}
    priority: dict[State, int] = {start: neutral}
    found: list[State] = [start]
    todo = [start]
    while todo:
        state = todo.pop()
        if state in transitions:
            continue
        if len(transitions) >= MAX_DETERMINISED_STATES:
            raise ConversionError(
                f"determinisation passed {MAX_DETERMINISED_STATES} states "
                f"(from {len(automaton.states)})"
            )
        row = transitions[state] = {}
        for a in symbols:
            key = (state[0], same[a])
            if key not in cache:
                cache[key] = _step(state[0], same[a], buchi.transitions, accepting, n)
            target = row[a] = cache[key]
            if target not in priority:
                priority[target] = target[1]
                found.append(target)
            if target not in transitions:
                todo.append(target)
    return found, buchi.alphabet, transitions, priority


def weak_table(
    automaton: NondeterministicOmegaAutomaton,
) -> (
    tuple[list[State], frozenset[Symbol], dict[State, dict[Symbol, State]], dict[State, int]] | None
):
    """For a weak (generalised) Büchi automaton, one whose every cycle of a strongly
    connected part accepts or every cycle rejects, :func:`safra_table`'s result from the
    breakpoint construction (Miyano and Hayashi) instead: a run of a weak automaton
    accepts iff it stays in an accepting part from some step on, so a state is the set
    of states reached with the subset of those that have stayed in accepting parts since
    the last breakpoint (the subset emptied); priority 1 at a breakpoint, 2 elsewhere
    (rejected iff breakpoints recur). ``None`` when the automaton is not weak."""
    condition = automaton.condition
    sets = [condition.accepting] if isinstance(condition, Buchi) else _generalised_sets(condition)
    if sets is None:
        return None
    graph: nx.DiGraph[State] = nx.DiGraph()
    graph.add_nodes_from(automaton.states)
    graph.add_edges_from(
        (q, r) for q, row in automaton.transitions.items() for rs in row.values() for r in rs
    )
    good: set[State] = set()
    for part in nx.strongly_connected_components(graph):
        q = next(iter(part))
        if len(part) == 1 and not graph.has_edge(q, q):
            continue  # on no cycle: seen once, never decides
        if all(part <= s for s in sets):
            good |= part
        elif all(not part.isdisjoint(s) for s in sets):
            return None  # some cycles of the part accept and some do not
    symbols = sorted(automaton.alphabet, key=sort_key)
    table = automaton.transitions

    def image(states: frozenset[State], a: Symbol) -> frozenset[State]:
        return frozenset(r for q in states for r in table.get(q, {}).get(a, ()))

    Macro = tuple[frozenset[State], frozenset[State]]
    start: Macro = (frozenset(automaton.initial), frozenset())
    transitions: dict[State, dict[Symbol, State]] = {}
    found: dict[Macro, None] = {start: None}  # in the order found: the initial first
    todo = [start]
    while todo:
        state = todo.pop()
        if len(transitions) >= MAX_DETERMINISED_STATES:
            raise ConversionError(
                f"determinisation passed {MAX_DETERMINISED_STATES} states "
                f"(from {len(automaton.states)})"
            )
        reached, kept = state
        row = transitions[state] = {}
        for a in symbols:
            after = image(reached, a)
            target = (after, (image(kept, a) if kept else after) & good)
            row[a] = target
            if target not in found:
                found[target] = None
                todo.append(target)
    states: list[State] = list(found)
    return states, automaton.alphabet, transitions, {q: 2 if q[1] else 1 for q in found}


__all__ = [
    "MAX_DETERMINISED_STATES",
    "SafraNode",
    "degeneralise",
    "determinise",
    "safra_table",
    "weak_table",
]
