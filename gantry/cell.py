"""A discrete-event simulator of the gantry cell (thesis 9.1.2), in exact continuous time.

An action runs for its duration while arrivals, completions, failures and repairs happen
in time order. The simulator imports nothing of the RL or reward-machine layers.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import NamedTuple

from gantry.config import POSITIONS, CellConfig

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
) = range(len(ERROR_REASONS))

# Rewards of Table 9.3.
R_LOAD_IN, R_UNLOAD_STATION, R_LOAD_STATION, R_DELIVER = 1.0, 2.0, 1.0, 5.0


def action_names(grippers: int) -> tuple[str, ...]:
    moves = tuple(f"move {p}" for p in POSITIONS)
    loads = tuple(f"load gripper {g + 1}" for g in range(grippers))
    unloads = tuple(f"unload gripper {g + 1}" for g in range(grippers))
    return (*moves, *loads, *unloads, "wait")


def judge(
    action: int,
    location: int,
    part_available: bool,
    stations: tuple[int, int] | list[int],
    grippers: tuple[int, ...] | list[int],
    wait_rule: str = "here",
) -> tuple[int, int, int]:
    """The verdict on ``action`` in a state, for any (also hypothetical) grippers.

    Returns ``(error, gripper, new_content)``: ``error`` is 0 or an index into
    ERROR_REASONS; ``gripper`` the gripper whose content becomes ``new_content`` (-1:
    none). The simulator and the labelling functions both use this one rule, so that
    labels computed for counterfactual machine states match what the cell would do.
    """
    n = len(grippers)
    if action < 4:
        return (E_MOVE_SELF, -1, 0) if action == location else (OK, -1, 0)
    if action < 4 + n:
        g = action - 4
        if grippers[g] != EMPTY:
            return E_LOAD_FULL, -1, 0
        if location == IN:
            return (OK, g, UNPROCESSED) if part_available else (E_LOAD_NOTHING, -1, 0)
        if location == OUT or stations[location - 1] != S_COMPLETED:
            return E_LOAD_NOTHING, -1, 0
        return OK, g, PROCESSED
    if action < 4 + 2 * n:
        g = action - 4 - n
        content = grippers[g]
        if content == EMPTY:
            return E_UNLOAD_EMPTY, -1, 0
        if location == IN:
            return E_UNLOAD_AT_IN, -1, 0
        if location == OUT:
            return (OK, g, EMPTY) if content == PROCESSED else (E_UNPROCESSED_AT_OUT, -1, 0)
        status = stations[location - 1]
        if status == S_FAILED:
            return E_UNLOAD_FAILED, -1, 0
        if status != S_EMPTY:
            return E_UNLOAD_OCCUPIED, -1, 0
        if content == PROCESSED:
            return E_PROCESSED_ONTO_STATION, -1, 0
        return OK, g, EMPTY
    # wait
    if wait_rule == "never":
        return OK, -1, 0
    places = (location,) if wait_rule == "here" else (IN, A, B, OUT)
    for place in places:
        for other in range(4, 4 + 2 * n):
            if judge(other, place, part_available, stations, grippers)[0] == OK:
                return E_WAIT, -1, 0
    return OK, -1, 0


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
    """The cell's state, readable at any time (thesis Table 9.2, plus the clock)."""

    time: float
    location: str  # "IN", "A", "B" or "OUT"
    part_available: bool
    queue_length: int
    grippers: tuple[str, ...]  # "empty", "unprocessed" or "processed"
    stations: tuple[str, str]  # "empty", "in_progress", "completed" or "failed"
    delivered: int

    @property
    def key(self) -> tuple[object, ...]:
        """The observable part (what the observation encodes), without clock and queue."""
        return (self.location, self.part_available, self.grippers, self.stations)


class Snapshot(NamedTuple):
    fields: tuple[object, ...]
    rng_state: object


