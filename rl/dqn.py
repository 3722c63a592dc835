"""DQN with counterfactual experiences, readable top to bottom (after CleanRL's dqn.py).

One loop trains the thesis's three approaches (gantry-cell.md, "three learning
approaches"): ``adjusted`` and ``original`` learn on a :class:`RewardMachineEnv` from
every non-terminal machine state's experience; ``basic`` learns on the plain
environment. The network is the thesis's small MLP; its train step is written out in
numpy (:mod:`rl.mlp`), which on this network is several times faster than eager PyTorch.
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
from typing import Any, Literal, get_args, get_origin, get_type_hints

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from rl.checkpoint import load, save_atomic, write_text_atomic
from rl.errors import RLError
from rl.mlp import MLP, Adam, Gradients, Layout, init_like_torch, masked_max, select
from rl.replay import ReplayMemory
from rl.seeds import episode_seed, episode_seeds
from rl.shaping import potentials
from rl.wrapper import RewardMachineEnv

Approach = Literal["adjusted", "original", "basic"]


#: Checkpoints hold flat numpy parameters since the numpy train step (format 2).
CHECKPOINT_FORMAT = 2


class TrainingDiverged(RLError, RuntimeError):
    """The loss became NaN or infinite: the Q-values diverged."""


@dataclass(frozen=True)
class DQNConfig:
    """Training parameters; the defaults are the thesis's adjusted approach's (Table 9.4);
    the gantry experiments' presets are in :mod:`gantry.experiments.presets`."""

    approach: Approach = "adjusted"
    episodes: int = 100
    memory_size: int = 450_000
    min_replay: int = 10_000
    batch_size: int = 288
    epsilon_start: float = 1.0
    epsilon_decay: float = 0.998  # per episode, once the memory has been full
    min_epsilon: float = 0.001
    target_update_episodes: int = 7
    train_probability: float = 0.66
    gamma: float = 0.99
    time_discount: bool = True  # gamma ** duration
    loss: Literal["mse", "huber"] = "mse"
    double_dqn: bool = False
    hidden_layers: int = 4
    hidden_units: int = 32
    relu_layers: int = 3  # the thesis: four hidden layers, three of them ReLU
    #: Not given by the thesis: Adam with this learning rate (our choice).
    learning_rate: float = 1e-3
    #: The step size of the tabular learner (rl.qlearning.TabularTrainer).
    alpha: float = 0.1
    #: basic approach: "multiply" (the thesis's multiply layer: masked Q-values become 0
    #: in the bootstrap target; acting is masked), "neg-inf" (masked actions are never
    #: chosen, never bootstrapped) or "none" (no mask anywhere: invalid actions are
    #: errors, as for the reward-machine approaches; thesis basicModel2).
    mask: Literal["multiply", "neg-inf", "none"] = "neg-inf"
    #: > 0: epsilon falls linearly per action from epsilon_start to min_epsilon over
    #: this many actions, from the first action on (epsilon_decay is then unused).
    epsilon_decay_actions: int = 0
    #: Model selection. "review": the thesis's rule, the epsilon-greedy training
    #: episodes' mean throughput since the last target update; "evaluate": the greedy
    #: policy played on ``review_episodes`` fixed review episodes (a seed stream of its
    #: own) every ``select_every`` episodes.
    select: Literal["review", "evaluate"] = "review"
    select_every: int = 25
    review_episodes: int = 5
    seed: int = 0
    checkpoint_every: int = 25  # episodes
    #: > 0: potential-based shaping of the machine's reward (rl.shaping; the reward-
    #: machine literature's RS): r + gamma**duration * Phi(u') - Phi(u), Phi = -V from
    #: value iteration over the machine with this discount, 0 on F. 0: none.
    shaping_gamma: float = 0.0
    #: ...but not sooner than this after the last checkpoint: the original approach's
    #: first 27,000 episodes last a few milliseconds each, and a checkpoint holds the
    #: whole replay memory (about 100 MB).
    checkpoint_min_seconds: float = 60.0
    #: Record the Q-values of the probe states every this many episodes (the thesis's
    #: Fig. 9.10-9.12 take every 25th episode).
    probe_every: int = 25
    #: > 0: at most this many experiences per action, the real machine state's and
    #: others drawn at random (RewardMachineEnv's ``crm_samples``); 0: every
    #: non-terminal state's (the thesis).
    crm_samples: int = 0
    #: When exploring, take the Trainer's ``guide`` policy's action (a dispatching
    #: rule, say) with this probability instead of a uniformly random one, so that the
    #: memory holds the rule's experiences from the start. 0: random only (the thesis).
    guide_probability: float = 0.0
    #: > 0: learn from the guide's demonstrations too: every real experience is
    #: labelled with the guide's action in its state, and the loss adds this weight
    #: times DQfD's large-margin loss (rl.mlp), so that the network starts from the
    #: guide's choices and leaves them only where the TD targets say it pays.
    demonstration_weight: float = 0.0
    demonstration_margin: float = 0.8
    #: > 0: the demonstration weight falls linearly to ``demonstration_final`` over
    #: this many actions (a greedy-cloned start that the TD targets then take over,
    #: held near the guide by what is left); 0: it stays.
    demonstration_decay_actions: int = 0
    demonstration_final: float = 0.0
    #: > 0: this many actions in a row without a positive reward are a livelock: the
    #: episode ends there (truncated) and the real experience of its last action is
    #: stored as terminal, worth its reward alone, as an endless loop without reward
    #: is worth nothing. 0: no guard.
    livelock_actions: int = 0
    #: > 0: training ends with the episode in which the run's actions reach this (a
    #: budget that, unlike wall clock, gives the same model at any speed or load).
    actions: int = 0
    #: The reward-machine approaches' machine-state input: "one-hot" (the thesis) or
    #: "features", the environment's own vector per state (RewardMachineEnv's
    #: ``state_features``), which the Trainer checks the env has.
    machine_input: Literal["one-hot", "features"] = "one-hot"
    #: The reward-machine approaches act only among the actions ``info["action_mask"]``
    #: allows and bootstrap only over those each experience's next state allows (its
    #: own machine state's: RewardMachineEnv's ``action_mask_of``); the basic
    #: approach's ``mask`` decides its own.
    act_mask: bool = False

    @property
    def acts_masked(self) -> bool:
        """Whether the agent acts only among ``info["action_mask"]``: the basic
        approach by ``mask``, the reward-machine approaches by ``act_mask``."""
        return self.mask != "none" if self.approach == "basic" else self.act_mask


