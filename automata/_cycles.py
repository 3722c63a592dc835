"""Accepting-cycle search on labelled graphs: the engine of emptiness and acceptance.

A node's label is an automaton state; a cycle's inf-set is the set of labels on it.
The search finds a cycle reachable from the sources whose inf-set satisfies a
condition, SCC by SCC, and returns it with a path to it, or ``None``.

The graph is held as compressed sparse rows of node numbers (:class:`IntGraph`), and
reachability, strongly connected components and shortest paths are scipy's compiled
routines (``scipy.sparse.csgraph``), each linear in nodes plus edges. What the
conditions ask of a component (does it meet this set, which labels does it have) is
answered for all components at once with numpy. So the search is linear, once per Fin
set the condition removes (a Rabin pair, a parity priority, a disjunct) and once per
refinement of a component (Streett, Emerson-Lei, the complement of a Muller table),
and each refinement works on the component's own nodes and edges only.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Literal, Union

import networkx as nx
import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_array
from scipy.sparse.csgraph import breadth_first_order, connected_components

from automata._order import sort_key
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
Ints = npt.NDArray[np.int64]
Mask = npt.NDArray[np.bool_]


def _rows(sources: Ints, n: int) -> Ints:
    """Row pointers of edges whose (ascending) sources are ``sources``."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(sources, minlength=n), out=indptr[1:])
    return indptr


def _csr(indptr: Ints, indices: Ints, n: int) -> csr_array:
    """The graph as scipy wants it: float weights and 32-bit indices (what csgraph
    would otherwise convert to, copying, on every call), without repeated edges (on
    which scipy 1.17's strong components never return)."""
    graph = csr_array(
        (np.ones(len(indices)), indices.astype(np.int32), indptr.astype(np.int32)),
        shape=(n, n),
    )
    graph.sum_duplicates()
    return graph


def _bfs(indptr: Ints, indices: Ints, starts: Sequence[int]) -> tuple[Ints, Ints]:
    """Breadth-first search from several nodes at once: the nodes in the order found
    (nondecreasing distance) and each node's predecessor (-1 for a start, -9999 for a
    node not found; scipy's marker)."""
    n = len(indptr) - 1
    root = n  # a virtual node with an edge to each start
    indptr = np.append(indptr, indptr[-1] + len(starts))
    indices = np.concatenate([indices, np.asarray(starts, dtype=np.int64)])
    order, parent = breadth_first_order(
        _csr(indptr, indices, n + 1), root, directed=True, return_predecessors=True
    )
    parent = np.asarray(parent, dtype=np.int64)
    parent[parent == root] = -1
    return np.asarray(order[1:], dtype=np.int64), parent[:n]


def _walk_back(parent: Ints, goal: int) -> list[int]:
    """The path a breadth-first search found to ``goal``, from its start."""
    path = [goal]
    while parent[path[-1]] >= 0:
        path.append(int(parent[path[-1]]))
    return path[::-1]


