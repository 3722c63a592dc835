"""The reward-machine learners on Q-networks (rl.deep_agents): each finds the known
optimum of a tiny world where the order of subgoals matters, HRM's option experiences
follow its definition, shaping adds the potential difference, and a saved state
continues exactly as an uninterrupted run."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rewardmachines.dsl import parse
from rl.deep_agents import LEARNERS, DeepAgent, DeepConfig
from rl.shaping import potentials
from rl.wrapper import RewardMachineEnv
from tests.test_rm_agents import Corridor

#: Visit both ends of the corridor (cells 0..4, start at 1), in either order: left
#: first takes 1 + 4 = 5 steps, right first 3 + 4 = 7; so the controller of HRM must
#: choose the option to ``left_done`` in ``start``.
BOTH_ENDS = """
name "both ends of the corridor, in either order"
propositions left, right
states start, left_done, right_done, both
initial start
terminal both
assume !(left & right)
start -> left_done : left / 0
start -> right_done : right / 0
start -> start : else / 0
left_done -> both : right / 1
left_done -> left_done : else / 0
right_done -> both : left / 1
right_done -> right_done : else / 0
"""


def ends(u: str, s: Any, a: int, s_next: Any) -> set[str]:
    return {"right"} if s_next[0] == 4 else {"left"} if s_next[0] == 0 else set()


def corridor_env(learner: str = "crm") -> RewardMachineEnv:
    crm = "thesis" if learner.startswith("crm") else None
    machine = parse(BOTH_ENDS)
    return RewardMachineEnv(Corridor(), machine, ends, mode="original", crm=crm)


def small(learner: str, **changes: Any) -> DeepConfig:
    settings: dict[str, Any] = {"steps": 3000, "learning_starts": 200, "batch_size": 16}
    return DeepConfig(learner=learner, seed=0, **{**settings, **changes})


@pytest.mark.slow
@pytest.mark.parametrize("learner", LEARNERS)
def test_each_deep_learner_finds_the_known_optimum(learner: str) -> None:
    agent = DeepAgent(corridor_env(learner), small(learner))
    episodes = agent.train()
    assert sum(e.length for e in episodes) == 3000 == agent.steps
    episode = agent.greedy_episode(corridor_env(learner), seed=0)
    assert (episode.reward, episode.length) == (1.0, 5)


def test_hrm_rewards_each_option_by_the_edge_the_step_takes() -> None:
    """From ``start``, a step onto the left end takes the edge start -> left_done:
    that option earns r_max and ends, start -> right_done earns r_min and ends, and the
    options of the other states neither end nor earn."""
    env = corridor_env("hrm")
    agent = DeepAgent(env, small("hrm", r_max=2.0, r_min=-0.5))
    env.reset(seed=0)
    obs = env.env_observation
    _, _, _, _, info = env.step(0)  # cell 1 -> 0: the left end
    agent.remember_options(obs, 0, {**info, "world_terminated": False}, env.env_observation)
    memory = agent.options.memory
    names = [(env.machine_states[i], v) for i, v in agent.edges]
    rewards = dict(zip(names, memory.rewards[: memory.size], strict=True))
    ended = dict(zip(names, memory.terminals[: memory.size] > 0.5, strict=True))
    assert rewards == {
        ("start", "left_done"): 2.0,
        ("start", "right_done"): -0.5,
        ("left_done", "both"): 0.0,
        ("right_done", "both"): 1.0 + 2.0,  # the machine pays 1 on this edge too
    }
    assert ended == {
        ("start", "left_done"): True,
        ("start", "right_done"): True,
        ("left_done", "both"): False,
        ("right_done", "both"): True,
    }
    # each option sees its own one-hot beside the observation, scaled to [0, 1] by the
    # observation space (cell 1 of 0..4), and the next cell (0) as next input
    k = len(agent.edges)
    assert np.array_equal(memory.inputs[:k, -k:], np.eye(k))
    assert np.allclose(memory.inputs[:k, 0], 0.25)
    kept = ~(memory.terminals[:k] > 0.5)
    assert np.allclose(memory.next_inputs[:k, 0][kept], 0.0)


def test_shaping_adds_the_potential_difference() -> None:
    env = corridor_env("ql-rs")
    shaped = DeepAgent(env, small("ql-rs"))
    plain = DeepAgent(corridor_env("ql"), small("ql"))
    for agent in (shaped, plain):
        agent.train(episodes=2)
    phi = potentials(env.machine, 0.9)
    index = {i: u for i, u in enumerate(env.machine_states)}
    n = plain.net.memory.size
    assert shaped.net.memory.size == n
    inputs = plain.net.memory.inputs[:n, 1:]
    next_inputs = plain.net.memory.next_inputs[:n, 1:]
    for row in range(n):
        u = index[int(np.argmax(inputs[row]))]
        v = index[int(np.argmax(next_inputs[row]))] if next_inputs[row].any() else "both"
        expected = plain.net.memory.rewards[row] + 0.9 * phi[v] - phi[u]
        assert shaped.net.memory.rewards[row] == pytest.approx(expected, abs=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("learner", ["crm", "hrm"])
def test_a_saved_state_continues_as_an_uninterrupted_run(learner: str) -> None:
    whole = DeepAgent(corridor_env(learner), small(learner, steps=1200))
    whole.train()
    first = DeepAgent(corridor_env(learner), small(learner, steps=1200))
    first.train(episodes=10)
    assert first.episode == 10 and first.steps < 1200
    state = first.state_dict()
    second = DeepAgent(corridor_env(learner), small(learner, steps=1200))
    second.load_state_dict(state)
    second.train()
    assert second.episodes == whole.episodes
    nets = ("options", "controller") if learner == "hrm" else ("net",)
    for name in nets:
        assert np.array_equal(getattr(second, name).q.flat, getattr(whole, name).q.flat)
    with pytest.raises(ValueError, match="another configuration"):
        DeepAgent(corridor_env(learner), small(learner, steps=999)).load_state_dict(state)


@pytest.mark.slow
def test_evaluating_snapshots_leaves_training_as_it_is() -> None:
    plain = DeepAgent(corridor_env("hrm"), small("hrm", steps=1500))
    plain.train()
    watched = DeepAgent(corridor_env("hrm"), small("hrm", steps=1500))
    lengths: list[int] = []
    watched.train(
        every=500,
        on_tick=lambda steps, agent: lengths.append(
            agent.greedy_episode(corridor_env("hrm"), seed=0).length
        ),
    )
    assert len(lengths) == 3 and watched.episodes == plain.episodes
    assert np.array_equal(watched.options.q.flat, plain.options.q.flat)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("learner", "sarsa", "unknown learner"),
        ("steps", 0, "steps must be at least 1"),
        ("gamma", 1.0, r"gamma must be in \(0, 1\)"),
        ("final_epsilon", 1.5, r"final_epsilon must be in \[0, 1\]"),
        ("learning_rate", 0.0, "learning_rate must be positive"),
        ("loss", "l1", "loss must be"),
    ],
)
def test_bad_settings_are_refused(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        DeepConfig(**{field: value})  # type: ignore[arg-type]


def test_crm_needs_counterfactual_experiences() -> None:
    with pytest.raises(ValueError, match="crm learners need"):
        DeepAgent(corridor_env("ql"), DeepConfig(learner="crm"))
