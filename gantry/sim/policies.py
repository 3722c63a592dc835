"""Baseline policies for the gantry cell.

A policy maps the simulator (its state and the action mask) to an action:
``policy(cell) -> action``. ``random`` picks any action; ``masked-random`` any action
that is not an error; ``greedy`` follows a dispatching rule; ``thesis`` is a scripted
version of the learned policy the thesis describes in 9.3.1; ``optimal-cycle`` plays
the cycle of the throughput bound; ``full-information`` plays the optimum of the cell
with failures for a policy that sees the hidden state (:mod:`gantry.sim.optimum`), an upper
bound on every policy acting on the thesis's observation, not a rule to compare with.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass

from gantry.sim.cell import (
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
)
from gantry.sim.config import CellConfig

Policy = Callable[[GantryCell], int]


def _valid(cell: GantryCell, action: int) -> bool:
    return cell.verdict(action)[0] == OK


def _move(position: int) -> int:
    return position  # the first actions move to each position in turn


def _load(cell: GantryCell, gripper: int) -> int:
    return cell.layout.n_moves + gripper


def _unload(cell: GantryCell, gripper: int) -> int:
    return cell.layout.n_moves + cell.config.grippers + gripper


def _wait(cell: GantryCell) -> int:
    return cell.layout.n_moves + 2 * cell.config.grippers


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


def _free_station_for(cell: GantryCell, content: int) -> bool:
    """Some station of the stage ``content`` needs next is empty."""
    lay = cell.layout
    stage = lay.next_stage[content]
    return any(
        status == S_EMPTY and lay.station_stage[i] == stage
        for i, status in enumerate(cell.stations)
    )


def _load_at_in_is_safe(cell: GantryCell) -> bool:
    """Loading one more unprocessed part cannot dead-lock the cell: a gripper stays free
    for a processed part, or a station is free to take the new one."""
    free_after = cell.grippers.count(EMPTY) - 1
    return free_after > 0 or _free_station_for(cell, cell.head)


def _pick_is_safe(cell: GantryCell, station: int) -> bool:
    """Picking a station's part up cannot dead-lock the cell: a gripper stays free, or
    the part is processed (the output always takes it), or a station of its next stage
    is free."""
    part = cell.parts[station]
    free_after = cell.grippers.count(EMPTY) - 1
    return free_after > 0 or cell.layout.finished[part] or _free_station_for(cell, part)


def _for_station(cell: GantryCell, station: int) -> int | None:
    """The first gripper holding a part for ``station``'s stage, if any."""
    lay = cell.layout
    stage = lay.station_stage[station]
    for g, content in enumerate(cell.grippers):
        if content != EMPTY and lay.next_stage[content] == stage:
            return g
    return None


def _useful_here(cell: GantryCell) -> int | None:
    """The greedy rule's action at the current position, if any."""
    lay = cell.layout
    loc, g = cell.location, cell.grippers
    if loc == lay.output:
        for i, content in enumerate(g):
            if lay.finished[content]:
                return _unload(cell, i)
        return None
    if loc == lay.input:
        if cell.queue > 0 and EMPTY in g and _load_at_in_is_safe(cell):
            return _load(cell, g.index(EMPTY))
        return None
    station = lay.station_at[loc]
    status = cell.stations[station]
    if status == S_COMPLETED and EMPTY in g and _pick_is_safe(cell, station):
        return _load(cell, g.index(EMPTY))
    if status == S_EMPTY and (gripper := _for_station(cell, station)) is not None:
        return _unload(cell, gripper)
    return None


def _targets(cell: GantryCell) -> list[int]:
    """Positions with work for the greedy rule, most urgent first."""
    lay = cell.layout
    g, stations = cell.grippers, cell.stations
    wanted: list[int] = []
    if any(lay.finished[c] for c in g):
        wanted.append(lay.output)
    if EMPTY in g:
        wanted += [
            lay.station_position[i]
            for i, s in enumerate(stations)
            if s == S_COMPLETED and _pick_is_safe(cell, i)
        ]
    wanted += [
        lay.station_position[i]
        for i, s in enumerate(stations)
        if s == S_EMPTY and _for_station(cell, i) is not None
    ]
    if cell.queue > 0 and EMPTY in g and _load_at_in_is_safe(cell):
        wanted.append(lay.input)
    return wanted


