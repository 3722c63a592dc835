"""Learning on any cell (docs/results.md, "A preset for any cell"): the action budget,
counterfactual sampling, the greedy guide, the livelock guard, the kept-model rule and
``--preset auto``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from gantry import CellConfig
from gantry.experiments.presets import (
    auto_budget,
    auto_config,
    check_preset,
    greedy_guide,
    greedy_reference,
)
from gantry.experiments.training import THROUGHPUT, make_env, selection_text, train_main
from gantry.sim.cellfile import load_cell
from rl import DQNConfig, RewardMachineEnv, Trainer
from rl.seeds import review_seeds
from rl.trainer import paired_difference
from tests.test_rl import read_metrics as records


def small(**kw: Any) -> DQNConfig:
    base: dict[str, Any] = dict(
        episodes=10**6,
        memory_size=3000,
        min_replay=300,
        batch_size=32,
        target_update_episodes=2,
        epsilon_decay_actions=2000,
        seed=5,
    )
    base.update(kw)
    return DQNConfig(**base)


# ---------------------------------------------------------------- the action budget


def test_an_action_budget_ends_with_the_episode_that_reaches_it(tmp_path: Path) -> None:
    trainer = Trainer(make_env("adjusted"), small(actions=700), tmp_path)
    trainer.train()
    rows = records(tmp_path)
    assert rows[-1]["actions_total"] >= 700 > rows[-2]["actions_total"]
    assert trainer.actions_total == rows[-1]["actions_total"]
    assert (tmp_path / "checkpoint.pt").exists() and (tmp_path / "selection.json").exists()


def test_the_same_seed_and_action_budget_give_the_same_model_twice(tmp_path: Path) -> None:
    import torch

    config = small(actions=900, crm_samples=4, guide_probability=0.5, livelock_actions=30)
    for name in ("a", "b"):
        Trainer(make_env("adjusted"), config, tmp_path / name, guide=greedy_guide).train()
    assert records(tmp_path / "a") == records(tmp_path / "b")
    a = torch.load(tmp_path / "a" / "application_model.pt")
    b = torch.load(tmp_path / "b" / "application_model.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)


# ---------------------------------------------------------------- sampled counterfactuals


def test_sampled_counterfactuals_hold_the_real_state_and_distinct_others() -> None:
    env = make_env("adjusted", "thesis", load_cell("flow-shop"))
    assert isinstance(env, RewardMachineEnv)
    env.sample_counterfactuals(5)
    env.reset(seed=1)
    seen: set[int] = set()
    for action in [0, 5, 1, 2, 5, 3, 4] * 5:
        real = env.machine_index[env.u]
        _, _, _, _, info = env.step(action)
        machines = [e.machine for e in info["experiences"]]
        assert len(machines) == 5 == len(set(machines))
        assert machines[0] == real
        seen |= set(machines[1:])
    assert len(seen) > 5  # drawn anew at each step
    env.sample_counterfactuals(len(env.machine_states) + 3)  # more than there are: all
    _, _, _, _, info = env.step(0)
    assert len(info["experiences"]) == len(env.machine_states)


def test_sampled_counterfactuals_follow_the_reset_seed() -> None:
    def draws(seed: int) -> list[list[int]]:
        env = make_env("adjusted", "thesis", load_cell("flow-shop"))
        assert isinstance(env, RewardMachineEnv)
        env.sample_counterfactuals(3)
        env.reset(seed=seed)
        return [[e.machine for e in env.step(a)[4]["experiences"]] for a in (0, 1, 2, 3)]

    assert draws(7) == draws(7) != draws(8)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_crm_samples_must_be_a_non_negative_integer(bad: Any) -> None:
    with pytest.raises(ValueError, match="crm_samples must be a non-negative integer"):
        Trainer(make_env("adjusted"), small(crm_samples=bad), "/tmp/never-made-crm")


def test_crm_samples_need_a_reward_machine(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="crm_samples needs a reward machine"):
        Trainer(make_env("basic"), small(approach="basic", crm_samples=3), tmp_path)


# ---------------------------------------------------------------- the guide


def test_exploration_follows_the_guide_when_told_to(tmp_path: Path) -> None:
    calls: list[int] = []

    def guide(env: gym.Env[Any, int], info: dict[str, Any]) -> int:
        calls.append(1)
        return greedy_guide(env, info)

    config = small(episodes=1, epsilon_decay_actions=10**9, guide_probability=1.0)
    Trainer(make_env("adjusted"), config, tmp_path, guide=guide, score=THROUGHPUT).train()
    row = records(tmp_path)[0]
    assert len(calls) == row["steps"]  # every action explored, every one the guide's
    assert row["errors"] == 0 and row["throughput"] > 80  # greedy's level, not random's


def test_a_guide_probability_needs_a_guide(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="needs a guide policy"):
        Trainer(make_env("adjusted"), small(guide_probability=0.5), tmp_path)
    with pytest.raises(ValueError, match=r"guide_probability must be in \[0, 1\]"):
        Trainer(make_env("adjusted"), small(guide_probability=1.5), tmp_path, guide=greedy_guide)


# ---------------------------------------------------------------- the livelock guard


class Ring(gym.Env[np.ndarray, int]):
    """Two places; action 0 rides to the other place (reward 0), action 1 delivers
    (reward 1). Without delivering, the agent rides in circles for ever."""

    observation_space = gym.spaces.Box(0.0, 1.0, (2,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.place, self.t = 0, 0
        return self._obs(), {}

    def _obs(self) -> np.ndarray:
        return np.eye(2, dtype=np.float32)[self.place]

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.t += 1
        if action == 0:
            self.place = 1 - self.place
        reward = float(action == 1)
        return self._obs(), reward, False, self.t >= 200, {"delivered": action == 1}


def test_the_livelock_guard_cuts_the_loop_and_stores_it_as_terminal(tmp_path: Path) -> None:
    def ride(env: gym.Env[Any, int], info: dict[str, Any]) -> int:
        return 0

    config = small(
        approach="basic",
        episodes=2,
        min_replay=10**6,  # no learning: only what is stored
        epsilon_decay_actions=10**9,
        guide_probability=1.0,
        livelock_actions=12,
    )
    trainer = Trainer(Ring(), config, tmp_path, guide=ride)
    trainer.train()
    rows = records(tmp_path)
    assert [r["steps"] for r in rows] == [12, 12] and all(r["livelock"] for r in rows)
    terminal = trainer.learner.memory.terminals[: trainer.learner.memory.size]
    assert list(np.flatnonzero(terminal)) == [11, 23]  # the last ride of each loop
    # without the guard the same rides fill the whole 200-action episode
    Trainer(Ring(), DQNConfig(**{**config.__dict__, "livelock_actions": 0}), tmp_path / "n",
            guide=ride).train()  # fmt: skip
    assert [r["steps"] for r in records(tmp_path / "n")] == [200, 200]


def test_the_livelock_guard_makes_the_real_machine_experience_terminal(tmp_path: Path) -> None:
    env = make_env("adjusted")
    config = small(episodes=1, min_replay=10**6, livelock_actions=1)
    trainer = Trainer(env, config, tmp_path)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(1)  # ride to A: no reward, no machine change
    inputs, _, _, _, terminal, _ = trainer.experience_rows(info, cut=True)
    real = env.machine_index[info["rm_state"]]
    cut = np.flatnonzero(terminal & (inputs[:, -len(env.machine_states) + real] == 1))
    assert reward == 0 and len(cut) == 1
    plain = trainer.experience_rows(info)[4]
    assert terminal.sum() == plain.sum() + 1


# ---------------------------------------------------------------- the kept-model rule


def test_paired_difference_against_a_reference() -> None:
    result = paired_difference([10, 12, 14, 16], [9, 10, 11, 12])
    assert result["difference"] == pytest.approx(2.5)
    assert result["standard_error"] == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2)
    assert result["wins"] == 4 and result["losses"] == 0 and result["beats_reference"]
    tied = paired_difference([10, 8, 12], [10, 10, 10])
    assert not tied["beats_reference"] and tied["wins"] == 1 and tied["losses"] == 1
    assert paired_difference([3.0], [1.0])["standard_error"] == math.inf


def test_the_greedy_reference_is_greedy_played_on_the_review_episodes() -> None:
    from gantry.sim.evaluation import Baseline, play

    cell = CellConfig()
    reference = greedy_reference(cell, 3)
    greedy = Baseline("greedy", cell)
    assert reference == [play(greedy, cell, s).throughput for s in review_seeds(3)]


def test_a_reference_must_match_the_review_episodes(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="2 throughputs for 5 review episodes"):
        Trainer(make_env("adjusted"), small(select="evaluate"), tmp_path, reference=[1.0, 2.0])


@pytest.mark.slow
def test_a_model_that_loses_to_greedy_is_reported_loudly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = ["--preset", "fast", "--episodes", "10", "--set", "min_replay=100000"]
    assert train_main([*argv, "--out", str(out)]) == 0  # nothing learned: a random network
    selection = json.loads((out / "selection.json").read_text())
    assert selection["kept_episode"] == 9 and selection["review_episodes"] == 5
    assert not selection["beats_reference"] and selection["difference"] < 0
    err = capsys.readouterr().err
    assert "WARNING: the kept model does NOT beat greedy on its 5 review episodes" in err


def test_the_selection_verdict_text() -> None:
    base = {"review_episodes": 10, "difference": 1.5, "standard_error": 0.5, "wins": 8}
    assert selection_text({"review_episodes": 10}) is None
    good = selection_text({**base, "beats_reference": True})
    assert good is not None and good.startswith("the kept model beats greedy")
    assert "+1.50 parts/h (standard error 0.50, 8 wins of 10)" in good
    bad = selection_text({**base, "beats_reference": False})
    assert bad is not None and bad.startswith("WARNING")
    confirmed = {
        "episodes": 100,
        "candidates": [{}] * 5,
        "difference": -0.4,
        "standard_error": 0.3,
        "wins": 45,
        "beats_reference": False,
    }
    # the confirmation's test decides, whatever the review said
    doubted = selection_text({**base, "beats_reference": True, "confirmation": confirmed})
    assert doubted is not None and doubted.startswith(
        "WARNING: the kept model does NOT beat greedy on 100 further review episodes, "
        "the best of 5 candidates on them"
    )
    assert (
        "-0.40 parts/h (standard error 0.30, 45 wins of 100; on its 10 review episodes +1.50)"
        in doubted
    )
    confirmed.update(difference=0.9, beats_reference=True)
    sure = selection_text({**base, "beats_reference": False, "confirmation": confirmed})
    assert sure is not None and sure.startswith("the kept model beats greedy on 100 further")


# ---------------------------------------------------------------- --preset auto


def test_the_auto_preset_follows_the_rule() -> None:
    from gantry.experiments.presets import actions_per_part

    thesis = auto_config("adjusted", CellConfig())
    assert thesis.epsilon_decay_actions == 30_000 and thesis.crm_samples == 1
    assert thesis.machine_input == "features" and thesis.act_mask
    assert thesis.guide_probability == 0.5 and thesis.review_episodes == 20
    assert thesis.confirm_candidates == 5 and thesis.confirm_episodes == 100
    assert thesis.demonstration_weight == 1.0 and thesis.demonstration_decay_actions == 60_000
    assert thesis.livelock_actions == max(20, math.ceil(4 * actions_per_part(CellConfig())))
    assert auto_budget(thesis) == 150_000 and thesis.extension_actions == 150_000
    large = load_cell("large")
    scaled = auto_config("adjusted", large)
    ratio = actions_per_part(large) / actions_per_part(CellConfig())
    assert scaled.epsilon_decay_actions == int(round(30_000 * max(1.0, ratio), -3))
    original = auto_config("original", large)
    assert original.approach == "original" and original.crm_samples == 1
    basic = auto_config("basic", large)
    assert basic.approach == "basic" and basic.crm_samples == 0 and basic.mask == "neg-inf"
    assert basic.machine_input == "one-hot" and not basic.act_mask


def test_preset_names_are_checked() -> None:
    assert check_preset("adjusted", "auto") is None and check_preset("basic", "auto") is None
    problem = check_preset("original", "quick")
    assert problem is not None and "'quick' is not one of the original approach's" in problem
    assert "auto" in problem


def test_an_auto_run_keeps_its_budget_across_a_resume(tmp_path: Path) -> None:
    out = tmp_path / "auto"
    argv = ["--cell", "flow-line", "--preset", "auto", "--actions", "600", "--out", str(out)]
    assert train_main(argv) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["preset"] == "auto" and settings["dqn"]["actions"] == 600
    assert settings["dqn"]["crm_samples"] == 1 and settings["minutes"] is None
    assert settings["dqn"]["machine_input"] == "features" and settings["dqn"]["act_mask"]
    assert settings["deadlock_guard"] is True
    assert settings["dqn"]["extension_actions"] == 0  # a budget the user gives holds
    done = len(records(out))
    assert train_main(["--resume", "--out", str(out)]) == 0  # spent: nothing more
    assert len(records(out)) == done
    assert train_main(["--resume", "--actions", "1200", "--out", str(out)]) == 0  # extended
    rows = records(out)
    assert rows[-1]["actions_total"] >= 1200 > rows[-2]["actions_total"]
    assert json.loads((out / "settings.json").read_text())["dqn"]["actions"] == 1200


def test_an_auto_run_confirms_its_kept_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ten episodes of the thesis's cell: one review, so one candidate, confirmed on 100
    further review episodes against greedy; the run's last words give both tests."""
    out = tmp_path / "auto"
    argv = ["--preset", "auto", "--actions", "2500", "--out", str(out)]
    assert train_main(argv) == 0
    selection = json.loads((out / "selection.json").read_text())
    confirmation = selection["confirmation"]
    assert confirmation["episodes"] == 100 and confirmation["chosen"] == 0
    assert [c["kept_episode"] for c in confirmation["candidates"]] == [9]
    assert selection["kept_episode"] == 9
    words = capsys.readouterr()
    assert "greedy on 100 further review episodes: " in words.out + words.err