class IntGraph:
    """Nodes ``0..n-1`` on compressed sparse rows, and a label per node.

    ``label_ids`` numbers the labels (``labels[i]`` is label ``label_ids[i]`` of
    ``label_values``), so that a set of labels becomes a mask over the nodes."""

    def __init__(
        self,
        nodes: Sequence[Node],
        indptr: Ints,
        indices: Ints,
        labels: Sequence[Hashable],
        *,
        label_index: dict[Hashable, int] | None = None,
        label_ids: Ints | None = None,
    ):
        self.nodes, self.labels = nodes, labels
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.indices = np.asarray(indices, dtype=np.int64)
        if label_index is None or label_ids is None:
            label_index = {}
            for q in labels:
                label_index.setdefault(q, len(label_index))
            label_ids = np.fromiter(
                (label_index[q] for q in labels), dtype=np.int64, count=len(labels)
            )
        self.label_index, self.label_ids = label_index, label_ids
        self._masks: dict[StateSet, Mask] = {}

    @classmethod
    def from_networkx(
        cls, graph: nx.DiGraph[Node], label: Label
    ) -> tuple[IntGraph, dict[Node, int]]:
        """The graph, and each node's number."""
        nodes = list(graph)
        index = {n: i for i, n in enumerate(nodes)}
        adjacency = graph.adj
        targets = [index[m] for n in nodes for m in adjacency[n]]
        counts = np.fromiter((len(adjacency[n]) for n in nodes), dtype=np.int64, count=len(nodes))
        indptr = np.zeros(len(nodes) + 1, dtype=np.int64)
        np.cumsum(counts, out=indptr[1:])
        indices = np.asarray(targets, dtype=np.int64)
        return cls(nodes, indptr, indices, [label(n) for n in nodes]), index

    def __len__(self) -> int:
        return len(self.indptr) - 1

    def mask(self, labels: StateSet, *, keep: bool = True) -> Mask:
        """The nodes whose labels are in ``labels`` (kept for the next call when
        ``keep``: the sets of a condition's pairs and atoms are asked for again)."""
        found = self._masks.get(labels)
        if found is not None:
            return found
        wanted = np.zeros(len(self.label_index), dtype=np.bool_)
        ids = [self.label_index[q] for q in labels if q in self.label_index]
        wanted[np.asarray(ids, dtype=np.int64)] = True
        result: Mask = wanted[self.label_ids]
        if keep:
            self._masks[labels] = result
        return result

    def reach(self, sources: Iterable[int]) -> Mask:
        """The nodes reachable from ``sources``."""
        starts = list(dict.fromkeys(sources))
        seen = np.zeros(len(self), dtype=np.bool_)
        if starts:
            order, _ = _bfs(self.indptr, self.indices, starts)
            seen[order] = True
        return seen

    def path_to(self, sources: Sequence[int], goal: int) -> list[int]:
        """A shortest path from some source to ``goal``, without ``goal`` itself."""
        _, parent = _bfs(self.indptr, self.indices, list(dict.fromkeys(sources)))
        if parent[goal] == -9999:
            raise AssertionError("the cycle is reachable by construction")
        return _walk_back(parent, goal)[:-1]

    def part(self, members: Mask) -> Part:
        """The subgraph on the nodes ``members`` marks."""
        nodes = np.flatnonzero(members).astype(np.int64)
        local = np.full(len(self), -1, dtype=np.int64)
        local[nodes] = np.arange(len(nodes), dtype=np.int64)
        src = np.repeat(np.arange(len(self), dtype=np.int64), np.diff(self.indptr))
        inside = members[src] & members[self.indices]
        return Part(
            self,
            nodes,
            _rows(local[src[inside]], len(nodes)),
            local[self.indices[inside]],
        )


@dataclass(eq=False)
class Part:
    """A set of a graph's nodes (ascending numbers) and the edges between them, on
    local numbers ``0..len(nodes)-1``."""

    graph: IntGraph
    nodes: Ints
    indptr: Ints
    indices: Ints

    def __len__(self) -> int:
        return len(self.nodes)

    def mask(self, labels: StateSet, *, keep: bool = True) -> Mask:
        """The local nodes whose labels are in ``labels``."""
        return self.graph.mask(labels, keep=keep)[self.nodes]

    def label_ids(self) -> Ints:
        return self.graph.label_ids[self.nodes]

    def present(self) -> frozenset[Hashable]:
        """The labels the part's nodes have."""
        labels = self.graph.labels
        return frozenset(labels[int(v)] for v in self.nodes)

    def split(self, keep: Mask | None = None) -> Components:
        """The non-trivial SCCs (a cycle inside) of the nodes ``keep`` marks."""
        n = len(self)
        src = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr))
        dst = self.indices
        if keep is not None:
            inside = keep[src] & keep[dst]
            src, dst = src[inside], dst[inside]
        count, comp = connected_components(_csr(_rows(src, n), dst, n), connection="strong")
        comp = np.asarray(comp, dtype=np.int64)
        internal = comp[src] == comp[dst]
        src, dst = src[internal], dst[internal]
        # a component is non-trivial when it has an internal edge: two nodes or a loop
        good = np.zeros(count, dtype=np.bool_)
        good[comp[src]] = True
        return Components(self, comp, good, src, dst)

    def first(self, wanted: Mask) -> int:
        """The first local node ``wanted`` marks."""
        return int(np.argmax(wanted))

    def path(self, start: int, goal: int) -> list[int]:
        """A shortest path of at least one edge from ``start`` to ``goal`` (local
        numbers; the part is strongly connected)."""
        order, parent = _bfs(self.indptr, self.indices, [start])
        if start != goal:
            return _walk_back(parent, goal)
        src = np.repeat(np.arange(len(self), dtype=np.int64), np.diff(self.indptr))
        into = src[self.indices == start]  # the nodes with an edge back to ``start``
        rank = np.empty(len(self), dtype=np.int64)
        rank[order] = np.arange(len(order), dtype=np.int64)
        last = int(into[np.argmin(rank[into])])  # the nearest of them
        return [*_walk_back(parent, last), start]

    def cycle_through(self, targets: Sequence[int]) -> list[int]:
        """A cycle (global numbers) that visits every target (local numbers)."""
        goals = list(dict.fromkeys(targets))
        cycle = [goals[0]]
        for goal in goals[1:]:
            cycle.extend(self.path(cycle[-1], goal)[1:])
        cycle.extend(self.path(cycle[-1], goals[0])[1:])
        cycle.pop()  # the closing node repeats the first
        return [int(self.nodes[v]) for v in cycle]