#: What a run fixes itself and an override may not set.
NOT_OVERRIDDEN = ("approach", "episodes", "seed", "actions")


def override_value(field: str, value: object) -> object:
    """``value`` for the DQNConfig ``field``, checked against the type of its default
    (an integer is taken for a float); ValueError names the field, or lists the fields
    that may be set."""
    fields = {f.name: f for f in dataclasses.fields(DQNConfig)}
    if field not in fields or field in NOT_OVERRIDDEN:
        settable = ", ".join(f for f in fields if f not in NOT_OVERRIDDEN)
        raise ValueError(f"{field!r} is not a field to set; the fields: {settable}")
    default = fields[field].default
    numeric = isinstance(value, int | float) and not isinstance(value, bool)
    if isinstance(default, float) and numeric:
        value = float(value)  # type: ignore[arg-type]
    if type(value) is not type(default):
        raise ValueError(f"{field} must be like {default!r}, not {value!r}")
    _check_choice(field, value)
    return value


def _check_choice(field: str, value: object) -> None:
    """ValueError unless ``value`` is one of a Literal field's choices (others pass)."""
    choices = CHOICES.get(field)
    if choices and value not in choices:
        raise ValueError(f"{field} must be one of {', '.join(map(repr, choices))}, not {value!r}")


def _choices() -> dict[str, tuple[object, ...]]:
    hints = get_type_hints(DQNConfig)
    return {name: get_args(t) for name, t in hints.items() if get_origin(t) is Literal}


#: The values a DQNConfig field of a Literal type may take.
CHOICES = _choices()


def layout(inputs: int, outputs: int, config: DQNConfig) -> Layout:
    """The thesis's network: ``hidden_layers`` of ``hidden_units``, the first
    ``relu_layers`` of them followed by a ReLU."""
    return Layout.of(inputs, outputs, config.hidden_layers, config.hidden_units, config.relu_layers)