class GantryCell:
    """The cell's simulator. ``reset(seed)``, then ``step(action)`` per decision."""

    __slots__ = (
        "_done_at",
        "_fail_at",
        "_next_event",
        "_repair_at",
        "_rng",
        "_ttf_left",
        "config",
        "delivered",
        "failure_count",
        "grippers",
        "location",
        "next_arrival",
        "queue",
        "stations",
        "time",
    )

    def __init__(self, config: CellConfig | None = None, seed: int | None = None) -> None:
        self.config = config or CellConfig()
        self._rng = random.Random(seed)
        self.reset(seed)

    # ------------------------------------------------------------------ state
    def reset(self, seed: int | None = None) -> None:
        """The initial state: at IN, nothing anywhere (thesis Table 9.2)."""
        if seed is not None:
            self._rng.seed(seed)
        c = self.config
        self.time = 0.0
        self.location = IN
        self.queue = 0
        self.grippers = [EMPTY] * c.grippers
        self.stations = [S_EMPTY, S_EMPTY]
        self.delivered = 0
        self.failure_count = 0
        self._done_at = [INF, INF]
        self._fail_at = [INF, INF]
        self._repair_at = [INF, INF]
        self._ttf_left = [self._time_to_failure(), self._time_to_failure()]
        self.next_arrival = self._interarrival() if c.first_arrival_random else 0.0
        self._update_next_event()

    def state(self) -> CellState:
        return CellState(
            time=self.time,
            location=POSITIONS[self.location],
            part_available=self.queue > 0,
            queue_length=self.queue,
            grippers=tuple(GRIPPER_NAMES[g] for g in self.grippers),
            stations=(STATION_NAMES[self.stations[0]], STATION_NAMES[self.stations[1]]),
            delivered=self.delivered,
        )

    def snapshot(self) -> Snapshot:
        """Everything, the random state included, to replay from this point."""
        return Snapshot(
            (
                self.time,
                self.location,
                self.queue,
                tuple(self.grippers),
                tuple(self.stations),
                self.delivered,
                self.failure_count,
                tuple(self._done_at),
                tuple(self._fail_at),
                tuple(self._repair_at),
                tuple(self._ttf_left),
                self.next_arrival,
            ),
            self._rng.getstate(),
        )

    def restore(self, snapshot: Snapshot) -> None:
        (
            self.time,
            self.location,
            self.queue,
            grippers,
            stations,
            self.delivered,
            self.failure_count,
            done_at,
            fail_at,
            repair_at,
            ttf_left,
            self.next_arrival,
        ) = snapshot.fields  # type: ignore[assignment]
        self.grippers = list(grippers)  # type: ignore[call-overload]
        self.stations = list(stations)  # type: ignore[call-overload]
        self._done_at = list(done_at)  # type: ignore[call-overload]
        self._fail_at = list(fail_at)  # type: ignore[call-overload]
        self._repair_at = list(repair_at)  # type: ignore[call-overload]
        self._ttf_left = list(ttf_left)  # type: ignore[call-overload]
        self._rng.setstate(snapshot.rng_state)  # type: ignore[arg-type]
        self._update_next_event()

    def set_grippers(self, contents: tuple[int, ...] | list[int]) -> None:
        """Replace the grippers' contents (for counterfactual replays from a snapshot)."""
        if len(contents) != self.config.grippers or any(c not in (0, 1, 2) for c in contents):
            raise ValueError(f"gripper contents must be {self.config.grippers} values in 0..2")
        self.grippers = list(contents)

    def fail_station(self, station: int, repair_after: float) -> None:
        """Fail station 0 (A) or 1 (B) now, repaired ``repair_after`` seconds later
        (scripted scenarios; the part on it is lost at repair, as with any failure)."""
        self.stations[station] = S_FAILED
        self._done_at[station] = self._fail_at[station] = INF
        self._repair_at[station] = self.time + repair_after
        self.failure_count += 1
        self._update_next_event()

    @property
    def truncated(self) -> bool:
        return self.time >= self.config.episode_length

    # ------------------------------------------------------------------ randomness
    def _interarrival(self) -> float:
        c = self.config
        return c.interarrival_low + (c.interarrival_high - c.interarrival_low) * self._rng.random()

    def _time_to_failure(self) -> float:
        return self._rng.expovariate(1.0 / self.config.mtbf) if self.config.failures else INF

    def _repair_time(self) -> float:
        k = self.config.repair_erlang_k
        rate = k / self.config.mttr
        return sum(self._rng.expovariate(rate) for _ in range(k))

    # ------------------------------------------------------------------ events
    def _update_next_event(self) -> None:
        d, f, r = self._done_at, self._fail_at, self._repair_at
        self._next_event = min(self.next_arrival, d[0], f[0], r[0], d[1], f[1], r[1])

    def _fire_next(self) -> tuple[bool, int, int]:
        """Process the earliest event; returns (observable change, failure bit, repair bit)."""
        t = self._next_event
        self.time = t
        observable, failed, repaired = False, 0, 0
        if t == self.next_arrival:
            observable = self.queue == 0
            self.queue += 1
            self.next_arrival = t + self._interarrival()
        else:
            for i in (0, 1):
                if t == self._fail_at[i]:
                    self.stations[i] = S_FAILED
                    self._done_at[i] = self._fail_at[i] = INF
                    self._repair_at[i] = t + self._repair_time()
                    self.failure_count += 1
                    failed = 1 << i
                    break
                if t == self._done_at[i]:
                    self.stations[i] = S_COMPLETED
                    self._done_at[i] = INF
                    self._ttf_left[i] -= self.config.processing_time
                    break
                if t == self._repair_at[i]:
                    self.stations[i] = S_EMPTY  # the part is lost
                    self._repair_at[i] = INF
                    self._ttf_left[i] = self._time_to_failure()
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

    def _start_processing(self, i: int) -> None:
        c = self.config
        self.stations[i] = S_IN_PROGRESS
        self._done_at[i] = self.time + c.processing_time
        left = self._ttf_left[i]
        self._fail_at[i] = self.time + left if left < c.processing_time else INF
        self._update_next_event()

    # ------------------------------------------------------------------ acting
    def step(self, action: int) -> Outcome:
        """Carry out ``action`` (0-3 move IN/A/B/OUT, then loads, unloads, wait)."""
        c = self.config
        n = c.grippers
        if not 0 <= action < 5 + 2 * n:
            raise ValueError(f"action must be in 0..{4 + 2 * n}, not {action!r}")
        start = self.time
        error, gripper, content = judge(
            action, self.location, self.queue > 0, self.stations, self.grippers, c.wait_rule
        )
        reward = 0.0
        delivered = False
        if error:
            failed, repaired = self._advance(start + c.error_time)
        elif action < 4:
            failed, repaired = self._advance(start + c.ride_time(self.location, action))
            self.location = action
        elif action == 4 + 2 * n:  # wait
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
        elif action < 4 + n:  # load
            failed, repaired = self._advance(start + c.load_times[gripper])
            self.grippers[gripper] = content
            if self.location == IN:
                self.queue -= 1
                reward = R_LOAD_IN
            else:
                self.stations[self.location - 1] = S_EMPTY
                reward = R_LOAD_STATION
        else:  # unload
            failed, repaired = self._advance(start + c.unload_times[gripper])
            self.grippers[gripper] = EMPTY
            if self.location == OUT:
                self.delivered += 1
                delivered = True
                reward = R_DELIVER
            else:
                self._start_processing(self.location - 1)
                reward = R_UNLOAD_STATION
        return Outcome(
            reward,
            self.time - start,
            error,
            delivered,
            failed,
            repaired,
            self.time >= c.episode_length,
        )

    def action_mask(self) -> list[bool]:
        """Which actions are not errors now."""
        c = self.config
        loc, avail, stations, grippers = self.location, self.queue > 0, self.stations, self.grippers
        return [
            judge(a, loc, avail, stations, grippers, c.wait_rule)[0] == OK
            for a in range(c.n_actions)
        ]
