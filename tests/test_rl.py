import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

import gantry  # noqa: F401
from gantry import CellConfig
from gantry.rm.counterfactual import GantryCounterfactuals
from gantry.rm.labelling import GantryLabelling
from rewardmachines import builtin, parse
from rl import (
    DQNConfig,
    QLearningConfig,
    ReplayMemory,
    RewardMachineEnv,
    Trainer,
    train_q_learning,
)


def gantry_env(
    mode: str = "adjusted", crm: str | None = "thesis", config: CellConfig | None = None
) -> RewardMachineEnv:
    config = config or CellConfig()
    env = gym.make("gantry/Cell-v0", config=config, include_grippers=False)
    labelling = GantryLabelling(config)
    exact = GantryCounterfactuals(env.unwrapped, labelling) if crm == "exact" else None  # type: ignore[arg-type]
    return RewardMachineEnv(
        env,
        builtin("gantry"),
        labelling,
        mode=mode,
        crm=crm,
        exact=exact,  # type: ignore[arg-type]
        state_of=lambda obs, info: info["state"],
    )


@pytest.mark.parametrize("crm", ["thesis", "exact"])
def test_one_experience_per_non_terminal_machine_state(crm: str) -> None:
    env = gantry_env(crm=crm)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        u = env.u
        _, _, _, truncated, info = env.step(int(rng.integers(9)))
        experiences = info["experiences"]
        assert len(experiences) == 9
        assert [e.machine for e in experiences] == list(range(9))
        real = experiences[env.machine_index[u]]
        assert real.terminal == info["rm_terminal"]
        for e in experiences:
            assert e.terminal == (e.next_machine == -1)
        if truncated:
            env.reset()


def test_forwarding_follows_algorithm_4() -> None:
    env = gantry_env()
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(4 + 2)  # unload gripper 1 while empty: an error
    assert info["rm_terminal"] and info["rm_reached"] == "Error"
    assert info["forwarded"] and info["rm_next_state"] == "G1 & G2: empty"
    assert reward == 0.0 and terminated is False
    assert env.u == "G1 & G2: empty"


def test_original_mode_ends_the_episode_at_F() -> None:
    env = gantry_env(mode="original")
    env.reset(seed=0)
    obs, _, terminated, _, info = env.step(6)
    assert terminated and info["rm_next_state"] == "Error" and not info["forwarded"]
    assert obs[-9:].sum() == 0  # no non-terminal machine state


def test_exact_and_thesis_counterfactuals_agree_on_moves() -> None:
    thesis, exact = gantry_env(crm="thesis"), gantry_env(crm="exact")
    thesis.reset(seed=4)
    exact.reset(seed=4)
    for action in [8, 5, 1, 2, 3, 0, 8, 4, 2, 1]:
        a = thesis.step(action)[4]["experiences"]
        b = exact.step(action)[4]["experiences"]
        if action < 4:  # a move does not depend on the grippers
            for x, y in zip(a, b, strict=True):
                assert x.reward == y.reward and x.next_machine == y.next_machine
                assert np.array_equal(x.next_observation, y.next_observation)


class Corridor(gym.Env[np.ndarray, int]):
    """Positions 0..n-1 on a line; 'a' holds at 0, 'b' at n-1. Deterministic."""

    def __init__(self, n: int = 6, horizon: int = 60) -> None:
        self.n, self.horizon = n, horizon
        self.observation_space = gym.spaces.Box(0, 1, (n,), np.float32)
        self.action_space = gym.spaces.Discrete(2)

    def _obs(self) -> np.ndarray:
        return np.eye(self.n, dtype=np.float32)[self.pos]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.pos, self.t = self.n // 2, 0
        return self._obs(), {"pos": self.pos}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.pos = max(0, min(self.n - 1, self.pos + (1 if action else -1)))
        self.t += 1
        return self._obs(), 0.0, False, self.t >= self.horizon, {"pos": self.pos}


PATROL = parse(
    """propositions a, b
states seekA, seekB
initial seekA
accept {seekA, seekB}
seekA -> seekB : a / 1
seekA -> seekA : !a
seekB -> seekA : b / 1
seekB -> seekB : !b
"""
)


