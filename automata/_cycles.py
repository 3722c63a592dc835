"""Accepting-cycle search on labelled graphs: the engine of emptiness and acceptance.

A node's label is an automaton state; a cycle's inf-set is the set of labels on it.
The search finds a cycle reachable from the sources whose inf-set satisfies a
condition, SCC by SCC, and returns it with a path to it, or ``None``.

Everything runs on integer-indexed successor lists (:class:`IntGraph`): reachability,
Tarjan's SCC algorithm (iterative) and the searches inside a component take time
linear in nodes plus edges, once per Fin set the condition removes (a Rabin pair, a
parity priority, a disjunct of an Emerson-Lei condition) and once per refinement of a
Streett component.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass
from typing import Literal, Union

import networkx as nx

from automata._base import sort_key
from automata.acceptance import (
    And,
    Buchi,
    CoBuchi,
    Condition,
    EmersonLei,
    Fin,
    Formula,
    Inf,
    Muller,
    Or,
    Rabin,
    StateSet,
    Streett,
)

Node = Hashable
Label = Callable[[Node], Hashable]
Witness = tuple[list[Node], list[Node]]  # (path to the cycle's first node, cycle)


class IntGraph:
    """Nodes ``0..n-1`` with successor lists and a label per node."""

    def __init__(self, nodes: Sequence[Node], succ: list[list[int]], labels: list[Hashable]):
        self.nodes, self.succ, self.labels = nodes, succ, labels

    @classmethod
    def from_networkx(
        cls, graph: nx.DiGraph[Node], label: Label
    ) -> tuple[IntGraph, dict[Node, int]]:
        """The graph, and each node's number."""
        nodes = list(graph)
        index = {n: i for i, n in enumerate(nodes)}
        adjacency = graph.adj
        succ = [[index[m] for m in adjacency[n]] for n in nodes]
        return cls(nodes, succ, [label(n) for n in nodes]), index

    def reach(self, sources: Iterable[int]) -> bytearray:
        seen = bytearray(len(self.succ))
        stack = []
        for s in sources:
            if not seen[s]:
                seen[s] = 1
                stack.append(s)
        while stack:
            for w in self.succ[stack.pop()]:
                if not seen[w]:
                    seen[w] = 1
                    stack.append(w)
        return seen

    def sccs(self, allowed: bytearray) -> list[list[int]]:
        """The non-trivial SCCs (a cycle inside) of the nodes ``allowed`` marks, each
        sorted, in the order Tarjan's algorithm finds them (iterative, linear)."""
        n = len(self.succ)
        succ = self.succ
        order = [-1] * n
        low = [0] * n
        on_stack = bytearray(n)
        stack: list[int] = []
        found: list[list[int]] = []
        counter = 0
        for root in range(n):
            if not allowed[root] or order[root] != -1:
                continue
            order[root] = low[root] = counter
            counter += 1
            stack.append(root)
            on_stack[root] = 1
            frames = [root]  # the DFS path, with the next edge of each in positions
            positions = [0]
            while frames:
                v = frames[-1]
                edges = succ[v]
                i = positions[-1]
                while i < len(edges):
                    w = edges[i]
                    i += 1
                    if not allowed[w]:
                        continue
                    if order[w] == -1:
                        break
                    if on_stack[w] and order[w] < low[v]:
                        low[v] = order[w]
                else:
                    frames.pop()
                    positions.pop()
                    if frames:
                        u = frames[-1]
                        if low[v] < low[u]:
                            low[u] = low[v]
                    if low[v] == order[v]:
                        component = []
                        while True:
                            w = stack.pop()
                            on_stack[w] = 0
                            component.append(w)
                            if w == v:
                                break
                        if len(component) > 1 or v in succ[v]:
                            component.sort()
                            found.append(component)
                    continue
                positions[-1] = i
                order[w] = low[w] = counter
                counter += 1
                stack.append(w)
                on_stack[w] = 1
                frames.append(w)
                positions.append(0)
        return found

    def path_inside(self, members: bytearray, source: int, goal: int) -> list[int]:
        """A shortest path of at least one edge from ``source`` to ``goal`` through
        ``members`` (strongly connected)."""
        parent: dict[int, int] = {}
        queue: deque[int] = deque([source])
        while queue:
            node = queue.popleft()
            for w in self.succ[node]:
                if not members[w]:
                    continue
                if w == goal:
                    path = [goal, node]
                    while path[-1] != source:
                        path.append(parent[path[-1]])
                    return path[::-1]
                if w not in parent:
                    parent[w] = node
                    queue.append(w)
        raise AssertionError("no path inside a strongly connected component")

    def cycle_through(self, component: list[int], targets: Sequence[int]) -> list[int]:
        """A cycle inside ``component`` (strongly connected) that visits every target."""
        members = bytearray(len(self.succ))
        for v in component:
            members[v] = 1
        goals = list(dict.fromkeys(targets))
        cycle = [goals[0]]
        for goal in goals[1:]:
            cycle.extend(self.path_inside(members, cycle[-1], goal)[1:])
        cycle.extend(self.path_inside(members, cycle[-1], goals[0])[1:])
        cycle.pop()  # the closing node repeats the first
        return cycle

    def path_to(self, sources: Sequence[int], goal: int) -> list[int]:
        """A shortest path from some source to ``goal``, without ``goal`` itself."""
        parent: dict[int, int] = {}
        seen = set(sources)
        queue: deque[int] = deque(sources)
        while queue:
            node = queue.popleft()
            if node == goal:
                path = []
                while node in parent:
                    node = parent[node]
                    path.append(node)
                return path[::-1]
            for w in self.succ[node]:
                if w not in seen:
                    seen.add(w)
                    parent[w] = node
                    queue.append(w)
        raise AssertionError("the cycle is reachable by construction")


