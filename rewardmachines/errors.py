"""Errors of the reward-machine layer: part of the automata core's exception tree."""

from __future__ import annotations

from automata import AutomatonError, NondeterminismError


class RewardMachineError(AutomatonError):
    """A reward machine is malformed, or an operation on it cannot be carried out."""


class AssumeViolation(RewardMachineError, NondeterminismError):
    """A valuation breaks the machine's ``assume`` formula, so that guards disjoint
    under it both hold (also a :class:`NondeterminismError`: no single transition)."""


class DSLError(RewardMachineError):
    """Reward-machine text that cannot be read, located by file, line and column.

    ``str(error)`` is one line, ``path:line:column: message``; :meth:`excerpt` gives the
    offending source line with a caret under the column.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str = "<string>",
        line: int | None = None,
        column: int | None = None,
        source_line: str | None = None,
    ) -> None:
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.source_line = source_line
        where = path
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")

    def excerpt(self) -> str:
        """The source line and a caret under the error's column ('' when unknown)."""
        if self.source_line is None or self.column is None:
            return ""
        text = self.source_line.rstrip("\n").expandtabs(1)
        return f"    {text}\n    {' ' * (self.column - 1)}^"

    def with_path(self, path: str) -> DSLError:
        return DSLError(
            self.message,
            path=path,
            line=self.line,
            column=self.column,
            source_line=self.source_line,
        )
