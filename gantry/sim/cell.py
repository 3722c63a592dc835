"""A discrete-event simulator of the gantry cell (thesis 9.1.2), in exact continuous time.

An action runs for its duration while arrivals, completions, failures and repairs happen
in time order. The simulator imports nothing of the RL or reward-machine layers.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

from gantry.sim.config import POSITIONS, CellConfig, Layout

INF = math.inf

# Gripper contents and station statuses (thesis Table 9.2).
EMPTY, UNPROCESSED, PROCESSED = 0, 1, 2
GRIPPER_NAMES = ("empty", "unprocessed", "processed")
S_EMPTY, S_IN_PROGRESS, S_COMPLETED, S_FAILED = 0, 1, 2, 3
STATION_NAMES = ("empty", "in_progress", "completed", "failed")
IN, A, B, OUT = 0, 1, 2, 3

# Why an action is an error (0: it is not). Thesis 9.2.2 and 9.2.3.
OK = 0
ERROR_REASONS = (
    "",
    "move to the current position",
    "load with a full gripper",
    "load where nothing can be picked up",
    "unload with an empty gripper",
    "unload at the input conveyor",
    "unload onto an occupied station",
    "unload onto a failed station",
    "unload of an unprocessed part at the output conveyor",
    "unload of a processed part onto a station",
    "wait while a load or unload is possible",
    "unload onto a station of a stage the part does not need next",
)
(
    _,
    E_MOVE_SELF,
    E_LOAD_FULL,
    E_LOAD_NOTHING,
    E_UNLOAD_EMPTY,
    E_UNLOAD_AT_IN,
    E_UNLOAD_OCCUPIED,
    E_UNLOAD_FAILED,
    E_UNPROCESSED_AT_OUT,
    E_PROCESSED_ONTO_STATION,
    E_WAIT,
    E_WRONG_STAGE,
) = range(len(ERROR_REASONS))


def action_names(grippers: int, positions: tuple[str, ...] = POSITIONS) -> tuple[str, ...]:
    moves = tuple(f"move {p}" for p in positions)
    loads = tuple(f"load gripper {g + 1}" for g in range(grippers))
    unloads = tuple(f"unload gripper {g + 1}" for g in range(grippers))
    return (*moves, *loads, *unloads, "wait")


_THESIS = CellConfig().layout


def judge(
    action: int,
    location: int,
    head: int,
    stations: tuple[int, ...] | list[int],
    grippers: tuple[int, ...] | list[int],
    wait_rule: str = "here",
    layout: Layout | None = None,
    parts: tuple[int, ...] | list[int] | None = None,
) -> tuple[int, int, int]:
    """The verdict on ``action`` in a state, for any (also hypothetical) grippers.

    ``head`` is the content a load at the input conveyor gives (0: no part waiting; in a
    one-product cell ``True`` will do), ``stations`` the stations' statuses, ``parts``
    the content each station's part is picked up as (it may be left out in a
    one-product cell). Returns ``(error, gripper, new_content)``: ``error`` is 0 or an
    index into ERROR_REASONS; ``gripper`` the gripper whose content becomes
    ``new_content`` (-1: none). The simulator and the labelling functions both use this
    one rule, so that labels computed for counterfactual machine states match what the
    cell would do.
    """
    lay = layout or _THESIS
    n = len(grippers)
    moves = lay.n_moves
    if action < moves:
        return (E_MOVE_SELF, -1, 0) if action == location else (OK, -1, 0)
    station = lay.station_at[location]
    if action < moves + n:
        g = action - moves
        if grippers[g] != EMPTY:
            return E_LOAD_FULL, -1, 0
        if location == lay.input:
            return (OK, g, int(head)) if head else (E_LOAD_NOTHING, -1, 0)
        if station < 0 or stations[station] != S_COMPLETED:
            return E_LOAD_NOTHING, -1, 0
        part = parts[station] if parts is not None else lay.station_contents[station][0]
        return OK, g, part
    if action < moves + 2 * n:
        g = action - moves - n
        content = grippers[g]
        if content == EMPTY:
            return E_UNLOAD_EMPTY, -1, 0
        if location == lay.input:
            return E_UNLOAD_AT_IN, -1, 0
        if location == lay.output:
            return (OK, g, EMPTY) if lay.finished[content] else (E_UNPROCESSED_AT_OUT, -1, 0)
        status = stations[station]
        if status == S_FAILED:
            return E_UNLOAD_FAILED, -1, 0
        if status != S_EMPTY:
            return E_UNLOAD_OCCUPIED, -1, 0
        if lay.finished[content]:
            return E_PROCESSED_ONTO_STATION, -1, 0
        if lay.next_stage[content] != lay.station_stage[station]:
            return E_WRONG_STAGE, -1, 0
        return OK, g, EMPTY
    # wait
    if wait_rule == "never":
        return OK, -1, 0
    places = (location,) if wait_rule == "here" else range(moves)
    for place in places:
        for other in range(moves, moves + 2 * n):
            if judge(other, place, head, stations, grippers, "never", lay, parts)[0] == OK:
                return E_WAIT, -1, 0
    return OK, -1, 0


def dead_end(
    action: int,
    location: int,
    head: int,
    stations: tuple[int, ...] | list[int],
    grippers: tuple[int, ...] | list[int],
    layout: Layout | None = None,
    parts: tuple[int, ...] | list[int] | None = None,
) -> bool:
    """Whether ``action`` is a load (no error) after which the cell is stuck for good:
    every gripper holds a part, none of them processed, and every station of each part's
    next stage holds a part too (a failed station will be empty after its repair).

    Only an unload frees a station and only a load fills the last gripper, so such a
    state is never left again; the routes follow the stages' order, so that refusing
    these loads alone leaves the cell a way forward from every state (the last stage's
    parts always go to the output). The arguments are :func:`judge`'s."""
    lay = layout or _THESIS
    moves, n = lay.n_moves, len(grippers)
    if not moves <= action < moves + n:
        return False
    error, gripper, new = judge(action, location, head, stations, grippers, "never", lay, parts)
    if error != OK:
        return False
    after = list(grippers)
    after[gripper] = new
    if EMPTY in after:
        return False
    free = list(stations)
    if location != lay.input:
        free[lay.station_at[location]] = S_EMPTY  # the picked part's station
    open_stages = {
        lay.station_stage[i] for i, status in enumerate(free) if status in (S_EMPTY, S_FAILED)
    }
    return not any(lay.finished[c] or lay.next_stage[c] in open_stages for c in after)


