"""A continuing task beyond the gantry cell: patrol A, B and C on a grid, forever.

The grid world knows nothing of the task; the reward machine (examples/machines/
patrol.rm, written in the DSL) does. Tabular Q-learning with adjusted CRM learns it,
and the learned trace's inf-set is checked against 𝓕.

Run: ``python examples/patrol.py [--episodes N] [--seed S]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from rewardmachines import check, load
from rl import QLearningConfig, RewardMachineEnv, greedy_episode, train_q_learning

MACHINE = Path(__file__).parent / "machines" / "patrol.rm"


class PatrolGrid(gym.Env[np.ndarray, int]):
    """A 5x5 grid; actions up, down, left, right; A, B, C in three corners."""

    SIZE = 5
    PLACES: ClassVar[dict[str, tuple[int, int]]] = {"at_a": (0, 0), "at_b": (0, 4), "at_c": (4, 4)}

    def __init__(self, horizon: int = 200) -> None:
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(0, 1, (self.SIZE * self.SIZE,), np.float32)
        self.action_space = gym.spaces.Discrete(4)

    def _obs(self) -> np.ndarray:
        obs = np.zeros(self.SIZE * self.SIZE, np.float32)
        obs[self.pos[0] * self.SIZE + self.pos[1]] = 1
        return obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.pos, self.t = (self.SIZE // 2, self.SIZE // 2), 0
        return self._obs(), {"pos": self.pos}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        dr, dc = ((-1, 0), (1, 0), (0, -1), (0, 1))[action]
        r, c = self.pos
        self.pos = (min(max(r + dr, 0), self.SIZE - 1), min(max(c + dc, 0), self.SIZE - 1))
        self.t += 1
        return self._obs(), 0.0, False, self.t >= self.horizon, {"pos": self.pos}


def labelling(u: str, s: Any, action: int, s_next: Any) -> set[str]:
    return {p for p, place in PatrolGrid.PLACES.items() if s_next["pos"] == place}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    machine = load(MACHINE)
    report = check(machine)
    print(f"{machine.name}: {'well-formed' if report.well_formed else 'NOT well-formed'}")
    env = RewardMachineEnv(
        PatrolGrid(), machine, labelling, mode="adjusted", crm="thesis", state_of=lambda o, i: i
    )
    config = QLearningConfig(episodes=args.episodes, gamma=0.95, epsilon_decay=0.97, seed=args.seed)
    table, metrics = train_q_learning(env, config)
    print(f"trained {len(metrics)} episodes; last return {metrics[-1]['return']:.0f}")
    result = greedy_episode(env, table, seed=args.seed + 10_000)
    laps = result["return"] / 3
    print(
        f"greedy episode: return {result['return']:.0f} ({laps:.1f} laps of A, B, C in 200 steps)"
    )
    print(f"inf-set of the trace's second half: {result['inf_set']}")
    print(f"meets the Muller condition 𝓕: {result['meets_muller']}")


if __name__ == "__main__":
    main()
