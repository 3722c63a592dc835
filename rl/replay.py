"""A replay memory of fixed size (a ring buffer of numpy arrays), seeded sampling."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


class ReplayMemory:
    """Inputs, actions, rewards, next inputs, terminal flags, durations and (for the
    masked baseline) the next state's action mask."""

    def __init__(self, capacity: int, input_size: int, n_actions: int) -> None:
        self.capacity = capacity
        self.inputs = np.zeros((capacity, input_size), np.float32)
        self.next_inputs = np.zeros((capacity, input_size), np.float32)
        self.actions = np.zeros(capacity, np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminals = np.zeros(capacity, np.bool_)
        self.durations = np.ones(capacity, np.float32)
        self.next_masks = np.ones((capacity, n_actions), np.bool_)
        self.position = 0
        self.size = 0
        self.filled_count = 0  # how many times the memory has been filled completely
        self.added = 0

    def add(
        self,
        inputs: NDArray[np.float32],
        action: int,
        reward: float,
        next_inputs: NDArray[np.float32],
        terminal: bool,
        duration: float,
        next_mask: NDArray[Any] | None = None,
    ) -> None:
        i = self.position
        self.inputs[i] = inputs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_inputs[i] = next_inputs
        self.terminals[i] = terminal
        self.durations[i] = duration
        if next_mask is not None:
            self.next_masks[i] = next_mask
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1
        if self.position == 0:
            self.filled_count += 1

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, NDArray[Any]]:
        index = rng.integers(0, self.size, size=batch_size)
        return {
            "inputs": self.inputs[index],
            "actions": self.actions[index],
            "rewards": self.rewards[index],
            "next_inputs": self.next_inputs[index],
            "terminals": self.terminals[index],
            "durations": self.durations[index],
            "next_masks": self.next_masks[index],
        }

    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "capacity": self.capacity,
            "inputs": self.inputs[:n].copy() if n < self.capacity else self.inputs.copy(),
            "next_inputs": self.next_inputs[:n].copy()
            if n < self.capacity
            else self.next_inputs.copy(),
            "actions": self.actions[:n].copy(),
            "rewards": self.rewards[:n].copy(),
            "terminals": self.terminals[:n].copy(),
            "durations": self.durations[:n].copy(),
            "next_masks": self.next_masks[:n].copy(),
            "position": self.position,
            "size": self.size,
            "filled_count": self.filled_count,
            "added": self.added,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n = state["size"]
        for name in (
            "inputs",
            "next_inputs",
            "actions",
            "rewards",
            "terminals",
            "durations",
            "next_masks",
        ):
            getattr(self, name)[:n] = state[name][:n]
        self.position, self.size = state["position"], n
        self.filled_count, self.added = state["filled_count"], state["added"]

    def statistics(self, env_columns: int | None = None, top: int = 5) -> dict[str, Any]:
        """What the memory holds (thesis Tables 9.5-9.14): distinct inputs, distinct
        environment states (the first ``env_columns`` entries of an input; the rest is
        the machine state), and the ``top`` most frequent environment states, each with
        its count over all machine states and the count of its most frequent input."""
        inputs = self.inputs[: self.size]
        columns = inputs.shape[1] if env_columns is None else env_columns
        rows, counts = np.unique(inputs, axis=0, return_counts=True)
        env_rows, env_index = np.unique(rows[:, :columns], axis=0, return_inverse=True)
        env_index = env_index.reshape(-1)
        env_counts = np.bincount(env_index, weights=counts, minlength=len(env_rows))
        best_single = np.zeros(len(env_rows), np.int64)
        np.maximum.at(best_single, env_index, counts)
        order = np.lexsort((np.arange(len(env_rows)), -env_counts))[:top]
        return {
            "size": int(self.size),
            "added": int(self.added),
            "distinct_inputs": len(rows),
            "distinct_env_states": len(env_rows),
            "top": [
                {
                    "env_state": [float(v) for v in env_rows[i]],
                    "count_all_machine_states": int(env_counts[i]),
                    "count_single_input": int(best_single[i]),
                }
                for i in order
            ],
        }