class GreedyPolicy:
    """A dispatching rule, for any cell: any number of grippers, stations and stages.

    1. Act here if it helps: deliver a processed part at the output; pick a finished
       part from a station into an empty gripper; put a part onto an empty station of
       the stage it needs next; take a part at the input. A load is made only when it
       cannot dead-lock the cell: a gripper stays empty, or the part is processed, or a
       station of its next stage is empty.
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
        lay = cell.layout
        busy = [
            lay.station_position[i]
            for i, s in enumerate(cell.stations)
            if s == S_IN_PROGRESS and lay.station_position[i] != cell.location
        ]
        if busy:
            return _move(busy[0])
        return _move(lay.input if cell.location != lay.input else lay.station_position[0])


class ThesisPolicy:
    """The learned policy of thesis 9.3.1, scripted, and safe under failures.

    Gripper 2 carries unprocessed parts from IN to the stations, gripper 1 carries
    processed parts from the stations to OUT; station A is preferred to B. At a
    station the gantry first takes the finished part with gripper 1, then puts the new
    part down with gripper 2 (the thesis's swap). With a processed part in gripper 1
    and gripper 2 empty it collects a second finished part with gripper 2 if a station
    has one, else fetches a new part first when a station is free for it; it delivers
    on the way (B lies between A and OUT). Failed stations are skipped; with nothing to
    do it waits. It needs two grippers and the thesis's layout; elsewhere it acts as
    ``greedy``.
    """

    def __init__(self) -> None:
        self.greedy = GreedyPolicy()

    def __call__(self, cell: GantryCell) -> int:
        if not cell.layout.is_thesis_shaped:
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


def _optimal_cycle(config: CellConfig) -> tuple[tuple[tuple[int, ...], int], ...]:
    """The bound's optimal cycle as (cell key, action) pairs; the key is what the cycle
    state looks like to the cell: location, grippers, station statuses."""
    from gantry.sim.bound import COMPLETED, EMPTY_STATION, relaxed_bound

    bound = relaxed_bound(config)
    names = action_names(config.grippers, config.positions)
    steps = []
    for state, name in bound.cycle:
        n = config.grippers
        location, grippers, stations = state[0], state[1 : 1 + n], state[1 + n :]
        statuses = tuple(
            S_EMPTY if s == EMPTY_STATION else S_COMPLETED if s <= COMPLETED else S_IN_PROGRESS
            for s in stations
        )
        # An "idle (error)" edge stands for any error; the cycle then waits instead.
        action = names.index(name) if name in names else len(names) - 1
        steps.append(((location, *grippers, *statuses), action))
    return tuple(steps)


def has_optimal_cycle(config: CellConfig) -> bool:
    """Whether ``config``'s cell has a bound, and so an ``optimal-cycle`` policy."""
    from gantry.sim.bound import BoundUnavailable, relaxed_bound

    try:
        relaxed_bound(config)
    except BoundUnavailable:
        return False
    return True


class OptimalCyclePolicy:
    """Plays the cycle of :func:`gantry.sim.bound.throughput_bound` (the best possible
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


@dataclass(frozen=True)
class BaselineSpec:
    """A baseline policy and all the commands need to know of it: adding a baseline is
    one entry of :data:`BASELINES`."""

    #: a fresh policy for (seed, cell)
    make: Callable[[int | None, CellConfig], Policy]
    #: whether a cell has it (None: every cell)
    exists: Callable[[CellConfig], bool] | None = None
    #: every ``gantry-eval`` plays it beside the agent, where the cell has it
    evaluated: bool = False
    #: evaluations pair the agent against it (where it was played)
    paired: bool = False
    #: solves what it plays, within a state limit, before it plays (raises
    #: :class:`gantry.sim.bound.BoundUnavailable` where it cannot)
    prepare: Callable[[CellConfig, int], object] | None = None


def _prepare_cycle(config: CellConfig, limit: int) -> object:
    from gantry.sim.bound import relaxed_bound, report_to_stderr

    return relaxed_bound(config, limit, report_to_stderr)


def _prepare_optimum(config: CellConfig, limit: int) -> object:
    from gantry.sim.optimum import full_information_optimum, report_to_stderr

    return full_information_optimum(config, max_states=limit, report=report_to_stderr)


def _full_information(config: CellConfig) -> Policy:
    # scipy and the solver load only when the policy is asked for
    from gantry.sim.optimum import FullInformationPolicy

    return FullInformationPolicy(config, fallback=GreedyPolicy())


#: Every baseline, in the order evaluations show them.
BASELINES: dict[str, BaselineSpec] = {
    "random": BaselineSpec(lambda seed, config: RandomPolicy(seed)),
    "masked-random": BaselineSpec(lambda seed, config: MaskedRandomPolicy(seed)),
    "greedy": BaselineSpec(lambda seed, config: GreedyPolicy(), evaluated=True, paired=True),
    "optimal-cycle": BaselineSpec(
        lambda seed, config: OptimalCyclePolicy(config),
        exists=has_optimal_cycle,
        evaluated=True,
        paired=True,
        prepare=_prepare_cycle,
    ),
    "thesis": BaselineSpec(
        lambda seed, config: ThesisPolicy(),
        exists=lambda config: config.layout.is_thesis_shaped,
        evaluated=True,
    ),
    "full-information": BaselineSpec(
        lambda seed, config: _full_information(config), paired=True, prepare=_prepare_optimum
    ),
}


class _Factories(Mapping[str, Callable[[int | None, CellConfig], Policy]]):
    """The factories of :data:`BASELINES`, by name (a live view: a baseline added there
    is here too)."""

    def __getitem__(self, name: str) -> Callable[[int | None, CellConfig], Policy]:
        return BASELINES[name].make

    def __iter__(self) -> Iterator[str]:
        return iter(BASELINES)

    def __len__(self) -> int:
        return len(BASELINES)


POLICIES: Mapping[str, Callable[[int | None, CellConfig], Policy]] = _Factories()


def evaluated_baselines(config: CellConfig) -> tuple[str, ...]:
    """The baselines every evaluation of ``config``'s cell plays beside the agent."""
    return tuple(
        name
        for name, spec in BASELINES.items()
        if spec.evaluated and (spec.exists is None or spec.exists(config))
    )


def paired_baselines(played: Iterable[str]) -> tuple[str, ...]:
    """Of the policies ``played``, those the agent is paired against, in registry order."""
    names = set(played)
    return tuple(name for name, spec in BASELINES.items() if spec.paired and name in names)


def make_policy(name: str, seed: int | None = None, config: CellConfig | None = None) -> Policy:
    """A fresh policy (policies may keep state within an episode)."""
    if name not in POLICIES:
        raise KeyError(f"unknown policy {name!r}; choose from {', '.join(POLICIES)}")
    return POLICIES[name](seed, config or CellConfig())
