"""Baseline policies for the gantry cell.

A policy maps the simulator (its state and the action mask) to an action:
``policy(cell) -> action``. ``random`` picks any action; ``masked-random`` any action
that is not an error; ``greedy`` follows a dispatching rule; ``thesis`` is a scripted
version of the learned policy the thesis describes in 9.3.1; ``optimal-cycle`` plays
the cycle of the throughput bound.
"""

from __future__ import annotations

import dataclasses
import functools
import random
from collections.abc import Callable

from gantry.cell import (
    EMPTY,
    IN,
    OK,
    OUT,
    PROCESSED,
    S_COMPLETED,
    S_EMPTY,
    S_IN_PROGRESS,
    UNPROCESSED,
    GantryCell,
    action_names,
    judge,
)
from gantry.config import CellConfig

Policy = Callable[[GantryCell], int]


def _valid(cell: GantryCell, action: int) -> bool:
    return (
        judge(
            action,
            cell.location,
            cell.queue > 0,
            cell.stations,
            cell.grippers,
            cell.config.wait_rule,
        )[0]
        == OK
    )


def _move(position: int) -> int:
    return position  # actions 0-3 move to IN, A, B, OUT


def _load(cell: GantryCell, gripper: int) -> int:
    return 4 + gripper


def _unload(cell: GantryCell, gripper: int) -> int:
    return 4 + cell.config.grippers + gripper


def _wait(cell: GantryCell) -> int:
    return 4 + 2 * cell.config.grippers


class RandomPolicy:
    """Uniformly random actions, errors included."""

    def __init__(self, seed: int | None = None) -> None:
        self.rng = random.Random(seed)

    def __call__(self, cell: GantryCell) -> int:
        return self.rng.randrange(cell.config.n_actions)


class MaskedRandomPolicy:
    """Uniformly random among the actions that are not errors."""

    def __init__(self, seed: int | None = None) -> None:
        self.rng = random.Random(seed)

    def __call__(self, cell: GantryCell) -> int:
        allowed = [a for a, ok in enumerate(cell.action_mask()) if ok]
        return self.rng.choice(allowed)


def _load_at_in_is_safe(cell: GantryCell) -> bool:
    """Loading one more unprocessed part cannot dead-lock the cell: a gripper stays free
    for a processed part, or a station is free to take the new one."""
    free_after = cell.grippers.count(EMPTY) - 1
    return free_after > 0 or S_EMPTY in cell.stations


def _useful_here(cell: GantryCell) -> int | None:
    """The greedy rule's action at the current position, if any."""
    loc, g = cell.location, cell.grippers
    if loc == OUT:
        for i, content in enumerate(g):
            if content == PROCESSED:
                return _unload(cell, i)
        return None
    if loc == IN:
        if cell.queue > 0 and EMPTY in g and _load_at_in_is_safe(cell):
            return _load(cell, g.index(EMPTY))
        return None
    status = cell.stations[loc - 1]
    if status == S_COMPLETED and EMPTY in g:
        return _load(cell, g.index(EMPTY))
    if status == S_EMPTY and UNPROCESSED in g:
        return _unload(cell, g.index(UNPROCESSED))
    return None


def _targets(cell: GantryCell) -> list[int]:
    """Positions with work for the greedy rule, most urgent first."""
    g, stations = cell.grippers, cell.stations
    wanted: list[int] = []
    if PROCESSED in g:
        wanted.append(OUT)
    if EMPTY in g:
        wanted += [1 + i for i, s in enumerate(stations) if s == S_COMPLETED]
    if UNPROCESSED in g:
        wanted += [1 + i for i, s in enumerate(stations) if s == S_EMPTY]
    if cell.queue > 0 and EMPTY in g and _load_at_in_is_safe(cell):
        wanted.append(IN)
    return wanted


class GreedyPolicy:
    """A dispatching rule, for any number of grippers.

    1. Act here if it helps: deliver a processed part at OUT; pick a finished part from
       a station into an empty gripper; put an unprocessed part onto an empty station;
       take a part at IN when that cannot dead-lock the cell (a gripper stays empty, or
       a station is empty).
    2. Else ride to the nearest position with such work (ties: the order above).
    3. Else wait; where waiting would be an error (work is possible here, but the rule
       declines it), ride to a station in progress, or to IN.
    """

    def __call__(self, cell: GantryCell) -> int:
        here = _useful_here(cell)
        if here is not None:
            return here
        targets = [t for t in _targets(cell) if t != cell.location]
        if targets:
            ride = cell.config.ride_time
            return _move(min(targets, key=lambda t: (ride(cell.location, t), targets.index(t))))
        if _valid(cell, _wait(cell)):
            return _wait(cell)
        busy = [
            1 + i
            for i, s in enumerate(cell.stations)
            if s == S_IN_PROGRESS and 1 + i != cell.location
        ]
        return _move(busy[0] if busy else (IN if cell.location != IN else 1))


