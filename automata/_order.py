"""How states and symbols sort and read: a total order on mixed hashables and their text
(a leaf module: every other one may import it)."""

from __future__ import annotations

from collections.abc import Hashable, Iterable


def sort_key(item: object) -> tuple[str, object]:
    """A total order on mixed hashables that does not depend on hash seeds."""
    if isinstance(item, frozenset | set):
        return ("frozenset", tuple(sorted(sort_key(x) for x in item)))
    if isinstance(item, tuple):
        return ("tuple", tuple(sort_key(x) for x in item))
    return (type(item).__name__, repr(item))


def text(item: object) -> str:
    """A state or symbol as it is drawn: sets with their members sorted."""
    if isinstance(item, frozenset | set):
        return "{" + ",".join(sorted(text(x) for x in item)) + "}"
    if isinstance(item, tuple):
        return "(" + ", ".join(text(x) for x in item) + ")"
    return str(item)


def set_text(states: Iterable[Hashable]) -> str:
    """A set of states as a legend writes it: ``{a, b}``, sorted."""
    return "{" + ", ".join(text(q) for q in sorted(states, key=sort_key)) + "}"
