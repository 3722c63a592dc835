"""Atomic checkpoints: written to a temporary file beside the target, then renamed."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from rl.errors import RunDamaged


def save_atomic(state: dict[str, Any], path: str | Path) -> None:
    import torch  # on first use: importing it takes seconds, and --help needs none of it

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=target.name + ".", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            torch.save(state, handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as error:
        if os.path.exists(tmp):
            os.unlink(tmp)
        # a Ctrl-C inside torch.save surfaces as the RuntimeError of its half-written
        # zip file: it is still the user's abort, and the last checkpoint is whole
        if _interrupted(error):
            raise KeyboardInterrupt from None
        raise


def _interrupted(error: BaseException | None) -> bool:
    seen = 0
    while error is not None and seen < 20:
        if isinstance(error, KeyboardInterrupt):
            return True
        error, seen = error.__context__, seen + 1
    return False


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (a temporary file, then rename)."""
    target = Path(path)
    tmp = target.with_name(target.name + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(target)
    except BaseException:  # a Ctrl-C in between leaves no half-written file behind
        tmp.unlink(missing_ok=True)
        raise


class CheckpointDamaged(RunDamaged):
    """A file that :func:`save_atomic` wrote whole is no longer whole."""


def load(path: str | Path) -> dict[str, Any]:
    """What :func:`save_atomic` wrote; :class:`CheckpointDamaged` names a file that is
    empty, cut short or otherwise not a PyTorch file (rather than the reader's error)."""
    import torch

    source = Path(path)
    size = source.stat().st_size  # OSError (missing, unreadable) as it is
    if size == 0:
        raise CheckpointDamaged(f"{source} is empty (0 bytes): it was cut outside training")
    try:
        state: dict[str, Any] = torch.load(source, map_location="cpu", weights_only=False)
    except Exception as error:  # whatever a foreign or garbled pickle raises
        # save_atomic writes whole files only, so a file that reads as cut short or
        # garbled was changed after it was written (a copy cut off, a full disk)
        first = str(error).splitlines()[0].split(". ")[0] if str(error) else type(error).__name__
        raise CheckpointDamaged(
            f"{source} is damaged or cut short ({size:,} bytes): PyTorch cannot read it "
            f"({first}); checkpoints are written whole, so it was changed after training "
            "wrote it"
        ) from error
    return state