@pytest.mark.slow
def test_a_minutes_budget_is_kept_in_the_settings(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert train_main(["--minutes", "0.02", "--out", str(out)]) == 0
    assert json.loads((out / "settings.json").read_text())["minutes"] == 0.02
    done = len(records(out))
    assert train_main(["--resume", "--out", str(out)]) == 0  # its minutes are spent
    assert len(records(out)) == done


# ---------------------------------------------------------------- learning from demonstrations


def test_the_large_margin_loss_and_its_gradient_equal_pytorchs() -> None:
    import torch

    from rl.dqn import layout, q_network
    from rl.mlp import MLP, Gradients

    config = DQNConfig()
    rng = np.random.default_rng(2)
    n, inputs, actions = 64, 12, 7
    x = (rng.random((n, inputs)) < 0.4).astype(np.float32)
    chosen = rng.integers(0, actions, n)
    target = rng.normal(0, 2, n).astype(np.float32)
    experts = np.where(rng.random(n) < 0.6, rng.integers(0, actions, n), -1)
    torch.manual_seed(0)
    reference = q_network(inputs, actions, config)
    net = MLP(layout(inputs, actions, config))
    net.load_state_dict({k: v.detach().numpy() for k, v in reference.state_dict().items()})
    gradients = Gradients(net.layout)
    value = gradients.loss_and_backward(
        net, x, chosen, target, "mse", experts=experts, margin=0.8, weight=0.5
    )
    q = reference(torch.from_numpy(x))
    rows = torch.arange(n)
    td = ((q[rows, torch.from_numpy(chosen)] - torch.from_numpy(target)) ** 2).mean()
    demo = torch.from_numpy(np.flatnonzero(experts >= 0))
    e = torch.from_numpy(experts[experts >= 0])
    margins = torch.full((len(demo), actions), 0.8)
    margins[torch.arange(len(demo)), e] = 0.0
    large = ((q[demo] + margins).max(1).values - q[demo, e]).sum() / n
    total = td + 0.5 * large
    total.backward()
    assert value == pytest.approx(total.item(), rel=1e-5)
    expected = torch.cat([p.grad.reshape(-1) for p in reference.parameters()]).numpy()
    assert np.allclose(gradients.flat, expected, atol=1e-5)
    none = gradients.loss_and_backward(net, x, chosen, target, "mse")
    assert none == pytest.approx(td.item(), rel=1e-5)


def test_real_experiences_carry_the_guides_action(tmp_path: Path) -> None:
    config = small(episodes=1, min_replay=10**6, demonstration_weight=1.0, crm_samples=3)
    env = make_env("adjusted", "thesis", load_cell("flow-shop"))
    trainer = Trainer(env, config, tmp_path, guide=greedy_guide)
    trainer.train()
    size = trainer.learner.memory.size
    experts = trainer.learner.memory.experts[:size]
    steps = records(tmp_path)[0]["steps"]
    assert size == 3 * steps and (experts >= 0).sum() == steps  # one labelled row a step
    assert (experts[::3] >= 0).all()  # the real machine state's row comes first
    with pytest.raises(ValueError, match="needs a guide policy"):
        Trainer(make_env("adjusted"), small(demonstration_weight=1.0), tmp_path / "x")


def test_the_demonstration_weight_falls_to_zero_over_its_decay(tmp_path: Path) -> None:
    config = small(demonstration_weight=2.0, demonstration_decay_actions=1000)
    trainer = Trainer(make_env("adjusted"), config, tmp_path, guide=greedy_guide)
    weights = []
    for actions in (0, 500, 1000, 5000):
        trainer.actions_total = actions
        weights.append(trainer.demonstration_weight())
    assert weights == [2.0, 1.0, 0.0, 0.0]
    steady = Trainer(make_env("adjusted"), small(demonstration_weight=2.0), tmp_path / "s",
                     guide=greedy_guide)  # fmt: skip
    steady.actions_total = 10**6
    assert steady.demonstration_weight() == 2.0


# ---------------------------------------------------------------- start-up


def test_a_machine_too_large_is_refused_before_the_run_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import dataclasses

    from gantry.sim.cellfile import dump_cell

    large = load_cell("large")
    more = dataclasses.replace(
        large,
        products=tuple(  # 20 gripper contents: 8,000 machine states
            dataclasses.replace(p, share=0.2)
            for p in (
                *large.products,
                *(dataclasses.replace(large.products[0], name=n) for n in ("beam", "rail", "bar")),
            )
        ),
    )
    path = tmp_path / "huge.toml"
    path.write_text(dump_cell(more))
    with pytest.raises(SystemExit) as exit_info:
        train_main(["--cell", str(path), "--episodes", "1", "--out", str(tmp_path / "run")])
    assert exit_info.value.code == 2
    assert "8,000 states" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_ctrl_c_while_the_libraries_load_is_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib
    import signal

    from gantry.cli.run import run_command

    def interrupted(name: str) -> Any:
        raise KeyboardInterrupt

    # run() ignores Ctrl-C on its way out; here that would outlive the test, and every
    # later subprocess would inherit it
    monkeypatch.setattr(signal, "signal", lambda *args: None)
    monkeypatch.setattr(importlib, "import_module", interrupted)
    with pytest.raises(SystemExit) as exit_info:
        run_command("gantry.experiments.training", "train_main")
    assert exit_info.value.code == 130
    assert capsys.readouterr().err.strip() == "interrupted"


# ---------------------------------------------------------------- machine input and masking


def test_feature_input_gives_each_state_its_grippers_contents() -> None:
    cell = load_cell("flow-shop")
    env = make_env("adjusted", "thesis", cell, machine_input="features")
    assert isinstance(env, RewardMachineEnv) and env.encoded == "features"
    width = len(cell.layout.contents) * cell.grippers
    assert env.machine_encoding.shape == (len(env.machine_states) + 1, width)
    assert not env.machine_encoding[-1].any()  # F's row
    # one content per gripper, and no two states alike
    assert (env.machine_encoding[:-1].sum(axis=1) == cell.grippers).all()
    assert len({row.tobytes() for row in env.machine_encoding}) == len(env.machine_encoding)
    obs, info = env.reset(seed=2)
    assert env.observation_space.contains(obs)
    code = env.machine_encoding[env.machine_index[info["rm_state"]]]
    assert np.array_equal(obs[-width:], code)


@pytest.mark.parametrize(
    ("features", "message"),
    [
        ({}, "no features for machine state"),
        ("ragged", "same non-zero length"),
        ("nan", "finite"),
        ("same", "same features"),
    ],
)
def test_bad_state_features_are_refused(features: Any, message: str) -> None:
    machine_env = make_env("adjusted")
    assert isinstance(machine_env, RewardMachineEnv)
    states = machine_env.machine_states
    if features == "ragged":
        features = {u: [1.0] * (1 + i % 2) for i, u in enumerate(states)}
    elif features == "nan":
        features = {u: [float(i), math.nan] for i, u in enumerate(states)}
    elif features == "same":
        features = {u: [1.0] for u in states}
    with pytest.raises(ValueError, match=message):
        RewardMachineEnv(
            machine_env.env,
            machine_env.machine,
            machine_env.labelling,
            state_of=lambda obs, info: info["state"],
            state_features=features,
        )


def test_the_trainer_checks_the_machine_input_against_the_env(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="needs a RewardMachineEnv with state_features"):
        Trainer(make_env("adjusted"), small(machine_input="features"), tmp_path / "a")
    features = make_env("adjusted", machine_input="features")
    with pytest.raises(ValueError, match="machine_input='features'"):
        Trainer(features, small(), tmp_path / "b")
    trainer = Trainer(features, small(machine_input="features", actions=300), tmp_path / "c")
    trainer.train()
    assert trainer.machine_columns == features.machine_encoding.shape[1]


def test_act_mask_keeps_a_machine_approach_to_allowed_actions(tmp_path: Path) -> None:
    env = make_env("adjusted")
    trainer = Trainer(env, small(act_mask=True), tmp_path)
    obs, info = env.reset(seed=4)
    mask = trainer._mask(info)
    assert mask.tolist() == list(info["action_mask"]) and not mask.all()
    for epsilon in (1.0, 0.0):  # exploring and exploiting
        trainer.epsilon = epsilon
        assert all(mask[trainer.act(obs, mask, info=info)] for _ in range(50))
    assert Trainer(env, small(), tmp_path / "plain")._mask(info).all()


@pytest.mark.slow
@pytest.mark.parametrize("cell", ["thesis", "three-stations", "large"])
def test_the_labellings_action_mask_is_the_cells_for_the_real_machine_state(cell: str) -> None:
    env = make_env("adjusted", "thesis", load_cell(cell))
    assert isinstance(env, RewardMachineEnv) and env.action_mask_of is not None
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=3)
    for _ in range(1500):
        allowed = np.flatnonzero(info["action_mask"])
        wrong = rng.random() < 0.05  # now and then an error, to pass through F
        action = int(rng.integers(env.action_space.n) if wrong else rng.choice(allowed))
        _, _, _, truncated, info = env.step(action)
        if env.u in env.machine_index:
            assert env.action_mask_of(env.u, info["state"]) == list(map(bool, info["action_mask"]))
        if truncated:
            _, info = env.reset(seed=4)


