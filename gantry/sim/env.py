"""Gymnasium environments of the gantry cell: ``gantry/Cell-v0`` (two grippers),
``gantry/RunningExample-v0`` (one gripper) and any cell a :class:`CellConfig` or a cell
file describes."""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from gantry.sim.cell import (
    ERROR_REASONS,
    OK,
    STATION_NAMES,
    CellState,
    GantryCell,
    Snapshot,
    action_names,
)
from gantry.sim.config import CellConfig

Observation = NDArray[np.float32]


def observation_labels(config: CellConfig, include_grippers: bool = True) -> list[str]:
    """The meaning of each observation entry, in order."""
    lay = config.layout
    labels = [f"location={p}" for p in lay.positions]
    if len(lay.products) == 1:
        labels.append("part_available")
    else:
        labels += [f"next_part={p.name}" for p in lay.products]
    if include_grippers:
        for g in range(config.grippers):
            labels += [f"gripper{g + 1}={c}" for c in lay.content_names]
    for i, station in enumerate(lay.station_names):
        labels += [f"station{station}={s}" for s in STATION_NAMES]
        products = lay.station_products[i]
        if len(products) > 1:
            labels += [f"station{station} holds {lay.products[k].name}" for k in products]
    return labels


class GantryEnv(gym.Env[Observation, int]):
    """The cell as a continuing task: ``terminated`` is always False; the episode's time
    limit (``config.episode_length``) sets ``truncated``.

    Observation (float32, see :func:`observation_labels`): one-hot location (4 in the
    thesis's cell), part available at the input (1; one-hot product at the head of the
    queue when there are several), one-hot content of each gripper (3 each; left out
    with ``include_grippers=False``, as in the reward-machine approaches), one-hot
    status of each station (4 each; and one-hot product on it where several products
    visit it). Actions: move to each position, load per gripper, unload per gripper,
    wait. Rewards: thesis Table 9.3 (``config.rewards``). ``info["action_mask"]``: the
    actions that are no error; with ``deadlock_guard``, also no load after which the
    cell is stuck for good (:func:`gantry.sim.cell.dead_end`).
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012 (Gymnasium's convention)

    def __init__(
        self,
        config: CellConfig | None = None,
        include_grippers: bool = True,
        render_mode: str | None = None,
        deadlock_guard: bool = False,
    ) -> None:
        self.config = config or CellConfig()
        self.include_grippers = include_grippers
        self.deadlock_guard = deadlock_guard
        self.render_mode = render_mode
        self.cell = GantryCell(self.config, seed=0)
        size = len(observation_labels(self.config, include_grippers))
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(size,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(self.config.n_actions)  # type: ignore[assignment]
        self.action_labels = action_names(self.config.grippers, self.config.positions)
        lay = self.config.layout
        self._radix = (len(lay.contents), len(lay.contents))
        # Which part a station holds matters to the key only where it may hold several.
        self._parts_matter = any(len(c) > 1 for c in lay.station_contents)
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
            "failures": self._stations_of(outcome.failures),
            "repairs": self._stations_of(outcome.repairs),
            "action_mask": entry.mask.copy(),
            "state": self._state(entry),
        }
        return entry.obs.copy(), outcome.reward, False, outcome.truncated, info

    def _stations_of(self, bits: int) -> tuple[str, ...]:
        if not bits:
            return ()
        names = self.config.layout.station_names
        return tuple(name for i, name in enumerate(names) if bits >> i & 1)

    def render(self) -> str | None:
        s = self.cell.state()
        names = self.config.layout.station_names
        stations = " ".join(f"{n}={status}" for n, status in zip(names, s.stations, strict=True))
        return (
            f"t={s.time:7.1f}s at {s.location:3s} {self.config.input}:{s.queue_length} "
            f"grippers={s.grippers} {stations} delivered={s.delivered}"
        )

    # ------------------------------------------------------------------ masks, replays
    def _key(self) -> int:
        c = self.cell
        heads, contents = self._radix
        key = c.location * heads + c.head
        for g in c.grippers:
            key = key * contents + g
        for status in c.stations:
            key = key * 4 + status
        if self._parts_matter:
            for part in c.parts:
                key = key * contents + part
        return key

    def _entry(self) -> _Entry:
        key = self._key()
        entry = self._entries.get(key)
        if entry is None:
            state = self.cell.state()
            entry = self._entries[key] = _Entry(
                self.encode(state),
                np.array(self.cell.action_mask(self.deadlock_guard), dtype=np.int8),
                state.location,
                state.part_available,
                state.grippers,
                state.stations,
                state.station_parts,
                state.next_part,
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
            entry.station_parts,
            entry.next_part,
        )

    def action_masks(self) -> NDArray[np.int8]:
        """1 for each action that is not an error now (sb3-contrib's convention; with
        ``deadlock_guard``, nor a load that leaves the cell stuck:
        :func:`gantry.sim.cell.dead_end`)."""
        return self._entry().mask.copy()

    def _observation(self) -> Observation:
        return self._entry().obs.copy()  # callers keep observations: each gets its own

    def encode(self, state: CellState) -> Observation:
        """The observation of a structured state."""
        lay = self.config.layout
        values = [float(state.location == p) for p in lay.positions]
        if len(lay.products) == 1:
            values.append(float(state.part_available))
        else:
            values += [float(state.next_part == p.name) for p in lay.products]
        if self.include_grippers:
            for content in state.grippers:
                values += [float(content == c) for c in lay.content_names]
        parts = state.station_parts or ("",) * len(state.stations)
        for i, status in enumerate(state.stations):
            values += [float(status == s) for s in STATION_NAMES]
            products = lay.station_products[i]
            if len(products) > 1:
                held = lay.product_of_content(parts[i])
                values += [float(held == k) for k in products]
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


class _Entry(NamedTuple):
    obs: Observation
    mask: NDArray[np.int8]
    location: str
    part_available: bool
    grippers: tuple[str, ...]
    stations: tuple[str, ...]
    station_parts: tuple[str, ...]
    next_part: str
