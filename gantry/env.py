"""Gymnasium environments of the gantry cell: ``gantry/Cell-v0`` (two grippers) and
``gantry/RunningExample-v0`` (one gripper)."""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from gantry.cell import ERROR_REASONS, OK, CellState, GantryCell, Snapshot, action_names
from gantry.config import POSITIONS, CellConfig

Observation = NDArray[np.float32]


def observation_labels(config: CellConfig, include_grippers: bool = True) -> list[str]:
    """The meaning of each observation entry, in order."""
    labels = [f"location={p}" for p in POSITIONS] + ["part_available"]
    if include_grippers:
        for g in range(config.grippers):
            labels += [f"gripper{g + 1}={c}" for c in ("empty", "unprocessed", "processed")]
    for station in ("A", "B"):
        labels += [f"station{station}={s}" for s in ("empty", "in_progress", "completed", "failed")]
    return labels


class GantryEnv(gym.Env[Observation, int]):
    """The cell as a continuing task: ``terminated`` is always False; the episode's time
    limit (``config.episode_length``) sets ``truncated``.

    Observation (float32, see :func:`observation_labels`): one-hot location (4), part
    available at IN (1), one-hot content of each gripper (3 each; left out with
    ``include_grippers=False``, as in the reward-machine approaches), one-hot status of
    stations A and B (4 each). Actions: move IN/A/B/OUT, load per gripper, unload per
    gripper, wait. Rewards: thesis Table 9.3.
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012 (Gymnasium's convention)

    def __init__(
        self,
        config: CellConfig | None = None,
        include_grippers: bool = True,
        render_mode: str | None = None,
    ) -> None:
        self.config = config or CellConfig()
        self.include_grippers = include_grippers
        self.render_mode = render_mode
        self.cell = GantryCell(self.config, seed=0)
        size = len(observation_labels(self.config, include_grippers))
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(size,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(self.config.n_actions)  # type: ignore[assignment]
        self.action_labels = action_names(self.config.grippers)
        # Per observable state (a small finite set): observation, mask, names.
        self._entries: dict[int, _Entry] = {}

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        self.cell.reset(int(self.np_random.integers(2**63 - 1)))
        entry = self._entry()
        return entry.obs.copy(), {"state": self._state(entry), "action_mask": entry.mask.copy()}

    def step(self, action: int) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        outcome = self.cell.step(int(action))
        entry = self._entry()
        info = {
            "duration": outcome.duration,
            "error": ERROR_REASONS[outcome.error] if outcome.error else None,
            "delivered": outcome.delivered,
            "failures": _STATIONS[outcome.failures],
            "repairs": _STATIONS[outcome.repairs],
            "action_mask": entry.mask.copy(),
            "state": self._state(entry),
        }
        return entry.obs.copy(), outcome.reward, False, outcome.truncated, info

    def render(self) -> str | None:
        s = self.cell.state()
        return (
            f"t={s.time:7.1f}s at {s.location:3s} IN:{s.queue_length} grippers={s.grippers} "
            f"A={s.stations[0]} B={s.stations[1]} delivered={s.delivered}"
        )

    # ------------------------------------------------------------------ masks, replays
    def _key(self) -> int:
        c = self.cell
        key = c.location * 2 + (c.queue > 0)
        for g in c.grippers:
            key = key * 3 + g
        return (key * 4 + c.stations[0]) * 4 + c.stations[1]

    def _entry(self) -> _Entry:
        key = self._key()
        entry = self._entries.get(key)
        if entry is None:
            state = self.cell.state()
            entry = self._entries[key] = _Entry(
                self.encode(state),
                np.array(self.cell.action_mask(), dtype=np.int8),
                state.location,
                state.part_available,
                state.grippers,
                state.stations,
            )
        return entry

    def _state(self, entry: _Entry) -> CellState:
        c = self.cell
        return CellState(
            c.time,
            entry.location,
            entry.part_available,
            c.queue,
            entry.grippers,
            entry.stations,
            c.delivered,
        )

    def action_masks(self) -> NDArray[np.int8]:
        """1 for each action that is not an error now (sb3-contrib's convention)."""
        return self._entry().mask.copy()

    def _observation(self) -> Observation:
        return self._entry().obs.copy()  # callers keep observations: each gets its own

    def encode(self, state: CellState) -> Observation:
        """The observation of a structured state."""
        values = [float(state.location == p) for p in POSITIONS] + [float(state.part_available)]
        if self.include_grippers:
            for content in state.grippers:
                values += [float(content == c) for c in ("empty", "unprocessed", "processed")]
        for status in state.stations:
            values += [float(status == s) for s in ("empty", "in_progress", "completed", "failed")]
        return np.array(values, dtype=np.float32)

    def snapshot(self) -> Snapshot:
        return self.cell.snapshot()

    def restore(self, snapshot: Snapshot) -> None:
        self.cell.restore(snapshot)

    def replay(
        self, snapshot: Snapshot, action: int, grippers: tuple[int, ...]
    ) -> tuple[Observation, float, dict[str, Any]]:
        """What ``action`` does from ``snapshot`` with the grippers set to ``grippers``
        (an exact counterfactual); the environment is left as it was before the call."""
        current = self.cell.snapshot()
        try:
            self.cell.restore(snapshot)
            self.cell.set_grippers(grippers)
            outcome = self.cell.step(int(action))
            obs = self._observation()
            info = {
                "duration": outcome.duration,
                "error": outcome.error != OK,
                "state": self.cell.state(),
            }
            return obs, outcome.reward, info
        finally:
            self.cell.restore(current)


_STATIONS: tuple[tuple[str, ...], ...] = ((), ("A",), ("B",), ("A", "B"))


class _Entry(NamedTuple):
    obs: Observation
    mask: NDArray[np.int8]
    location: str
    part_available: bool
    grippers: tuple[str, ...]
    stations: tuple[str, str]
