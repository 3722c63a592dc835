"""Tabular learners that exploit a reward machine, in the protocol of Toro Icarte et al.
(JAIR 2022): Q-learning on (observation, machine state) (``ql``), with counterfactual
experiences (``crm``) and hierarchical RL with one option per machine edge (``hrm``),
each with or without potential-based shaping from the machine (``-rs``; rl.shaping).

Constant epsilon, optimistic initial values, a budget of environment steps; every
episode's return (the machine's, unshaped) and length is recorded. Works on any
:class:`rl.wrapper.RewardMachineEnv`, episodic (``mode="original"``) or continuing
(``mode="adjusted"``); the crm learners need the wrapper's ``crm`` set.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

from rl.shaping import potentials
from rl.tabular import q_step
from rl.wrapper import Experience, RewardMachineEnv

LEARNERS = ("ql", "ql-rs", "crm", "crm-rs", "hrm", "hrm-rs")


@dataclass(frozen=True)
class AgentConfig:
    """The published defaults for the grid worlds: learning rate 0.5 (for the options
    and the controller alike), epsilon 0.1, gamma 0.9, initial Q 2.0, shaping discount
    0.9, 100,000 steps; HRM's option rewards ``r_max`` 1 (the option's edge is taken)
    and ``r_min`` 0 (another edge is)."""

    learner: str = "crm"
    steps: int = 100_000
    lr: float = 0.5
    epsilon: float = 0.1
    gamma: float = 0.9
    q_init: float = 2.0
    shaping_gamma: float = 0.9
    r_max: float = 1.0
    r_min: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.learner not in LEARNERS:
            raise ValueError(f"unknown learner {self.learner!r}; choose from {', '.join(LEARNERS)}")
        if self.steps < 1:
            raise ValueError(f"steps must be at least 1, not {self.steps}")
        for name in ("lr", "epsilon", "gamma", "shaping_gamma"):
            value = getattr(self, name)
            if not 0 <= value <= 1 or (name in ("lr",) and value == 0):
                raise ValueError(
                    f"{name} must be in {'(0' if name == 'lr' else '[0'}, 1], not {value}"
                )

    @property
    def shaping(self) -> bool:
        return self.learner.endswith("-rs")

    @property
    def method(self) -> str:
        return self.learner.removesuffix("-rs")


@dataclass(frozen=True)
class Episode:
    """One training episode: the step count at its end, its return and length."""

    end: int
    reward: float
    length: int


@dataclass
class Training:
    episodes: list[Episode] = field(default_factory=list)
    #: (observation bytes, machine state index) -> Q-values (ql, crm) or, for hrm, the
    #: controller's values over the options valid in that machine state
    table: dict[tuple[bytes, int], list[float]] = field(default_factory=dict)
    #: hrm: option index -> observation bytes -> Q-values
    options: dict[int, dict[bytes, list[float]]] = field(default_factory=dict)


def train(
    env: RewardMachineEnv,
    config: AgentConfig,
    *,
    every: int = 0,
    on_tick: Callable[[int, Training], None] | None = None,
) -> Training:
    """Train ``config.learner`` for ``config.steps`` environment steps; with ``every``,
    call ``on_tick(steps, training)`` after every ``every`` steps (to evaluate
    snapshots of the policy on an environment of its own)."""
    if config.method == "crm" and env.crm is None:
        raise ValueError("the crm learners need RewardMachineEnv(..., crm='thesis' or 'exact')")
    if every < 0 or (every and on_tick is None):
        raise ValueError("every must be positive and come with on_tick")
    learner: _QLearning | _HRM = (
        _HRM(env, config) if config.method == "hrm" else _QLearning(env, config)
    )
    learner.every, learner.on_tick = every, on_tick
    return learner.run()


def option_edges(env: RewardMachineEnv) -> tuple[list[tuple[int, str]], dict[int, list[int]]]:
    """HRM's options: one per machine edge u -> v (v != u, δ_f left out), as (index of
    u among the non-terminal states, v); and per state index the options starting there."""
    edges: list[tuple[int, str]] = []
    valid: dict[int, list[int]] = {}
    for i, u in enumerate(env.machine_states):
        targets = dict.fromkeys(
            t.target for t in env.machine.outgoing(u) if not t.forwarding and t.target != u
        )
        if not targets:
            raise ValueError(f"HRM: machine state {u!r} has no edge to another state")
        for v in targets:
            valid.setdefault(i, []).append(len(edges))
            edges.append((i, v))
    return edges, valid


class _Base:
    def __init__(self, env: RewardMachineEnv, config: AgentConfig) -> None:
        self.env, self.c = env, config
        self.rng = random.Random(config.seed)
        assert env.action_space.n is not None  # type: ignore[attr-defined]
        self.n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
        phi = potentials(env.machine, config.shaping_gamma) if config.shaping else {}
        self.phi = [phi.get(u, 0.0) for u in env.machine_states]
        self.result = Training()
        self.every, self.done = 0, 0
        self.on_tick: Callable[[int, Training], None] | None = None

    def tick(self) -> None:
        self.done += 1
        if self.every and self.done % self.every == 0:
            assert self.on_tick is not None
            self.on_tick(self.done, self.result)

    def shape(self, reward: float, machine: int, next_machine: int) -> float:
        if not self.c.shaping:
            return reward
        after = 0.0 if next_machine < 0 else self.phi[next_machine]
        return reward + self.c.gamma * after - self.phi[machine]

    def choose(self, values: list[float]) -> int:
        if self.rng.random() < self.c.epsilon:
            return self.rng.randrange(len(values))
        best = max(values)
        return self.rng.choice([i for i, v in enumerate(values) if v == best])

    def row(self, table: dict[Any, list[float]], key: Hashable, size: int) -> list[float]:
        found = table.get(key)
        if found is None:
            found = table[key] = [self.c.q_init] * size
        return found

    def episodes(self, play: Callable[[int], int]) -> Training:
        """Run episodes until the step budget is spent; ``play(budget)`` plays one
        and returns its length."""
        steps, episode = 0, 0
        while steps < self.c.steps:
            self.env.reset(seed=self.c.seed * 1_000_003 + episode)
            self.total = 0.0
            length = play(self.c.steps - steps)
            steps += length
            self.result.episodes.append(Episode(steps, self.total, length))
            episode += 1
        return self.result


class _QLearning(_Base):
    def run(self) -> Training:
        return self.episodes(self.play)

    def update(self, e: Experience) -> None:
        table = self.result.table
        reward = self.shape(e.reward, e.machine, e.next_machine)
        future = None
        if not e.terminal:
            future = max(
                self.row(table, (e.next_observation.tobytes(), e.next_machine), self.n_actions)
            )
        values = self.row(table, (e.observation.tobytes(), e.machine), self.n_actions)
        q_step(values, e.action, reward, future, self.c.gamma, self.c.lr)

    def play(self, budget: int) -> int:
        env, table = self.env, self.result.table
        for t in range(1, budget + 1):
            obs = env.env_observation
            u = env.machine_index[env.u]
            action = self.choose(self.row(table, (obs.tobytes(), u), self.n_actions))
            _, reward, terminated, truncated, info = env.step(action)
            self.total += reward
            if self.c.method == "crm":
                for e in info["experiences"]:
                    self.update(e)
            else:
                self.update(env.real_experience(obs, action, reward, env.env_observation, info))
            self.tick()
            if terminated or truncated:
                return t
        return budget


class _HRM(_Base):
    """One option per machine edge u -> v (v != u). An option ends when the machine
    leaves u; it is rewarded with the machine's reward plus ``r_max`` when it leaves to
    v and ``r_min`` when to another state. Every option learns from every step, off
    policy. The controller picks an option (epsilon-greedy) in each machine state and
    learns by SMDP Q-learning from the discounted reward the option collected."""

    def __init__(self, env: RewardMachineEnv, config: AgentConfig) -> None:
        super().__init__(env, config)
        self.edges, self.valid = option_edges(env)
        self.result.options = {o: {} for o in range(len(self.edges))}

    def run(self) -> Training:
        return self.episodes(self.play)

    def learn_options(
        self, obs: bytes, action: int, label: frozenset[str], next_obs: bytes
    ) -> None:
        machine, states, index = self.env.machine, self.env.machine_states, self.env.machine_index
        c = self.c
        for o, (i, v) in enumerate(self.edges):
            taken = machine.delta(states[i], label)
            assert taken is not None
            reached, reward = taken
            j = index.get(reached, -1)
            reward = self.shape(reward, i, j)
            done = reached != states[i]
            if done:
                reward += c.r_max if reached == v else c.r_min
            q = self.result.options[o]
            target = reward
            if not done:
                target += c.gamma * max(self.row(q, next_obs, self.n_actions))
            values = self.row(q, obs, self.n_actions)
            values[action] += c.lr * (target - values[action])

    def play(self, budget: int) -> int:
        env, c, table = self.env, self.c, self.result.table
        option: int | None = None
        start: tuple[bytes, int] = (b"", 0)
        collected, discount = 0.0, 1.0
        for t in range(1, budget + 1):
            obs = env.env_observation.tobytes()
            u = env.machine_index[env.u]
            if option is None:
                pick = self.choose(self.row(table, (obs, u), len(self.valid[u])))
                option, start = self.valid[u][pick], (obs, u)
                collected, discount = 0.0, 1.0
            action = self.choose(self.row(self.result.options[option], obs, self.n_actions))
            _, reward, terminated, truncated, info = env.step(action)
            self.total += reward
            next_obs = env.env_observation.tobytes()
            self.learn_options(obs, action, info["label"], next_obs)
            reached = env.machine_index.get(info["rm_reached"], -1)
            collected += discount * self.shape(reward, u, reached)
            discount *= c.gamma
            ended = terminated or info["rm_reached"] != info["rm_state"] or info["forwarded"]
            if ended or truncated:
                target = collected
                if not (terminated or info["rm_terminal"]):
                    v = env.machine_index[env.u]
                    target += discount * max(self.row(table, (next_obs, v), len(self.valid[v])))
                u0 = start[1]
                values = self.row(table, start, len(self.valid[u0]))
                pick = self.valid[u0].index(option)
                values[pick] += c.lr * (target - values[pick])
                option = None
            self.tick()
            if terminated or truncated:
                return t
        return budget


def greedy_episode(
    env: RewardMachineEnv, training: Training, config: AgentConfig, seed: int
) -> Episode:
    """One episode acting greedily on what ``training`` learned (ties: first best);
    for hrm the controller picks options and the options act."""
    learner = _HRM(env, config) if config.method == "hrm" else None
    env.reset(seed=seed)
    total, option, length = 0.0, None, 0
    done = False
    while not done:
        obs = env.env_observation.tobytes()
        u = env.machine_index[env.u]
        if learner is None:
            values = training.table.get((obs, u), [config.q_init] * int(env.action_space.n))  # type: ignore[attr-defined]
        else:
            if option is None:
                choices = training.table.get((obs, u), [config.q_init] * len(learner.valid[u]))
                option = learner.valid[u][choices.index(max(choices))]
            values = training.options[option].get(obs, [config.q_init] * learner.n_actions)
        _, reward, terminated, truncated, info = env.step(values.index(max(values)))
        total += reward
        length += 1
        if info["rm_reached"] != info["rm_state"] or info["forwarded"]:
            option = None
        done = terminated or truncated
    return Episode(length, total, length)
