import random

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gantry  # noqa: F401  (registers the environments)
from gantry import CellConfig
from gantry.sim.env import GantryEnv, observation_labels


@pytest.mark.parametrize("env_id", ["gantry/Cell-v0", "gantry/RunningExample-v0"])
def test_check_env(env_id: str) -> None:
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


def test_spaces_and_labels() -> None:
    env = gym.make("gantry/Cell-v0")
    assert env.action_space == gym.spaces.Discrete(9)
    assert env.observation_space.shape == (19,)
    small = GantryEnv(include_grippers=False)
    assert small.observation_space.shape == (13,)
    assert len(observation_labels(CellConfig(), include_grippers=False)) == 13
    one = gym.make("gantry/RunningExample-v0")
    assert one.action_space == gym.spaces.Discrete(7)


def test_make_takes_a_config() -> None:
    env = gym.make("gantry/Cell-v0", config=CellConfig(episode_length=60.0))
    env.reset(seed=0)
    truncated, steps = False, 0
    while not truncated:
        _, _, terminated, truncated, _ = env.step(8)
        assert terminated is False
        steps += 1
    assert steps < 100


def test_initial_observation_and_info() -> None:
    env = GantryEnv()
    obs, info = env.reset(seed=0)
    labels = observation_labels(env.config)
    on = {labels[i] for i in np.flatnonzero(obs)}
    assert on == {
        "location=IN",
        "gripper1=empty",
        "gripper2=empty",
        "stationA=empty",
        "stationB=empty",
    }
    assert info["state"].location == "IN"
    _, _, _, _, info = env.step(0)
    assert info["error"] == "move to the current position"
    assert info["duration"] == pytest.approx(1.0)
    assert list(info["action_mask"]) == list(env.action_masks())


def test_seeding_reproduces_and_masks_match_errors() -> None:
    def run(seed: int) -> list[float]:
        env, rng = GantryEnv(), random.Random(0)
        env.reset(seed=seed)
        rewards = []
        for _ in range(2000):
            action = rng.randrange(9)
            mask = env.action_masks()
            _, reward, _, truncated, info = env.step(action)
            assert (info["error"] is None) == bool(mask[action])
            rewards.append(reward)
            if truncated:
                env.reset()
        return rewards

    assert run(3) == run(3)


def test_vector_env() -> None:
    envs = gym.make_vec("gantry/Cell-v0", num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 19)
    obs, _rewards, terminated, _truncated, _ = envs.step(np.array([8, 8]))
    assert obs.shape == (2, 19) and not terminated.any()


def test_replay_is_exact_and_leaves_the_env_alone() -> None:
    env = GantryEnv()
    env.reset(seed=1)
    for a in (8, 5, 1):
        env.step(a)
    snap = env.snapshot()
    before = env.cell.state()
    _obs, reward, info = env.replay(snap, 7, (0, 1))  # unload gripper 2 holding a part
    assert reward == 2.0 and not info["error"]
    assert env.cell.state() == before
    _, reward, info = env.replay(snap, 7, (0, 0))
    assert info["error"]
