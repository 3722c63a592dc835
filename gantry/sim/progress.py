"""Progress of the long commands: a tqdm bar with rate and ETA on a terminal, plain
periodic lines elsewhere (a log file, CI), nothing when switched off."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TextIO

#: Units counted in whole numbers; others (seconds, hours) are shown to one decimal.
COUNTED = ("episode", "point")
#: tqdm's default bar with the amounts to one decimal ("3.2/18.0 h", not 3.19999...).
MEASURED = "{l_bar}{bar}| {n:.1f}/{total:.1f} {unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


class Progress:
    """``update(n, line)`` after each unit of work: on a terminal the bar advances and
    shows ``postfix``; elsewhere ``line()`` is printed every ``every`` units (and on the
    last). ``every=0`` switches both off."""

    def __init__(
        self,
        total: float | None,
        *,
        unit: str,
        description: str,
        every: int,
        stream: TextIO | None = None,
        terminal: bool | None = None,
    ) -> None:
        self.stream = stream or sys.stderr
        self.every = every
        self.count = 0
        on_terminal = self.stream.isatty() if terminal is None else terminal
        self.bar: Any = None
        if every and on_terminal:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total,
                unit=unit,
                desc=description,
                file=self.stream,
                dynamic_ncols=True,
                leave=True,
                bar_format=None if unit in COUNTED else MEASURED,
            )

    def update(
        self,
        advance: float = 1,
        line: Callable[[], str] | None = None,
        postfix: dict[str, Any] | None = None,
        last: bool = False,
    ) -> None:
        self.count += 1
        if self.bar is not None:
            if postfix:
                self.bar.set_postfix(postfix, refresh=False)
            self.bar.update(advance)
        elif self.every and line is not None and (self.count % self.every == 0 or last):
            print(line(), file=sys.stdout, flush=True)

    def write(self, text: str) -> None:
        """A line that does not break the bar."""
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
