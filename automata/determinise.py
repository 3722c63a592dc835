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
from dataclasses import dataclass

from automata._base import sort_key
from automata.acceptance import And, Buchi, EmersonLei, Inf, Parity
from automata.errors import ConversionError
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
    fresh = max(old) + 1

    def branch(node: _Node) -> None:
        nonlocal fresh
        for c in node.children:
            branch(c)
        part = node.label & accepting
        if part:
            node.children.append(_Node(fresh, set(part), []))
            fresh += 1

    def advance(node: _Node) -> None:
        node.label = {r for q in node.label for r in successors.get(q, {}).get(symbol, ())}
        for c in node.children:
            advance(c)

    removed: list[int] = []

    def restrict(node: _Node, allowed: set[State]) -> None:
        node.label &= allowed
        for c in node.children:
            restrict(c, node.label)

    def merge(node: _Node) -> None:
        seen: set[State] = set()
        for c in node.children:
            restrict(c, c.label - seen)
            seen |= c.label
            merge(c)

    def prune(node: _Node) -> None:
        kept = []
        for c in node.children:
            if c.label:
                prune(c)
                kept.append(c)
            else:
                removed.extend(_names(c))
        node.children = kept

    def collapse(node: _Node) -> None:
        if node.children and set().union(*(c.label for c in node.children)) == node.label:
            for c in node.children:
                removed.extend(_names(c))
            node.children = []
            node.flash = True
            return
        for c in node.children:
            collapse(c)

    branch(root)
    advance(root)
    merge(root)
    if not root.label:
        return None, 1  # the rejecting sink; an odd priority that outranks all others
    prune(root)
    collapse(root)

    def flashed(node: _Node) -> list[int]:
        return ([node.name] if node.flash else []) + [m for c in node.children for m in flashed(c)]

    f = min(flashed(root), default=None)
    e = min((m for m in removed if m in old), default=None)
    if f is not None and (e is None or f < e):
        priority = 2 * f
    elif e is not None:
        priority = 2 * e - 1
    else:
        priority = neutral
    rename = {m: i + 1 for i, m in enumerate(sorted(_names(root)))}
    return _freeze(root, rename), priority


def degeneralise(automaton: NondeterministicOmegaAutomaton) -> NondeterministicOmegaAutomaton:
    """A generalised Büchi automaton (an Emerson-Lei condition ``Inf(S1) & ... & Inf(Sk)``)
    as a Büchi automaton with states ``(q, i)``: ``i`` counts the sets met in turn."""
    condition = automaton.condition
    if isinstance(condition, Buchi):
        return automaton
    sets = _generalised_sets(condition)
    if sets is None:
        raise ConversionError(
            "determinisation takes a Büchi or generalised Büchi condition "
            f"(Inf(S1) & ... & Inf(Sk)), not {type(condition).__name__}"
        )
    k = len(sets)
    if k == 0:  # Inf over nothing is 'true': every infinite run accepts
        sets = [automaton.states]
        k = 1

    def counter(q: State, i: int) -> int:
        return (i + 1) % k if q in sets[i] else i

    states = [(q, i) for q in automaton.states for i in range(k)]
    transitions: dict[State, dict[Symbol, set[State]]] = {
        (q, i): {a: {(r, counter(q, i)) for r in targets} for a, targets in row.items()}
        for q, row in automaton.transitions.items()
        for i in range(k)
    }
    return NondeterministicOmegaAutomaton(
        states=states,
        alphabet=automaton.alphabet,
        transitions=transitions,
        initial=[(q, 0) for q in automaton.initial],
        condition=Buchi((q, k - 1) for q in sets[k - 1]),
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
    (``None``: no run is left) and the priority of the step that entered it."""
    buchi = degeneralise(automaton)
    assert isinstance(buchi.condition, Buchi)
    accepting = buchi.condition.accepting
    n = max(len(buchi.states), 1)
    neutral = 2 * n + 1
    symbols = sorted(buchi.alphabet, key=sort_key)
    start_tree = SafraNode(1, frozenset(buchi.initial)) if buchi.initial else None
    start = (start_tree, neutral)
    transitions: dict[State, dict[Symbol, State]] = {}
    cache: dict[tuple[SafraNode | None, Symbol], tuple[SafraNode | None, int]] = {}
    priority: dict[State, int] = {start: neutral}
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
            key = (state[0], a)
            if key not in cache:
                cache[key] = _step(state[0], a, buchi.transitions, accepting, n)
            target = row[a] = cache[key]
            priority[target] = target[1]
            if target not in transitions:
                todo.append(target)
    return DeterministicOmegaAutomaton(
        states=transitions,
        alphabet=buchi.alphabet,
        transitions=transitions,
        initial=start,
        condition=Parity(priority, order="min", kind="even"),
    )


__all__ = ["MAX_DETERMINISED_STATES", "SafraNode", "degeneralise", "determinise"]