def q_network(inputs: int, outputs: int, config: DQNConfig) -> Any:
    """The same network as a PyTorch ``nn.Sequential`` (for users of PyTorch, and the
    reference the numpy step is tested and benchmarked against)."""
    from torch import nn

    layers: list[nn.Module] = []
    size = inputs
    for i in range(config.hidden_layers):
        layers.append(nn.Linear(size, config.hidden_units))
        if i < config.relu_layers:
            layers.append(nn.ReLU())
        size = config.hidden_units
    layers.append(nn.Linear(size, outputs))
    return nn.Sequential(*layers)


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
        throughput: Callable[[list[dict[str, Any]], float], float] | None = None,
        probes: Mapping[str, NDArray[np.float32]] | None = None,
        review_env: gym.Env[Any, int] | None = None,
        guide: Guide | None = None,
        reference: Sequence[float] | None = None,
    ) -> None:
        """``probes``: named network inputs whose Q-values the metrics record every
        ``config.probe_every`` episodes. ``review_env``: where ``select="evaluate"``
        plays the greedy policy (default ``env``; its observations must match).
        ``guide(env, info)``: the action exploration takes with probability
        ``config.guide_probability``. ``reference``: a policy's throughput on each
        review episode (``review_seeds``), which each review is paired against; the
        kept model's paired difference goes to ``selection.json``."""
        self.env, self.config, self.out = env, config, Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        # A write killed halfway leaves its temporary file (the target stays whole).
        for stale in self.out.glob("*.pt.*.tmp"):
            stale.unlink()
        self.throughput = throughput or _default_throughput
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
        self._build_learner()
        self.epsilon = config.epsilon_start
        self.episode = 0
        self.actions_total = 0
        self.gradient_steps = 0
        self.review: list[float] = []  # throughputs since the last target update
        self.application_score = -float("inf")
        self.first_failure_episode: int | None = None
        self.first_fill_recorded = False
        self.stop_requested = False
        self.interrupted = False  # stopped by a signal, not by its budget
        self._review_seeds = review_seeds(config.review_episodes)
        if reference is not None and len(reference) != len(self._review_seeds):
            raise ValueError(
                f"reference: {len(reference)} throughputs for {len(self._review_seeds)} "
                "review episodes"
            )
        self.reference = None if reference is None else [float(x) for x in reference]
        #: The kept model's review against the reference (see :meth:`selection`).
        self.kept: dict[str, Any] | None = None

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

    # ------------------------------------------------------------------ the learner
    # What a learner other than the DQN (rl.qlearning.TabularTrainer) replaces.
    def _build_learner(self) -> None:
        c = self.config
        self.layout = layout(self.input_size, self.n_actions, c)
        self.q = init_like_torch(self.layout, c.seed)
        self.target = self.q.copy()
        self.application = self.q.copy()
        self.gradients = Gradients(self.layout)
        self.optimizer = Adam(self.q.flat, lr=c.learning_rate)
        self.memory = ReplayMemory(c.memory_size, self.input_size, self.n_actions)

    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        """The online Q-values of a batch of inputs."""
        return self.q.forward(inputs)

    def learn(self) -> float | None:
        """Learn after a step; the loss, or None where nothing was learned."""
        c = self.config
        if self.memory.size >= c.min_replay and self.rng.random() < c.train_probability:
            return self.train_step()
        return None

    def update_target(self) -> None:
        self.target.load(self.q)

    def keep_application(self) -> None:
        self.application.load(self.q)

    @property
    def experiences_total(self) -> int:
        return self.memory.added

    @property
    def memory_fills(self) -> int:
        return self.memory.filled_count

    def learner_state(self) -> dict[str, Any]:
        return {
            "q": self.q.flat.copy(),
            "target": self.target.flat.copy(),
            "application": self.application.flat.copy(),
            "optimizer": self.optimizer.state_dict(),
            "memory": self.memory.state_dict(),
            "gradient_steps": self.gradient_steps,
        }

    def load_learner_state(self, state: dict[str, Any]) -> None:
        self.q.flat[:] = state["q"]
        self.target.flat[:] = state["target"]
        self.application.flat[:] = state["application"]
        self.optimizer.load_state_dict(state["optimizer"])
        self.memory.load_state_dict(state["memory"])
        self.gradient_steps = state["gradient_steps"]

    def save_application(self) -> None:
        save_model(self.application, self.out / "application_model.pt")

    def write_memory_statistics(self, moment: str) -> None:
        """Add the memory's statistics now, under ``moment``, to memory_stats.json."""
        if not self.memory.size:
            return
        path = self.out / "memory_stats.json"
        stats = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
        stats[moment] = {
            "episode": self.episode,
            **self.memory.statistics(self.env_columns),
        }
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
        q = self.q_values(np.asarray(obs, np.float32)[None])[0]
        return int(np.argmax(np.where(mask, q, -np.inf)))

    # ------------------------------------------------------------------ learning
    @property
    def _bootstrap(self) -> str:
        """How the bootstrap target treats disallowed next actions (see ``mask``)."""
        c = self.config
        if c.approach == "basic":
            return c.mask
        return "neg-inf" if c.act_mask else "none"

    def train_step(self) -> float:
        """One gradient step on a sampled batch; returns the loss."""
        c = self.config
        batch = self.memory.sample(c.batch_size, self.np_rng, masks=self._bootstrap != "none")
        with np.errstate(invalid="ignore", over="ignore"):  # a non-finite loss is caught below
            loss = self._loss_and_gradients(batch)
        if not math.isfinite(loss):
            raise TrainingDiverged(
                f"the loss is {loss} at episode {self.episode}, gradient step "
                f"{self.gradient_steps + 1}: the Q-values diverged (try a lower "
                "learning_rate or loss='huber'); the last checkpoint is kept"
            )
        self.optimizer.step(self.gradients.flat)
        self.gradient_steps += 1
        return loss

    def _loss_and_gradients(self, batch: dict[str, NDArray[Any]]) -> float:
        c = self.config
        next_inputs = batch["next_inputs"]
        masks = batch.get("next_masks")
        next_q = self.target.forward(next_inputs)
        mode = self._bootstrap
        if c.double_dqn:
            if masks is not None and mode == "multiply":
                next_q = next_q * masks  # the thesis's multiply layer
            choice = select(self.q.forward(next_inputs), masks, "neg-inf")
            best = next_q[np.arange(len(choice)), choice]
        else:
            best = masked_max(next_q, masks, mode)
        gamma = np.float32(c.gamma)
        discount = np.power(gamma, batch["durations"]) if c.time_discount else gamma
        target = batch["rewards"] + np.where(batch["terminals"], 0.0, discount * best)
        weight = self.demonstration_weight()
        return self.gradients.loss_and_backward(
            self.q,
            batch["inputs"],
            batch["actions"],
            target.astype(np.float32),
            c.loss,
            experts=batch["experts"] if weight else None,
            margin=c.demonstration_margin,
            weight=weight,
        )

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
            self.memory.add(
                obs,
                action,
                reward,
                next_obs,
                terminated or cut,
                float(info.get("duration", 1.0)),
                np.asarray(info["action_mask"], bool) if "action_mask" in info else None,
                expert,
            )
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
        self.memory.add_many(*rows, experts, masks)
        return len(rows[1])

    def experience_rows(
        self, info: dict[str, Any], cut: bool = False
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.int64],
        NDArray[np.float32],
        NDArray[np.float32],
        NDArray[np.bool_],
        NDArray[np.float32],
    ]:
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
        }
        if self.kept is not None:
            result.update(self.kept)
        return result

    def greedy_throughput(self, env: gym.Env[Any, int], seed: int) -> float:
        """The throughput of one episode of ``env`` (its observations must match the
        network's) played by the greedy online policy."""
        obs, info = env.reset(seed=seed)
        infos: list[dict[str, Any]] = []
        duration, done = 0.0, False
        while not done:
            obs, _, terminated, truncated, info = env.step(
                self.act(obs, self._mask(info), greedy=True)
            )
            duration += float(info.get("duration", 1.0))
            infos.append({"delivered": info.get("delivered", False)})
            done = terminated or truncated
        return self.throughput(infos, duration)

    # ------------------------------------------------------------------ the loop
    def run_episode(self) -> dict[str, Any]:
        c = self.config
        start = time.perf_counter()
        obs, info = self.env.reset(seed=episode_seed("training", self.episode, c.seed))
        mask = self._mask(info)
        total = duration = 0.0
        steps = experiences = errors = livelocks = since_reward = 0
        infos: list[dict[str, Any]] = []
        losses: list[float] = []
        done = False
        demonstrate = bool(self.demonstration_weight()) and self.guide is not None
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
            loss = self.learn()
            if loss is not None:
                losses.append(loss)
            if info.get("failures") and self.first_failure_episode is None:
                self.first_failure_episode = self.episode
            if c.epsilon_decay_actions > 0:
                done_share = min(1.0, (self.actions_total + steps + 1) / c.epsilon_decay_actions)
                self.epsilon = c.epsilon_start + done_share * (c.min_epsilon - c.epsilon_start)
            total += reward
            duration += float(info.get("duration", 1.0))
            errors += info.get("error") is not None
            steps += 1
            infos.append({"delivered": info.get("delivered", False)})
            obs, mask, done = next_obs, self._mask(info), terminated or truncated or cut
        self.actions_total += steps
        score = self.throughput(infos, duration)
        self.review.append(score)
        if self.memory_fills > 0 and c.epsilon_decay_actions == 0:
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
            "experiences_total": self.experiences_total,
            "memory_fills": self.memory_fills,
            "epsilon": self.epsilon,
            "loss": float(np.mean(losses)) if losses else None,
            "first_failure_episode": self.first_failure_episode,
            "application_updated": app_updated,
            "gradient_steps": self.gradient_steps,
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
        if self.memory_fills > 0 and not self.first_fill_recorded:
            self.write_memory_statistics("first_fill")
            self.first_fill_recorded = True
        self.episode += 1
        return record

    def _review_and_select(self) -> tuple[bool, float | None, dict[str, Any] | None]:
        """At the episode's end: the target update and the thesis's review, or the review
        episodes; the application model kept where the review beats the best so far.
        Returns (kept now, the review's throughput, the paired review)."""
        c = self.config
        app_updated = False
        review_score: float | None = None
        if (self.episode + 1) % c.target_update_episodes == 0:
            self.update_target()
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
        if selection_score is not None and selection_score > self.application_score:
            self.keep_application()
            self.application_score, app_updated = selection_score, True
            self.kept = {
                "kept_episode": self.episode,
                "kept_actions": self.actions_total,
                **(paired or {}),
            }
        return app_updated, review_score, paired

    def probe_values(self) -> dict[str, list[float]]:
        """The Q-network's values of every action in each probe state."""
        names = list(self.probes)
        q = self.q_values(np.stack([self.probes[n] for n in names]))
        return {n: [float(v) for v in q[i]] for i, n in enumerate(names)}

    def train(
        self,
        episodes: int | None = None,
        on_episode: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        """Train until ``episodes`` in all (default: the config's); Ctrl-C or SIGTERM
        stops after the current episode with a checkpoint (a second one aborts at once,
        as KeyboardInterrupt; the last checkpoint stays whole)."""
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
            with (self.out / "metrics.jsonl").open("a", encoding="utf-8") as log:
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
        done = min(1.0, self.actions_total / c.demonstration_decay_actions)
        return c.demonstration_weight + done * (c.demonstration_final - c.demonstration_weight)

    def spent(self) -> bool:
        """The action budget (``config.actions``) is used up."""
        return 0 < self.config.actions <= self.actions_total

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT,
            "config": dataclasses.asdict(self.config),
            **self.learner_state(),
            "epsilon": self.epsilon,
            "episode": self.episode,
            "actions_total": self.actions_total,
            "review": list(self.review),
            "application_score": self.application_score,
            "kept": self.kept,
            "first_failure_episode": self.first_failure_episode,
            "first_fill_recorded": self.first_fill_recorded,
            "random": self.rng.getstate(),
            "numpy": self.np_rng.bit_generator.state,
        }

    def save(self) -> Path:
        path = self.out / "checkpoint.pt"
        save_atomic(self.state_dict(), path)
        self.save_application()
        write_text_atomic(self.out / "selection.json", json.dumps(self.selection(), indent=2))
        return path

    def resume(self) -> None:
        """Continue exactly where the last checkpoint stopped; later log lines are cut."""
        state = load(self.out / "checkpoint.pt")
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(
                f"{self.out / 'checkpoint.pt'} is not a checkpoint of this version "
                f"(format {CHECKPOINT_FORMAT}; checkpoints of the PyTorch train step cannot "
                "be resumed)"
            )
        self.load_learner_state(state)
        self.epsilon, self.episode = state["epsilon"], state["episode"]
        self.actions_total, self.review = state["actions_total"], list(state["review"])
        self.application_score = state["application_score"]
        self.kept = state.get("kept")
        self.first_failure_episode = state["first_failure_episode"]
        self.first_fill_recorded = state["first_fill_recorded"]
        self.rng.setstate(state["random"])
        self.np_rng.bit_generator.state = state["numpy"]
        lines = self._kept_metrics()
        log = self.out / "metrics.jsonl"
        write_text_atomic(log, "".join(line + "\n" for line in lines))

    def _kept_metrics(self) -> list[str]:
        """The lines of metrics.jsonl up to the checkpoint, each checked to be the record
        of its episode (the lines after it, written after the checkpoint, are cut)."""
        log = self.out / "metrics.jsonl"
        if not log.exists():
            if self.episode:
                raise ValueError(
                    f"{log} is missing, but the checkpoint is at episode {self.episode}"
                )
            return []
        lines = log.read_text(encoding="utf-8").split("\n")[: self.episode]
        if len(lines) < self.episode or (lines and lines[-1] == "" and self.episode):
            held = len([line for line in lines if line])
            raise ValueError(
                f"{log} holds {held} episode records, but the checkpoint is at episode "
                f"{self.episode}: the records of the episodes in between are missing"
            )
        for i, line in enumerate(lines):
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                record = None
            if not isinstance(record, dict) or record.get("episode") != i:
                raise ValueError(
                    f"{log}, line {i + 1}: not the record of episode {i} "
                    f"({line[:40]!r}); the log before the checkpoint is damaged"
                )
        return lines