def find_accepting_cycle(
    graph: nx.DiGraph[Node], sources: Iterable[Node], label: Label, condition: Condition
) -> Witness | None:
    """A reachable cycle whose labels satisfy ``condition``, with a path to it."""
    g, index = IntGraph.from_networkx(graph, label)
    found = accepting_cycle(g, [index[s] for s in sources if s in index], condition)
    if found is None:
        return None
    path, cycle = found
    return [g.nodes[i] for i in path], [g.nodes[i] for i in cycle]


def accepting_cycle(
    g: IntGraph, sources: Sequence[int], condition: Condition
) -> tuple[list[int], list[int]] | None:
    """The search on an :class:`IntGraph`: (path to the cycle, cycle) as node numbers."""
    live = g.reach(sources)
    if not any(live):
        return None
    found: list[int] | None
    if isinstance(condition, Streett):
        found = _streett_cycle(g, live, condition)
    elif isinstance(condition, EmersonLei) and condition.muller_complement is not None:
        found = _co_muller_cycle(g, live, condition.muller_complement)
    elif isinstance(condition, EmersonLei):
        found = _emerson_lei_cycle(g, live, _term(condition.expression))
    elif isinstance(condition, Muller):
        found = _muller_cycle(g, live, condition)
    else:
        found = _fin_inf_cycle(g, live, _disjuncts(condition, g, live))
    if found is None:
        return None
    return g.path_to(list(dict.fromkeys(sources)), found[0]), found


def _disjuncts(
    condition: Condition, g: IntGraph, live: bytearray
) -> Iterable[tuple[StateSet, tuple[StateSet, ...]]]:
    """(avoid these labels, visit each of these sets) alternatives, produced lazily."""
    if isinstance(condition, Buchi):
        return [(frozenset(), (condition.accepting,))]
    if isinstance(condition, CoBuchi):
        return [(condition.rejecting, ())]
    if isinstance(condition, Rabin):
        return [(fin, (inf,)) for fin, inf in condition.pairs]
    # parity (and any other condition): its formula's DNF, one disjunct per good priority
    universe = frozenset(g.labels[i] for i in range(len(live)) if live[i])
    return condition.formula(universe).dnf()


def _fin_inf_cycle(
    g: IntGraph,
    live: bytearray,
    disjuncts: Iterable[tuple[StateSet, tuple[StateSet, ...]]],
) -> list[int] | None:
    labels = g.labels
    for fin, infs in disjuncts:
        allowed = bytearray(live)
        if fin:
            for i, q in enumerate(labels):
                if allowed[i] and q in fin:
                    allowed[i] = 0
        for component in g.sccs(allowed):
            targets: list[int] = []
            for wanted in infs:
                hit = next((v for v in component if labels[v] in wanted), None)
                if hit is None:
                    break
                targets.append(hit)
            else:
                return g.cycle_through(component, targets or [component[0]])
    return None


