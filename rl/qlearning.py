"""Tabular Q-learning with counterfactual experiences (original and adjusted CRM):
``train_q_learning`` for small examples, and :class:`TabularLearner`, a learner of
:class:`rl.trainer.Trainer`'s loop (model selection, checkpoints, metrics) for the
experiments."""

from __future__ import annotations

import random
import zipfile
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from rl.errors import RunDamaged
from rl.learner import Learner, Rows
from rl.tabular import q_step
from rl.wrapper import Experience, RewardMachineEnv


def _key(observation: NDArray[np.float32]) -> Hashable:
    return observation.tobytes()


@dataclass
class QLearningConfig:
    episodes: int = 300
    alpha: float = 0.5
    gamma: float = 0.99
    #: Discount by gamma ** duration (the thesis's time discount) instead of gamma.
    time_discount: bool = True
    epsilon: float = 1.0
    epsilon_decay: float = 0.98
    min_epsilon: float = 0.01
    #: Learn from every non-terminal machine state's experience (needs env.crm set).
    use_crm: bool = True
    seed: int = 0


@dataclass
class QTable:
    n_actions: int
    values: dict[tuple[Hashable, int], NDArray[np.float64]] = field(default_factory=dict)

    def row(self, observation: NDArray[np.float32], machine: int) -> NDArray[np.float64]:
        key = (_key(observation), machine)
        if key not in self.values:
            self.values[key] = np.zeros(self.n_actions)
        return self.values[key]

    def greedy(self, observation: NDArray[np.float32], machine: int) -> int:
        return int(np.argmax(self.row(observation, machine)))


def q_update(table: QTable, e: Experience, config: QLearningConfig) -> None:
    discount = config.gamma**e.duration if config.time_discount else config.gamma
    future = None
    if not e.terminal:
        future = float(np.max(table.row(e.next_observation, e.next_machine)))
    q_step(table.row(e.observation, e.machine), e.action, e.reward, future, discount, config.alpha)


def train_q_learning(
    env: RewardMachineEnv,
    config: QLearningConfig,
    on_episode: Callable[[int, dict[str, Any]], None] | None = None,
) -> tuple[QTable, list[dict[str, Any]]]:
    """Train; returns the table and per-episode metrics (return, steps, experiences)."""
    rng = random.Random(config.seed)
    assert env.action_space.n is not None  # type: ignore[attr-defined]
    table = QTable(int(env.action_space.n))  # type: ignore[attr-defined]
    epsilon = config.epsilon
    metrics: list[dict[str, Any]] = []
    experiences = 0
    for episode in range(config.episodes):
        env.reset(seed=config.seed * 100_003 + episode)
        total, steps, done = 0.0, 0, False
        while not done:
            u = env.machine_index[env.u]
            env_obs = env.env_observation
            if rng.random() < epsilon:
                action = rng.randrange(table.n_actions)
            else:
                action = table.greedy(env_obs, u)
            _, reward, terminated, truncated, info = env.step(action)
            batch = (
                info["experiences"]
                if config.use_crm and "experiences" in info
                else [env.real_experience(env_obs, action, reward, env.env_observation, info)]
            )
            for e in batch:
                q_update(table, e, config)
            experiences += len(batch)
            total += reward
            steps += 1
            done = terminated or truncated
        epsilon = max(config.min_epsilon, epsilon * config.epsilon_decay)
        record = {
            "episode": episode,
            "return": total,
            "steps": steps,
            "experiences": experiences,
            "epsilon": epsilon,
        }
        metrics.append(record)
        if on_episode is not None:
            on_episode(episode, record)
    return table, metrics


def greedy_episode(env: RewardMachineEnv, table: QTable, seed: int) -> dict[str, Any]:
    """One episode acting greedily; returns the return, steps and the trace's verdict."""
    env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    while not done:
        action = table.greedy(env.env_observation, env.machine_index[env.u])
        _, reward, terminated, truncated, _ = env.step(action)
        total += reward
        steps += 1
        done = terminated or truncated
    meets, inf = env.meets_muller_condition()
    return {"return": total, "steps": steps, "meets_muller": meets, "inf_set": sorted(inf)}


