"""Gradient steps per second of the DQN train step: the numpy step (rl.mlp) against the
eager PyTorch step it replaced (rl.torch_reference), in one run, on one core, with the
thesis's network and batch (4 hidden layers of 32, batch 288, MSE, target net,
gamma ** duration). Also actions per second of the whole training loop.

Run: ``python benchmarks/bench_train_step.py`` (``make bench`` runs it).
"""

from __future__ import annotations

import time

import numpy as np
import torch

from gantry.experiments.training import make_env
from rl import DQNConfig, DQNLearner, Trainer
from rl.torch_reference import TorchReference

STEPS = 3000


def filled_trainer(config: DQNConfig, out: str) -> Trainer:
    """A trainer whose memory holds real experiences of the cell (random actions)."""
    trainer = Trainer(make_env("adjusted"), config, out)
    assert isinstance(trainer.learner, DQNLearner)
    env, rng = trainer.env, np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    while trainer.learner.memory.size < 20_000:
        action = int(rng.integers(9))
        next_obs, reward, terminated, truncated, info = env.step(action)
        trainer.remember(obs, action, float(reward), next_obs, info, terminated)
        obs = next_obs
        if truncated:
            obs, info = env.reset()
    return trainer


def rate(step: object, steps: int = STEPS) -> float:
    for _ in range(200):  # warm up
        step()  # type: ignore[operator]
    start = time.perf_counter()
    for _ in range(steps):
        step()  # type: ignore[operator]
    return steps / (time.perf_counter() - start)


def main() -> None:
    import tempfile

    torch.set_num_threads(1)
    config = DQNConfig()
    with tempfile.TemporaryDirectory() as out:
        trainer = filled_trainer(config, out)
        assert isinstance(trainer.learner, DQNLearner)
        reference = TorchReference(trainer.learner.q, config)
        batch_rng = np.random.default_rng(1)

        def torch_step() -> None:
            reference.train_step(trainer.learner.memory.sample(config.batch_size, batch_rng))

        eager = rate(torch_step)
        fast = rate(trainer.learner.train_step)
        print(f"eager PyTorch train step: {eager:8,.0f} gradient steps/s")
        print(f"numpy train step:         {fast:8,.0f} gradient steps/s")
        print(f"ratio: {fast / eager:.2f}x")
        # The whole loop (acting, the cell, CRM, memory, learning) once learning runs.
        loop = Trainer(make_env("adjusted"), DQNConfig(min_replay=2_000, episodes=40), out + "/l")
        loop.train(episodes=10)
        start, actions = time.perf_counter(), loop.actions_total
        steps = loop.learner.gradient_steps
        loop.train(episodes=40)
        seconds = time.perf_counter() - start
        print(
            f"training loop: {(loop.actions_total - actions) / seconds:,.0f} actions/s, "
            f"{(loop.gradient_steps - steps) / seconds:,.0f} gradient steps/s"
        )


if __name__ == "__main__":
    main()
