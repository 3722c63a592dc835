"""The learners of :mod:`rl.rm_agents` (QL, CRM and HRM, each with or without shaping)
on Q-networks instead of tables, for observations a table cannot hold; after the
published deep variants (Toro Icarte et al., JAIR 2022, and their code).

- ``ql``, ``crm``: one DQN over (observation, one-hot machine state), learning from the
  real experience or from every non-terminal machine state's counterfactual one.
- ``hrm``: one DQN for all the options, over (observation, one-hot option), learning
  every option from every step off-policy; and a controller DQN over (observation,
  one-hot machine state) whose actions are the options, masked to the ones that start in
  the current machine state, learning from each option's discounted reward (SMDP).
- ``-rs``: the machine's reward shaped with Φ = −V (:mod:`rl.shaping`).

The networks and their train step are the DQN's (:mod:`rl.mlp`). As in the published
code, memory and batch grow with the experiences a step adds (machine states for crm,
options for hrm); ε falls linearly from 1 over ``exploration_fraction`` of the steps,
and the controller explores with a constant ``controller_epsilon``. The loop below reads
top to bottom in :meth:`DeepAgent.train`; :meth:`DeepAgent.state_dict` holds all of
training, so that a run can be saved and continued.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from rl.mlp import Adam, Gradients, Layout, init_like_torch, masked_max
from rl.replay import ReplayMemory
from rl.rm_agents import LEARNERS, Episode, option_edges
from rl.seeds import episode_seed
from rl.shaping import potentials
from rl.wrapper import Experience, RewardMachineEnv

Array = NDArray[np.float32]


@dataclass(frozen=True)
class DeepConfig:
    """Training parameters; the defaults are the published deep settings scaled to
    these small worlds (a 2 x 64 ReLU network, Adam 1e-3, Huber loss)."""

    learner: str = "crm"
    steps: int = 100_000
    gamma: float = 0.9
    shaping_gamma: float = 0.9
    r_max: float = 1.0
    r_min: float = 0.0
    hidden_layers: int = 2
    hidden_units: int = 64
    learning_rate: float = 1e-3
    loss: Literal["mse", "huber"] = "huber"
    #: per experience a step adds (times the machine states for crm, the options for hrm)
    memory_size: int = 50_000
    batch_size: int = 32
    learning_starts: int = 1_000  # environment steps before the first gradient step
    target_update_steps: int = 100
    exploration_fraction: float = 0.1
    final_epsilon: float = 0.02
    controller_epsilon: float = 0.1
    controller_learning_starts: int = 100  # finished options before the controller learns
    seed: int = 0

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise ValueError(f"unknown learner {self.learner!r}; choose from {', '.join(LEARNERS)}")
        for name in (
            "steps", "hidden_layers", "hidden_units", "memory_size", "batch_size",
            "target_update_steps",
        ):  # fmt: skip
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, not {getattr(self, name)}")
        for name in ("learning_starts", "controller_learning_starts", "seed"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be at least 0, not {getattr(self, name)}")
        for name in ("exploration_fraction", "final_epsilon", "controller_epsilon"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in [0, 1], not {getattr(self, name)}")
        for name in ("gamma", "shaping_gamma"):
            if not 0 < getattr(self, name) < 1:
                raise ValueError(f"{name} must be in (0, 1), not {getattr(self, name)}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be positive, not {self.learning_rate}")
        if self.loss not in ("mse", "huber"):
            raise ValueError(f"loss must be 'mse' or 'huber', not {self.loss!r}")

    @property
    def method(self) -> str:
        return self.learner.removesuffix("-rs")

    @property
    def shaping(self) -> bool:
        return self.learner.endswith("-rs")


class _QNet:
    """A Q-network with its target network, optimizer and replay memory."""

    def __init__(
        self, inputs: int, outputs: int, config: DeepConfig, memory: int, seed: int
    ) -> None:
        c = config
        self.layout = Layout.of(inputs, outputs, c.hidden_layers, c.hidden_units, c.hidden_layers)
        self.q = init_like_torch(self.layout, seed)
        self.target = self.q.copy()
        self.gradients = Gradients(self.layout)
        self.optimizer = Adam(self.q.flat, lr=c.learning_rate)
        self.memory = ReplayMemory(memory, inputs, outputs)
        self.gamma, self.loss = np.float32(c.gamma), c.loss

    def values(self, inputs: Array) -> Array:
        return self.q.forward(inputs)

    def train_step(self, batch_size: int, rng: np.random.Generator, masked: bool) -> float:
        batch = self.memory.sample(batch_size, rng, masks=masked)
        best = masked_max(
            self.target.forward(batch["next_inputs"]), batch.get("next_masks"), "neg-inf"
        )
        discount = np.power(self.gamma, batch["durations"])
        target = batch["rewards"] + np.where(batch["terminals"], 0.0, discount * best)
        loss = self.gradients.loss_and_backward(
            self.q, batch["inputs"], batch["actions"], target.astype(np.float32), self.loss
        )
        if not math.isfinite(loss):
            raise FloatingPointError(f"the loss is {loss}: the Q-values diverged")
        self.optimizer.step(self.gradients.flat)
        return loss

    def state_dict(self) -> dict[str, Any]:
        return {
            "q": self.q.flat.copy(),
            "target": self.target.flat.copy(),
            "optimizer": self.optimizer.state_dict(),
            "memory": self.memory.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.q.flat[:] = state["q"]
        self.target.flat[:] = state["target"]
        self.optimizer.load_state_dict(state["optimizer"])
        self.memory.load_state_dict(state["memory"])


class DeepAgent:
    """One learner of :data:`rl.rm_agents.LEARNERS` on Q-networks, on ``env``."""

    def __init__(self, env: RewardMachineEnv, config: DeepConfig) -> None:
        c = self.config = config
        if c.method == "crm" and env.crm is None:
            raise ValueError("the crm learners need RewardMachineEnv(..., crm='thesis' or 'exact')")
        self.env = env
        self.n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
        space = env.env.observation_space
        self.obs_size = int(space.shape[0])  # type: ignore[index]
        # Inputs scaled to [0, 1] by the observation space's bounds where they are finite:
        # raw coordinates (0 to 11, say) learn far slower.
        low = np.asarray(getattr(space, "low", np.zeros(self.obs_size)), np.float64)
        high = np.asarray(getattr(space, "high", np.ones(self.obs_size)), np.float64)
        finite = np.isfinite(low) & np.isfinite(high) & (high > low)
        self._low = np.where(finite, low, 0.0).astype(np.float32)
        self._span = np.where(finite, high - low, 1.0).astype(np.float32)
        self.n_machine = len(env.machine_states)
        phi = potentials(env.machine, c.shaping_gamma) if c.shaping else {}
        # Per machine-state index; the last entry (index -1) is F's 0.
        self.phi = np.array([phi.get(u, 0.0) for u in env.machine_states] + [0.0], np.float32)
        self.rng = random.Random(c.seed)
        self.np_rng = np.random.default_rng(c.seed)
        inputs = self.obs_size + self.n_machine
        if c.method == "hrm":
            self.edges, self.valid = option_edges(env)
            k = len(self.edges)
            self.options = _QNet(self.obs_size + k, self.n_actions, c, c.memory_size * k, c.seed)
            self.controller = _QNet(inputs, k, c, c.memory_size, c.seed + 1)
            self.valid_masks = np.zeros((self.n_machine, k), np.bool_)
            for u, options in self.valid.items():
                self.valid_masks[u, options] = True
            self._option_eye = np.eye(k, dtype=np.float32)
            self.batch = c.batch_size * k
        else:
            per_step = self.n_machine if c.method == "crm" else 1
            self.net = _QNet(inputs, self.n_actions, c, c.memory_size * per_step, c.seed)
            self.batch = c.batch_size * per_step
        self.steps = 0
        self.episode = 0
        self.controller_steps = 0
        self.episodes: list[Episode] = []

    # ------------------------------------------------------------------ acting
    def epsilon(self) -> float:
        """The exploration of the low-level actions at this step."""
        c = self.config
        span = c.exploration_fraction * c.steps
        share = 1.0 if span <= 0 else min(1.0, self.steps / span)
        return 1.0 + share * (c.final_epsilon - 1.0)

    def _greedy_or_random(self, values: Array, epsilon: float, allowed: list[int]) -> int:
        # Greedy play draws nothing, so that evaluating snapshots leaves training as it is.
        if epsilon > 0 and self.rng.random() < epsilon:
            return allowed[self.rng.randrange(len(allowed))]
        return max(allowed, key=lambda a: (values[a], -a))

    def scale(self, env_obs: Array) -> Array:
        """Observations (one or a batch) as the networks take them."""
        scaled: Array = (np.asarray(env_obs, np.float32) - self._low) / self._span
        return scaled

    def _input(self, env_obs: Array, machine: int) -> Array:
        one_hot = np.zeros(self.n_machine, np.float32)
        if machine >= 0:
            one_hot[machine] = 1.0
        return np.concatenate([self.scale(env_obs), one_hot])

    def _option_input(self, env_obs: Array, option: int) -> Array:
        return np.concatenate([self.scale(env_obs), self._option_eye[option]])

    def act(self, env_obs: Array, machine: int, option: int | None, epsilon: float) -> int:
        """The low-level action: of the Q-network on (observation, machine state) or,
        for hrm, of ``option``'s policy."""
        x = self._input(env_obs, machine) if option is None else self._option_input(env_obs, option)
        net = self.net if option is None else self.options
        values = net.values(x[None])[0]
        return self._greedy_or_random(values, epsilon, list(range(self.n_actions)))

    def pick_option(self, env_obs: Array, machine: int, epsilon: float) -> int:
        values = self.controller.values(self._input(env_obs, machine)[None])[0]
        return self._greedy_or_random(values, epsilon, self.valid[machine])

    # ------------------------------------------------------------------ experiences
    def _shaped(self, rewards: Array, machines: Any, next_machines: Any, durations: Array) -> Array:
        if not self.config.shaping:
            return rewards
        discount = np.power(np.float32(self.config.gamma), durations)
        shaped: Array = rewards + discount * self.phi[next_machines] - self.phi[machines]
        return shaped

    def remember(self, experiences: list[Experience]) -> None:
        """ql and crm: experiences as rows of (observation, one-hot machine state)."""
        eye = np.vstack([np.eye(self.n_machine), np.zeros(self.n_machine)]).astype(np.float32)
        machines = np.array([e.machine for e in experiences])
        following = np.array([e.next_machine for e in experiences])
        terminal = np.array([e.terminal for e in experiences])
        durations = np.array([e.duration for e in experiences], np.float32)
        observations = self.scale(np.stack([e.observation for e in experiences]))
        inputs = np.hstack([observations, eye[machines]])
        next_observations = self.scale(np.stack([e.next_observation for e in experiences]))
        next_inputs = np.hstack([next_observations, eye[following]])
        next_inputs[terminal] = 0.0
        rewards = np.array([e.reward for e in experiences], np.float32)
        self.net.memory.add_many(
            inputs,
            np.array([e.action for e in experiences], np.int64),
            self._shaped(rewards, machines, following, durations),
            next_inputs,
            terminal,
            durations,
        )

    def remember_options(
        self, env_obs: Array, action: int, info: dict[str, Any], next_env_obs: Array
    ) -> None:
        """hrm: every option's experience of this step. An option ends when the machine
        leaves its start state (or the world ends); it earns the machine's reward, plus
        ``r_max`` when it leaves along its own edge and ``r_min`` when along another."""
        c, machine, states = self.config, self.env.machine, self.env.machine_states
        index = self.env.machine_index
        world_ended = bool(info.get("world_terminated"))
        k = len(self.edges)
        rewards = np.zeros(k, np.float32)
        done = np.zeros(k, np.bool_)
        starts, reached_index = np.zeros(k, np.int64), np.zeros(k, np.int64)
        for o, (i, v) in enumerate(self.edges):
            taken = machine.delta(states[i], info["label"])
            assert taken is not None  # the wrapper checked the machine is complete
            reached, reward = taken
            starts[o], reached_index[o] = i, index.get(reached, -1)
            left = reached != states[i]
            done[o] = left or world_ended
            rewards[o] = reward + (
                c.r_max if left and reached == v else c.r_min if done[o] else 0.0
            )
        duration = float(info.get("duration", 1.0))
        durations = np.full(k, duration, np.float32)
        rewards = self._shaped(rewards, starts, reached_index, durations)
        obs = np.broadcast_to(self.scale(env_obs), (k, len(env_obs)))
        next_obs = np.broadcast_to(self.scale(next_env_obs), (k, len(env_obs)))
        next_inputs = np.hstack([next_obs, self._option_eye])
        next_inputs[done] = 0.0
        self.options.memory.add_many(
            np.hstack([obs, self._option_eye]),
            np.full(k, action, np.int64),
            rewards,
            next_inputs,
            done,
            durations,
        )

    # ------------------------------------------------------------------ the loop
    def train(
        self,
        every: int = 0,
        on_tick: Callable[[int, DeepAgent], None] | None = None,
        episodes: int | None = None,
    ) -> list[Episode]:
        """Train until ``config.steps`` environment steps in all, or until ``episodes``
        episodes in all; a loaded state continues where it stopped. With ``every``, call
        ``on_tick(steps, self)`` every ``every`` steps. Returns every episode's (machine)
        return and length."""
        if every < 0 or (every and on_tick is None):
            raise ValueError("every must be positive and come with on_tick")
        c, env = self.config, self.env
        hrm = c.method == "hrm"
        while self.steps < c.steps and (episodes is None or self.episode < episodes):
            env.reset(seed=episode_seed("training", self.episode, c.seed))
            total, length = 0.0, 0
            option: int | None = None
            start = np.zeros(0, np.float32)
            collected, discount, elapsed = 0.0, 1.0, 0.0
            done = False
            while not done and self.steps < c.steps:
                env_obs = env.env_observation
                u = env.machine_index[env.u]
                if hrm and option is None:
                    option = self.pick_option(env_obs, u, c.controller_epsilon)
                    start, collected, discount, elapsed = self._input(env_obs, u), 0.0, 1.0, 0.0
                action = self.act(env_obs, u, option if hrm else None, self.epsilon())
                _, reward, terminated, truncated, info = env.step(action)
                info["world_terminated"] = terminated and not (
                    env.mode == "original" and info["rm_terminal"]
                )
                self.steps += 1
                length += 1
                total += reward
                next_env_obs = env.env_observation
                if hrm:
                    self.remember_options(env_obs, action, info, next_env_obs)
                elif c.method == "crm":
                    self.remember(info["experiences"])
                else:
                    self.remember(
                        [env.real_experience(env_obs, action, reward, next_env_obs, info)]
                    )
                net = self.options if hrm else self.net
                if self.steps > c.learning_starts:
                    net.train_step(self.batch, self.np_rng, masked=False)
                if self.steps % c.target_update_steps == 0:
                    net.target.load(net.q)
                done = terminated or truncated
                if hrm:
                    assert option is not None
                    duration = float(info.get("duration", 1.0))
                    reached = env.machine_index.get(info["rm_reached"], -1)
                    r = np.array([reward], np.float32)
                    shaped = float(self._shaped(r, [u], [reached], np.array([duration]))[0])
                    collected += discount * shaped
                    discount *= c.gamma**duration
                    elapsed += duration
                    ended = info["rm_reached"] != info["rm_state"] or info["forwarded"]
                    if ended or done:
                        self.learn_controller(start, option, collected, elapsed, terminated, info)
                        option = None
                if every and on_tick is not None and self.steps % every == 0:
                    on_tick(self.steps, self)
            self.episodes.append(Episode(self.steps, total, length))
            self.episode += 1
        return self.episodes

    def learn_controller(
        self,
        start: Array,
        option: int,
        collected: float,
        elapsed: float,
        terminated: bool,
        info: dict[str, Any],
    ) -> None:
        """Store the finished option's experience for the controller and learn."""
        c, env = self.config, self.env
        terminal = terminated or bool(info["rm_terminal"])
        k = len(self.edges)
        if terminal:
            next_input, mask = np.zeros_like(start), np.ones(k, np.bool_)
        else:
            v = env.machine_index[env.u]
            next_input, mask = self._input(env.env_observation, v), self.valid_masks[v]
        self.controller.memory.add(start, option, collected, next_input, terminal, elapsed, mask)
        self.controller_steps += 1
        if self.controller_steps > c.controller_learning_starts:
            self.controller.train_step(c.batch_size, self.np_rng, masked=True)
        if self.controller_steps % c.target_update_steps == 0:
            self.controller.target.load(self.controller.q)

    # ------------------------------------------------------------------ evaluation
    def greedy_episode(self, env: RewardMachineEnv, seed: int) -> Episode:
        """One episode of ``env`` (the same world and machine) played greedily: for
        hrm the controller picks options and the options act."""
        env.reset(seed=seed)
        total, length, option, done = 0.0, 0, None, False
        hrm = self.config.method == "hrm"
        while not done:
            u = env.machine_index[env.u]
            if hrm and option is None:
                option = self.pick_option(env.env_observation, u, 0.0)
            _, reward, terminated, truncated, info = env.step(
                self.act(env.env_observation, u, option, 0.0)
            )
            total += reward
            length += 1
            if info["rm_reached"] != info["rm_state"] or info["forwarded"]:
                option = None
            done = terminated or truncated
        return Episode(length, total, length)

    # ------------------------------------------------------------------ saving
    def state_dict(self) -> dict[str, Any]:
        """Everything training holds (networks, memories, random states, counters)."""
        nets = (
            {"options": self.options, "controller": self.controller}
            if self.config.method == "hrm"
            else {"net": self.net}
        )
        return {
            "config": asdict(self.config),
            "nets": {name: net.state_dict() for name, net in nets.items()},
            "steps": self.steps,
            "episode": self.episode,
            "controller_steps": self.controller_steps,
            "episodes": [asdict(e) for e in self.episodes],
            "random": self.rng.getstate(),
            "numpy": self.np_rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["config"] != asdict(self.config):
            raise ValueError("the state was saved under another configuration")
        for name, held in state["nets"].items():
            getattr(self, name).load_state_dict(held)
        self.steps, self.episode = state["steps"], state["episode"]
        self.controller_steps = state["controller_steps"]
        self.episodes = [Episode(**e) for e in state["episodes"]]
        self.rng.setstate(state["random"])
        self.np_rng.bit_generator.state = state["numpy"]


def train(env: RewardMachineEnv, config: DeepConfig) -> DeepAgent:
    """Train ``config.learner`` on ``env`` for ``config.steps`` steps."""
    agent = DeepAgent(env, config)
    agent.train()
    return agent


__all__ = ["LEARNERS", "DeepAgent", "DeepConfig", "train"]
