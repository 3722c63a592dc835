"""Shared validation and formatting helpers for automata."""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import Any

from automata.errors import InvalidStateError, InvalidSymbolError

State = Hashable
Symbol = Hashable


class Frozen:
    """Instances refuse attribute assignment once constructed."""

    _frozen: bool = False

    def __setattr__(self, name: str, value: Any) -> None:
        if self._frozen:
            raise AttributeError(f"{type(self).__name__} is immutable")
        object.__setattr__(self, name, value)

    def _freeze(self) -> None:
        object.__setattr__(self, "_frozen", True)


def require_state(states: frozenset[State], state: State, where: str) -> None:
    if state not in states:
        raise InvalidStateError(f"{where}: unknown state {state!r}")


def require_symbol(alphabet: frozenset[Symbol], symbol: Symbol, where: str) -> None:
    if symbol not in alphabet:
        raise InvalidSymbolError(f"{where}: symbol {symbol!r} is not in the alphabet")


def require_word(alphabet: frozenset[Symbol], word: Iterable[Symbol]) -> None:
    for i, symbol in enumerate(word):
        require_symbol(alphabet, symbol, f"position {i} of the word")


def require_lasso(
    alphabet: frozenset[Symbol], prefix: Iterable[Symbol], cycle: Iterable[Symbol]
) -> None:
    for part, symbols in (("prefix", prefix), ("cycle", cycle)):
        for i, symbol in enumerate(symbols):
            require_symbol(alphabet, symbol, f"position {i} of the lasso's {part}")


def fresh_state(states: Iterable[State], base: str = "sink") -> str:
    """A state name not among ``states``."""
    taken = set(states)
    name, i = base, 0
    while name in taken:
        i += 1
        name = f"{base}{i}"
    return name


def sort_key(item: object) -> tuple[str, object]:
    """A total order on mixed hashables that does not depend on hash seeds."""
    if isinstance(item, frozenset | set):
        return ("frozenset", tuple(sorted(sort_key(x) for x in item)))
    if isinstance(item, tuple):
        return ("tuple", tuple(sort_key(x) for x in item))
    return (type(item).__name__, repr(item))