def _muller_cycle(g: IntGraph, live: bytearray, condition: Muller) -> list[int] | None:
    labels = g.labels
    by_label: dict[Hashable, list[int]] = {}
    for i, q in enumerate(labels):
        if live[i]:
            by_label.setdefault(q, []).append(i)
    for wanted in sorted(condition.table, key=sort_key):
        if not wanted <= by_label.keys():
            continue
        allowed = bytearray(len(labels))
        for q in wanted:
            for v in by_label[q]:
                allowed[v] = 1
        for component in g.sccs(allowed):
            if {labels[v] for v in component} == wanted:
                first: dict[Hashable, int] = {}
                for v in component:
                    first.setdefault(labels[v], v)
                return g.cycle_through(component, list(first.values()))
    return None


def _co_muller_cycle(g: IntGraph, live: bytearray, table: frozenset[StateSet]) -> list[int] | None:
    """A cycle whose labels are none of ``table``'s sets. An SCC whose label set is not
    in the table holds such a cycle. A cycle with fewer labels inside an SCC misses some
    label, so it lies in an SCC of the SCC without that label's nodes: those are searched
    in turn, each SCC once, and only SCCs in the table are split, so the work is at most
    the table's size times an SCC's labels times one decomposition."""
    labels = g.labels
    work = g.sccs(live)
    split: set[tuple[int, ...]] = set()
    while work:
        component = work.pop()
        present = frozenset(labels[v] for v in component)
        if present not in table:
            return _cycle_outside(g, component, table)
        key = tuple(component)
        if key in split:
            continue
        split.add(key)
        for q in sorted(present, key=sort_key):
            for piece in g.sccs(_members(g, component, frozenset({q}))):
                if frozenset(labels[u] for u in piece) not in table:
                    return _cycle_outside(g, piece, table)
                work.append(piece)
    return None


def _cycle_outside(g: IntGraph, component: list[int], table: frozenset[StateSet]) -> list[int]:
    """A cycle in ``component`` (whose labels are not a table set) whose labels are not
    a table set: a short cycle, grown by a detour to a missing label while its labels
    are in the table (its label sets grow, so at most one detour per table set)."""
    labels = g.labels
    members = bytearray(len(labels))
    for v in component:
        members[v] = 1
    cycle = g.path_inside(members, component[0], component[0])[:-1]
    seen = {labels[v] for v in cycle}
    while frozenset(seen) in table:
        missing = next(v for v in component if labels[v] not in seen)
        there = g.path_inside(members, cycle[0], missing)
        back = g.path_inside(members, missing, cycle[0])
        cycle = cycle + there + back[1:-1]
        seen |= {labels[v] for v in there} | {labels[v] for v in back}
    return cycle


def _streett_cycle(g: IntGraph, live: bytearray, condition: Streett) -> list[int] | None:
    # Classic recursion: an SCC that serves every request it contains is accepting;
    # otherwise the requests it cannot serve are removed and its pieces examined.
    labels = g.labels
    work: list[list[int]] = g.sccs(live)
    while work:
        component = work.pop()
        present = {labels[v] for v in component}
        unserved = [
            request
            for request, response in condition.pairs
            if not request.isdisjoint(present) and response.isdisjoint(present)
        ]
        if not unserved:
            targets: list[int] = []
            for request, response in condition.pairs:
                if not request.isdisjoint(present):
                    targets.append(next(v for v in component if labels[v] in response))
            return g.cycle_through(component, targets or [component[0]])
        work.extend(g.sccs(_members(g, component, frozenset().union(*unserved))))
    return None


# ------------------------------------------------------------------ Emerson-Lei


@dataclass(frozen=True)
class _Atom:
    kind: Literal["inf", "fin"]
    states: StateSet


@dataclass(frozen=True)
class _Op:
    kind: Literal["and", "or"]
    args: tuple[Term, ...]


Term = Union[bool, _Atom, _Op]  # noqa: UP007  (a runtime alias, used before _Op's body)