def refuse_dead_ends(
    mask: list[bool],
    location: int,
    head: int,
    stations: tuple[int, ...] | list[int],
    grippers: tuple[int, ...] | list[int],
    layout: Layout | None = None,
    parts: tuple[int, ...] | list[int] | None = None,
) -> list[bool]:
    """``mask`` (the actions that are no error) without the :func:`dead_end` loads: the
    deadlock guard's mask, the one rule the env's and the labelling's masks share."""
    lay = layout or _THESIS
    guarded = list(mask)
    for a in range(lay.n_moves, lay.n_moves + len(grippers)):
        if guarded[a] and dead_end(a, location, head, stations, grippers, lay, parts):
            guarded[a] = False
    return guarded


class Outcome(NamedTuple):
    """What one action did."""

    reward: float
    duration: float
    error: int  # 0, or an index into ERROR_REASONS
    delivered: bool
    failures: int  # bit i: station i failed during the action
    repairs: int  # bit i: station i was repaired during the action
    truncated: bool


@dataclass(frozen=True, slots=True)
class CellState:
    """The cell's state, readable at any time (thesis Table 9.2, plus the clock).

    ``stations`` holds each station's status in the order of ``config.layout``;
    ``station_parts`` the content each station's part will be picked up as (``""``:
    none) and ``next_part`` the product at the head of the input queue (``""``: none),
    which matter in cells with several products or stages."""

    time: float
    location: str
    part_available: bool
    queue_length: int
    grippers: tuple[str, ...]  # content names: "empty", "unprocessed", "processed", ...
    stations: tuple[str, ...]  # "empty", "in_progress", "completed" or "failed"
    delivered: int
    station_parts: tuple[str, ...] = ()
    next_part: str = ""

    @property
    def key(self) -> tuple[object, ...]:
        """The observable part (what the observation encodes), without clock and queue."""
        return (
            self.location,
            self.part_available,
            self.grippers,
            self.stations,
            self.station_parts,
            self.next_part,
        )