class Components:
    """The non-trivial SCCs of a part, as a component number per local node; a
    component becomes a :class:`Part` of its own only when it is asked for."""

    def __init__(self, part: Part, comp: Ints, good: Mask, src: Ints, dst: Ints):
        self.part, self.comp, self.good = part, comp, good
        self._edges = (src, dst)
        first = np.full(len(good), len(comp), dtype=np.int64)
        np.minimum.at(first, comp, np.arange(len(comp), dtype=np.int64))
        ids = np.flatnonzero(good)
        self.order: Ints = ids[np.argsort(first[ids], kind="stable")]  # by first node
        self._groups: tuple[Ints, Ints, Ints, Ints, Ints] | None = None

    def __len__(self) -> int:
        return len(self.order)

    def meets(self, wanted: Mask) -> Mask:
        """Per component number: whether it has a node ``wanted`` marks."""
        met = np.zeros(len(self.good), dtype=np.bool_)
        met[self.comp[wanted]] = True
        return met & self.good

    def distinct_labels(self) -> Ints:
        """Per component number: how many different labels its nodes have."""
        pairs = np.unique(self.comp * len(self.part.graph.label_index) + self.part.label_ids())
        return np.bincount(
            pairs // len(self.part.graph.label_index), minlength=len(self.good)
        ).astype(np.int64)

    def first_where(self, ok: Mask) -> int | None:
        """The first component (by first node) that ``ok`` marks."""
        chosen = self.order[ok[self.order]]
        return int(chosen[0]) if len(chosen) else None

    def get(self, c: int) -> Part:
        """Component ``c`` as a part of its own."""
        if self._groups is None:
            src, dst = self._edges
            nodes = np.argsort(self.comp, kind="stable")  # grouped, ascending inside
            node_start = np.zeros(len(self.good) + 1, dtype=np.int64)
            np.cumsum(np.bincount(self.comp, minlength=len(self.good)), out=node_start[1:])
            local = np.empty(len(self.comp), dtype=np.int64)
            local[nodes] = np.arange(len(nodes), dtype=np.int64) - node_start[self.comp[nodes]]
            edges = np.argsort(self.comp[src], kind="stable")  # grouped, by source inside
            edge_start = np.zeros(len(self.good) + 1, dtype=np.int64)
            np.cumsum(np.bincount(self.comp[src], minlength=len(self.good)), out=edge_start[1:])
            self._groups = (nodes, node_start, local, edges, edge_start)
        nodes, node_start, local, edges, edge_start = self._groups
        src, dst = self._edges
        members = nodes[node_start[c] : node_start[c + 1]]
        chosen = edges[edge_start[c] : edge_start[c + 1]]
        return Part(
            self.part.graph,
            self.part.nodes[members],
            _rows(local[src[chosen]], len(members)),
            local[dst[chosen]],
        )

    def __iter__(self) -> Iterator[Part]:
        for c in self.order:
            yield self.get(int(c))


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
    if not live.any():
        return None
    top = g.part(live)
    found: list[int] | None
    if isinstance(condition, Streett):
        found = _streett_cycle(top, condition)
    elif (
        isinstance(condition, EmersonLei)
        and condition.muller_complement is not None
        # "none of the table's sets" is what the formula says only on inf-sets within
        # the states it names (a Muller dual built without the automaton's states).
        and top.present() <= condition.states()
    ):
        found = _co_muller_cycle(top, condition.muller_complement)
    elif isinstance(condition, EmersonLei):
        found = _emerson_lei_cycle(top, None, _term(condition.expression))
    elif isinstance(condition, Muller):
        found = _muller_cycle(top, condition)
    else:
        found = _fin_inf_cycle(top, _disjuncts(condition, top))
    if found is None:
        return None
    return g.path_to(list(dict.fromkeys(sources)), found[0]), found


