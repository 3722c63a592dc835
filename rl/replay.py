"""A replay memory of fixed size (a ring buffer of numpy arrays), seeded sampling."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


class ReplayMemory:
    """Inputs, actions, rewards, next inputs, terminal flags, durations, (for the
    masked baseline) the next state's action mask and (for learning from
    demonstrations) the demonstrator's action in the input's state, -1 where none."""

    def __init__(self, capacity: int, input_size: int, n_actions: int) -> None:
        if capacity < 1:
            raise ValueError(f"a replay memory needs a capacity of at least 1, not {capacity}")
        self.capacity = capacity
        n = input_size
        # One row per experience, so that a batch is one gather: inputs, next inputs,
        # action, reward, terminal (0/1), duration. The named fields are views.
        self.rows = np.zeros((capacity, 2 * n + 4), np.float32)
        self.inputs = self.rows[:, :n]
        self.next_inputs = self.rows[:, n : 2 * n]
        self.actions = self.rows[:, 2 * n]
        self.rewards = self.rows[:, 2 * n + 1]
        self.terminals = self.rows[:, 2 * n + 2]
        self.durations = self.rows[:, 2 * n + 3]
        self.durations[:] = 1.0
        self.next_masks = np.ones((capacity, n_actions), np.bool_)
        self.experts = np.full(capacity, -1, np.int64)
        self._n = n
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
        expert: int = -1,
    ) -> None:
        i = self.position
        self.experts[i] = expert
        self.inputs[i] = inputs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_inputs[i] = next_inputs
        self.terminals[i] = terminal
        self.durations[i] = duration
        self.next_masks[i] = True if next_mask is None else next_mask
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1
        if self.position == 0:
            self.filled_count += 1

    def add_many(
        self,
        inputs: NDArray[np.float32],
        actions: NDArray[np.int64],
        rewards: NDArray[np.float32],
        next_inputs: NDArray[np.float32],
        terminals: NDArray[np.bool_],
        durations: NDArray[np.float32],
        experts: NDArray[np.int64] | None = None,
        next_masks: NDArray[np.bool_] | None = None,
    ) -> None:
        """Add ``len(actions)`` experiences at once (rows in order, as ``add`` would)."""
        k = len(actions)
        if k > self.capacity:
            raise ValueError(f"{k} experiences do not fit a memory of {self.capacity}")
        i = self.position
        first = min(k, self.capacity - i)
        for lo, hi, src in ((i, i + first, slice(0, first)), (0, k - first, slice(first, k))):
            if hi <= lo:
                continue
            self.inputs[lo:hi] = inputs[src]
            self.actions[lo:hi] = actions[src]
            self.rewards[lo:hi] = rewards[src]
            self.next_inputs[lo:hi] = next_inputs[src]
            self.terminals[lo:hi] = terminals[src]
            self.durations[lo:hi] = durations[src]
            self.experts[lo:hi] = -1 if experts is None else experts[src]
            self.next_masks[lo:hi] = True if next_masks is None else next_masks[src]
        self.position = (i + k) % self.capacity
        self.size = min(self.size + k, self.capacity)
        self.added += k
        self.filled_count += (i + k) // self.capacity

    def sample(
        self, batch_size: int, rng: np.random.Generator, masks: bool = True
    ) -> dict[str, NDArray[Any]]:
        """A batch drawn uniformly with replacement; ``masks=False`` leaves out the next
        states' action masks (only the masked baseline needs them)."""
        index = rng.integers(0, self.size, size=batch_size)
        rows = self.rows.take(index, axis=0)
        n = self._n
        batch: dict[str, NDArray[Any]] = {
            "inputs": rows[:, :n],
            "actions": rows[:, 2 * n].astype(np.int64),
            "rewards": rows[:, 2 * n + 1],
            "next_inputs": rows[:, n : 2 * n],
            "terminals": rows[:, 2 * n + 2] > 0.5,
            "durations": rows[:, 2 * n + 3],
            "experts": self.experts[index],
        }
        if masks:
            batch["next_masks"] = self.next_masks[index]
        return batch

    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "capacity": self.capacity,
            "rows": self.rows[:n].copy(),
            "next_masks": self.next_masks[:n].copy(),
            "experts": self.experts[:n].copy(),
            "position": self.position,
            "size": self.size,
            "filled_count": self.filled_count,
            "added": self.added,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n = state["size"]
        if state["rows"].shape[1:] != self.rows.shape[1:] or n > self.capacity:
            raise ValueError(
                f"a memory of {n} rows of {state['rows'].shape[1:]} does not fit this one "
                f"({self.capacity} rows of {self.rows.shape[1:]})"
            )
        self.rows[:n] = state["rows"][:n]
        self.next_masks[:n] = state["next_masks"][:n]
        # checkpoints from before demonstrations hold none
        self.experts[:n] = state["experts"][:n] if "experts" in state else -1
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
