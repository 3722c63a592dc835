"""The training loop, readable top to bottom (after CleanRL's dqn.py): act
epsilon-greedily, store the step's experiences (the counterfactual ones on a
:class:`RewardMachineEnv`), learn, review for model selection, checkpoint atomically.

What learns is a :class:`rl.learner.Learner`: the thesis's DQN (:class:`rl.dqn.DQNLearner`,
the default) or a table (:class:`rl.qlearning.TabularLearner`). An episode's score is a
:class:`Rate` (default: the reward per unit of the environment's time).
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
import signal
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from rl.checkpoint import load, save_atomic, write_text_atomic
from rl.dqn import DQNConfig, DQNLearner, check_config
from rl.errors import RunDamaged
from rl.learner import Learner, Rows
from rl.seeds import attempt_seed, episode_seed, review_seeds
from rl.shaping import potentials
from rl.wrapper import RewardMachineEnv

#: Checkpoints hold flat numpy parameters since the numpy train step (format 2).
CHECKPOINT_FORMAT = 2

#: ``guide(env, info) -> action``: a policy exploration may follow.
Guide = Callable[[gym.Env[Any, int], dict[str, Any]], int]


def _reward(reward: float, info: Mapping[str, Any]) -> float:
    return reward


@dataclass(frozen=True)
class Rate:
    """An episode's score: what its steps count (``count(reward, info)``, summed) per
    ``per`` units of the environment's time (``info["duration"]`` a step, 1 where the
    env gives none). The default, the reward per unit of time, is the average-reward
    criterion of a continuing task; the cell counts deliveries per hour."""

    count: Callable[[float, Mapping[str, Any]], float] = _reward
    per: float = 1.0

    def __call__(self, counted: float, duration: float) -> float:
        return counted * self.per / duration if duration > 0 else 0.0


def _prepare_env(env: gym.Env[Any, int], config: DQNConfig) -> None:
    """Check that ``env`` gives what ``config`` asks for (machine inputs, sampled
    counterfactuals, action masks) and set it up for them."""
    encoded = env.encoded if isinstance(env, RewardMachineEnv) else None
    if config.machine_input != "one-hot" and encoded != config.machine_input:
        raise ValueError(
            f"machine_input={config.machine_input!r} needs a RewardMachineEnv with state_features"
        )
    if config.machine_input == "one-hot" and encoded not in (None, "one-hot"):
        raise ValueError("the env encodes machine states by features: machine_input='features'")
    if config.crm_samples:
        if not isinstance(env, RewardMachineEnv):
            raise ValueError("crm_samples needs a reward machine: not the basic approach")
        env.sample_counterfactuals(config.crm_samples)
    if isinstance(env, RewardMachineEnv):
        if config.act_mask and env.action_mask_of is None:
            raise ValueError("act_mask needs a RewardMachineEnv with action_mask_of")
        env.record_masks(config.act_mask)


class Trainer:
    """Holds everything a run needs, so that it can be checkpointed and resumed."""

    def __init__(
        self,
        env: gym.Env[Any, int],
        config: DQNConfig,
        out: str | Path,
        score: Rate | None = None,
        probes: Mapping[str, NDArray[np.float32]] | None = None,
        review_env: gym.Env[Any, int] | None = None,
        guide: Guide | None = None,
        reference: Sequence[float] | None = None,
        learner: type[Learner] = DQNLearner,
    ) -> None:
        """``score``: an episode's score, which the metrics record as its throughput
        and model selection maximises (default: the reward rate). ``probes``: named
        network inputs whose Q-values the metrics record every ``config.probe_every``
        episodes. ``review_env``: where ``select="evaluate"`` plays the greedy policy
        (default ``env``; its observations must match). ``guide(env, info)``: the action
        exploration takes with probability ``config.guide_probability``. ``reference``:
        a policy's throughput on each review episode (``review_seeds``), which each
        review is paired against; the kept model's paired difference goes to
        ``selection.json``. ``learner``: what learns (default: the DQN)."""
        self.env, self.config, self.out = env, config, Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        # A write killed halfway leaves its temporary file (the target stays whole).
        for stale in self.out.glob("*.pt.*.tmp"):
            stale.unlink()
        self.score = score or Rate()
        self.review_env = review_env or env
        check_config(config)
        if (config.guide_probability or config.demonstration_weight) and guide is None:
            raise ValueError("guide_probability or demonstration_weight > 0 needs a guide policy")
        self.guide = guide
        _prepare_env(env, config)
        self.rng = random.Random(config.seed)
        self.np_rng = np.random.default_rng(config.seed)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError("the DQN needs a 1-D Box observation space")
        self.n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
        self.input_size = int(space.shape[0])
        self.probes = {name: np.asarray(x, np.float32) for name, x in (probes or {}).items()}
        for name, x in self.probes.items():
            if x.shape != (self.input_size,):
                raise ValueError(
                    f"probe {name!r}: shape {x.shape}, the network takes ({self.input_size},)"
                )
        self._machine_inputs(env, config)
        self.learner = learner(config, self.input_size, self.n_actions, self.rng, self.np_rng)
        self.epsilon = config.epsilon_start
        self.episode = 0
        self.actions_total = 0
        self.review: list[float] = []  # throughputs since the last target update
        self.application_score = -float("inf")
        self.first_failure_episode: int | None = None
        self.first_fill_recorded = False
        #: the episode count when the action budget was reached (None: not yet)
        self.budget_episode: int | None = None
        #: the actions before the current attempt (an extension's restart) began, and
        #: the extension's fresh starts so far (``extension_attempts`` at most)
        self.attempt_start, self.restarts = 0, 0
        self.stop_requested = False
        self.interrupted = False  # stopped by a signal, not by its budget
        n, m = config.review_episodes, config.confirm_episodes
        seeds = review_seeds(n + m)
        self._review_seeds, self._confirm_seeds = seeds[:n], seeds[n:]
        if reference is not None and len(reference) != len(seeds):
            raise ValueError(
                f"reference: {len(reference)} throughputs for {len(seeds)} review episodes"
                + (f" ({n} to review, {m} to confirm)" if m else "")
            )
        ref = None if reference is None else [float(x) for x in reference]
        self.reference = None if ref is None else ref[:n]
        self.confirm_reference = None if ref is None else ref[n:]
        #: The kept model's review against the reference (see :meth:`selection`).
        self.kept: dict[str, Any] | None = None
        #: The reviews' best models (``confirm_candidates``), best first: each with its
        #: review, its values, and its confirmation once played (:meth:`confirm`).
        self.candidates: list[dict[str, Any]] = []
        #: The confirmation's figures of every candidate and which one was kept.
        self.confirmation: dict[str, Any] | None = None

    def _machine_inputs(self, env: gym.Env[Any, int], config: DQNConfig) -> None:
        """The input columns of the environment and the machine, the machine states'
        input rows and their shaping potentials."""
        # The memory statistics group inputs by their environment part.
        self.env_columns = self.input_size
        self.machine_columns = 0
        if isinstance(env, RewardMachineEnv):
            self.machine_columns = env.machine_encoding.shape[1]
            self.env_columns -= self.machine_columns
        # The machine states' input rows; the last row (index -1) is F's zeros.
        self._machine_rows = (
            env.machine_encoding
            if isinstance(env, RewardMachineEnv)
            else np.zeros((1, 0), dtype=np.float32)
        )
        # Shaping potentials per machine state; the last entry (index -1) is F's 0.
        n_states = len(env.machine_states) if isinstance(env, RewardMachineEnv) else 0
        self._phi = np.zeros(n_states + 1, dtype=np.float32)
        if config.shaping_gamma:
            if not 0 < config.shaping_gamma < 1:
                raise ValueError(f"shaping_gamma must be in (0, 1), not {config.shaping_gamma}")
            if not isinstance(env, RewardMachineEnv) or config.approach == "basic":
                raise ValueError("reward shaping needs a reward machine: not the basic approach")
            phi = potentials(env.machine, config.shaping_gamma)
            self._phi[:-1] = [phi[u] for u in env.machine_states]

    def write_memory_statistics(self, moment: str) -> None:
        """Add the memory's statistics now, under ``moment``, to memory_stats.json."""
        statistics = self.learner.memory_statistics(self.env_columns)
        if statistics is None:
            return
        path = self.out / "memory_stats.json"
        stats = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
        stats[moment] = {"episode": self.episode, **statistics}
        write_text_atomic(path, json.dumps(stats, indent=1))

    # ------------------------------------------------------------------ acting
    def _mask(self, info: dict[str, Any]) -> np.ndarray[Any, Any]:
        if self.config.acts_masked and "action_mask" in info:
            return np.asarray(info["action_mask"], dtype=bool)
        return np.ones(self.n_actions, dtype=bool)

    def act(
        self,
        obs: np.ndarray[Any, Any],
        mask: np.ndarray[Any, Any],
        greedy: bool = False,
        info: dict[str, Any] | None = None,
    ) -> int:
        allowed = np.flatnonzero(mask)
        if not greedy and self.rng.random() < self.epsilon:
            p = self.config.guide_probability
            if p and self.guide is not None and self.rng.random() < p:
                return self.guide(self.env, info or {})
            return int(allowed[self.rng.randrange(len(allowed))])
        q = self.learner.q_values(np.asarray(obs, np.float32)[None])[0]
        return int(np.argmax(np.where(mask, q, -np.inf)))

    # ------------------------------------------------------------------ experiences
    def remember(
        self,
        obs: np.ndarray[Any, Any],
        action: int,
        reward: float,
        next_obs: np.ndarray[Any, Any],
        info: dict[str, Any],
        terminated: bool,
        cut: bool = False,
        expert: int = -1,
    ) -> int:
        """Store the step's experiences; returns how many. ``cut``: the livelock guard
        ended the episode here, so the real experience is terminal; ``expert``: the
        guide's action in the real state (-1: none)."""
        if self.config.approach == "basic":
            rows: Rows = (
                np.asarray(obs, np.float32)[None],
                np.array([action], np.int64),
                np.array([reward], np.float32),
                np.asarray(next_obs, np.float32)[None],
                np.array([terminated or cut]),
                np.array([float(info.get("duration", 1.0))], np.float32),
            )
            mask = np.asarray(info["action_mask"], bool)[None] if "action_mask" in info else None
            self.learner.add(rows, np.array([expert], np.int64), mask)
            return 1
        rows = self.experience_rows(info, cut)
        experts = None
        if expert >= 0:
            assert isinstance(self.env, RewardMachineEnv)
            real = self.env.machine_index[info["rm_state"]]
            experts = np.where([e.machine == real for e in info["experiences"]], expert, -1).astype(
                np.int64
            )
        masks = None
        if self.config.act_mask:
            all_allowed = np.ones(self.n_actions, np.bool_)
            masks = np.stack(
                [all_allowed if e.next_mask is None else e.next_mask for e in info["experiences"]]
            )
        self.learner.add(rows, experts, masks)
        return len(rows[1])

    def experience_rows(self, info: dict[str, Any], cut: bool = False) -> Rows:
        """A step's counterfactual experiences as network inputs: inputs, actions,
        rewards, next inputs (zeros where terminal), terminal flags, durations; with
        ``cut``, the real machine state's experience is terminal."""
        experiences = info["experiences"]
        rows = self._machine_rows
        machines = np.fromiter((e.machine for e in experiences), np.int64)
        next_machines = np.fromiter((e.next_machine for e in experiences), np.int64)
        terminal = np.fromiter((e.terminal for e in experiences), np.bool_)
        if cut:
            assert isinstance(self.env, RewardMachineEnv)
            terminal |= machines == self.env.machine_index[info["rm_state"]]
        inputs = np.hstack([np.stack([e.observation for e in experiences]), rows[machines]])
        next_inputs = np.hstack(
            [np.stack([e.next_observation for e in experiences]), rows[next_machines]]
        )
        next_inputs[terminal] = 0.0
        rewards = np.fromiter((e.reward for e in experiences), np.float32)
        durations = np.fromiter((e.duration for e in experiences), np.float32)
        c = self.config
        if c.shaping_gamma:
            discount = np.power(c.gamma, durations) if c.time_discount else c.gamma
            rewards = rewards + discount * self._phi[next_machines] - self._phi[machines]
        return (
            inputs,
            np.fromiter((e.action for e in experiences), np.int64),
            rewards.astype(np.float32),
            next_inputs,
            terminal,
            durations,
        )

    # ------------------------------------------------------------------ selection
    def review_score(self) -> float:
        """Mean throughput of the greedy online policy on the fixed review episodes."""
        return float(np.mean(self.review_throughputs()))

    def review_throughputs(self) -> list[float]:
        """The greedy online policy's throughput on each fixed review episode."""
        return [self.greedy_throughput(self.review_env, seed) for seed in self._review_seeds]

    def selection(self) -> dict[str, Any]:
        """How the kept application model did on the review episodes against the
        reference, paired: ``beats_reference`` when the mean difference exceeds twice
        its standard error. With a reference, ``application_score`` is that lower end
        (mean - 2 se), which selection maximises; else the mean review throughput."""
        result: dict[str, Any] = {
            "select": self.config.select,
            "review_episodes": len(self._review_seeds),
            "application_score": self.application_score,
            "reference": self.reference is not None,
            "actions_total": self.actions_total,
            "extended": self.extended,
            "restarted": self.attempt_start > 0,
            "restarts": self.restarts,
        }
        if self.kept is not None:
            result.update(self.kept)
        if self.confirmation is not None:
            result["confirmation"] = self.confirmation
        return result

    def greedy_throughput(self, env: gym.Env[Any, int], seed: int) -> float:
        """The throughput of one episode of ``env`` (its observations must match the
        network's) played by the greedy online policy."""
        obs, info = env.reset(seed=seed)
        counted = duration = 0.0
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(
                self.act(obs, self._mask(info), greedy=True)
            )
            duration += float(info.get("duration", 1.0))
            counted += self.score.count(float(reward), info)
            done = terminated or truncated
        return self.score(counted, duration)

    # ------------------------------------------------------------------ the loop
    def run_episode(self) -> dict[str, Any]:
        c = self.config
        start = time.perf_counter()
        obs, info = self.env.reset(seed=episode_seed("training", self.episode, c.seed))
        mask = self._mask(info)
        total = duration = counted = 0.0
        steps = experiences = errors = livelocks = since_reward = 0
        losses: list[float] = []
        done = False
        # the weight follows the actions of the attempt, which change between episodes
        weight = self.demonstration_weight()
        demonstrate = bool(weight) and self.guide is not None
        while not done:
            expert = self.guide(self.env, info) if demonstrate else -1  # type: ignore[misc]
            action = self.act(obs, mask, info=info)
            next_obs, raw_reward, terminated, truncated, info = self.env.step(action)
            reward = float(raw_reward)
            since_reward = 0 if reward > 0 else since_reward + 1
            cut = 0 < c.livelock_actions <= since_reward and not (terminated or truncated)
            experiences += self.remember(
                obs, action, reward, next_obs, info, terminated, cut, expert
            )
            livelocks += cut
            loss = self.learner.learn(weight, self.episode)
            if loss is not None:
                losses.append(loss)
            if info.get("failures") and self.first_failure_episode is None:
                self.first_failure_episode = self.episode
            if c.epsilon_decay_actions > 0:
                done_share = min(1.0, (self.learnt + steps + 1) / c.epsilon_decay_actions)
                self.epsilon = c.epsilon_start + done_share * (c.min_epsilon - c.epsilon_start)
            total += reward
            duration += float(info.get("duration", 1.0))
            errors += info.get("error") is not None
            steps += 1
            counted += self.score.count(reward, info)
            obs, mask, done = next_obs, self._mask(info), terminated or truncated or cut
        self.actions_total += steps
        score = self.score(counted, duration)
        self.review.append(score)
        if self.learner.memory_fills > 0 and c.epsilon_decay_actions == 0:
            self.epsilon = max(c.min_epsilon, self.epsilon * c.epsilon_decay)
        app_updated, review_score, paired = self._review_and_select()
        record: dict[str, Any] = {
            "episode": self.episode,
            "throughput": score,
            "return": total,
            "duration": duration,
            "steps": steps,
            "errors": errors,
            "livelock": bool(livelocks),
            "actions_total": self.actions_total,
            "experiences_total": self.learner.experiences,
            "memory_fills": self.learner.memory_fills,
            "epsilon": self.epsilon,
            "loss": float(np.mean(losses)) if losses else None,
            "first_failure_episode": self.first_failure_episode,
            "application_updated": app_updated,
            "gradient_steps": self.learner.gradient_steps,
            "wall_seconds": time.perf_counter() - start,
        }
        if c.select == "evaluate" and review_score is not None:
            record["review_throughput"] = review_score
        if paired is not None:
            record["review_against_reference"] = paired["difference"]
        if isinstance(self.env, RewardMachineEnv):
            record["machine_states_visited"] = sorted(set(self.env.trace))
        if self.probes and self.episode % c.probe_every == 0:
            record["probe_q"] = self.probe_values()
        if self.learner.memory_fills > 0 and not self.first_fill_recorded:
            self.write_memory_statistics("first_fill")
            self.first_fill_recorded = True
        self.episode += 1
        self._extend()
        return record

    def _extend(self) -> None:
        """At an episode's end: note where the action budget is reached, and start an
        extension afresh (``extension_restart``) where the current attempt (the budget,
        then each extension) is used up and the kept model does not beat the reference."""
        c = self.config
        if self.budget_episode is None and 0 < c.actions <= self.actions_total:
            self.budget_episode = self.episode
        length = c.extension_actions if self.restarts else c.actions
        if (
            self.budget_episode is not None
            and c.extension_restart
            and self.restarts < c.extension_attempts
            and self.learnt >= length
            and not self.spent()
        ):
            self._restart()

    @property
    def learnt(self) -> int:
        """The actions of the current attempt, which exploration and demonstrations
        follow."""
        return self.actions_total - self.attempt_start

    def _restart(self) -> None:
        """The extension's fresh start: the learner from a seed of its own, exploration
        and demonstrations from their beginning; the kept model stays."""
        self.attempt_start = self.actions_total
        self.restarts += 1
        self.learner.restart(attempt_seed(self.config.seed, self.restarts))
        self.epsilon = self.config.epsilon_start
        self.review = []

    def _review_and_select(self) -> tuple[bool, float | None, dict[str, Any] | None]:
        """At the episode's end: the target update and the thesis's review, or the review
        episodes; the application model kept where the review beats the best so far.
        Returns (kept now, the review's throughput, the paired review)."""
        c = self.config
        app_updated = False
        review_score: float | None = None
        if (self.episode + 1) % c.target_update_episodes == 0:
            self.learner.end_of_period()
            if c.select == "review":
                review_score = float(np.mean(self.review))
            self.review = []
        paired: dict[str, Any] | None = None
        selection_score = review_score
        if c.select == "evaluate" and (self.episode + 1) % c.select_every == 0:
            scores = self.review_throughputs()
            review_score = selection_score = float(np.mean(scores))
            if self.reference is not None:
                # paired against the reference, a model is kept by the lower end of its
                # difference (mean - 2 se): one that collapses on some episodes loses
                paired = paired_difference(scores, self.reference)
                selection_score = paired["difference"] - 2 * paired["standard_error"]
        if selection_score is None:
            return app_updated, review_score, paired
        reviewed = {
            "kept_episode": self.episode,
            "kept_actions": self.actions_total,
            **(paired or {}),
        }
        if selection_score > self.application_score:
            self.learner.keep()
            self.application_score, app_updated = selection_score, True
            self.kept = reviewed
        if c.select == "evaluate":
            self._add_candidate(selection_score, reviewed)
        return app_updated, review_score, paired

    def _add_candidate(self, score: float, reviewed: dict[str, Any]) -> None:
        """The reviewed model joins the candidates if it is among the best so far."""
        k = self.config.confirm_candidates
        if not k or (len(self.candidates) == k and score <= self.candidates[-1]["score"]):
            return
        self.candidates.append(
            {"score": score, **reviewed, "values": self.learner.snapshot(), "confirmation": None}
        )
        # stable: of equal scores the earlier model stays ahead, as in the review's rule
        self.candidates.sort(key=lambda c: -c["score"])
        del self.candidates[k:]
        self.confirmation = None

    def confirm(self) -> dict[str, Any] | None:
        """Play each candidate on the confirmation episodes and keep the best as the
        application model (paired against the reference: the highest mean - 2 se; else
        the highest mean throughput). Candidates played before are not played again.
        Returns the confirmation's figures (None without candidates)."""
        if not self.candidates:
            return None
        online = self.learner.snapshot()
        for candidate in self.candidates:
            if candidate["confirmation"] is None:
                self.learner.restore(candidate["values"])
                scores = [
                    self.greedy_throughput(self.review_env, seed) for seed in self._confirm_seeds
                ]
                result: dict[str, Any] = {"throughput": float(np.mean(scores))}
                if self.confirm_reference is not None:
                    result.update(paired_difference(scores, self.confirm_reference))
                    result["score"] = result["difference"] - 2 * result["standard_error"]
                else:
                    result["score"] = result["throughput"]
                candidate["confirmation"] = result
        best = max(
            range(len(self.candidates)), key=lambda i: self.candidates[i]["confirmation"]["score"]
        )
        chosen = self.candidates[best]
        self.learner.restore(chosen["values"])
        self.learner.keep()
        self.learner.restore(online)
        self.kept = {
            k: v for k, v in chosen.items() if k not in ("values", "confirmation", "score")
        }
        self.confirmation = {
            "episodes": len(self._confirm_seeds),
            "chosen": best,
            **{k: v for k, v in chosen["confirmation"].items() if k != "score"},
            "candidates": [
                {
                    "kept_episode": c["kept_episode"],
                    "kept_actions": c["kept_actions"],
                    "review_score": c["score"],
                    **{f"confirmation_{k}": v for k, v in c["confirmation"].items()},
                }
                for c in self.candidates
            ],
        }
        return self.confirmation

    def probe_values(self) -> dict[str, list[float]]:
        """The Q-network's values of every action in each probe state."""
        names = list(self.probes)
        q = self.learner.q_values(np.stack([self.probes[n] for n in names]))
        return {n: [float(v) for v in q[i]] for i, n in enumerate(names)}

    def train(
        self,
        episodes: int | None = None,
        on_episode: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        """Train until ``episodes`` in all (default: the config's); Ctrl-C or SIGTERM
        stops after the current episode with a checkpoint (a second one aborts at once,
        as KeyboardInterrupt; the last checkpoint stays whole).

        numpy's BLAS runs on one thread meanwhile: the order in which a threaded matrix
        product sums depends on the thread count, so on larger networks a seed's model
        would differ between machines with different numbers of cores."""
        goal = self.config.episodes if episodes is None else episodes
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def request_stop(signum: int, frame: object) -> None:
            if self.stop_requested:
                for s, handler in previous.items():
                    signal.signal(s, handler)
                raise KeyboardInterrupt
            self.stop_requested = self.interrupted = True
            print(
                "\nstopping after this episode (Ctrl-C again to abort without saving)", flush=True
            )

        for s in previous:
            signal.signal(s, request_stop)
        try:
            last_save = time.monotonic()
            log_path = self.out / "metrics.jsonl"
            with (
                threadpool_limits(limits=1, user_api="blas"),
                log_path.open("a", encoding="utf-8") as log,
            ):
                while self.episode < goal and not self.stop_requested and not self.spent():
                    record = self.run_episode()
                    log.write(json.dumps(record) + "\n")
                    log.flush()
                    if on_episode is not None:
                        on_episode(record)
                    due = (
                        self.episode % self.config.checkpoint_every == 0
                        and time.monotonic() - last_save >= self.config.checkpoint_min_seconds
                    )
                    if due or self.episode == goal or self.spent():
                        self.save()
                        last_save = time.monotonic()
                if not self.interrupted and self.candidates and self.confirmation is None:
                    self.confirm()
                    self.save()
            if self.stop_requested:
                self.save()
            self.write_memory_statistics("end")
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    def demonstration_weight(self) -> float:
        """The large-margin loss's weight now (``demonstration_decay_actions``)."""
        c = self.config
        if not c.demonstration_decay_actions:
            return c.demonstration_weight
        done = min(1.0, self.learnt / c.demonstration_decay_actions)
        return c.demonstration_weight + done * (c.demonstration_final - c.demonstration_weight)

    def spent(self) -> bool:
        """The action budget (``config.actions``) is used up, and with
        ``extension_actions`` the kept model beats the reference or the extensions
        (``extension_attempts`` of them) are used up too."""
        c = self.config
        if not 0 < c.actions <= self.actions_total:
            return False
        if c.extension_actions and self.reference is not None and not self.kept_beats():
            return self.actions_total >= c.actions + c.extension_attempts * c.extension_actions
        return True

    @property
    def extended(self) -> bool:
        """Training went on past the action budget (``extension_actions``)."""
        return self.budget_episode is not None and self.episode > self.budget_episode

    def kept_beats(self) -> bool:
        """The kept model beats the reference on the review episodes."""
        return self.kept is not None and bool(self.kept.get("beats_reference"))

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT,
            "config": dataclasses.asdict(self.config),
            **self.learner.state(),
            "epsilon": self.epsilon,
            "episode": self.episode,
            "actions_total": self.actions_total,
            "review": list(self.review),
            "application_score": self.application_score,
            "kept": self.kept,
            "candidates": self.candidates,
            "confirmation": self.confirmation,
            "first_failure_episode": self.first_failure_episode,
            "first_fill_recorded": self.first_fill_recorded,
            "budget_episode": self.budget_episode,
            "attempt_start": self.attempt_start,
            "restarts": self.restarts,
            "random": self.rng.getstate(),
            "numpy": self.np_rng.bit_generator.state,
        }

    def save(self) -> Path:
        path = self.out / "checkpoint.pt"
        save_atomic(self.state_dict(), path)
        self.learner.save(self.out)
        write_text_atomic(self.out / "selection.json", json.dumps(self.selection(), indent=2))
        return path

    def resume(self) -> None:
        """Continue exactly where the last checkpoint stopped; later log lines are cut.
        :class:`RunDamaged` names a checkpoint or log that cannot be read back."""
        path = self.out / "checkpoint.pt"
        state = load(path)
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            raise RunDamaged(
                f"{path} is not a checkpoint of this version (format {CHECKPOINT_FORMAT}; "
                "checkpoints of the PyTorch train step cannot be resumed)"
            )
        try:
            self._load_state(state)
        except (KeyError, TypeError, ValueError, IndexError) as error:
            raise RunDamaged(
                f"{path} is not a checkpoint of this run: {type(error).__name__} {error}"
            ) from error
        lines = self._kept_metrics()
        log = self.out / "metrics.jsonl"
        write_text_atomic(log, "".join(line + "\n" for line in lines))

    def _load_state(self, state: dict[str, Any]) -> None:
        self.learner.load_state(state)
        self.epsilon, self.episode = state["epsilon"], state["episode"]
        self.actions_total, self.review = state["actions_total"], list(state["review"])
        self.application_score = state["application_score"]
        self.kept = state.get("kept")
        self.candidates = list(state.get("candidates", []))
        self.confirmation = state.get("confirmation")
        self.first_failure_episode = state["first_failure_episode"]
        self.first_fill_recorded = state["first_fill_recorded"]
        self.budget_episode = state.get("budget_episode")
        self.attempt_start = state.get("attempt_start", 0)
        # checkpoints from before extension_attempts held one restart at most
        self.restarts = state.get("restarts", int(self.attempt_start > 0))
        self.rng.setstate(state["random"])
        self.np_rng.bit_generator.state = state["numpy"]

    def _kept_metrics(self) -> list[str]:
        """The lines of metrics.jsonl up to the checkpoint, each checked to be the record
        of its episode (the lines after it, written after the checkpoint, are cut)."""
        log = self.out / "metrics.jsonl"
        if not log.exists():
            if self.episode:
                raise RunDamaged(
                    f"{log} is missing, but the checkpoint is at episode {self.episode}"
                )
            return []
        lines = log.read_text(encoding="utf-8").split("\n")[: self.episode]
        if len(lines) < self.episode or (lines and lines[-1] == "" and self.episode):
            held = len([line for line in lines if line])
            raise RunDamaged(
                f"{log} holds {held} episode records, but the checkpoint is at episode "
                f"{self.episode}: the records of the episodes in between are missing"
            )
        for i, line in enumerate(lines):
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                record = None
            if not isinstance(record, dict) or record.get("episode") != i:
                raise RunDamaged(
                    f"{log}, line {i + 1}: not the record of episode {i} "
                    f"({line[:40]!r}); the log before the checkpoint is damaged"
                )
        return lines


def paired_difference(scores: Sequence[float], reference: Sequence[float]) -> dict[str, Any]:
    """``scores - reference`` episode by episode: mean, standard error, wins, and
    whether the mean exceeds twice its standard error."""
    d = np.asarray(scores, float) - np.asarray(reference, float)
    se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.inf
    mean = float(d.mean())
    return {
        "difference": mean,
        "standard_error": se,
        "wins": int((d > 0).sum()),
        "losses": int((d < 0).sum()),
        "beats_reference": bool(mean > 2 * se),
    }
