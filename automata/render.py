"""Graphviz diagrams of DFAs, Mealy and Moore machines and omega-automata.

States are circles with an arrow into each initial state; the symbols that lead from
one state to another share one edge. Accepting states of a DFA or a Büchi condition are
double circles; a parity condition shows each state's priority; any other condition is
spelled out in a legend.

What to draw comes from the model itself (:class:`Drawable`: its labels, accepting
states, initial states, edges and legend), so this module imports no model.
"""

from __future__ import annotations

import shutil
from collections.abc import Hashable, Iterable
from typing import Protocol

import graphviz

from automata._order import sort_key, text


class Drawable(Protocol):
    """What a diagram needs of an automaton (every model of :mod:`automata` has it)."""

    states: frozenset[Hashable]

    def _drawn_label(self, state: Hashable) -> str: ...

    def _drawn_accepting(self) -> frozenset[Hashable]: ...

    def _drawn_initial(self) -> list[Hashable]: ...

    def _drawn_edges(self) -> Iterable[tuple[Hashable, Hashable, str]]: ...

    def _drawn_legend(self) -> list[str]: ...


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
    accepting = automaton._drawn_accepting()
    for q in states:
        attrs = {"label": _escape(automaton._drawn_label(q))}
        if q in accepting:
            attrs["shape"] = "doublecircle"
        graph.node(ids[q], **attrs)
    for i, q in enumerate(automaton._drawn_initial()):
        graph.node(f"__start{i}__", label="", shape="point", width="0.08")
        graph.edge(f"__start{i}__", ids[q])
    labels: dict[tuple[Hashable, Hashable], list[str]] = {}
    for q, target, label in automaton._drawn_edges():
        labels.setdefault((q, target), []).append(label)
    for (q, r), symbols in labels.items():
        graph.edge(ids[q], ids[r], label=_escape(", ".join(symbols)))
    lines = automaton._drawn_legend()
    if lines:
        legend = "\\l".join(_escape(line) for line in lines) + "\\l"
        graph.node("__legend__", label=legend, shape="box", style="rounded", fontsize="9")
    return graph


def has_dot() -> bool:
    return shutil.which("dot") is not None


def svg_or_none(automaton: Drawable) -> str | None:
    """SVG text for Jupyter, or ``None`` (plain repr) where ``dot`` is missing."""
    if not has_dot():
        return None
    return str(to_graphviz(automaton).pipe(format="svg").decode("utf-8"))


__all__ = ["Drawable", "has_dot", "svg_or_none", "text", "to_graphviz"]