def _disjuncts(condition: Condition, top: Part) -> Iterable[tuple[StateSet, tuple[StateSet, ...]]]:
    """(avoid these labels, visit each of these sets) alternatives, produced lazily."""
    if isinstance(condition, Buchi):
        return [(frozenset(), (condition.accepting,))]
    if isinstance(condition, CoBuchi):
        return [(condition.rejecting, ())]
    if isinstance(condition, Rabin):
        return [(fin, (inf,)) for fin, inf in condition.pairs]
    # parity (and any other condition): its formula's DNF, one disjunct per good priority
    return condition.formula(top.present()).dnf()


def _fin_inf_cycle(
    top: Part, disjuncts: Iterable[tuple[StateSet, tuple[StateSet, ...]]]
) -> list[int] | None:
    for fin, infs in disjuncts:
        keep = ~top.mask(fin) if fin else None
        components = top.split(keep)
        if not len(components):
            continue
        ok = components.good.copy()
        wanted = [top.mask(inf) for inf in infs]
        for w in wanted:
            ok &= components.meets(w if keep is None else w & keep)
        c = components.first_where(ok)
        if c is not None:
            part = components.get(c)
            targets = [part.first(part.mask(inf)) for inf in infs]
            return part.cycle_through(targets or [0])
    return None


def _muller_cycle(top: Part, condition: Muller) -> list[int] | None:
    present = top.present()
    for wanted in sorted(condition.table, key=sort_key):
        if not wanted <= present:
            continue
        components = top.split(top.mask(wanted, keep=False))
        c = components.first_where(components.distinct_labels() == len(wanted))
        if c is not None:
            part = components.get(c)
            _, first = np.unique(part.label_ids(), return_index=True)
            return part.cycle_through([int(v) for v in np.sort(first)])
    return None


def _co_muller_cycle(top: Part, table: frozenset[StateSet]) -> list[int] | None:
    """A cycle whose labels are none of ``table``'s sets. An SCC whose label set is not
    in the table holds such a cycle. A cycle with fewer labels inside an SCC misses some
    label, so it lies in an SCC of the SCC without that label's nodes: those are searched
    in turn, each SCC once, and only SCCs in the table are split, so the work is at most
    the table's size times an SCC's labels times one decomposition of that SCC."""
    work = list(top.split())
    split: set[bytes] = set()
    while work:
        part = work.pop()
        present = part.present()
        if present not in table:
            return _cycle_outside(part, table)
        key = part.nodes.tobytes()
        if key in split:
            continue
        split.add(key)
        ids = part.label_ids()
        index = part.graph.label_index
        for q in sorted(present, key=sort_key):
            for piece in part.split(ids != index[q]):
                if piece.present() not in table:
                    return _cycle_outside(piece, table)
                work.append(piece)
    return None