def _term(formula: Formula) -> Term:
    if isinstance(formula, Inf):
        return _Atom("inf", formula.states)
    if isinstance(formula, Fin):
        return _Atom("fin", formula.states)
    if isinstance(formula, And):
        return _join("and", [_term(a) for a in formula.args])
    if isinstance(formula, Or):
        return _join("or", [_term(a) for a in formula.args])
    raise TypeError(f"not an Emerson-Lei formula: {formula!r}")


def _join(kind: Literal["and", "or"], parts: Iterable[Term]) -> Term:
    unit = kind == "and"
    kept: list[Term] = []
    for p in parts:
        if p is (not unit):
            return not unit
        if p is unit:
            continue
        kept.extend(p.args if isinstance(p, _Op) and p.kind == kind else [p])
    if not kept:
        return unit
    return kept[0] if len(kept) == 1 else _Op(kind, tuple(kept))


def _restrict(term: Term, present: set[Hashable]) -> Term:
    """The term on a component whose labels are ``present``: a set it never meets is
    never seen (Inf false, Fin true)."""
    if isinstance(term, bool):
        return term
    if isinstance(term, _Atom):
        return term if not present.isdisjoint(term.states) else term.kind == "fin"
    return _join(term.kind, (_restrict(t, present) for t in term.args))


def _holds(term: Term, present: set[Hashable]) -> bool:
    """The term's value when exactly the labels ``present`` are seen infinitely often."""
    if isinstance(term, bool):
        return term
    if isinstance(term, _Atom):
        return present.isdisjoint(term.states) == (term.kind == "fin")
    values = (_holds(t, present) for t in term.args)
    return all(values) if term.kind == "and" else any(values)


def _set_atom(term: Term, atom: _Atom, value: bool) -> Term:
    if term == atom:
        return value
    if isinstance(term, _Op):
        return _join(term.kind, (_set_atom(t, atom, value) for t in term.args))
    return term


def _atoms(term: Term, kind: str) -> list[_Atom]:
    if isinstance(term, _Atom):
        return [term] if term.kind == kind else []
    if isinstance(term, _Op):
        return [a for t in term.args for a in _atoms(t, kind)]
    return []


def _emerson_lei_cycle(g: IntGraph, allowed: bytearray, term: Term) -> list[int] | None:
    """The generic search, without expanding the formula: on each SCC, restrict the
    formula to the labels the SCC has. If the whole SCC satisfies it, a cycle through one
    node of each Inf set suffices (Inf and Fin occur positively, so seeing fewer labels
    only makes more Fin atoms true). Otherwise a Fin set that is a conjunct must be
    avoided (removed, as Streett refinement does); failing that, branch on one Fin set:
    avoid it, or see it infinitely often (then that Fin is false)."""
    labels = g.labels
    for component in g.sccs(allowed):
        present = {labels[v] for v in component}
        found = _emerson_lei_in(g, component, present, _restrict(term, present))
        if found is not None:
            return found
    return None


def _emerson_lei_in(
    g: IntGraph, component: list[int], present: set[Hashable], term: Term
) -> list[int] | None:
    labels = g.labels
    if term is False:
        return None
    if _holds(term, present):
        targets = [
            next(v for v in component if labels[v] in atom.states) for atom in _atoms(term, "inf")
        ]
        return g.cycle_through(component, targets or [component[0]])
    conjuncts = term.args if isinstance(term, _Op) and term.kind == "and" else (term,)
    forced = [t for t in conjuncts if isinstance(t, _Atom) and t.kind == "fin"]
    if forced:
        banned = frozenset().union(*(t.states for t in forced))
        return _emerson_lei_cycle(g, _members(g, component, banned), term)
    fin = _atoms(term, "fin")[0]  # the term is false on the SCC, so some Fin set is met
    avoided = _emerson_lei_cycle(g, _members(g, component, fin.states), term)
    if avoided is not None:
        return avoided
    return _emerson_lei_in(g, component, present, _set_atom(term, fin, False))


def _members(g: IntGraph, component: list[int], banned: StateSet) -> bytearray:
    allowed = bytearray(len(g.labels))
    for v in component:
        if g.labels[v] not in banned:
            allowed[v] = 1
    return allowed
