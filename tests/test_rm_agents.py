"""The reward-machine learners (QL, CRM, HRM, each with shaping) on a tiny world whose
optimum is known, and the laws of the machine's shaping."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from rewardmachines.dsl import parse
from rl.rm_agents import LEARNERS, AgentConfig, greedy_episode, train
from rl.shaping import machine_values, potentials, shaped
from rl.wrapper import RewardMachineEnv

KEY_DOOR = """
name "fetch the key at the right end, then open the door at the left end"
propositions key, door
states find_key, find_door, open
initial find_key
terminal open
assume !(key & door)
find_key -> find_door : key / 0
find_key -> find_key : else / 0
find_door -> open : door / 1
find_door -> find_door : else / 0
"""


class Corridor(gym.Env[np.ndarray, int]):
    """Cells 0..4, start at 1; actions left, right; the door at 0, the key at 4."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(0, 4, (1,), np.float32)
        self.action_space = gym.spaces.Discrete(2)
        self.cell, self.t = 1, 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.cell, self.t = 1, 0
        return np.array([self.cell], np.float32), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.cell = min(max(self.cell + (1 if action else -1), 0), 4)
        self.t += 1
        return np.array([self.cell], np.float32), 0.0, False, self.t >= 50, {}


def corridor_labels(u: str, s: Any, a: int, s_next: Any) -> set[str]:
    return {"key"} if s_next[0] == 4 else {"door"} if s_next[0] == 0 else set()


@pytest.mark.parametrize("learner", LEARNERS)
def test_each_learner_finds_the_known_optimum(learner: str) -> None:
    """Key at 4 (three steps right), then the door at 0 (four steps left): 7 steps."""
    machine = parse(KEY_DOOR)
    crm = "thesis" if learner.startswith("crm") else None
    env = RewardMachineEnv(Corridor(), machine, corridor_labels, mode="original", crm=crm)
    config = AgentConfig(learner=learner, steps=6000, seed=3)
    training = train(env, config)
    assert sum(e.length for e in training.episodes) == 6000
    episode = greedy_episode(env, training, config, seed=0)
    assert (episode.reward, episode.length) == (1.0, 7)


def test_crm_needs_counterfactual_experiences() -> None:
    env = RewardMachineEnv(Corridor(), parse(KEY_DOOR), corridor_labels, mode="original")
    with pytest.raises(ValueError, match="crm learners need"):
        train(env, AgentConfig(learner="crm"))


@pytest.mark.parametrize(
    ("field", "value"), [("learner", "sarsa"), ("steps", 0), ("lr", 0.0), ("epsilon", 1.5)]
)
def test_bad_settings_are_refused(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field if field != "learner" else "unknown learner"):
        AgentConfig(**{field: value})  # type: ignore[arg-type]


def test_machine_values_by_value_iteration() -> None:
    machine = parse(KEY_DOOR)
    values = machine_values(machine, 0.9)
    assert values == pytest.approx({"find_key": 0.9, "find_door": 1.0, "open": 0.0})
    assert potentials(machine, 0.9) == pytest.approx(
        {"find_key": -0.9, "find_door": -1.0, "open": 0.0}
    )


def test_shaping_telescopes_along_any_run() -> None:
    """Potential-based shaping adds, along a run from u0 into F, exactly
    sum_t gamma^t (gamma Phi(u_t+1) - Phi(u_t)) = -Phi(u0): the same for every run, so
    the optimal policies stay optimal."""
    machine = parse(KEY_DOOR)
    phi, gamma = potentials(machine, 0.9), 0.9
    rng = np.random.default_rng(0)
    for _ in range(20):
        u, discount, added = machine.initial, 1.0, 0.0
        while u not in machine.terminal:
            label = rng.choice([set(), {"key"}, {"door"}])
            taken = machine.delta(u, label)
            assert taken is not None
            v, r = taken
            added += discount * (shaped(r, phi[u], phi[v], gamma) - r)
            u, discount = v, discount * gamma
        assert added == pytest.approx(-phi[machine.initial])


def test_snapshots_are_taken_every_so_many_steps() -> None:
    machine = parse(KEY_DOOR)
    env = RewardMachineEnv(Corridor(), machine, corridor_labels, mode="original", crm="thesis")
    seen: list[tuple[int, int]] = []
    train(
        env,
        AgentConfig(learner="crm", steps=2500),
        every=1000,
        on_tick=lambda steps, training: seen.append((steps, len(training.table))),
    )
    assert [s for s, _ in seen] == [1000, 2000] and all(rows > 0 for _, rows in seen)
    with pytest.raises(ValueError, match="every must be positive"):
        train(env, AgentConfig(learner="crm"), every=10)


def test_the_dqn_shapes_the_machine_reward_of_every_experience(tmp_path: Any) -> None:
    """With shaping_gamma the DQN (and the tabular trainer on its loop) learns from
    r + gamma**duration * Phi(u') - Phi(u), on a non-gantry world (the office)."""
    from rl.domains import office
    from rl.dqn import DQNConfig
    from rl.trainer import Trainer

    machine = office.office_machine("coffee")
    env = RewardMachineEnv(
        office.OfficeWorld(horizon=60), machine, office.labelling, mode="original", crm="thesis"
    )
    config = DQNConfig(
        episodes=3, memory_size=2000, min_replay=50, batch_size=16, shaping_gamma=0.9, seed=1
    )
    trainer = Trainer(env, config, tmp_path / "dqn")
    env.reset(seed=0)
    _, _, _, _, info = env.step(3)
    _, _, rewards, _, _, durations = trainer.experience_rows(info)
    assert len(durations) == len(rewards) == len(env.machine_states)
    phi = potentials(machine, 0.9)
    for e, r in zip(info["experiences"], rewards, strict=True):
        after = 0.0 if e.next_machine < 0 else phi[env.machine_states[e.next_machine]]
        expected = e.reward + 0.99**e.duration * after - phi[env.machine_states[e.machine]]
        assert r == pytest.approx(expected, abs=1e-6)
    trainer.train()
    assert trainer.episode == 3
    with pytest.raises(ValueError, match="not the basic approach"):
        Trainer(env, DQNConfig(approach="basic", shaping_gamma=0.9), tmp_path / "basic")
    with pytest.raises(ValueError, match="shaping_gamma must be in"):
        Trainer(env, DQNConfig(shaping_gamma=1.5), tmp_path / "bad")
