"""The training loop over the learner interface: any learner, any environment, its score."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest
from numpy.typing import NDArray

from rl.dqn import DQNConfig, DQNLearner
from rl.learner import Learner, Rows
from rl.qlearning import TabularLearner
from rl.trainer import Rate, Trainer


class Steps(gym.Env[NDArray[np.float32], int]):
    """Five steps of two time units each; action 1 earns 1, action 0 nothing."""

    observation_space = gym.spaces.Box(0.0, 5.0, (1,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        self.t += 1
        obs = np.array([self.t], np.float32)
        return obs, float(action), False, self.t == 5, {"duration": 2.0, "good": action == 1}


class Counting(Learner):
    """A learner that learns nothing: Q-values favour action 1; it counts what it gets."""

    model_file: ClassVar[str] = "counts.json"

    def start(self) -> None:
        self.added = 0
        self.kept = -1
        self.restarts: list[int] = []

    def restart(self, seed: int) -> None:
        self.restarts.append(seed)

    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        return np.tile(np.array([0.0, 1.0], np.float32), (len(inputs), 1))

    def add(
        self, rows: Rows, experts: NDArray[np.int64] | None, masks: NDArray[np.bool_] | None
    ) -> None:
        assert len(rows[0]) == 1 and rows[0].shape[1] == self.input_size
        self.added += 1

    def keep(self) -> None:
        self.kept = self.added

    def snapshot(self) -> Any:
        return self.added

    def restore(self, snapshot: Any) -> None:
        self.added = snapshot

    def save(self, folder: Path) -> None:
        (folder / self.model_file).write_text(json.dumps(self.kept))

    @property
    def experiences(self) -> int:
        return self.added

    def state(self) -> dict[str, Any]:
        return {"added": self.added, "kept": self.kept}

    def load_state(self, state: dict[str, Any]) -> None:
        self.added, self.kept = state["added"], state["kept"]


def config(**changes: Any) -> DQNConfig:
    base: dict[str, Any] = dict(
        approach="basic",
        mask="none",
        episodes=4,
        epsilon_start=0.0,
        min_epsilon=0.0,
        epsilon_decay_actions=10,
        target_update_episodes=1,
        checkpoint_every=1,
        checkpoint_min_seconds=0.0,
    )
    return DQNConfig(**{**base, **changes})


def records(out: Path) -> list[dict[str, Any]]:
    lines = (out / "metrics.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


def test_the_loop_trains_a_new_learner_on_any_env(tmp_path: Path) -> None:
    trainer = Trainer(Steps(), config(), tmp_path, learner=Counting)
    trainer.train()
    rows = records(tmp_path)
    assert [r["experiences_total"] for r in rows] == [5, 10, 15, 20]
    assert all(r["gradient_steps"] == 0 and r["memory_fills"] == 0 for r in rows)
    # greedy by its Q-values: action 1 every step, reward 1 per 2 time units
    assert [r["return"] for r in rows] == [5.0] * 4
    assert [r["throughput"] for r in rows] == [0.5] * 4  # the default score: reward rate
    assert json.loads((tmp_path / "counts.json").read_text()) == 5  # kept after episode 0
    resumed = Trainer(Steps(), config(episodes=6), tmp_path, learner=Counting)
    resumed.resume()
    assert isinstance(resumed.learner, Counting) and resumed.learner.added == 20
    resumed.train()
    assert [r["experiences_total"] for r in records(tmp_path)][-1] == 30


def test_a_rate_counts_what_it_is_told_per_its_unit(tmp_path: Path) -> None:
    score = Rate(count=lambda reward, info: 2.0 if info["good"] else 0.0, per=60.0)
    Trainer(Steps(), config(episodes=1), tmp_path, learner=Counting, score=score).train()
    assert records(tmp_path)[0]["throughput"] == pytest.approx(10 * 60.0 / 10.0)
    assert Rate()(3.0, 0.0) == 0.0  # an episode without time scores 0, not a division error


def test_the_dqn_and_the_table_are_learners(tmp_path: Path) -> None:
    assert issubclass(DQNLearner, Learner) and issubclass(TabularLearner, Learner)
    for learner in (DQNLearner, TabularLearner):
        out = tmp_path / learner.__name__
        c = config(episodes=2, min_replay=3, batch_size=2, memory_size=100)
        trainer = Trainer(Steps(), c, out, learner=learner)
        trainer.train()
        assert isinstance(trainer.learner, learner)
        assert (out / learner.model_file).exists()
        assert records(out)[-1]["experiences_total"] == 10
    with pytest.raises(ValueError, match="epsilon_decay_actions > 0"):
        Trainer(Steps(), config(epsilon_decay_actions=0), tmp_path / "t", learner=TabularLearner)


def test_an_incomplete_learner_cannot_be_made() -> None:
    class Half(Learner):
        model_file = "half"

        def start(self) -> None:
            pass

        def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
            return inputs

    with pytest.raises(TypeError, match="abstract"):
        Half(config(), 1, 2, __import__("random").Random(0), np.random.default_rng(0))  # type: ignore[abstract]


def test_a_model_file_that_is_not_one_is_named(tmp_path: Path) -> None:
    from rl.dqn import layout, load_model, save_model
    from rl.errors import RunDamaged
    from rl.mlp import MLP
    from rl.qlearning import load_table

    bad = tmp_path / "application_model.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(RunDamaged, match=r"application_model\.npz is not a Q-table"):
        load_table(bad)
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    with pytest.raises(RunDamaged, match=r"other\.npz is not a Q-table"):
        load_table(tmp_path / "other.npz")
    c = config()
    net = MLP(layout(4, 2, c))
    save_model(net, tmp_path / "net.pt")
    with pytest.raises(RunDamaged, match=r"net\.pt is not a model of this network"):
        load_model(tmp_path / "net.pt", 5, 2, c)
    assert np.array_equal(load_model(tmp_path / "net.pt", 4, 2, c).flat, net.flat)


#: 10 actions (two episodes) and up to 10 more; a review of two episodes after each.
EXTENDED = config(
    episodes=100,
    select="evaluate",
    select_every=1,
    review_episodes=2,
    actions=10,
    extension_actions=10,
)


@pytest.mark.parametrize(("reference", "episodes"), [(0.5, 4), (0.0, 2)])
def test_the_budget_extends_only_while_the_kept_model_does_not_beat_the_reference(
    tmp_path: Path, reference: float, episodes: int
) -> None:
    """The greedy policy scores 0.5 on every review episode: against a reference of 0.5
    it never beats it, so training takes its extension too; against 0 it beats it at
    once and stops at its budget, as it would without an extension."""
    extended = EXTENDED
    runs = {}
    for name, c in (
        ("extended", extended),
        ("plain", dataclasses.replace(extended, extension_actions=0)),
    ):
        out = tmp_path / name
        trainer = Trainer(Steps(), c, out, learner=Counting, reference=[reference] * 2)
        trainer.train()
        runs[name] = (records(out), json.loads((out / "selection.json").read_text()))
    rows, selection = runs["extended"]
    assert len(rows) == episodes and selection["actions_total"] == 5 * episodes
    assert selection["extended"] is (episodes == 4)
    assert selection["beats_reference"] is (reference == 0.0)
    plain_rows, plain = runs["plain"]
    assert len(plain_rows) == 2 and not plain["extended"]
    if reference == 0.0:  # the same run, with or without an extension
        assert [r["experiences_total"] for r in rows] == [
            r["experiences_total"] for r in plain_rows
        ]


def test_an_extended_run_resumes_into_its_extension(tmp_path: Path) -> None:
    c = EXTENDED
    whole = Trainer(Steps(), c, tmp_path / "whole", learner=Counting, reference=[0.5] * 2)
    whole.train()
    part = Trainer(Steps(), c, tmp_path / "part", learner=Counting, reference=[0.5] * 2)
    part.train(episodes=3)
    resumed = Trainer(Steps(), c, tmp_path / "part", learner=Counting, reference=[0.5] * 2)
    resumed.resume()
    assert resumed.budget_episode == 2 and resumed.extended
    resumed.train()
    assert resumed.episode == whole.episode == 4 and resumed.selection() == whole.selection()


def test_an_extension_may_learn_again_from_scratch(tmp_path: Path) -> None:
    from rl.seeds import attempt_seed

    c = dataclasses.replace(EXTENDED, epsilon_start=1.0, extension_restart=True)
    trainer = Trainer(Steps(), c, tmp_path, learner=Counting, reference=[0.5] * 2)
    trainer.train()
    assert isinstance(trainer.learner, Counting)
    assert trainer.learner.restarts == [attempt_seed(0, 1)] and attempt_seed(0, 1) != 0
    # exploration starts again with the restart, after the budget's two episodes
    assert [r["epsilon"] for r in records(tmp_path)] == [0.5, 0.0, 0.5, 0.0]
    assert json.loads((tmp_path / "selection.json").read_text())["restarted"]
    beaten = Trainer(Steps(), c, tmp_path / "b", learner=Counting, reference=[0.0] * 2)
    beaten.train()  # the kept model beats the reference in time: no restart
    assert isinstance(beaten.learner, Counting) and beaten.learner.restarts == []


def test_each_extension_may_learn_again_from_a_seed_of_its_own(tmp_path: Path) -> None:
    """Two extensions: the reference is never beaten, so the run restarts after its
    budget and again after its first extension, each from a seed of its own; a run
    stopped in its second extension resumes to the same end."""
    from rl.seeds import attempt_seed

    c = dataclasses.replace(
        EXTENDED, epsilon_start=1.0, extension_restart=True, extension_attempts=2
    )
    trainer = Trainer(Steps(), c, tmp_path / "whole", learner=Counting, reference=[0.5] * 2)
    trainer.train()
    assert isinstance(trainer.learner, Counting)
    assert trainer.learner.restarts == [attempt_seed(0, 1), attempt_seed(0, 2)]
    assert len(set(trainer.learner.restarts)) == 2
    assert [r["epsilon"] for r in records(tmp_path / "whole")] == [0.5, 0.0] * 3
    selection = json.loads((tmp_path / "whole" / "selection.json").read_text())
    assert selection["actions_total"] == 30 and selection["restarts"] == 2
    part = Trainer(Steps(), c, tmp_path / "part", learner=Counting, reference=[0.5] * 2)
    part.train(episodes=5)
    resumed = Trainer(Steps(), c, tmp_path / "part", learner=Counting, reference=[0.5] * 2)
    resumed.resume()
    assert resumed.restarts == 2
    resumed.train()
    assert resumed.episode == trainer.episode == 6
    assert resumed.selection() == trainer.selection()
    beaten = Trainer(Steps(), c, tmp_path / "b", learner=Counting, reference=[0.0] * 2)
    beaten.train()  # the kept model beats the reference in time: no restart at all
    assert isinstance(beaten.learner, Counting) and beaten.learner.restarts == []
    assert beaten.restarts == 0 and beaten.episode == 2


@pytest.mark.parametrize("attempts", [0, -1, True, 1.5])
def test_extension_attempts_is_a_positive_integer(tmp_path: Path, attempts: object) -> None:
    c = dataclasses.replace(EXTENDED, extension_attempts=attempts)
    with pytest.raises(ValueError, match="extension_attempts must be a positive integer"):
        Trainer(Steps(), c, tmp_path, learner=Counting)


def test_a_restarted_dqn_keeps_its_application_model() -> None:
    import random

    learner = DQNLearner(config(), 3, 2, random.Random(0), np.random.default_rng(0))
    before = learner.q.flat.copy()
    learner.application.flat[:] = 7.0
    learner.add(
        (
            np.zeros((1, 3), np.float32),
            np.zeros(1, np.int64),
            np.ones(1, np.float32),
            np.zeros((1, 3), np.float32),
            np.ones(1, np.bool_),
            np.ones(1, np.float32),
        ),
        None,
        None,
    )
    learner.restart(12345)
    assert learner.memory.size == 0 and learner.gradient_steps == 0
    assert not np.array_equal(learner.q.flat, before)
    assert np.all(learner.application.flat == 7.0)


class Payoffs(Steps):
    """Steps whose better action depends on the episode: on the confirmation episodes
    (``confirming``) action 0 earns 1 and action 1 nothing; elsewhere action 1 earns 1
    and action 0 earns 0.9."""

    def __init__(self, confirming: set[int]) -> None:
        self.confirming = confirming
        self.flipped = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        self.flipped = seed in self.confirming
        return super().reset(seed=seed)

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        obs, _, terminated, truncated, info = super().step(action)
        reward = float(action == 0) if self.flipped else (1.0 if action == 1 else 0.9)
        return obs, reward, terminated, truncated, info


class Switching(Counting):
    """Prefers action 1 for its first 10 experiences, action 0 after them."""

    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        row = [0.0, 1.0] if self.added < 10 else [1.0, 0.0]
        return np.tile(np.array(row, np.float32), (len(inputs), 1))


CONFIRMED = config(
    select="evaluate", select_every=1, review_episodes=2, confirm_candidates=2, confirm_episodes=3
)


def confirming_env() -> Payoffs:
    from rl.seeds import review_seeds

    return Payoffs(set(review_seeds(5)[2:]))


def test_the_confirmation_keeps_the_candidate_best_on_further_review_episodes(
    tmp_path: Path,
) -> None:
    """The model of episode 0 (action 1) is the review's best, 0.5 against 0.45, but
    earns nothing on the confirmation's episodes, where episode 1's (action 0) earns 0.5."""
    runs = {}
    for name, c in (
        ("confirmed", CONFIRMED),
        ("plain", config(**{**vars(CONFIRMED), "confirm_candidates": 0, "confirm_episodes": 0})),
    ):
        reference = [0.0] * (c.review_episodes + c.confirm_episodes)
        trainer = Trainer(
            confirming_env(), c, tmp_path / name, learner=Switching, reference=reference
        )
        trainer.train()
        runs[name] = json.loads((tmp_path / name / "selection.json").read_text())
        assert isinstance(trainer.learner, Switching) and trainer.learner.added == 20
    plain, confirmed = runs["plain"], runs["confirmed"]
    assert plain["kept_episode"] == 0 and "confirmation" not in plain
    assert json.loads((tmp_path / "plain" / "counts.json").read_text()) == 5
    assert confirmed["kept_episode"] == 1 and confirmed["difference"] == pytest.approx(0.45)
    confirmation = confirmed["confirmation"]
    assert confirmation["episodes"] == 3 and confirmation["chosen"] == 1
    assert confirmation["difference"] == pytest.approx(0.5) and confirmation["beats_reference"]
    assert [c["kept_episode"] for c in confirmation["candidates"]] == [0, 1]
    assert [c["confirmation_throughput"] for c in confirmation["candidates"]] == [0.0, 0.5]
    # the application model is episode 1's (10 experiences), the online values go on
    assert json.loads((tmp_path / "confirmed" / "counts.json").read_text()) == 10


def test_a_confirmed_run_resumes_to_the_same_choice(tmp_path: Path) -> None:
    """A run stopped by a signal confirms nothing; resumed, it ends as the whole run."""
    reference = [0.0] * 5

    def run(name: str) -> Trainer:
        env = confirming_env()
        return Trainer(env, CONFIRMED, tmp_path / name, learner=Switching, reference=reference)

    whole = run("whole")
    whole.train()
    part = run("part")

    def stop(record: dict[str, Any]) -> None:
        if record["episode"] == 1:
            part.stop_requested = part.interrupted = True

    part.train(on_episode=stop)
    assert part.episode == 2 and len(part.candidates) == 2
    assert json.loads((tmp_path / "part" / "selection.json").read_text())["kept_episode"] == 0
    assert part.confirmation is None
    resumed = run("part")
    resumed.resume()
    assert [c["kept_episode"] for c in resumed.candidates] == [0, 1]
    resumed.train()
    assert resumed.selection() == whole.selection()
    assert resumed.selection()["confirmation"]["chosen"] == 1


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"confirm_candidates": 3}, "go together"),
        ({"confirm_episodes": 3}, "go together"),
        ({"confirm_candidates": -1, "confirm_episodes": 3}, "non-negative"),
        ({"confirm_candidates": 2, "confirm_episodes": 3}, "select='evaluate'"),
    ],
)
def test_a_confirmation_needs_both_numbers_and_review_episodes(
    tmp_path: Path, changes: dict[str, Any], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        Trainer(Steps(), config(**changes), tmp_path, learner=Counting)


def test_a_reference_must_cover_the_confirmation_too(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"2 to review, 3 to confirm"):
        Trainer(Steps(), CONFIRMED, tmp_path, learner=Counting, reference=[0.0] * 2)
