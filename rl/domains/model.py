"""Exact optima of a task on a deterministic world: value iteration on the product of
the world's states and the machine's, and the average reward per step of the
epsilon-greedy optimal policy (the published normalisation of learning curves)."""

from __future__ import annotations

import random
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path

from rewardmachines import RewardMachine
from rewardmachines.dsl import load

MACHINES = Path(__file__).parent / "machines"

State = Hashable
Labels = Callable[[State], set[str]]


@dataclass(frozen=True)
class DeterministicModel:
    """A world as a function: ``step(s, a)`` is the next state, ``labels(s)`` the
    propositions true on entering ``s``."""

    states: tuple[State, ...]
    actions: int
    step: Callable[[State, int], State]
    labels: Labels
    start: State


def optimal_q(
    model: DeterministicModel, machine: RewardMachine, gamma: float, tolerance: float = 1e-10
) -> dict[tuple[State, str], list[float]]:
    """Q*(s, u, a) of the episodic task: entering a terminal machine state ends it."""
    pairs = [(s, u) for s in model.states for u in machine.non_terminal]
    nxt: dict[tuple[State, str], list[tuple[State, str, float, bool]]] = {}
    for s, u in pairs:
        row = []
        for a in range(model.actions):
            s2 = model.step(s, a)
            taken = machine.delta(u, model.labels(s2))
            if taken is None:
                raise ValueError(f"machine state {u!r} has no transition for {model.labels(s2)}")
            u2, r = taken
            row.append((s2, u2, r, u2 in machine.terminal))
        nxt[(s, u)] = row
    q = {p: [0.0] * model.actions for p in pairs}
    while True:
        change = 0.0
        for p in pairs:
            values = q[p]
            for a, (s2, u2, r, end) in enumerate(nxt[p]):
                new = r if end else r + gamma * max(q[(s2, u2)])
                change = max(change, abs(new - values[a]))
                values[a] = new
        if change < tolerance:
            return q


def epsilon_greedy_reward_per_step(
    model: DeterministicModel,
    machine: RewardMachine,
    q: dict[tuple[State, str], list[float]],
    *,
    epsilon: float,
    episodes: int,
    horizon: int,
    seed: int,
) -> float:
    """The mean over episodes of (return / length) acting epsilon-greedily on ``q``;
    an episode ends in a terminal machine state or after ``horizon`` steps."""
    rng = random.Random(seed)
    ratios = []
    for _ in range(episodes):
        s, u, total = model.start, machine.initial, 0.0
        length = 0
        for length in range(1, horizon + 1):  # noqa: B007  (the length is used after)
            values = q[(s, u)]
            if rng.random() < epsilon:
                a = rng.randrange(model.actions)
            else:
                best = max(values)
                a = rng.choice([i for i, v in enumerate(values) if v == best])
            s = model.step(s, a)
            taken = machine.delta(u, model.labels(s))
            assert taken is not None
            u, r = taken
            total += r
            if u in machine.terminal:
                break
        ratios.append(total / length)
    return sum(ratios) / len(ratios)


def greedy_steps(
    model: DeterministicModel, machine: RewardMachine, q: dict[tuple[State, str], list[float]]
) -> int | None:
    """Steps the greedy policy (first best action) takes to reach a terminal state
    with positive reward, or ``None`` if it never does."""
    s, u = model.start, machine.initial
    seen: set[tuple[State, str]] = set()
    steps = 0
    while (s, u) not in seen:
        seen.add((s, u))
        values = q[(s, u)]
        a = values.index(max(values))
        s = model.step(s, a)
        taken = machine.delta(u, model.labels(s))
        assert taken is not None
        u, r = taken
        steps += 1
        if u in machine.terminal:
            return steps if r > 0 else None
    return None


def task_machine(world: str, tasks: dict[str, str], task: str) -> RewardMachine:
    """The reward machine of one of a world's tasks (``tasks``: name -> file in
    ``rl/domains/machines/``)."""
    if task not in tasks:
        raise ValueError(f"unknown {world} task {task!r}; choose from {', '.join(tasks)}")
    return load(MACHINES / tasks[task])
