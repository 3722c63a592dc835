"""The one tabular Q-learning step, shared by every tabular learner."""

from __future__ import annotations

from typing import Any, Protocol


class Row(Protocol):
    """One state's action values: a list or a numpy row."""

    def __getitem__(self, action: int, /) -> Any: ...

    def __setitem__(self, action: int, value: Any, /) -> None: ...


def q_step(
    row: Row,
    action: int,
    reward: float,
    future: float | None,
    discount: float,
    alpha: float,
) -> None:
    """Move ``row[action]`` by ``alpha`` of the way to ``reward + discount * future``
    (``future``: the best value of the next state; None where the step is terminal)."""
    target = reward if future is None else reward + discount * future
    row[action] += alpha * (target - row[action])
