"""One evaluation path for every policy on the cell: baselines and learned models play
the very same episodes (the same seeds through the same ``env.reset``), and throughput
is measured one way, deliveries per hour of the time the episode really took.

A policy here is an :class:`EvalPolicy`: it builds the environment it acts on (the plain
cell, or the cell inside a reward-machine wrapper for a learned model) and chooses an
action from the observation and info. Whatever it is wrapped in, ``reset(seed=...)``
seeds the same cell, so same actions give the same trajectory.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import gymnasium as gym

from gantry.sim.cell import GantryCell
from gantry.sim.config import CellConfig
from gantry.sim.env import GantryEnv
from gantry.sim.policies import make_policy


class EvalPolicy(Protocol):
    name: str

    def make_env(self, config: CellConfig) -> gym.Env[Any, int]: ...

    def start(self) -> None:
        """Called before each episode (policies may keep state within one)."""

    def act(self, env: gym.Env[Any, int], obs: Any, info: dict[str, Any]) -> int: ...


class Baseline:
    """A policy of :mod:`gantry.sim.policies` (it reads the simulator), on the plain cell."""

    def __init__(self, name: str, config: CellConfig | None = None, seed: int = 0) -> None:
        self.name, self.seed = name, seed
        self._config = config or CellConfig()
        self._policy = make_policy(name, seed, self._config)

    def make_env(self, config: CellConfig) -> gym.Env[Any, int]:
        self._config = config
        return GantryEnv(config)

    def start(self) -> None:
        self._policy = make_policy(self.name, self.seed, self._config)

    def act(self, env: gym.Env[Any, int], obs: Any, info: dict[str, Any]) -> int:
        return self._policy(cell_of(env))


def cell_of(env: gym.Env[Any, int]) -> GantryCell:
    base = env.unwrapped
    if not isinstance(base, GantryEnv):
        raise TypeError(f"not a gantry-cell environment: {type(base).__name__}")
    return base.cell


@dataclass(frozen=True)
class EpisodeResult:
    seed: int
    throughput: float  # deliveries per hour of cell.time
    delivered: int
    seconds: float
    actions: int
    errors: int
    failures: int
    actions_taken: tuple[int, ...] = field(default=(), repr=False)


def play(
    policy: EvalPolicy,
    config: CellConfig,
    seed: int,
    env: gym.Env[Any, int] | None = None,
    on_step: Callable[[gym.Env[Any, int], dict[str, Any]], None] | None = None,
    keep_actions: bool = False,
) -> EpisodeResult:
    """One episode of ``config.episode_length`` seconds from ``env.reset(seed=seed)``."""
    env = env or policy.make_env(config)
    policy.start()
    obs, info = env.reset(seed=seed)
    actions: list[int] = []
    count = errors = 0
    done = False
    while not done:
        action = policy.act(env, obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        count += 1
        errors += info.get("error") is not None
        if keep_actions:
            actions.append(action)
        if on_step is not None:
            on_step(env, info)
        done = terminated or truncated
    cell = cell_of(env)
    return EpisodeResult(
        seed=seed,
        throughput=cell.delivered * 3600.0 / cell.time,
        delivered=cell.delivered,
        seconds=cell.time,
        actions=count,
        errors=errors,
        failures=cell.failure_count,
        actions_taken=tuple(actions),
    )


def play_all(
    policy: EvalPolicy,
    config: CellConfig,
    seeds: Sequence[int],
    on_episode: Callable[[int, EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    env = policy.make_env(config)
    results = []
    for i, seed in enumerate(seeds):
        results.append(play(policy, config, seed, env))
        if on_episode is not None:
            on_episode(i, results[-1])
    return results


@dataclass(frozen=True)
class Paired:
    """``a`` against ``b`` on the same episodes: the mean of the differences a - b,
    its standard error (sample sd / sqrt n), and the episodes a wins, ties, loses."""

    n: int
    mean_a: float
    mean_b: float
    mean_difference: float
    standard_error: float
    wins: int
    ties: int
    losses: int

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def text(self) -> str:
        return (
            f"{self.mean_difference:+.2f} parts/h (standard error {self.standard_error:.2f}; "
            f"wins/ties/losses {self.wins}/{self.ties}/{self.losses} of {self.n})"
        )


def paired(a: Sequence[EpisodeResult], b: Sequence[EpisodeResult]) -> Paired:
    if [x.seed for x in a] != [y.seed for y in b]:
        raise ValueError("a paired comparison needs the same episodes (seeds) on both sides")
    if not a:
        raise ValueError("a paired comparison needs at least one episode")
    diffs = [x.throughput - y.throughput for x, y in zip(a, b, strict=True)]
    n = len(diffs)
    se = statistics.stdev(diffs) / math.sqrt(n) if n > 1 else math.nan
    return Paired(
        n=n,
        mean_a=statistics.fmean(x.throughput for x in a),
        mean_b=statistics.fmean(y.throughput for y in b),
        mean_difference=statistics.fmean(diffs),
        standard_error=se,
        wins=sum(d > 1e-9 for d in diffs),
        ties=sum(abs(d) <= 1e-9 for d in diffs),
        losses=sum(d < -1e-9 for d in diffs),
    )


def summary(results: Sequence[EpisodeResult]) -> dict[str, float]:
    values = [r.throughput for r in results]
    return {
        "n": len(values),
        "throughput_mean": statistics.fmean(values),
        "throughput_sd": statistics.stdev(values) if len(values) > 1 else 0.0,
        "errors_mean": statistics.fmean(r.errors for r in results),
    }


def compare(
    results: Mapping[str, Sequence[EpisodeResult]], against: Sequence[str]
) -> dict[str, dict[str, dict[str, Any]]]:
    """Every policy against each of ``against``, paired."""
    return {
        name: {b: paired(r, results[b]).as_dict() for b in against if b != name}
        for name, r in results.items()
    }