def corridor_labelling(u: str, s: Any, a: int, s2: Any) -> set[str]:
    return {"a"} if s2["pos"] == 0 else {"b"} if s2["pos"] == 5 else set()


def test_crm_speeds_up_q_learning() -> None:
    def learn(use_crm: bool) -> float:
        totals = []
        for seed in range(5):
            env = RewardMachineEnv(
                Corridor(),
                PATROL,
                corridor_labelling,
                crm="thesis",
                state_of=lambda obs, info: info,
            )
            config = QLearningConfig(
                episodes=30,
                epsilon=0.3,
                epsilon_decay=1.0,
                alpha=0.5,
                gamma=0.9,
                use_crm=use_crm,
                seed=seed,
            )
            _, metrics = train_q_learning(env, config)
            totals.append(sum(m["return"] for m in metrics))
        return float(np.mean(totals))

    with_crm, without = learn(True), learn(False)
    assert with_crm > 1.2 * without, (with_crm, without)


@pytest.mark.slow
def test_q_learning_delivers_on_the_running_example() -> None:
    from rl.qlearning import greedy_episode

    config = CellConfig(grippers=1)
    env = RewardMachineEnv(
        gym.make("gantry/RunningExample-v0", include_grippers=False),
        builtin("running-example"),
        GantryLabelling(config),
        crm="thesis",
        state_of=lambda obs, info: info["state"],
    )
    table, _ = train_q_learning(env, QLearningConfig(episodes=120, seed=0))
    result = greedy_episode(env, table, seed=12345)
    assert env.unwrapped.cell.delivered >= 10  # type: ignore[attr-defined]
    assert result["meets_muller"]


def small_config(**kw: Any) -> DQNConfig:
    base = dict(
        episodes=4,
        memory_size=3000,
        min_replay=500,
        batch_size=32,
        checkpoint_every=2,
        target_update_episodes=2,
        seed=3,
    )
    base.update(kw)
    return DQNConfig(**base)  # type: ignore[arg-type]


