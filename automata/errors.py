"""One exception tree for the automata core, rooted in :class:`AutomatonError`."""

from __future__ import annotations


class AutomatonError(Exception):
    """Base class of every error the automata core raises."""


class InvalidStateError(AutomatonError, ValueError):
    """A state is referenced that the automaton does not have."""


class InvalidArgumentError(AutomatonError, TypeError):
    """A constructor or method argument has the wrong shape (a row that is not a mapping,
    a condition that is not a :class:`Condition`, one state where a collection is due)."""


class InvalidSymbolError(AutomatonError, ValueError):
    """A symbol is used that is not in the automaton's alphabet."""


class NondeterminismError(AutomatonError, ValueError):
    """Two transitions leave one state on one symbol where one is allowed."""


class IncompleteError(AutomatonError, ValueError):
    """A transition that must exist is missing."""


class InvalidConditionError(AutomatonError, ValueError):
    """An acceptance condition is malformed (bad priority, unknown state, ...)."""


class InvalidWordError(AutomatonError, ValueError):
    """A word or lasso is malformed, or its text cannot be parsed."""


class ConversionError(AutomatonError):
    """A conversion cannot be carried out on this automaton (precondition or size)."""


class HOAError(AutomatonError, ValueError):
    """HOA text is malformed or uses a feature this reader does not support."""

    def __init__(self, message: str, *, line: int | None = None) -> None:
        self.line = line
        super().__init__(f"line {line}: {message}" if line is not None else message)


class LTLSyntaxError(AutomatonError, ValueError):
    """LTL text cannot be parsed; ``column`` (1-based) is where it goes wrong."""

    def __init__(self, message: str, *, column: int | None = None) -> None:
        self.column = column
        super().__init__(f"column {column}: {message}" if column is not None else message)