def test_act_mask_bootstraps_over_each_experiences_own_allowed_actions(tmp_path: Path) -> None:
    env = make_env("adjusted", "thesis", load_cell("three-stations"))
    assert isinstance(env, RewardMachineEnv)
    trainer = Trainer(env, small(act_mask=True, crm_samples=5), tmp_path)
    assert env.masks_recorded and trainer.learner.bootstrap == "neg-inf"
    _, info = env.reset(seed=2)
    _, _, _, _, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    stored = trainer.remember(np.zeros(1), 0, 0.0, np.zeros(1), info, False)
    masks = trainer.learner.memory.next_masks[:stored]
    for experience, mask in zip(info["experiences"], masks, strict=True):
        if experience.terminal:
            assert mask.all()
        else:
            u = env.machine_states[experience.next_machine]
            assert mask.tolist() == env.labelling.action_mask(u, info["state"])  # type: ignore[attr-defined]
    # counterfactual grippers allow other actions than the real ones
    assert len({m.tobytes() for m in masks}) > 1
    batch = trainer.learner.memory.sample(8, np.random.default_rng(0))
    assert "next_masks" in batch
    plain = Trainer(make_env("adjusted"), small(), tmp_path / "plain")
    assert not plain.env.masks_recorded and plain.learner.bootstrap == "none"  # type: ignore[attr-defined]