class Snapshot(NamedTuple):
    fields: tuple[object, ...]
    rng_state: object


class GantryCell:
    """The cell's simulator. ``reset(seed)``, then ``step(action)`` per decision."""

    __slots__ = (
        "_done_at",
        "_fail_at",
        "_failed_at",
        "_next_event",
        "_proc_time",
        "_queue_types",
        "_repair_at",
        "_rng",
        "_single_start",
        "_ttf_left",
        "config",
        "delivered",
        "failure_count",
        "grippers",
        "layout",
        "location",
        "next_arrival",
        "parts",
        "queue",
        "stations",
        "time",
    )

    def __init__(self, config: CellConfig | None = None, seed: int | None = None) -> None:
        self.config = config or CellConfig()
        self.layout = self.config.layout
        starts = self.layout.start_content
        self._single_start = starts[0] if len(starts) == 1 else 0
        self._rng = random.Random(seed)
        self.reset(seed)

    # ------------------------------------------------------------------ state
    def reset(self, seed: int | None = None) -> None:
        """The initial state: at the input, nothing anywhere (thesis Table 9.2)."""
        if seed is not None:
            self._rng.seed(seed)
        c, lay = self.config, self.layout
        m = len(lay.stations)
        self.time = 0.0
        self.location = lay.input
        self.queue = 0
        self._queue_types: deque[int] = deque()
        self.grippers = [EMPTY] * c.grippers
        self.stations = [S_EMPTY] * m
        self.parts = [EMPTY] * m
        self.delivered = 0
        self.failure_count = 0
        self._done_at = [INF] * m
        self._fail_at = [INF] * m
        self._repair_at = [INF] * m
        self._failed_at = [INF] * m
        self._proc_time = [0.0] * m
        self._ttf_left = [self._time_to_failure(i) for i in range(m)]
        self.next_arrival = self._interarrival() if c.first_arrival_random else 0.0
        self._update_next_event()

    @property
    def head(self) -> int:
        """The content a load at the input gives now (0: no part waiting)."""
        if not self.queue:
            return EMPTY
        if self._single_start:
            return self._single_start
        return self.layout.start_content[self._queue_types[0]]

    def state(self) -> CellState:
        lay = self.layout
        names = lay.content_names
        head = self.head
        return CellState(
            time=self.time,
            location=lay.positions[self.location],
            part_available=self.queue > 0,
            queue_length=self.queue,
            grippers=tuple(names[g] for g in self.grippers),
            stations=tuple(STATION_NAMES[s] for s in self.stations),
            delivered=self.delivered,
            station_parts=tuple(names[p] if p else "" for p in self.parts),
            next_part=lay.products[lay.contents[head][0]].name if head else "",
        )

    def snapshot(self) -> Snapshot:
        """Everything, the random state included, to replay from this point."""
        return Snapshot(
            (
                self.time,
                self.location,
                self.queue,
                tuple(self._queue_types),
                tuple(self.grippers),
                tuple(self.stations),
                tuple(self.parts),
                self.delivered,
                self.failure_count,
                tuple(self._done_at),
                tuple(self._fail_at),
                tuple(self._repair_at),
                tuple(self._proc_time),
                tuple(self._ttf_left),
                self.next_arrival,
                tuple(self._failed_at),
            ),
            self._rng.getstate(),
        )

    def restore(self, snapshot: Snapshot) -> None:
        (
            self.time,
            self.location,
            self.queue,
            queue_types,
            grippers,
            stations,
            parts,
            self.delivered,
            self.failure_count,
            done_at,
            fail_at,
            repair_at,
            proc_time,
            ttf_left,
            self.next_arrival,
            failed_at,
        ) = snapshot.fields  # type: ignore[assignment]
        self._failed_at = list(failed_at)  # type: ignore[call-overload]
        self._queue_types = deque(queue_types)  # type: ignore[call-overload]
        self.grippers = list(grippers)  # type: ignore[call-overload]
        self.stations = list(stations)  # type: ignore[call-overload]
        self.parts = list(parts)  # type: ignore[call-overload]
        self._done_at = list(done_at)  # type: ignore[call-overload]
        self._fail_at = list(fail_at)  # type: ignore[call-overload]
        self._repair_at = list(repair_at)  # type: ignore[call-overload]
        self._proc_time = list(proc_time)  # type: ignore[call-overload]
        self._ttf_left = list(ttf_left)  # type: ignore[call-overload]
        self._rng.setstate(snapshot.rng_state)  # type: ignore[arg-type]
        self._update_next_event()

    def set_grippers(self, contents: tuple[int, ...] | list[int]) -> None:
        """Replace the grippers' contents (for counterfactual replays from a snapshot)."""
        k = len(self.layout.contents)
        if len(contents) != self.config.grippers or any(not 0 <= c < k for c in contents):
            raise ValueError(
                f"gripper contents must be {self.config.grippers} values in 0..{k - 1}"
            )
        self.grippers = list(contents)

    def fail_station(self, station: int, repair_after: float) -> None:
        """Fail ``station`` (an index into the layout's stations; A is 0, B is 1) now,
        repaired ``repair_after`` seconds later (scripted scenarios; the part on it is
        lost at repair, as with any failure)."""
        self.stations[station] = S_FAILED
        self._done_at[station] = self._fail_at[station] = INF
        self._repair_at[station] = self.time + repair_after
        self._failed_at[station] = self.time
        self.failure_count += 1
        self._update_next_event()

    def hidden(self, station: int) -> float:
        """What the observation hides of ``station``: the seconds of processing left
        while it works, the seconds since it failed while it is failed (else 0)."""
        status = self.stations[station]
        if status == S_IN_PROGRESS:
            return self._done_at[station] - self.time
        if status == S_FAILED:
            return self.time - self._failed_at[station]
        return 0.0

    @property
    def truncated(self) -> bool:
        return self.time >= self.config.episode_length

    # ------------------------------------------------------------------ randomness
    def _interarrival(self) -> float:
        return self.layout.arrival.sample(self._rng)

    def _product(self) -> int:
        shares = self.layout.cumulative_shares
        if len(shares) == 1:
            return 0  # no draw: a one-product cell keeps the thesis cell's random stream
        u = self._rng.random()
        return next((k for k, s in enumerate(shares) if u < s), len(shares) - 1)

    def _time_to_failure(self, i: int) -> float:
        failure = self.layout.stations[i].failure
        if not self.config.failures or failure is None:
            return INF
        return failure.time_to_failure.sample(self._rng)

    def _repair_time(self, i: int) -> float:
        failure = self.layout.stations[i].failure
        assert failure is not None
        return failure.repair.sample(self._rng)

    # ------------------------------------------------------------------ events
    def _update_next_event(self) -> None:
        self._next_event = min(self.next_arrival, *self._done_at, *self._fail_at, *self._repair_at)

    def _fire_next(self) -> tuple[bool, int, int]:
        """Process the earliest event; returns (observable change, failure bit, repair bit)."""
        t = self._next_event
        self.time = t
        observable, failed, repaired = False, 0, 0
        if t == self.next_arrival:
            observable = self.queue == 0
            self.queue += 1
            if len(self.layout.products) > 1:
                self._queue_types.append(self._product())
            self.next_arrival = t + self._interarrival()
        else:
            for i in range(len(self.stations)):
                if t == self._fail_at[i]:
                    self.stations[i] = S_FAILED
                    self._done_at[i] = self._fail_at[i] = INF
                    self._repair_at[i] = t + self._repair_time(i)
                    self._failed_at[i] = t
                    self.failure_count += 1
                    failed = 1 << i
                    break
                if t == self._done_at[i]:
                    self.stations[i] = S_COMPLETED
                    self._done_at[i] = INF
                    self._ttf_left[i] -= self._proc_time[i]
                    break
                if t == self._repair_at[i]:
                    self.stations[i] = S_EMPTY  # the part is lost
                    self.parts[i] = EMPTY
                    self._repair_at[i] = INF
                    self._ttf_left[i] = self._time_to_failure(i)
                    repaired = 1 << i
                    break
            observable = True
        self._update_next_event()
        return observable, failed, repaired

    def _advance(self, until: float) -> tuple[int, int]:
        failed = repaired = 0
        while self._next_event <= until:
            _, f, r = self._fire_next()
            failed |= f
            repaired |= r
        self.time = until
        return failed, repaired

    def _start_processing(self, i: int, content: int) -> None:
        self.stations[i] = S_IN_PROGRESS
        self.parts[i] = self.layout.processed[content]
        duration = self.layout.stations[i].processing.sample(self._rng)
        self._proc_time[i] = duration
        self._done_at[i] = self.time + duration
        left = self._ttf_left[i]
        self._fail_at[i] = self.time + left if left < duration else INF
        self._update_next_event()

    # ------------------------------------------------------------------ acting
    def step(self, action: int) -> Outcome:
        """Carry out ``action``: moves to each position, then loads, unloads, wait."""
        c, lay = self.config, self.layout
        n = c.grippers
        moves = lay.n_moves
        if not 0 <= action < moves + 1 + 2 * n:
            raise ValueError(f"action must be in 0..{moves + 2 * n}, not {action!r}")
        start = self.time
        error, gripper, content = self.verdict(action)
        reward = 0.0
        delivered = False
        rewards = lay.rewards
        if error:
            failed, repaired = self._advance(start + c.error_time)
        elif action < moves:
            failed, repaired = self._advance(start + lay.ride[self.location][action])
            self.location = action
        elif action == moves + 2 * n:  # wait
            failed = repaired = 0
            deadline = start + c.wait_timeout
            while True:
                if self._next_event > deadline:
                    self.time = deadline
                    break
                observable, f, r = self._fire_next()
                failed |= f
                repaired |= r
                if observable:
                    break
        elif action < moves + n:  # load
            failed, repaired = self._advance(start + c.load_times[gripper])
            self.grippers[gripper] = content
            if self.location == lay.input:
                self.queue -= 1
                if self._queue_types:
                    self._queue_types.popleft()
                reward = rewards.load_input
            else:
                station = lay.station_at[self.location]
                self.stations[station] = S_EMPTY
                self.parts[station] = EMPTY
                reward = rewards.load_station
        else:  # unload
            held = self.grippers[gripper]
            failed, repaired = self._advance(start + c.unload_times[gripper])
            self.grippers[gripper] = EMPTY
            if self.location == lay.output:
                self.delivered += 1
                delivered = True
                reward = rewards.deliver
            else:
                self._start_processing(lay.station_at[self.location], held)
                reward = rewards.unload_station
        return Outcome(
            reward,
            self.time - start,
            error,
            delivered,
            failed,
            repaired,
            self.time >= c.episode_length,
        )

    def verdict(self, action: int) -> tuple[int, int, int]:
        """:func:`judge` on ``action`` in the cell's present state."""
        return judge(
            action,
            self.location,
            self.head,
            self.stations,
            self.grippers,
            self.config.wait_rule,
            self.layout,
            self.parts,
        )

    def action_mask(self, deadlock_guard: bool = False) -> list[bool]:
        """Which actions are not errors now (``deadlock_guard``: nor :func:`dead_end` loads)."""
        mask = [self.verdict(a)[0] == OK for a in range(self.config.n_actions)]
        if not deadlock_guard:
            return mask
        return refuse_dead_ends(
            mask, self.location, self.head, self.stations, self.grippers, self.layout, self.parts
        )
