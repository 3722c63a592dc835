"""Steps per second of the gantry simulator core and of ``env.step`` through Gymnasium,
under the random policy, on one core. Run: ``python benchmarks/bench_gantry.py``."""

from __future__ import annotations

import random
import time

import gymnasium as gym

import gantry  # noqa: F401  (registers the environments)
from gantry import CellConfig, GantryCell

STEPS = 300_000


def core_rate() -> float:
    rng = random.Random(0)
    actions = [rng.randrange(9) for _ in range(STEPS)]
    cell = GantryCell(CellConfig(), seed=1)
    start = time.perf_counter()
    for action in actions:
        if cell.step(action).truncated:
            cell.reset()
    return STEPS / (time.perf_counter() - start)


def env_rate() -> float:
    rng = random.Random(0)
    actions = [rng.randrange(9) for _ in range(STEPS)]
    env = gym.make("gantry/Cell-v0")
    env.reset(seed=1)
    start = time.perf_counter()
    for action in actions:
        if env.step(action)[3]:
            env.reset()
    return STEPS / (time.perf_counter() - start)


if __name__ == "__main__":
    print(f"simulator core: {core_rate():,.0f} steps/s")
    print(f"gymnasium.make('gantry/Cell-v0').step: {env_rate():,.0f} steps/s")
