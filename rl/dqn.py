"""The thesis's DQN (Table 9.4) as a learner of :class:`rl.trainer.Trainer`'s loop: its
settings (:class:`DQNConfig`, which the loop and the tabular learner read too), the
small MLP and its train step, written out in numpy (:mod:`rl.mlp`; on this network
several times faster than eager PyTorch), a replay memory and a target network.

One loop trains the thesis's three approaches (gantry-cell.md, "three learning
approaches"): ``adjusted`` and ``original`` learn on a :class:`RewardMachineEnv` from
every non-terminal machine state's experience; ``basic`` learns on the plain
environment.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal, get_args, get_origin, get_type_hints

import numpy as np
from numpy.typing import NDArray

from rl.checkpoint import load, save_atomic
from rl.errors import RLError, RunDamaged
from rl.learner import Learner, Rows
from rl.mlp import MLP, Adam, Gradients, Layout, init_like_torch, masked_max, select
from rl.replay import ReplayMemory

Approach = Literal["adjusted", "original", "basic"]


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
    #: The step size of the tabular learner (rl.qlearning.TabularLearner).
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
    #: > 0 (with ``select="evaluate"``): this many of the reviews' best models are
    #: kept as candidates, and when training ends each plays ``confirm_episodes``
    #: further review episodes (the review stream's next ones); the candidate best on
    #: those (paired against the reference: mean - 2 se) becomes the application
    #: model. The best of many reviews on 20 episodes is partly luck (its review
    #: overstates it); a second test on other episodes corrects for it. 0: the
    #: review's best is kept.
    confirm_candidates: int = 0
    confirm_episodes: int = 0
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
    #: > 0: where the action budget is spent but the kept model does not beat the
    #: reference on its review episodes (``beats_reference``), training goes on for up
    #: to this many more actions, ending with the first episode whose model does. A run
    #: whose kept model beats the reference ends where it would without it.
    extension_actions: int = 0
    #: The extension learns again from scratch (new initial values, from a seed of its
    #: own, an empty memory, exploration and demonstrations from their start), keeping
    #: the kept model until a new one beats it; else it goes on learning as it was.
    extension_restart: bool = False
    #: How many extensions of ``extension_actions`` a run may take, one after another
    #: while its kept model does not beat the reference; with ``extension_restart``
    #: each learns again from a seed of its own (``rl.seeds.attempt_seed``). 1: one.
    extension_attempts: int = 1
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
    names = ("crm_samples", "livelock_actions", "actions", "extension_actions")
    confirm = ("confirm_candidates", "confirm_episodes")
    for name in (*names, *confirm, "demonstration_decay_actions"):
        value = getattr(c, name)
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise ValueError(f"{name} must be a non-negative integer, not {value!r}")
    attempts = c.extension_attempts
    if not isinstance(attempts, int) or isinstance(attempts, bool) or attempts < 1:
        raise ValueError(f"extension_attempts must be a positive integer, not {attempts!r}")
    if not 0 <= c.guide_probability <= 1:
        raise ValueError(f"guide_probability must be in [0, 1], not {c.guide_probability}")
    if (c.confirm_candidates > 0) != (c.confirm_episodes > 0):
        raise ValueError(
            "confirm_candidates and confirm_episodes go together (both > 0, or both 0), "
            f"not {c.confirm_candidates} and {c.confirm_episodes}"
        )
    if c.confirm_candidates and c.select != "evaluate":
        raise ValueError("confirm_candidates needs select='evaluate' (review episodes to confirm)")
    for name in ("demonstration_weight", "demonstration_margin", "demonstration_final"):
        if not 0 <= getattr(c, name) < math.inf:
            raise ValueError(f"{name} must be a non-negative number, not {getattr(c, name)}")


class DQNLearner(Learner):
    """The DQN: an online network, a target network, an application copy, Adam and a
    replay memory; after each step it trains on a sampled batch with probability
    ``train_probability`` once the memory holds ``min_replay`` experiences."""

    model_file: ClassVar[str] = "application_model.pt"

    def start(self) -> None:
        c = self.config
        self.layout = layout(self.input_size, self.n_actions, c)
        self.gradients = Gradients(self.layout)
        self._initial(c.seed)
        self.application = self.q.copy()

    def _initial(self, seed: int) -> None:
        c = self.config
        self.q = init_like_torch(self.layout, seed)
        self.target = self.q.copy()
        self.optimizer = Adam(self.q.flat, lr=c.learning_rate)
        self.memory = ReplayMemory(c.memory_size, self.input_size, self.n_actions)
        self._gradient_steps = 0

    def restart(self, seed: int) -> None:
        self._initial(seed)

    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        return self.q.forward(inputs)

    def add(
        self, rows: Rows, experts: NDArray[np.int64] | None, masks: NDArray[np.bool_] | None
    ) -> None:
        self.memory.add_many(*rows, experts, masks)

    def learn(self, demonstration_weight: float, episode: int) -> float | None:
        c = self.config
        if self.memory.size >= c.min_replay and self.rng.random() < c.train_probability:
            return self.train_step(episode, demonstration_weight)
        return None

    def end_of_period(self) -> None:
        self.target.load(self.q)

    def keep(self) -> None:
        self.application.load(self.q)

    def snapshot(self) -> NDArray[np.float32]:
        return self.q.flat.copy()

    def restore(self, snapshot: Any) -> None:
        self.q.flat[:] = snapshot

    def save(self, folder: Path) -> None:
        save_model(self.application, folder / self.model_file)

    @property
    def experiences(self) -> int:
        return self.memory.added

    @property
    def memory_fills(self) -> int:
        return self.memory.filled_count

    @property
    def gradient_steps(self) -> int:
        return self._gradient_steps

    def memory_statistics(self, env_columns: int) -> dict[str, Any] | None:
        return self.memory.statistics(env_columns) if self.memory.size else None

    def state(self) -> dict[str, Any]:
        return {
            "q": self.q.flat.copy(),
            "target": self.target.flat.copy(),
            "application": self.application.flat.copy(),
            "optimizer": self.optimizer.state_dict(),
            "memory": self.memory.state_dict(),
            "gradient_steps": self._gradient_steps,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.q.flat[:] = state["q"]
        self.target.flat[:] = state["target"]
        self.application.flat[:] = state["application"]
        self.optimizer.load_state_dict(state["optimizer"])
        self.memory.load_state_dict(state["memory"])
        self._gradient_steps = state["gradient_steps"]

    @property
    def bootstrap(self) -> str:
        """How the bootstrap target treats disallowed next actions (see ``mask``)."""
        c = self.config
        if c.approach == "basic":
            return c.mask
        return "neg-inf" if c.act_mask else "none"

    def train_step(self, episode: int = 0, demonstration_weight: float | None = None) -> float:
        """One gradient step on a sampled batch; returns the loss. The large-margin
        loss's weight: ``demonstration_weight``, default the config's."""
        c = self.config
        weight = c.demonstration_weight if demonstration_weight is None else demonstration_weight
        batch = self.memory.sample(c.batch_size, self.np_rng, masks=self.bootstrap != "none")
        with np.errstate(invalid="ignore", over="ignore"):  # a non-finite loss is caught below
            loss = self._loss_and_gradients(batch, weight)
        if not math.isfinite(loss):
            raise TrainingDiverged(
                f"the loss is {loss} at episode {episode}, gradient step "
                f"{self._gradient_steps + 1}: the Q-values diverged (try a lower "
                "learning_rate or loss='huber'); the last checkpoint is kept"
            )
        self.optimizer.step(self.gradients.flat)
        self._gradient_steps += 1
        return loss

    def _loss_and_gradients(self, batch: dict[str, NDArray[Any]], weight: float) -> float:
        c = self.config
        next_inputs = batch["next_inputs"]
        masks = batch.get("next_masks")
        next_q = self.target.forward(next_inputs)
        mode = self.bootstrap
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


def save_model(net: MLP, path: str | Path) -> None:
    """Write a network as a PyTorch ``nn.Sequential`` state dict (atomically), so that
    :func:`q_network` and :func:`load_model` both read it."""
    import torch

    save_atomic({k: torch.from_numpy(v) for k, v in net.state_dict().items()}, path)


def load_model(path: str | Path, inputs: int, outputs: int, config: DQNConfig) -> MLP:
    """A network written by :func:`save_model` (or any such PyTorch state dict);
    :class:`RunDamaged` names a file that is not one of this network's."""
    net = MLP(layout(inputs, outputs, config))
    state = load(path)
    try:
        net.load_state_dict(state)
    except (KeyError, ValueError, TypeError, AttributeError) as error:
        raise RunDamaged(f"{path} is not a model of this network: {error}") from error
    return net
