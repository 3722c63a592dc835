"""The Gymnasium side of a deterministic grid world: the observation is the agent's
cell, the four actions move it (or not, into a wall), and the world pays no reward of
its own (a task's reward machine does); ``horizon`` steps make an episode (truncated)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

Cell = tuple[int, int]


class GridWorld(gym.Env[NDArray[np.float32], int]):
    """A grid of cells ``0..size`` in each coordinate; ``move(cell, action)`` gives the
    next cell for actions 0-3 (up, right, down, left)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(
        self, start: Cell, move: Callable[[Cell, int], Cell], size: int, horizon: int
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be at least 1, not {horizon}")
        self.start, self._move, self.horizon = start, move, horizon
        self.observation_space = gym.spaces.Box(0, size, (2,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(4)  # type: ignore[assignment]
        self.cell, self.t = start, 0

    def _obs(self) -> NDArray[np.float32]:
        return np.array(self.cell, dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self.cell, self.t = self.start, 0
        return self._obs(), {"cell": self.cell}

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0-3 (up, right, down, left), not {action!r}")
        self.cell = self._move(self.cell, int(action))
        self.t += 1
        return self._obs(), 0.0, False, self.t >= self.horizon, {"cell": self.cell}


class OneHotCell(gym.ObservationWrapper[NDArray[np.float32], int, NDArray[np.float32]]):
    """A grid world whose observation is a one-hot of the agent's cell instead of its
    coordinates (what a Q-network fits without having to learn the walls from (x, y));
    ``info["cell"]`` still names the cell, for the labelling
    (``RewardMachineEnv(..., state_of=cell_of)``)."""

    def __init__(self, env: GridWorld) -> None:
        super().__init__(env)
        self.side = int(env.observation_space.high[0]) + 1  # type: ignore[attr-defined]
        self.observation_space = gym.spaces.Box(0, 1, (self.side**2,), dtype=np.float32)

    def observation(self, observation: NDArray[np.float32]) -> NDArray[np.float32]:
        one_hot = np.zeros(self.side**2, np.float32)
        one_hot[int(observation[0]) * self.side + int(observation[1])] = 1.0
        return one_hot


def cell_of(observation: object, info: dict[str, Any]) -> Cell:
    """The cell a grid world's ``info`` names (for ``RewardMachineEnv``'s ``state_of``)."""
    cell: Cell = info["cell"]
    return cell
