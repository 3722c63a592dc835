"""Finite words and ultimately periodic words (lassos) ``u v^ω``."""

from __future__ import annotations

import re
from collections.abc import Callable, Hashable, Iterable, Iterator
from typing import Final

from automata.errors import InvalidWordError

Symbol = Hashable
Word = tuple[Symbol, ...]

_OMEGA_SUFFIXES: Final = ("^w", "^ω", "^omega")
_TOKEN = re.compile(r"[^\s()^]+")


def _primitive_root(cycle: Word) -> Word:
    """The shortest ``r`` with ``cycle == r * k`` for some ``k``."""
    n = len(cycle)
    for size in range(1, n + 1):
        if n % size == 0 and cycle[:size] * (n // size) == cycle:
            return cycle[:size]
    return cycle


class Lasso:
    """The omega-word ``prefix cycle cycle cycle ...``, kept in a canonical normal form.

    The normal form has a primitive cycle and the shortest prefix, so equal omega-words
    compare and hash equal: ``Lasso(u, v) == Lasso(u + v, v) == Lasso(u, v + v)``.
    """

    __slots__ = ("_cycle", "_prefix")

    def __init__(self, prefix: Iterable[Symbol], cycle: Iterable[Symbol]) -> None:
        prefix_t = tuple(prefix)
        cycle_t = _primitive_root(tuple(cycle))
        if not cycle_t:
            raise InvalidWordError("the cycle of a lasso must not be empty")
        # Roll the cycle backwards into the prefix: u a (v' a)^ω == u (a v')^ω.
        while prefix_t and prefix_t[-1] == cycle_t[-1]:
            prefix_t = prefix_t[:-1]
            cycle_t = (cycle_t[-1], *cycle_t[:-1])
        self._prefix: Word = prefix_t
        self._cycle: Word = cycle_t

    @property
    def prefix(self) -> Word:
        return self._prefix

    @property
    def cycle(self) -> Word:
        return self._cycle

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Lasso):
            return NotImplemented
        return self._prefix == other._prefix and self._cycle == other._cycle

    def __hash__(self) -> int:
        return hash((self._prefix, self._cycle))

    def __repr__(self) -> str:
        return f"Lasso({self._prefix!r}, {self._cycle!r})"

    def __str__(self) -> str:
        try:
            return format_lasso(self)
        except InvalidWordError:
            return repr(self)

    def __getitem__(self, index: int) -> Symbol:
        """The symbol at position ``index`` (0-based) of the infinite word."""
        if index < 0:
            raise IndexError("an omega-word has no negative positions")
        if index < len(self._prefix):
            return self._prefix[index]
        return self._cycle[(index - len(self._prefix)) % len(self._cycle)]

    def take(self, n: int) -> Word:
        """The first ``n`` symbols."""
        return tuple(self[i] for i in range(n))

    def __iter__(self) -> Iterator[Symbol]:
        """Iterate the infinite word (never ends)."""
        yield from self._prefix
        while True:
            yield from self._cycle

    def symbols(self) -> frozenset[Symbol]:
        """Every symbol that occurs."""
        return frozenset(self._prefix) | frozenset(self._cycle)

    def infinity_set(self) -> frozenset[Symbol]:
        """The symbols that occur infinitely often."""
        return frozenset(self._cycle)

    def map(self, function: Callable[[Symbol], Symbol]) -> Lasso:
        """The lasso with ``function`` applied to every symbol."""
        return Lasso(map(function, self._prefix), map(function, self._cycle))


def format_word(word: Iterable[Symbol]) -> str:
    """Space-separated symbols; ``ε`` for the empty word."""
    tokens = [_format_token(s) for s in word]
    return " ".join(tokens) if tokens else "ε"


def format_lasso(lasso: Lasso) -> str:
    """The text notation ``u1 u2 (v1 v2)^w``."""
    cycle = " ".join(_format_token(s) for s in lasso.cycle)
    if lasso.prefix:
        return f"{format_word(lasso.prefix)} ({cycle})^w"
    return f"({cycle})^w"


def _format_token(symbol: Symbol) -> str:
    text = str(symbol)
    if not _TOKEN.fullmatch(text) or text == "ε":
        raise InvalidWordError(
            f"symbol {symbol!r} cannot be written in the lasso notation "
            "(it needs a non-empty text without spaces, parentheses or '^')"
        )
    return text


def parse_word(text: str) -> Word:
    """Parse space-separated symbols (``ε`` or an empty text is the empty word)."""
    stripped = text.strip()
    if stripped in ("", "ε"):
        return ()
    tokens = stripped.split()
    for column, token in _token_columns(text):
        if not _TOKEN.fullmatch(token):
            raise InvalidWordError(f"column {column}: unexpected {token!r} in a finite word")
    return tuple(tokens)


def parse_lasso(text: str) -> Lasso:
    """Parse ``u1 u2 (v1 v2)^w`` (also ``^ω``, ``^omega``) into a :class:`Lasso`."""
    stripped = text.rstrip()
    suffix = next((s for s in _OMEGA_SUFFIXES if stripped.endswith(s)), None)
    if suffix is None:
        raise InvalidWordError(
            f"a lasso ends in '(cycle)^w'; got {text!r} (column {len(stripped) + 1})"
        )
    body = stripped[: -len(suffix)].rstrip()
    if not body.endswith(")"):
        raise InvalidWordError(f"column {len(body) + 1}: expected ')' before '{suffix}'")
    open_at = body.rfind("(")
    if open_at < 0:
        raise InvalidWordError(f"column {len(body)}: ')' without a matching '('")
    prefix_text, cycle_text = body[:open_at], body[open_at + 1 : -1]
    for part, offset in ((prefix_text, 0), (cycle_text, open_at + 1)):
        for column, token in _token_columns(part):
            if not _TOKEN.fullmatch(token):
                raise InvalidWordError(f"column {offset + column}: unexpected {token!r}")
    cycle = tuple(cycle_text.split())
    if not cycle:
        raise InvalidWordError(f"column {open_at + 1}: the cycle of a lasso must not be empty")
    return Lasso(tuple(prefix_text.split()), cycle)


def _token_columns(text: str) -> Iterator[tuple[int, str]]:
    for match in re.finditer(r"\S+", text):
        yield match.start() + 1, match.group()


def run_lasso(
    initial: Hashable, step: Callable[[Hashable, Symbol], Hashable | None], word: Lasso
) -> Lasso | None:
    """The run of a deterministic ``step`` on ``word`` as a lasso of states (the state
    before each symbol), or ``None`` where ``step`` gives no next state. Only the states
    the run visits are stepped from."""
    states: list[Hashable] = []
    q: Hashable | None = initial
    for a in word.prefix:
        states.append(q)
        q = step(q, a)
        if q is None:
            return None
    first_seen: dict[Hashable, int] = {}
    while q not in first_seen:
        first_seen[q] = len(states)
        for a in word.cycle:
            states.append(q)
            q = step(q, a)
            if q is None:
                return None
    start = first_seen[q]
    return Lasso(states[:start], states[start:])
