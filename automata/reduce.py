"""Smaller deterministic parity automata with the same language.

:func:`reduce_parity` takes a min-even parity automaton (the determinisation's) and

1. renumbers each strongly connected part's priorities to the fewest that give every
   cycle the same verdict (Carton and Maceiras's normalisation): the least priority of
   the part keeps its parity at level 0 or 1, the rest recursively above it;
2. sends every state whose language is empty to one rejecting sink, and every state
   whose language is every word to one accepting sink (a missing transition rejects);
3. merges states that give every word the same normalised priorities (Moore's
   algorithm), where a state on no cycle has no say: it is seen at most once on a run,
   so its priority never decides, and it joins any block whose successors it shares.

The result is complete, its states are ``0..k-1`` numbered breadth-first from the
initial state ``0`` in the alphabet's order, so the same automaton always gives the
same result. It is not always minimal (that is NP-hard for parity automata); it is
equivalent (property tests) and never larger than the reachable part plus the sinks.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import networkx as nx

from automata._base import reaching
from automata._order import sort_key
from automata.acceptance import Parity
from automata.errors import ConversionError
from automata.omega import DeterministicOmegaAutomaton

State = Hashable
Symbol = Hashable


def reduce_parity(automaton: DeterministicOmegaAutomaton) -> DeterministicOmegaAutomaton:
    """An equivalent, usually much smaller, complete min-even parity automaton (the
    module's text says how)."""
    condition = automaton.condition
    if not (
        isinstance(condition, Parity) and condition.order == "min" and condition.kind == "even"
    ):
        raise ConversionError(f"reduce_parity takes a min-even parity automaton, not {condition!r}")
    symbols = sorted(automaton.alphabet, key=sort_key)
    given = condition.priority_map()
    index = {automaton.initial: 0}
    order: list[State] = [automaton.initial]
    succ: list[list[int]] = []
    for q in order:  # grows while it is read: breadth-first
        row = []
        for a in symbols:
            r = automaton.step(q, a)
            if r is None:
                row.append(-1)
            else:
                if r not in index:
                    index[r] = len(order)
                    order.append(r)
                row.append(index[r])
        succ.append(row)
    prio = [given[q] for q in order]
    k, table, priorities = reduce_table(succ, prio)
    return DeterministicOmegaAutomaton(
        states=range(k),
        alphabet=automaton.alphabet,
        transitions={q: dict(zip(symbols, table[q], strict=True)) for q in range(k)},
        initial=0,
        condition=Parity(dict(enumerate(priorities)), order="min", kind="even"),
    )


def reduce_table(
    succ: Sequence[Sequence[int]], prio: Sequence[int]
) -> tuple[int, list[list[int]], list[int]]:
    """:func:`reduce_parity` on a table: ``succ[q][i]`` the successor of state ``q`` on
    the ``i``-th letter (-1: none), ``prio[q]`` its min-even priority, state 0 initial,
    every state reachable. Returns the number of states, their table and priorities."""
    n = len(succ)
    width = len(succ[0]) if n else 0
    sink = n  # where missing transitions go: rejecting
    rows = [[sink if r < 0 else r for r in row] for row in succ] + [[sink] * width]
    raw = [*prio, 1]
    value, cyclic = _normalise(rows, raw)
    graph: nx.DiGraph[int] = nx.DiGraph()
    graph.add_nodes_from(range(n + 1))
    graph.add_edges_from((q, r) for q, row in enumerate(rows) for r in row)
    good = {q for q in range(n + 1) if cyclic[q] and value[q] % 2 == 0}
    bad = {q for q in range(n + 1) if cyclic[q] and value[q] % 2 == 1}
    nonempty = reaching(graph, good)
    rejecting = reaching(graph, bad)
    # the two sinks, as blocks of their own; every other state keeps its number
    empty_sink, full_sink = n + 1, n + 2
    where = [
        empty_sink if q not in nonempty else full_sink if q not in rejecting else q
        for q in range(n + 1)
    ]
    where += [empty_sink, full_sink]
    rows += [[empty_sink] * width, [full_sink] * width]
    value += [1, 0]
    raw += [1, 0]
    cyclic += [True, True]
    live = sorted(set(where))
    edges = {q: [where[r] for r in rows[q]] for q in live}
    # the same priorities on every word, normalised or as given, keep the verdict: the
    # one that merges more wins
    block, value = min(
        ((_moore(live, edges, key, cyclic), key) for key in (value, raw)),
        key=lambda found: len(set(found[0].values())),
    )
    # number the blocks breadth-first from the initial state's
    start = block[where[0]]
    members: dict[int, list[int]] = {}
    for q in live:
        members.setdefault(block[q], []).append(q)
    names = {start: 0}
    queue = [start]
    for b in queue:
        for r in edges[members[b][0]]:
            if block[r] not in names:
                names[block[r]] = len(names)
                queue.append(block[r])
    table = [[0] * width for _ in names]
    priorities = [0] * len(names)
    neutral = max(value) + 1
    neutral += neutral % 2 == 0
    for b, name in names.items():
        table[name] = [names[block[r]] for r in edges[members[b][0]]]
        decided = [value[q] for q in members[b] if cyclic[q]]
        # a block of states on no cycle: its priority never decides; odd, as no progress
        priorities[name] = decided[0] if decided else neutral
    return len(names), table, priorities


def _normalise(rows: list[list[int]], prio: list[int]) -> tuple[list[int], list[bool]]:
    """Each state's normalised priority, and whether it lies on a cycle."""
    n = len(rows)
    value = list(prio)
    cyclic = [False] * n
    graph: nx.DiGraph[int] = nx.DiGraph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from((q, r) for q, row in enumerate(rows) for r in row)
    work: list[tuple[frozenset[int], int]] = []
    for component in nx.strongly_connected_components(graph):
        q = next(iter(component))
        if len(component) > 1 or graph.has_edge(q, q):
            work.append((frozenset(component), 0))
            cyclic[q] = True
    while work:
        part, base = work.pop()
        least = min(prio[q] for q in part)
        level = base + (base % 2 != least % 2)
        rest = set()
        for q in part:
            cyclic[q] = True
            if prio[q] == least:
                value[q] = level
            else:
                rest.add(q)
        for inner in nx.strongly_connected_components(graph.subgraph(rest)):
            q = next(iter(inner))
            if len(inner) > 1 or graph.has_edge(q, q):
                work.append((frozenset(inner), level))
            else:  # every cycle through it meets a state of the least priority
                value[q] = level
    return value, cyclic


def _moore(
    states: list[int], edges: dict[int, list[int]], value: list[int], cyclic: list[bool]
) -> dict[int, int]:
    """Blocks of states with the same priorities on every word; a state on no cycle
    first forms blocks with its own kind, then joins a block whose successors it
    shares."""
    block = {q: (value[q] if cyclic[q] else -1) for q in states}
    count = len(set(block.values()))
    while True:
        names: dict[tuple[int, ...], int] = {}
        refined = {
            q: names.setdefault((block[q], *(block[r] for r in edges[q])), len(names))
            for q in states
        }
        if len(names) == count:
            break
        block, count = refined, len(names)
    block = refined
    transient = {block[q] for q in states if not cyclic[q]}
    members: dict[int, list[int]] = {}
    for q in states:
        members.setdefault(block[q], []).append(q)
    # the blocks of states on no cycle, successors first (they form no cycle)
    order: list[int] = []
    seen: set[int] = set()
    for root in sorted(transient):
        if root in seen:
            continue
        seen.add(root)
        stack = [(root, iter(edges[members[root][0]]))]
        while stack:
            b, rest = stack[-1]
            for r in rest:
                if block[r] in transient and block[r] not in seen:
                    seen.add(block[r])
                    stack.append((block[r], iter(edges[members[block[r]][0]])))
                    break
            else:
                stack.pop()
                order.append(b)
    for b in order:
        signature = tuple(block[r] for r in edges[members[b][0]])
        for other, qs in members.items():
            if (
                other not in transient
                and qs
                and (tuple(block[r] for r in edges[qs[0]]) == signature)
            ):
                for q in members[b]:
                    block[q] = other
                members[other] = qs + members[b]
                members[b] = []
                break
    return block


__all__ = ["reduce_parity", "reduce_table"]