Guide = Callable[[gym.Env[Any, int], dict[str, Any]], int]


def review_seeds(n: int) -> list[int]:
    """The seeds of the ``n`` review episodes model selection plays (a stream of
    their own, disjoint from training, validation and long runs)."""
    return episode_seeds("review", n)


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


def check_config(c: DQNConfig) -> None:
    """The fields' ranges and choices, and the fields that only a reward-machine
    approach has (ValueError names the field), before any run folder exists."""
    _check_schedule(c)
    if c.approach == "basic":
        if c.machine_input != "one-hot":
            raise ValueError(
                "machine_input is for the reward-machine approaches: the basic approach "
                "has no machine state (its grippers are in the observation)"
            )
        if c.act_mask:
            raise ValueError("act_mask is for the reward-machine approaches; basic has mask")


def _check_schedule(c: DQNConfig) -> None:
    """The fields' ranges and choices (ValueError names the field)."""
    for name in CHOICES:
        _check_choice(name, getattr(c, name))
    for name in ("crm_samples", "livelock_actions", "actions", "demonstration_decay_actions"):
        value = getattr(c, name)
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise ValueError(f"{name} must be a non-negative integer, not {value!r}")
    if not 0 <= c.guide_probability <= 1:
        raise ValueError(f"guide_probability must be in [0, 1], not {c.guide_probability}")
    for name in ("demonstration_weight", "demonstration_margin", "demonstration_final"):
        if not 0 <= getattr(c, name) < math.inf:
            raise ValueError(f"{name} must be a non-negative number, not {getattr(c, name)}")


def _default_throughput(infos: list[dict[str, Any]], duration: float) -> float:
    """Deliveries per hour of simulated time (``info["delivered"]`` flags)."""
    delivered = sum(bool(i.get("delivered")) for i in infos)
    return delivered * 3600.0 / duration if duration > 0 else 0.0


def save_model(net: MLP, path: str | Path) -> None:
    """Write a network as a PyTorch ``nn.Sequential`` state dict (atomically), so that
    :func:`q_network` and :func:`load_model` both read it."""
    import torch

    save_atomic({k: torch.from_numpy(v) for k, v in net.state_dict().items()}, path)


def load_model(path: str | Path, inputs: int, outputs: int, config: DQNConfig) -> MLP:
    """A network written by :func:`save_model` (or any such PyTorch state dict)."""
    net = MLP(layout(inputs, outputs, config))
    net.load_state_dict(load(path))
    return net