def _cycle_outside(part: Part, table: frozenset[StateSet]) -> list[int]:
    """A cycle in ``part`` (whose labels are not a table set) whose labels are not a
    table set: a short cycle, grown by a detour to a missing label while its labels
    are in the table (its label sets grow, so at most one detour per table set)."""
    labels, nodes = part.graph.labels, part.nodes
    cycle = part.path(0, 0)[:-1]
    seen = {labels[int(nodes[v])] for v in cycle}
    while frozenset(seen) in table:
        missing = next(v for v in range(len(part)) if labels[int(nodes[v])] not in seen)
        there = part.path(cycle[0], missing)
        back = part.path(missing, cycle[0])
        cycle = cycle + there + back[1:-1]
        seen |= {labels[int(nodes[v])] for v in (*there, *back)}
    return [int(nodes[v]) for v in cycle]


def _streett_cycle(top: Part, condition: Streett) -> list[int] | None:
    # Classic recursion: an SCC that serves every request it contains is accepting;
    # otherwise the requests it cannot serve are removed and its pieces examined.
    work: list[Part] = list(top.split())
    while work:
        part = work.pop()
        unserved: list[Mask] = []
        targets: list[int] = []
        for request, response in condition.pairs:
            asked = part.mask(request)
            if not asked.any():
                continue
            answered = part.mask(response)
            if answered.any():
                targets.append(part.first(answered))
            else:
                unserved.append(asked)
        if not unserved:
            return part.cycle_through(targets or [0])
        work.extend(part.split(~np.logical_or.reduce(unserved)))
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
Seen = Callable[[StateSet], bool]  # whether a component meets a set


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


def _restrict(term: Term, seen: Seen) -> Term:
    """The term on a component: a set it never meets is never seen (Inf false, Fin
    true)."""
    if isinstance(term, bool):
        return term
    if isinstance(term, _Atom):
        return term if seen(term.states) else term.kind == "fin"
    return _join(term.kind, (_restrict(t, seen) for t in term.args))


def _holds(term: Term, seen: Seen) -> bool:
    """The term's value when exactly the labels of the component are seen infinitely
    often."""
    if isinstance(term, bool):
        return term
    if isinstance(term, _Atom):
        return seen(term.states) != (term.kind == "fin")
    values = (_holds(t, seen) for t in term.args)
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


def _seen_in(part: Part) -> Seen:
    met: dict[StateSet, bool] = {}

    def seen(states: StateSet) -> bool:
        if states not in met:
            met[states] = bool(part.mask(states).any())
        return met[states]

    return seen


def _emerson_lei_cycle(part: Part, keep: Mask | None, term: Term) -> list[int] | None:
    """The generic search, without expanding the formula: on each SCC, restrict the
    formula to the labels the SCC has. If the whole SCC satisfies it, a cycle through one
    node of each Inf set suffices (Inf and Fin occur positively, so seeing fewer labels
    only makes more Fin atoms true). Otherwise a Fin set that is a conjunct must be
    avoided (removed, as Streett refinement does); failing that, branch on one Fin set:
    avoid it, or see it infinitely often (then that Fin is false)."""
    for component in part.split(keep):
        seen = _seen_in(component)
        found = _emerson_lei_in(component, seen, _restrict(term, seen))
        if found is not None:
            return found
    return None


def _emerson_lei_in(part: Part, seen: Seen, term: Term) -> list[int] | None:
    if term is False:
        return None
    if _holds(term, seen):
        targets = [part.first(part.mask(atom.states)) for atom in _atoms(term, "inf")]
        return part.cycle_through(targets or [0])
    conjuncts = term.args if isinstance(term, _Op) and term.kind == "and" else (term,)
    forced = [t for t in conjuncts if isinstance(t, _Atom) and t.kind == "fin"]
    if forced:
        banned = np.logical_or.reduce([part.mask(t.states) for t in forced])
        return _emerson_lei_cycle(part, ~banned, term)
    fin = _atoms(term, "fin")[0]  # the term is false on the SCC, so some Fin set is met
    avoided = _emerson_lei_cycle(part, ~part.mask(fin.states), term)
    if avoided is not None:
        return avoided
    return _emerson_lei_in(part, seen, _set_atom(term, fin, False))
