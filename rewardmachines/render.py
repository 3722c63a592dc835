"""Graphviz diagrams of reward machines (thesis 6.2 and 8.4 conventions).

States are circles, terminal states (F) double circles, an arrow points into u0;
δ_u edges are solid and labelled ``formula / reward`` in the thesis's simplified form
(non-negated propositions only), δ_f edges are dashed with reward 0, and each Muller
set of 𝓕 has a colour, explained in a legend.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import graphviz

from rewardmachines.errors import RewardMachineError
from rewardmachines.formulas import simplified_label, to_text

if TYPE_CHECKING:
    from rewardmachines.machine import RewardMachine, Transition

PALETTE = ("#cfe8ff", "#ffe0b3", "#d9f2d0", "#f7d0e4", "#e6dcf7", "#fff5b3")
FORMATS = ("svg", "png", "pdf", "dot")


def _edge_label(t: Transition, full_labels: bool) -> str:
    if t.otherwise:
        guard = "else"
    elif full_labels:
        guard = to_text(t.guard).replace("!", "¬").replace(" & ", " ∧ ").replace(" | ", " ∨ ")
    else:
        guard = simplified_label(t.guard)
    reward = int(t.reward) if t.reward.is_integer() else t.reward
    return f"{guard} / {reward}"


def to_graphviz(machine: RewardMachine, *, full_labels: bool = False) -> graphviz.Digraph:
    """The machine as a :class:`graphviz.Digraph` (render it, or read ``.source``)."""
    graph = graphviz.Digraph(name=machine.name or "reward_machine")
    graph.attr(rankdir="LR", fontname="Helvetica")
    graph.attr(
        "node",
        shape="circle",
        fontname="Helvetica",
        fontsize="11",
        style="filled",
        fillcolor="white",
    )
    graph.attr("edge", fontname="Helvetica", fontsize="9")
    ids = {u: f"u{i}" for i, u in enumerate(machine.states)}
    groups = sorted(machine.accepting, key=lambda g: sorted(machine.states.index(u) for u in g))
    colour = {g: PALETTE[i % len(PALETTE)] for i, g in enumerate(groups)}
    for u in machine.states:
        member_colours = [colour[g] for g in groups if u in g]
        attrs = {"label": _escape(_wrap(u))}
        if u in machine.terminal:
            attrs["shape"] = "doublecircle"
        if len(member_colours) == 1:
            attrs["fillcolor"] = member_colours[0]
        elif member_colours:
            attrs["style"] = "wedged"
            attrs["fillcolor"] = ":".join(member_colours)
        graph.node(ids[u], **attrs)
    graph.node("__start__", label="", shape="point", width="0.08")
    graph.edge("__start__", ids[machine.initial])
    for t in machine.transitions:
        attrs = {"label": _escape(_edge_label(t, full_labels))}
        if t.forwarding:
            attrs["style"] = "dashed"
        graph.edge(ids[t.source], ids[t.target], **attrs)
    terminal = ", ".join(sorted(machine.terminal, key=machine.states.index))
    rows = [(f"F = {{{_html(terminal)}}}", "white")]
    for i, g in enumerate(groups):
        members = ", ".join(sorted(g, key=machine.states.index))
        rows.append((f"ℱ{i + 1} = {{{_html(members)}}}", colour[g]))
    if machine.forwarding_transitions():
        rows.append(("dashed: forwarding δ_f (reward 0)", "white"))
    table = "".join(f'<tr><td align="left" bgcolor="{bg}">{text}</td></tr>' for text, bg in rows)
    graph.node(
        "__legend__",
        label=f'<<table border="0" cellborder="0" cellspacing="2">{table}</table>>',
        shape="box",
        style="rounded",
        fontsize="9",
    )
    return graph


def _wrap(name: str, width: int = 18) -> str:
    words, lines, current = name.split(" "), [], ""
    for word in words:
        if current and len(current) + 1 + len(word) > width:
            lines.append(current)
            current = word
        else:
            current = f"{current} {word}".strip()
    lines.append(current)
    return "\n".join(lines)


def _escape(label: str) -> str:
    """A backslash in a name is itself: DOT would read ``\\N`` as the node's id."""
    return label.replace("\\", "\\\\")


def _html(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def has_dot() -> bool:
    return shutil.which("dot") is not None


def render(machine: RewardMachine, output: str | Path, *, full_labels: bool = False) -> Path:
    """Write the diagram; the format follows the suffix (.svg, .png, .pdf or .dot).

    ``.dot`` needs nothing else; the other formats need Graphviz's ``dot`` program.
    """
    path = Path(output)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise RewardMachineError(
            f"{path}: unknown output format {path.suffix or '(none)'!r}; use one of "
            + ", ".join("." + f for f in FORMATS)
        )
    graph = to_graphviz(machine, full_labels=full_labels)
    if fmt == "dot":
        path.write_text(graph.source, encoding="utf-8")
        return path
    if not has_dot():
        raise RewardMachineError(
            f"rendering {path.name} needs Graphviz's 'dot' program, which is not installed "
            "(install it with 'apt-get install graphviz' or 'brew install graphviz'), "
            "or write a .dot file instead"
        )
    try:
        data = graph.pipe(format=fmt)
    except graphviz.ExecutableNotFound:  # pragma: no cover - raced with has_dot
        raise RewardMachineError(f"rendering {path.name} needs Graphviz's 'dot' program") from None
    path.write_bytes(data)
    return path


def svg_or_none(machine: RewardMachine) -> str | None:
    """SVG text for Jupyter, or ``None`` (plain repr) where ``dot`` is missing."""
    if not has_dot():
        return None
    return str(to_graphviz(machine).pipe(format="svg").decode("utf-8"))


__all__ = ["FORMATS", "has_dot", "render", "svg_or_none", "to_graphviz"]
