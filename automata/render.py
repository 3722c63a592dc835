"""Graphviz diagrams of DFAs, Mealy and Moore machines and omega-automata.

States are circles with an arrow into each initial state; the symbols that lead from
one state to another share one edge. Accepting states of a DFA or a Büchi condition are
double circles; a parity condition shows each state's priority; any other condition is
spelled out in a legend.
"""

from __future__ import annotations

import shutil
from collections.abc import Hashable, Iterable
from typing import Any

import graphviz

from automata._base import sort_key
from automata.acceptance import Buchi, CoBuchi, Condition, Muller, Parity, Rabin, Streett
from automata.dfa import DFA
from automata.omega import DeterministicOmegaAutomaton, NondeterministicOmegaAutomaton
from automata.transducers import Mealy, Moore

Drawable = DFA | Mealy | Moore | DeterministicOmegaAutomaton | NondeterministicOmegaAutomaton


def text(item: object) -> str:
    """A state or symbol as it is drawn: sets with their members sorted."""
    if isinstance(item, frozenset | set):
        return "{" + ",".join(sorted(text(x) for x in item)) + "}"
    if isinstance(item, tuple):
        return "(" + ", ".join(text(x) for x in item) + ")"
    return str(item)


def _set(states: Iterable[Hashable]) -> str:
    return "{" + ", ".join(text(q) for q in sorted(states, key=sort_key)) + "}"


def _condition_lines(condition: Condition) -> list[str]:
    if isinstance(condition, Buchi):
        return ["Büchi: a double circle infinitely often"]
    if isinstance(condition, CoBuchi):
        return [f"co-Büchi: {_set(condition.rejecting)} finitely often"]
    if isinstance(condition, Parity):
        return [f"parity {condition.order} {condition.kind}: state : priority"]
    if isinstance(condition, Muller):
        table = sorted(condition.table, key=lambda s: sorted(map(sort_key, s)))
        return ["Muller: the inf-set is one of"] + [f"  {_set(s)}" for s in table]
    if isinstance(condition, Rabin | Streett):
        kind = type(condition).__name__
        shape = "(finitely often, infinitely often)" if kind == "Rabin" else "(if inf, then inf)"
        return [f"{kind} pairs {shape}"] + [f"  {_set(e)}, {_set(f)}" for e, f in condition.pairs]
    return [f"acceptance: {condition.formula()!r}"]


def _escape(label: str) -> str:
    return label.replace("\\", "\\\\")


def to_graphviz(automaton: Drawable, *, name: str = "automaton") -> graphviz.Digraph:
    """The automaton as a :class:`graphviz.Digraph` (render it, or read ``.source``)."""
    graph = graphviz.Digraph(name=name)
    graph.attr(rankdir="LR", fontname="Helvetica")
    graph.attr("node", shape="circle", fontname="Helvetica", fontsize="11")
    graph.attr("edge", fontname="Helvetica", fontsize="9")
    states = sorted(automaton.states, key=sort_key)
    ids = {q: f"q{i}" for i, q in enumerate(states)}
    condition = getattr(automaton, "condition", None)
    priority = condition.priority_map() if isinstance(condition, Parity) else {}
    accepting: frozenset[Hashable] = frozenset()
    if isinstance(automaton, DFA):
        accepting = automaton.final
    elif isinstance(condition, Buchi):
        accepting = condition.accepting
    for q in states:
        label = text(q)
        if isinstance(automaton, Moore):
            label += f" / {text(automaton.outputs[q])}"
        if q in priority:
            label += f" : {priority[q]}"
        attrs = {"label": _escape(label)}
        if q in accepting:
            attrs["shape"] = "doublecircle"
        graph.node(ids[q], **attrs)
    if isinstance(automaton, NondeterministicOmegaAutomaton):
        initial = sorted(automaton.initial, key=sort_key)
    else:
        initial = [automaton.initial]
    for i, q in enumerate(initial):
        graph.node(f"__start{i}__", label="", shape="point", width="0.08")
        graph.edge(f"__start{i}__", ids[q])
    labels: dict[tuple[Hashable, Hashable], list[str]] = {}
    for q in states:
        row = automaton.transitions.get(q, {})
        for a in sorted(row, key=sort_key):
            value: Any = row[a]
            if isinstance(automaton, Mealy):
                target, output = value
                labels.setdefault((q, target), []).append(f"{text(a)} / {text(output)}")
                continue
            targets = value if isinstance(value, frozenset) else [value]
            for target in sorted(targets, key=sort_key):
                labels.setdefault((q, target), []).append(text(a))
    for (q, r), symbols in labels.items():
        graph.edge(ids[q], ids[r], label=_escape(", ".join(symbols)))
    if condition is not None and not isinstance(condition, Buchi):
        legend = "\\l".join(_escape(line) for line in _condition_lines(condition)) + "\\l"
        graph.node("__legend__", label=legend, shape="box", style="rounded", fontsize="9")
    return graph


def has_dot() -> bool:
    return shutil.which("dot") is not None


def svg_or_none(automaton: Drawable) -> str | None:
    """SVG text for Jupyter, or ``None`` (plain repr) where ``dot`` is missing."""
    if not has_dot():
        return None
    return str(to_graphviz(automaton).pipe(format="svg").decode("utf-8"))


__all__ = ["has_dot", "svg_or_none", "text", "to_graphviz"]