class TabularLearner(Learner):
    """SMDP Q-learning (``gamma ** duration``) with the same experiences as the DQN,
    counterfactual ones included, on a finite observation space: a table with one row
    of Q-values per observed network input, updated as each experience comes
    (:func:`rl.tabular.q_step`). ``config.alpha`` is the step size; epsilon must fall
    per action (``epsilon_decay_actions`` > 0), as there is no replay memory to wait for.
    """

    model_file: ClassVar[str] = "application_model.npz"

    def start(self) -> None:
        config = self.config
        if config.epsilon_decay_actions <= 0:
            raise ValueError("the tabular learner needs epsilon_decay_actions > 0")
        if not 0 < config.alpha <= 1:
            raise ValueError(f"alpha must be in (0, 1], not {config.alpha}")
        self.table: dict[bytes, NDArray[np.float64]] = {}
        self.application_table: dict[bytes, NDArray[np.float64]] = {}
        self.updates = 0
        self._zeros = np.zeros(self.n_actions)

    def _row(self, x: NDArray[np.float32]) -> NDArray[np.float64]:
        key = x.tobytes()
        row = self.table.get(key)
        if row is None:
            row = self.table[key] = np.zeros(self.n_actions)
        return row

    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        return np.stack(
            [self.table.get(np.asarray(x, np.float32).tobytes(), self._zeros) for x in inputs]
        ).astype(np.float32)

    def add(
        self, rows: Rows, experts: NDArray[np.int64] | None, masks: NDArray[np.bool_] | None
    ) -> None:
        c = self.config
        for x, a, r, nx, terminal, d in zip(*rows, strict=True):
            discount = c.gamma ** float(d) if c.time_discount else c.gamma
            future = None if terminal else float(self._row(nx).max())
            q_step(self._row(x), int(a), float(r), future, discount, c.alpha)
        self.updates += len(rows[1])

    def restart(self, seed: int) -> None:
        self.table = {}  # a table starts at zeros whatever the seed

    def keep(self) -> None:
        self.application_table = {k: v.copy() for k, v in self.table.items()}

    def snapshot(self) -> dict[bytes, NDArray[np.float64]]:
        return {k: v.copy() for k, v in self.table.items()}

    def restore(self, snapshot: Any) -> None:
        self.table = {k: np.array(v) for k, v in snapshot.items()}

    def save(self, folder: Path) -> None:
        save_table(
            self.application_table, self.input_size, self.n_actions, folder / self.model_file
        )

    @property
    def experiences(self) -> int:
        return self.updates

    def state(self) -> dict[str, Any]:
        return {
            "table": {k: v.copy() for k, v in self.table.items()},
            "application_table": {k: v.copy() for k, v in self.application_table.items()},
            "updates": self.updates,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.table = {k: np.array(v) for k, v in state["table"].items()}
        self.application_table = {k: np.array(v) for k, v in state["application_table"].items()}
        self.updates = state["updates"]


class TableModel:
    """A saved Q-table: Q-values of a network input (zeros where never seen)."""

    def __init__(self, inputs: NDArray[np.float32], values: NDArray[np.float64]) -> None:
        self.rows = {x.tobytes(): v for x, v in zip(inputs, values, strict=True)}
        self.zeros = np.zeros(values.shape[1])

    def values_of(self, x: NDArray[Any]) -> NDArray[np.float64]:
        row: NDArray[np.float64] = self.rows.get(np.asarray(x, np.float32).tobytes(), self.zeros)
        return row

    def __len__(self) -> int:
        return len(self.rows)


def save_table(
    table: dict[bytes, NDArray[np.float64]], input_size: int, n_actions: int, path: Path
) -> None:
    """Write a Q-table as ``inputs`` and ``values`` arrays (atomically)."""
    keys = sorted(table)
    inputs = np.array([np.frombuffer(k, np.float32) for k in keys], np.float32)
    values = np.array([table[k] for k in keys]).reshape(len(keys), n_actions)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        np.savez(handle, inputs=inputs.reshape(len(keys), input_size), values=values)
    tmp.replace(path)


def load_table(path: Path) -> TableModel:
    """A table written by :func:`save_table`; :class:`RunDamaged` names a file that is
    not one."""
    try:
        with np.load(path) as data:
            return TableModel(data["inputs"], data["values"])
    except OSError:
        if not path.exists():
            raise
        raise RunDamaged(f"{path} is not a Q-table: numpy cannot read it") from None
    except (KeyError, ValueError, TypeError, zipfile.BadZipFile) as error:
        raise RunDamaged(f"{path} is not a Q-table: {error}") from error
