"""Accepting-cycle search on labelled graphs: the engine of emptiness and acceptance.

A node's label is an automaton state; a cycle's inf-set is the set of labels on it.
The search finds a cycle reachable from the sources whose inf-set satisfies a
condition, SCC by SCC, and returns it with a path to it, or ``None``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Iterable, Sequence

import networkx as nx

from automata._base import sort_key
from automata.acceptance import Condition, Muller, StateSet, Streett

Node = Hashable
Label = Callable[[Node], Hashable]
Witness = tuple[list[Node], list[Node]]  # (path to the cycle's first node, cycle)


def reachable(graph: nx.DiGraph[Node], sources: Iterable[Node]) -> set[Node]:
    seen: set[Node] = set()
    for s in sources:
        if s in graph and s not in seen:
            seen.add(s)
            seen |= nx.descendants(graph, s)
    return seen


def find_accepting_cycle(
    graph: nx.DiGraph[Node], sources: Iterable[Node], label: Label, condition: Condition
) -> Witness | None:
    """A reachable cycle whose labels satisfy ``condition``, with a path to it."""
    source_list = [s for s in sources if s in graph]
    live = reachable(graph, source_list)
    if not live:
        return None
    universe = frozenset(label(n) for n in live)
    found: list[Node] | None
    if isinstance(condition, Streett):
        found = _streett_cycle(graph, live, label, condition)
    elif isinstance(condition, Muller):
        found = _muller_cycle(graph, live, label, condition)
    else:
        found = _dnf_cycle(graph, live, label, condition, universe)
    if found is None:
        return None
    return _shortest_path(graph, source_list, found[0]), found


def _restricted(graph: nx.DiGraph[Node], nodes: Iterable[Node]) -> nx.DiGraph[Node]:
    """The subgraph on ``nodes``, built in the graph's own node and edge order (networkx
    views iterate in set order, which would make witnesses depend on hash seeds)."""
    allowed = set(nodes)
    sub: nx.DiGraph[Node] = nx.DiGraph()
    sub.add_nodes_from(n for n in graph if n in allowed)
    sub.add_edges_from((u, v) for u in sub for v in graph.successors(u) if v in allowed)
    return sub


def _restricted_sccs(graph: nx.DiGraph[Node], nodes: Iterable[Node]) -> Iterable[list[Node]]:
    """Non-trivial SCCs of the restricted graph, each as a list in graph order."""
    sub = _restricted(graph, nodes)
    for component in nx.strongly_connected_components(sub):
        members = [n for n in sub if n in component] if len(component) > 1 else list(component)
        if len(members) > 1 or sub.has_edge(members[0], members[0]):
            yield members


def _dnf_cycle(
    graph: nx.DiGraph[Node], live: set[Node], label: Label, condition: Condition, universe: StateSet
) -> list[Node] | None:
    for fin, infs in condition.formula(universe).dnf():
        allowed = [n for n in live if label(n) not in fin]
        for component in _restricted_sccs(graph, allowed):
            targets: list[Node] = []
            for wanted in infs:
                hit = next((n for n in component if label(n) in wanted), None)
                if hit is None:
                    break
                targets.append(hit)
            else:
                return _cycle_through(graph, component, targets or [component[0]])
    return None


def _muller_cycle(
    graph: nx.DiGraph[Node], live: set[Node], label: Label, condition: Muller
) -> list[Node] | None:
    by_label: dict[Hashable, list[Node]] = {}
    for n in live:
        by_label.setdefault(label(n), []).append(n)
    for wanted in sorted(condition.table, key=sort_key):
        if not wanted <= by_label.keys():
            continue
        allowed = [n for q in wanted for n in by_label[q]]
        for component in _restricted_sccs(graph, allowed):
            labels = {label(n) for n in component}
            if labels == wanted:
                first: dict[Hashable, Node] = {}
                for n in component:
                    first.setdefault(label(n), n)
                return _cycle_through(graph, component, list(first.values()))
    return None


def _streett_cycle(
    graph: nx.DiGraph[Node], live: set[Node], label: Label, condition: Streett
) -> list[Node] | None:
    # Classic recursion: an SCC that serves every request it contains is accepting;
    # otherwise the requests it cannot serve are removed and its pieces examined.
    work: list[list[Node]] = list(_restricted_sccs(graph, live))
    while work:
        component = work.pop()
        labels = {label(n) for n in component}
        unserved = [
            request
            for request, response in condition.pairs
            if not request.isdisjoint(labels) and response.isdisjoint(labels)
        ]
        if not unserved:
            targets: list[Node] = []
            for request, response in condition.pairs:
                if not request.isdisjoint(labels):
                    targets.append(next(n for n in component if label(n) in response))
            return _cycle_through(graph, component, targets or [component[0]])
        banned = frozenset().union(*unserved)
        work.extend(_restricted_sccs(graph, [n for n in component if label(n) not in banned]))
    return None


def _cycle_through(
    graph: nx.DiGraph[Node], component: list[Node], targets: Sequence[Node]
) -> list[Node]:
    """A cycle inside ``component`` (strongly connected) that visits every target."""
    sub = _restricted(graph, component)
    goals = list(dict.fromkeys(targets))
    cycle: list[Node] = [goals[0]]
    for goal in goals[1:]:
        cycle.extend(_bfs(sub, cycle[-1], goal)[1:])
    cycle.extend(_bfs(sub, cycle[-1], goals[0])[1:])
    cycle.pop()  # the closing node repeats the first
    return cycle


def _bfs(graph: nx.DiGraph[Node], source: Node, goal: Node) -> list[Node]:
    """A shortest path of at least one edge from ``source`` to ``goal``."""
    parent: dict[Node, Node] = {}
    queue: deque[Node] = deque([source])
    visited: set[Node] = set()
    while queue:
        node = queue.popleft()
        for succ in graph.successors(node):
            if succ == goal:
                path = [goal, node]
                while path[-1] != source:
                    path.append(parent[path[-1]])
                return path[::-1]
            if succ not in visited:
                visited.add(succ)
                parent[succ] = node
                queue.append(succ)
    raise AssertionError("no path inside a strongly connected component")


def _shortest_path(graph: nx.DiGraph[Node], sources: Sequence[Node], goal: Node) -> list[Node]:
    """Shortest path from some source to ``goal``, without ``goal`` itself."""
    parent: dict[Node, Node | None] = {s: None for s in sources}
    queue: deque[Node] = deque(sources)
    while queue:
        node = queue.popleft()
        if node == goal:
            path: list[Node] = []
            step: Node | None = parent[node]
            while step is not None:
                path.append(step)
                step = parent[step]
            return path[::-1]
        for succ in graph.successors(node):
            if succ not in parent:
                parent[succ] = node
                queue.append(succ)
    raise AssertionError("the cycle is reachable by construction")