class ThesisPolicy:
    """The learned policy of thesis 9.3.1, scripted, and safe under failures.

    Gripper 2 carries unprocessed parts from IN to the stations, gripper 1 carries
    processed parts from the stations to OUT; station A is preferred to B. At a
    station the gantry first takes the finished part with gripper 1, then puts the new
    part down with gripper 2 (the thesis's swap). With a processed part in gripper 1
    and gripper 2 empty it collects a second finished part with gripper 2 if a station
    has one, else fetches a new part first when a station is free for it; it delivers
    on the way (B lies between A and OUT). Failed stations are skipped; with nothing to
    do it waits. It needs two grippers; for one it acts as ``greedy``.
    """

    def __init__(self) -> None:
        self.greedy = GreedyPolicy()

    def __call__(self, cell: GantryCell) -> int:
        if cell.config.grippers != 2:
            return self.greedy(cell)
        action = self._choose(cell)
        if _valid(cell, action):
            return action
        return self.greedy(cell)  # an unforeseen state: never commit an error

    def _choose(self, cell: GantryCell) -> int:
        g1, g2 = cell.grippers
        loc, stations = cell.location, cell.stations
        if loc == OUT and PROCESSED in (g1, g2):
            return _unload(cell, 0 if g1 == PROCESSED else 1)
        if loc in (1, 2):
            status = stations[loc - 1]
            if status == S_COMPLETED and g1 == EMPTY:
                return _load(cell, 0)
            if status == S_EMPTY and g2 == UNPROCESSED:
                return _unload(cell, 1)
            if status == S_COMPLETED and g2 == EMPTY:
                return _load(cell, 1)  # gripper 1 is full: take the part with gripper 2
        if loc == IN and cell.queue > 0 and g2 == EMPTY:
            return _load(cell, 1)
        destination = self._destination(cell)
        if destination == loc:
            return _wait(cell)
        return _move(destination)

    @staticmethod
    def _destination(cell: GantryCell) -> int:
        g1, g2 = cell.grippers
        stations = cell.stations
        empty = [1 + i for i, s in enumerate(stations) if s == S_EMPTY]
        completed = [1 + i for i, s in enumerate(stations) if s == S_COMPLETED]
        in_progress = [1 + i for i, s in enumerate(stations) if s == S_IN_PROGRESS]
        if g2 == PROCESSED:
            return OUT
        if g1 == PROCESSED:
            if g2 == UNPROCESSED and empty:
                return empty[-1]  # B first: it lies on the way to OUT
            if g2 == EMPTY and completed:
                return completed[-1]  # collect a second finished part on the way
            if g2 == EMPTY and empty:
                return IN
            return OUT
        if g2 == UNPROCESSED:
            if g1 == EMPTY and completed:
                return completed[0]
            if empty:
                return empty[0]
            if in_progress:
                return in_progress[0]
            return cell.location  # both failed: wait for a repair
        if cell.queue == 0 and completed:
            return completed[0]
        return IN


_STATUS_OF_BOUND = {-1: S_EMPTY, -2: S_COMPLETED}


@functools.cache
def _optimal_cycle(config: CellConfig) -> tuple[tuple[tuple[int, ...], int], ...]:
    """The bound's optimal cycle as (cell key, action) pairs; the key is what the cycle
    state looks like to the cell: location, grippers, station statuses."""
    from gantry.bound import throughput_bound

    bound = throughput_bound(dataclasses.replace(config, failures=False))
    names = action_names(config.grippers)
    steps = []
    for state, name in bound.cycle:
        n = config.grippers
        location, grippers, stations = state[0], state[1 : 1 + n], state[1 + n :]
        statuses = tuple(_STATUS_OF_BOUND.get(s, S_IN_PROGRESS) for s in stations)
        # An "idle (error)" edge stands for any error; the cycle then waits instead.
        action = names.index(name) if name in names else _WAIT_OF[n]
        steps.append(((location, *grippers, *statuses), action))
    return tuple(steps)


_WAIT_OF = {1: 6, 2: 8}


class OptimalCyclePolicy:
    """Plays the cycle of :func:`gantry.bound.throughput_bound` (the best possible
    throughput without failures, parts always waiting). It follows the cycle while the
    cell looks as the cycle expects (location, grippers, station statuses); where the
    cell leaves it (a failure, no part waiting, an action that would be an error) it
    acts as ``greedy`` and re-enters the cycle at the first state that matches."""

    def __init__(self, config: CellConfig | None = None) -> None:
        self.config = config or CellConfig()
        self.cycle = _optimal_cycle(self.config)
        self.greedy = GreedyPolicy()
        self.position = 0  # the cycle step expected next

    def __call__(self, cell: GantryCell) -> int:
        key = (cell.location, *cell.grippers, *cell.stations)
        n = len(self.cycle)
        for offset in range(n):
            k = (self.position + offset) % n
            expected, action = self.cycle[k]
            if expected == key and _valid(cell, action):
                self.position = (k + 1) % n
                return action
        return self.greedy(cell)


POLICIES: dict[str, Callable[[int | None, CellConfig], Policy]] = {
    "random": lambda seed, config: RandomPolicy(seed),
    "masked-random": lambda seed, config: MaskedRandomPolicy(seed),
    "greedy": lambda seed, config: GreedyPolicy(),
    "thesis": lambda seed, config: ThesisPolicy(),
    "optimal-cycle": lambda seed, config: OptimalCyclePolicy(config),
}


def make_policy(name: str, seed: int | None = None, config: CellConfig | None = None) -> Policy:
    """A fresh policy (policies may keep state within an episode)."""
    if name not in POLICIES:
        raise KeyError(f"unknown policy {name!r}; choose from {', '.join(POLICIES)}")
    return POLICIES[name](seed, config or CellConfig())