def test_act_mask_needs_the_allowed_actions(tmp_path: Path) -> None:
    env = make_env("adjusted")
    assert isinstance(env, RewardMachineEnv)
    bare = RewardMachineEnv(
        env.env, env.machine, env.labelling, crm="thesis", state_of=lambda obs, info: info["state"]
    )
    with pytest.raises(ValueError, match="act_mask needs a RewardMachineEnv with action_mask_of"):
        Trainer(bare, small(act_mask=True), tmp_path)


def test_a_choice_field_refuses_a_value_outside_its_choices(tmp_path: Path) -> None:
    from rl.dqn import CHOICES, override_value

    assert CHOICES["machine_input"] == ("one-hot", "features")
    assert "none" in CHOICES["mask"]
    with pytest.raises(ValueError, match="mask must be one of"):
        override_value("mask", "bogus")
    with pytest.raises(ValueError, match="machine_input must be one of"):
        Trainer(make_env("adjusted"), small(machine_input="bits"), tmp_path)  # type: ignore[arg-type]


# ---------------------------------------------------------------- the guards in use


def test_the_livelock_guard_in_use_hands_a_stuck_model_to_greedy(tmp_path: Path) -> None:
    from gantry.experiments.training import UNGUARDED, LearnedPolicy, evaluate, report_text
    from gantry.sim.evaluation import play

    out = tmp_path / "auto"
    argv = ["--cell", "flow-line", "--preset", "auto", "--actions", "300", "--out", str(out)]
    assert train_main(argv) == 0
    cell = load_cell("flow-line")
    moves = len(cell.positions)

    def riding(policy: LearnedPolicy) -> LearnedPolicy:
        # a model that prefers riding to anything else: it never delivers on its own
        policy.forward = lambda obs: np.array([10.0] * moves + [0.0] * (cell.n_actions - moves))
        return policy

    unguarded, guarded = riding(LearnedPolicy(out, guard=False)), riding(LearnedPolicy(out))
    assert unguarded.guard_after == 0 and guarded.guard_after > 0
    assert play(unguarded, cell, 3, unguarded.make_env(cell)).delivered == 0
    result = play(guarded, cell, 3, guarded.make_env(cell))
    assert result.delivered > 0 and 0 < guarded.guarded < guarded.acted

    results = evaluate(out, episodes=2, long_hours=0.1)
    guard = results["livelock_guard"]
    assert UNGUARDED in results["episodes"] and "greedy" in guard["unguarded_paired"]
    assert guard["after_actions"] == guarded.guard_after
    bound = results["bound"]  # flow-line: the exact bound is the best
    assert bound["best"] == bound["exact_without_failures"] < bound["capacity"]["parts_per_hour"]
    greedy = results["episodes"]["greedy"]["throughput_mean"]
    assert bound["shares"]["greedy"] == pytest.approx(greedy / bound["best"]) and greedy > 0
    assert UNGUARDED in results["long_run"]["failures"] and UNGUARDED not in results["baselines"]
    text = report_text(out, results)
    assert "best bound 71.08 parts/h (capacity bound 81.26 (gantry)" in text
    assert (
        "livelock guard (the greedy rule acts after" in text
        and "without it: agent - greedy" in text
    )


def test_a_thesis_preset_run_has_neither_guard(tmp_path: Path) -> None:
    from gantry.experiments.training import LearnedPolicy

    out = tmp_path / "fast"
    assert train_main(["--preset", "fast", "--episodes", "2", "--out", str(out)]) == 0
    assert json.loads((out / "settings.json").read_text())["deadlock_guard"] is False
    policy = LearnedPolicy(out)
    assert policy.guard_after == 0 and not policy.deadlock_guard


def test_the_auto_budget_comes_with_its_extension() -> None:
    from gantry.experiments.spec import RunSpec
    from gantry.experiments.training import _train_config

    own = _train_config(RunSpec(preset="auto"), False, CellConfig())
    assert own.actions == own.extension_actions == 150_000
    assert own.extension_restart and own.extension_attempts == 2
    given = _train_config(RunSpec(preset="auto", actions=1000), False, CellConfig())
    assert given.actions == 1000 and given.extension_actions == 0
    asked = RunSpec(preset="auto", actions=1000, dqn={"extension_actions": 500})
    assert _train_config(asked, False, CellConfig()).extension_actions == 500
