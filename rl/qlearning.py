"""Tabular Q-learning with counterfactual experiences (original and adjusted CRM)."""

from __future__ import annotations

import random
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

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
    target = e.reward
    if not e.terminal:
        discount = config.gamma**e.duration if config.time_discount else config.gamma
        target += discount * float(np.max(table.row(e.next_observation, e.next_machine)))
    row = table.row(e.observation, e.machine)
    row[e.action] += config.alpha * (target - row[e.action])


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
