"""Words of valuations in text: ``{a,b} {} {c}`` (finite) and ``{a} ({b} {c,d})^w``.

Each valuation lists, in braces, the propositions that are true.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

from automata import Lasso
from rewardmachines.errors import DSLError
from rewardmachines.formulas import Valuation

_TOKEN = re.compile(r"\s*(?:(\{[^{}]*\})|(\()|(\)\s*\^\s*(?:w|ω|omega))|(\S))")


def parse_valuation_word(
    text: str, propositions: Sequence[str] | None = None, *, path: str = "--word"
) -> tuple[Valuation, ...] | Lasso:
    """Parse a finite word or a lasso of valuations; unknown propositions are errors
    when ``propositions`` is given."""
    prefix: list[Valuation] = []
    cycle: list[Valuation] | None = None
    closed = False
    pos = 0
    known = set(propositions) if propositions is not None else None

    def fail(message: str, column: int) -> DSLError:
        return DSLError(message, path=path, line=1, column=column, source_line=text)

    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None:  # only trailing whitespace is left
            break
        column = match.start(match.lastindex or 0) + 1
        braces, opening, closing, other = match.groups()
        if closed:
            raise fail("nothing may follow the cycle ')^w'", column)
        if braces is not None:
            valuation = _valuation(braces, column, known, fail)
            (prefix if cycle is None else cycle).append(valuation)
        elif opening is not None:
            if cycle is not None:
                raise fail("a lasso has one cycle '( ... )^w'", column)
            cycle = []
        elif closing is not None:
            if cycle is None:
                raise fail("')^w' without a matching '('", column)
            if not cycle:
                raise fail("the cycle of a lasso must not be empty", column)
            closed = True
        else:
            raise fail(
                f"unexpected {other!r}; a valuation is written in braces, like {{a,b}}", column
            )
        pos = match.end()
    if cycle is not None and not closed:
        raise fail("the cycle '(' is not closed with ')^w'", len(text) + 1)
    if cycle is not None:
        return Lasso(prefix, cycle)
    return tuple(prefix)


def _valuation(braces: str, column: int, known: set[str] | None, fail: object) -> Valuation:
    names = [n.strip() for n in braces[1:-1].split(",")]
    if names == [""]:
        return frozenset()
    for name in names:
        if not name:
            raise fail("empty proposition name in a valuation", column)  # type: ignore[operator]
        if known is not None and name not in known:
            raise fail(f"unknown proposition {name!r}", column + braces.find(name))  # type: ignore[operator]
    return frozenset(names)


def format_valuation_word(word: Iterable[Valuation] | Lasso) -> str:
    def one(v: Valuation) -> str:
        return "{" + ",".join(sorted(v)) + "}"

    if isinstance(word, Lasso):
        prefix = " ".join(one(v) for v in word.prefix)  # type: ignore[arg-type]
        cycle = " ".join(one(v) for v in word.cycle)  # type: ignore[arg-type]
        return f"{prefix} ({cycle})^w".lstrip()
    return " ".join(one(v) for v in word) or "ε"