def read_metrics(out: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    for row in rows:
        row.pop("wall_seconds")
    return rows


def test_same_seed_same_metrics(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    Trainer(gantry_env(), small_config(), tmp_path / "a").train()
    Trainer(gantry_env(), small_config(), tmp_path / "b").train()
    assert read_metrics(tmp_path / "a") == read_metrics(tmp_path / "b")


def test_resume_equals_an_uninterrupted_run(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    Trainer(gantry_env(), small_config(), tmp_path / "whole").train()
    first = Trainer(gantry_env(), small_config(), tmp_path / "parts")
    first.train(episodes=2)
    second = Trainer(gantry_env(), small_config(), tmp_path / "parts")
    second.resume()
    second.train()
    assert read_metrics(tmp_path / "whole") == read_metrics(tmp_path / "parts")
    whole = torch.load(tmp_path / "whole" / "application_model.pt")
    parts = torch.load(tmp_path / "parts" / "application_model.pt")
    assert all(torch.equal(whole[k], parts[k]) for k in whole)


def test_basic_approach_never_errs_with_the_mask(tmp_path: Path) -> None:
    env = gym.make("gantry/Cell-v0")
    trainer = Trainer(env, small_config(approach="basic", episodes=2), tmp_path)
    trainer.train()
    assert all(row["errors"] == 0 for row in read_metrics(tmp_path))


@pytest.mark.slow
def test_patrol_example_learns_a_trace_that_meets_the_muller_condition() -> None:
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "examples/patrol.py", "--episodes", "150"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "meets the Muller condition 𝓕: True" in result.stdout


def test_a_requested_stop_saves_a_checkpoint_that_resumes(tmp_path: Path) -> None:
    """Ctrl-C sets stop_requested: the episode finishes, a checkpoint is written."""
    torch.set_num_threads(1)
    Trainer(gantry_env(), small_config(checkpoint_every=100), tmp_path / "whole").train()
    trainer = Trainer(gantry_env(), small_config(checkpoint_every=100), tmp_path / "stopped")

    def stop_after_first(record: dict[str, Any]) -> None:
        trainer.stop_requested = True

    trainer.train(on_episode=stop_after_first)
    assert trainer.episode == 1
    resumed = Trainer(gantry_env(), small_config(checkpoint_every=100), tmp_path / "stopped")
    resumed.resume()
    resumed.train()
    assert read_metrics(tmp_path / "whole") == read_metrics(tmp_path / "stopped")


def test_memory_statistics_group_inputs_by_their_environment_part() -> None:
    memory = ReplayMemory(10, 3, 2)
    rows = [[1, 0, 0], [1, 0, 1], [1, 0, 1], [0, 1, 0], [0, 1, 1], [1, 0, 0], [1, 0, 0]]
    for row in rows:
        x = np.array(row, np.float32)
        memory.add(x, 0, 0.0, x, False, 1.0)
    stats = memory.statistics(env_columns=2, top=5)
    assert stats["distinct_inputs"] == 4 and stats["distinct_env_states"] == 2
    first, second = stats["top"]
    assert first == {
        "env_state": [1.0, 0.0],
        "count_all_machine_states": 5,
        "count_single_input": 3,
    }
    assert second["env_state"] == [0.0, 1.0] and second["count_all_machine_states"] == 2


def test_training_records_probe_q_values_and_memory_statistics(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    env = gantry_env()
    probe = env.observation_space.sample() * 0
    trainer = Trainer(env, small_config(probe_every=2), tmp_path, probes={"zero": probe})
    trainer.train()
    rows = read_metrics(tmp_path)
    assert [r["episode"] for r in rows if "probe_q" in r] == [0, 2]
    assert len(rows[2]["probe_q"]["zero"]) == env.action_space.n
    assert rows[0]["probe_q"] != rows[2]["probe_q"]  # the network learned in between
    stats = json.loads((tmp_path / "memory_stats.json").read_text())
    assert stats["first_fill"]["size"] == 3000 and stats["end"]["episode"] == 4
    end = stats["end"]
    assert 0 < end["distinct_env_states"] <= end["distinct_inputs"] <= 3000
    assert len(end["top"][0]["env_state"]) == env.observation_space.shape[0] - 9


def test_a_probe_of_the_wrong_shape_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="probe 'bad'"):
        Trainer(gantry_env(), small_config(), tmp_path, probes={"bad": np.zeros(3, np.float32)})


@pytest.mark.parametrize(("min_seconds", "expected"), [(0.0, True), (3600.0, False)])
def test_periodic_checkpoints_are_spaced_in_time(
    tmp_path: Path, min_seconds: float, expected: bool
) -> None:
    config = small_config(episodes=3, checkpoint_every=1, checkpoint_min_seconds=min_seconds)
    trainer = Trainer(gantry_env(), config, tmp_path)
    seen: list[bool] = []
    trainer.train(on_episode=lambda record: seen.append((tmp_path / "checkpoint.pt").exists()))
    assert seen[1] is expected  # after the second episode: saved only when due in time
    assert (tmp_path / "checkpoint.pt").exists()  # the last episode always saves


def test_a_ctrl_c_inside_a_checkpoint_save_is_an_abort_and_keeps_the_last_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rl.checkpoint import load, save_atomic

    path = tmp_path / "checkpoint.pt"
    save_atomic({"episode": 1}, path)

    def pressed_while_writing(state: Any, handle: Any) -> None:
        # what CI once saw: torch's zip writer, closed by the interrupt, raises its own
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise RuntimeError("[enforce fail at inline_container.cc] unexpected pos") from None

    monkeypatch.setattr(torch, "save", pressed_while_writing)
    with pytest.raises(KeyboardInterrupt):
        save_atomic({"episode": 2}, path)
    monkeypatch.undo()
    assert load(path)["episode"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]  # no temporary left


def test_a_ctrl_c_inside_a_text_write_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rl.checkpoint import write_text_atomic

    target = tmp_path / "memory_stats.json"
    write_text_atomic(target, "old")

    def pressed(self: Path, other: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(Path, "replace", pressed)
    with pytest.raises(KeyboardInterrupt):
        write_text_atomic(target, "new")
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["memory_stats.json"]
