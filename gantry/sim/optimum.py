"""The best long-run throughput of a cell with failures, when the policy sees everything.

The cell is a semi-Markov decision process once its state holds what the observation
hides: each station's remaining processing time, and the repair phase of a failed
station (Erlang-k repair is k exponential phases; time to failure is exponential in
working time, so a working station fails at a constant rate). Parts always wait at the
input (more input can only help; at the thesis's arrival rate the queue grows without
bound). A state is (location, gripper contents, each station empty, completed, processing
with so many ticks left, or failed in a repair phase); the actions are the cell's own,
judged by :func:`gantry.sim.cell.judge`, with every error one 1-second idle.

Time: deterministic actions last their exact durations in ticks that divide every time
of the cell; what a failure or repair does during them is exact (matrix exponentials of
the stations' phase chains). A wait ends at the first observable event; a random event
(failure, repair) that ends it is moved to the end of its step of ``event_step``
seconds, the only approximation of the model (at most one step of delay per random
event; :func:`full_information_optimum` reports the gain at two steps to show its size).

The long-run gain is found by relative value iteration on the data-transformed process;
each sweep brackets the optimal gain of the model between two numbers (Odoni's bounds),
and iteration stops when they are within ``tolerance`` parts/h.

The policy sees hidden state, so its gain is an upper bound on every policy that acts
on the thesis's observation (up to the event step); :class:`FullInformationPolicy` plays
it in the real simulator.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
import os
import sys
import time as clock
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph
import scipy.sparse.linalg

from gantry.sim.bound import (
    COMPLETED,
    EMPTY_STATION,
    BoundUnavailable,
    advance_stations,
    cell_times,
    grid_tick,
    solution_key,
)
from gantry.sim.cell import OK, S_COMPLETED, S_EMPTY, S_FAILED, S_IN_PROGRESS, GantryCell, judge
from gantry.sim.config import CellConfig

EMPTY, FAILED = EMPTY_STATION, -100  # the bound's codes, and repair phases below -100
State = tuple[int, ...]  # (location, *grippers, *stations)
#: ``report(stage, count, detail)``: "states" expanded so far (every 20,000), then each
#: "sweep" of the value iteration with the bracket's width in parts/h as detail.
Report = Callable[[str, int, float], None]


def report_to_stderr(stage: str, count: int, width: float) -> None:
    """A :data:`Report` that says on standard error how far the solve got."""
    what = (
        f"{count:,} states expanded"
        if stage == "states"
        else f"iteration {count}, bracket {width:.4f} parts/h"
    )
    print(f"full-information optimum: {what}", file=sys.stderr, flush=True)


#: The model is refused beyond this many states.
MAX_STATES = 3_000_000


@dataclass(frozen=True)
class Optimum:
    """The solved model: its gain and the values a policy needs to act on it."""

    parts_per_hour: float
    #: Odoni's bracket on the model's optimal gain when iteration stopped
    lower: float
    upper: float
    states: int
    choices: int
    iterations: int
    seconds: float
    tick: float
    event_step: float
    failures: bool
    index: dict[State, int]
    values: np.ndarray  # relative values, per state, in deliveries
    #: each state's action values, as far as a policy has asked for them
    known: dict[State, dict[int, float]] = field(default_factory=dict, compare=False, repr=False)


class _Model:
    """The state space and its transitions (see the module's docstring)."""

    def __init__(self, config: CellConfig, event_step: float | None, failures: bool) -> None:
        lay = config.layout
        problems = [
            f"station {s.name} has random processing times ({s.processing})"
            for s in lay.stations
            if s.processing.kind != "constant"
        ]
        if len(lay.products) > 1:
            problems.append("the cell has several products")
        self.failing = [
            failures and config.failures and s.failure is not None for s in lay.stations
        ]
        for s, failing in zip(lay.stations, self.failing, strict=True):
            if not failing:
                continue
            assert s.failure is not None
            if s.failure.time_to_failure.kind != "exponential":
                problems.append(f"station {s.name}'s time to failure is not exponential")
            if s.failure.repair.kind not in ("exponential", "erlang"):
                problems.append(f"station {s.name}'s repair is neither exponential nor Erlang")
        if problems:
            raise BoundUnavailable("the model does not cover this cell: " + "; ".join(problems))
        self.config, self.lay = config, lay
        times = [*cell_times(config), config.wait_timeout]
        self.tick = grid_tick(times if event_step is None else [*times, event_step])
        self.dt = float(self.tick)
        step = self.tick if event_step is None else Fraction(str(event_step))
        self.step = int(step / self.tick)
        self.event_step = float(step)
        self.held = [len(c) for c in lay.station_contents]
        # rides in ticks from the segments' (a sum of floats need not be on the grid)
        seg = [self.ticks(t) for t in config.segment_times]
        self.ride = [
            [sum(seg[min(a, b) : max(a, b)]) for b in range(len(lay.positions))]
            for a in range(len(lay.positions))
        ]
        self.proc = [self.ticks(s.processing.params[0]) for s in lay.stations]
        self.cap = self.ticks(config.wait_timeout)
        self.error = self.ticks(config.error_time)
        self.rates: list[tuple[float, float, int]] = []  # failure rate, phase rate, phases
        for s, failing in zip(lay.stations, self.failing, strict=True):
            if not failing:
                self.rates.append((0.0, 0.0, 0))
                continue
            assert s.failure is not None
            repair = s.failure.repair
            k = 1 if repair.kind == "exponential" else int(repair.params[0])
            self.rates.append((1.0 / s.failure.time_to_failure.mean, k / repair.mean, k))

    def ticks(self, seconds: float) -> int:
        value = Fraction(str(seconds)) / self.tick
        assert value.denominator == 1
        return int(value)

    # ------------------------------------------------------------ the cell's view
    def statuses(self, stations: State) -> tuple[list[int], list[int]]:
        """The simulator's station statuses and parts for a model state's stations."""
        lay = self.lay
        status, parts = [], []
        for i, s in enumerate(stations):
            if s == EMPTY:
                status.append(S_EMPTY)
                parts.append(0)
            elif s <= FAILED:
                status.append(S_FAILED)
                parts.append(0)
            elif s <= COMPLETED:
                status.append(S_COMPLETED)
                parts.append(lay.station_contents[i][COMPLETED - s])
            else:
                status.append(S_IN_PROGRESS)
                parts.append(lay.station_contents[i][s % self.held[i]])
        return status, parts

    # ------------------------------------------------------------ station dynamics
    def evolve(self, i: int, s: int, d: int) -> list[tuple[int, float]]:
        """Station ``i`` in code ``s`` after ``d`` ticks of a deterministic action."""
        if s == EMPTY or FAILED < s <= COMPLETED:
            return [(s, 1.0)]
        lam, mu, k = self.rates[i]
        if s <= FAILED:
            start = 1 + FAILED - s
            worked = 0
        else:
            left, part = divmod(s, self.held[i])
            worked = min(left, d)
            start = 0
        probs = _chain(lam, mu, k, worked * self.dt, (d - worked) * self.dt)[start]
        out: list[tuple[int, float]] = []
        if start == 0 and probs[0] > 0:
            out.append(
                (COMPLETED - part if left <= d else (left - d) * self.held[i] + part, probs[0])
            )
        for j in range(k):
            if probs[1 + j] > 0:
                out.append((FAILED - j, probs[1 + j]))
        if k and probs[k + 1] > 0:
            out.append((EMPTY, probs[k + 1]))
        return out

    def after(self, stations: list[int], d: int) -> list[tuple[State, float]]:
        """The stations' joint outcomes after ``d`` ticks (stations are independent)."""
        joint: list[tuple[State, float]] = [((), 1.0)]
        for i, s in enumerate(stations):
            joint = [((*t, c), p * q) for t, p in joint for c, q in self.evolve(i, s, d)]
        return joint

    def wait(self, stations: State) -> tuple[list[tuple[State, float]], float]:
        """The outcomes of a wait from ``stations`` and its expected length in seconds."""
        busy = [s // self.held[i] for i, s in enumerate(stations) if s > 0]
        random_ = [i for i, s in enumerate(stations) if self.rates[i][2] and (s > 0 or s <= FAILED)]
        end = min([self.cap, *busy])
        if not random_:
            return [(tuple(self._advance(list(stations), end)), 1.0)], end * self.dt
        return _wait_outcomes(self, stations, random_, end)

    def _advance(self, stations: list[int], d: int) -> list[int]:
        return advance_stations(stations, d, self.held)

    # ------------------------------------------------------------ actions
    def choices(self, state: State) -> list[tuple[int, float, float, list[tuple[State, float]]]]:
        """Per allowed action: (action, expected seconds, deliveries, outcomes); the
        action -1 stands for every error (an idle of ``error_time``)."""
        c, lay = self.config, self.lay
        n = c.grippers
        loc, grippers, stations = state[0], list(state[1 : 1 + n]), list(state[1 + n :])
        status, parts = self.statuses(tuple(stations))
        head = lay.start_content[0]
        moves = lay.n_moves
        out = []
        for action in range(moves + 2 * n + 1):
            error, g, content = judge(action, loc, head, status, grippers, c.wait_rule, lay, parts)
            if error != OK:
                continue
            if action < moves:
                d = self.ride[loc][action]
                outcomes = [((action, *grippers, *st), p) for st, p in self.after(stations, d)]
                out.append((action, d * self.dt, 0.0, outcomes))
            elif action < moves + 2 * n:
                loading = action < moves + n
                d = self.ticks((c.load_times if loading else c.unload_times)[g])
                new = list(grippers)
                new[g] = content
                here = lay.station_at[loc]
                after = self.after(stations, d)
                if loading and here >= 0:
                    after = [((*st[:here], EMPTY, *st[here + 1 :]), p) for st, p in after]
                elif not loading and loc != lay.output:
                    made = lay.processed[grippers[g]]
                    code = self.proc[here] * self.held[here] + lay.station_contents[here].index(
                        made
                    )
                    after = [((*st[:here], code, *st[here + 1 :]), p) for st, p in after]
                delivered = 1.0 if not loading and loc == lay.output else 0.0
                outcomes = [((loc, *new, *st), p) for st, p in after]
                out.append((action, d * self.dt, delivered, outcomes))
            else:
                after, seconds = self.wait(tuple(stations))
                outcomes = [((loc, *grippers, *st), p) for st, p in after]
                out.append((action, seconds, 0.0, outcomes))
        outcomes = [((loc, *grippers, *st), p) for st, p in self.after(stations, self.error)]
        out.append((-1, self.error * self.dt, 0.0, outcomes))
        return out

    def start(self) -> State:
        lay = self.lay
        return (lay.input, *([0] * self.config.grippers), *([EMPTY] * len(lay.stations)))


def _generator(lam: float, mu: float, k: int, working: bool) -> np.ndarray:
    """The phase chain of one station: 0 working, 1..k repair phases, k+1 repaired."""
    q = np.zeros((k + 2, k + 2))
    if working:
        q[0, 1], q[0, 0] = lam, -lam
    for j in range(1, k + 1):
        q[j, j + 1], q[j, j] = mu, -mu
    return q


@functools.lru_cache(maxsize=100_000)
def _chain(lam: float, mu: float, k: int, working: float, rest: float) -> np.ndarray:
    """Transition probabilities of the phase chain over ``working`` seconds in which a
    working station works, then ``rest`` seconds in which it does not (it completed)."""
    if k == 0:
        return np.eye(2)
    p = scipy.linalg.expm(_generator(lam, mu, k, True) * working)
    if rest > 0:
        p = p @ scipy.linalg.expm(_generator(lam, mu, k, False) * rest)
    clipped: np.ndarray = np.clip(p, 0.0, 1.0)
    return clipped


Absorbing = list[tuple[int, tuple[int, ...]]]  # (the station that changed, all phases)


def _race(
    model: _Model, stations: State, random_: list[int]
) -> tuple[np.ndarray, list[tuple[int, ...]], Absorbing]:
    """The generator of the random stations' joint phase chain (a working station has
    one phase, left by failing) up to the first observable event, which absorbs: the
    generator, the transient joint phases and the absorbing events, in that order."""
    shape = [1 if stations[i] > 0 else model.rates[i][2] for i in random_]
    transient = list(np.ndindex(*shape))
    size = len(transient)
    index_of = {t: n for n, t in enumerate(transient)}
    absorbing: Absorbing = []
    rows: list[dict[int, float]] = []

    def absorb(key: tuple[int, tuple[int, ...]]) -> int:
        if key not in absorbing:
            absorbing.append(key)
        return size + absorbing.index(key)

    for t in transient:
        row: dict[int, float] = {}
        for slot, i in enumerate(random_):
            lam, mu, k = model.rates[i]
            if stations[i] > 0:
                col, rate = absorb((slot, t)), lam
            elif t[slot] + 1 < k:
                col, rate = index_of[(*t[:slot], t[slot] + 1, *t[slot + 1 :])], mu
            else:
                col, rate = absorb((slot, t)), mu
            row[col] = row.get(col, 0.0) + rate
        rows.append(row)
    total = size + len(absorbing)
    q = np.zeros((total, total))
    for r, row in enumerate(rows):
        for col, rate in row.items():
            q[r, col] += rate
        q[r, r] = -sum(row.values())
    return q, transient, absorbing


def _wait_outcomes(
    model: _Model, stations: State, random_: list[int], end: int
) -> tuple[list[tuple[State, float]], float]:
    """A wait among random events: the stations' joint phase chain until the first
    observable event (a failure or a repair), in steps of ``model.step`` ticks; an event
    takes effect at the end of its step. With no station processing, time changes
    nothing but the phases, and the wait is solved exactly in one step."""
    q, transient, absorbing = _race(model, stations, random_)
    size, total = len(transient), len(q)
    index_of = {t: n for n, t in enumerate(transient)}
    start = np.zeros(total)
    start[index_of[tuple(0 if stations[i] > 0 else FAILED - stations[i] for i in random_)]] = 1

    def landed(key: tuple[int, tuple[int, ...]], elapsed: int) -> State:
        slot, phases = key
        base = model._advance(list(stations), elapsed)
        for s2, i in enumerate(random_):
            if stations[i] <= FAILED:
                base[i] = FAILED - phases[s2]
        i = random_[slot]
        base[i] = FAILED if stations[i] > 0 else EMPTY
        return tuple(base)

    def steady(phases: tuple[int, ...], elapsed: int) -> State:
        base = model._advance(list(stations), elapsed)
        for s2, i in enumerate(random_):
            if stations[i] <= FAILED:
                base[i] = FAILED - phases[s2]
        return tuple(base)

    outcomes: dict[State, float] = {}
    steps: list[tuple[int, np.ndarray]] = []  # (elapsed ticks, mass absorbed by then)
    if not any(s > 0 for s in stations):
        length = end * model.dt
        v = start @ scipy.linalg.expm(q * length)
        # the expected time before absorption: the integral of the transient mass
        block = np.zeros((2 * total, 2 * total))
        block[:total, :total] = q
        block[:total, total:] = np.eye(total)
        integral = scipy.linalg.expm(block * length)[:total, total:]
        seconds = float((start @ integral)[:size].sum())
        steps.append((end, v))
    else:
        v, elapsed, seconds = start, 0, 0.0
        powers: dict[int, np.ndarray] = {}
        while elapsed < end:
            d = min(model.step, end - elapsed)
            if d not in powers:
                powers[d] = scipy.linalg.expm(q * (d * model.dt))
            v = v @ powers[d]
            elapsed += d
            steps.append((elapsed, v.copy()))
            seconds += float(v[size:].sum()) * elapsed * model.dt
            v[size:] = 0.0  # what was absorbed in this step ends the wait at its end
        seconds += float(v[:size].sum()) * end * model.dt
    for elapsed, dist in steps:
        for n, key in enumerate(absorbing):
            mass = float(dist[size + n])
            if mass > 1e-15:
                s = landed(key, elapsed)
                outcomes[s] = outcomes.get(s, 0.0) + mass
    for n, t in enumerate(transient):
        mass = float(v[n])
        if mass > 1e-15:
            s = steady(t, end)
            outcomes[s] = outcomes.get(s, 0.0) + mass
    total_mass = sum(outcomes.values())
    return [(s, p / total_mass) for s, p in outcomes.items()], seconds


# ====================================================================== solving


@dataclass
class _Arrays:
    """The model as arrays: per choice its owner state, action, seconds and deliveries;
    ``p`` its outcome distribution (choices x states); choices of a state are
    contiguous, from ``first[s]`` to ``first[s + 1]``."""

    states: list[State]
    index: dict[State, int]
    first: np.ndarray
    action: np.ndarray
    seconds: np.ndarray
    reward: np.ndarray
    p: scipy.sparse.csr_matrix


def _build(model: _Model, max_states: int, report: Report | None) -> _Arrays:
    start = model.start()
    index = {start: 0}
    states = [start]
    queue = deque([start])
    first: list[int] = [0]
    action: list[int] = []
    seconds: list[float] = []
    reward: list[float] = []
    rows: list[int] = []
    cols: list[int] = []
    data: list[float] = []
    while queue:
        state = queue.popleft()
        for a, sec, rew, outcomes in model.choices(state):
            row = len(action)
            action.append(a)
            seconds.append(sec)
            reward.append(rew)
            for succ, prob in outcomes:
                k = index.get(succ)
                if k is None:
                    if len(states) >= max_states:
                        raise BoundUnavailable(
                            f"the full-information model has more than {max_states:,} states "
                            f"({len(first) - 1:,} expanded so far); raise the limit to solve it"
                        )
                    k = index[succ] = len(states)
                    states.append(succ)
                    queue.append(succ)
                rows.append(row)
                cols.append(k)
                data.append(prob)
        first.append(len(action))
        if report is not None and (len(first) - 1) % 20_000 == 0:
            report("states", len(first) - 1, 0.0)
    p = scipy.sparse.csr_matrix((data, (rows, cols)), shape=(len(action), len(states)))
    return _Arrays(
        states,
        index,
        np.array(first),
        np.array(action),
        np.array(seconds),
        np.array(reward),
        p,
    )


def _bracket(m: _Arrays, h: np.ndarray) -> tuple[float, float, np.ndarray]:
    """For any values ``h``, the bracket [least, most] on the optimal gain from the start
    state (deliveries per second), and the policy that takes each state's best ratio
    rho = (r + P h - h(s)) / seconds. That policy gains at least the least best ratio over
    the states it reaches from the start, and no policy gains more than the largest
    ratio of any choice (sum the inequalities along any path; ``h`` is bounded)."""
    owner = np.repeat(np.arange(len(m.states)), np.diff(m.first))
    rho = (m.reward + m.p @ h - h[owner]) / m.seconds
    best = np.maximum.reduceat(rho, m.first[:-1])
    hit = rho >= np.repeat(best, np.diff(m.first))
    choice = np.minimum.reduceat(np.where(hit, np.arange(len(rho)), len(rho)), m.first[:-1])
    graph = m.p[choice]
    reached = scipy.sparse.csgraph.breadth_first_order(graph, 0, return_predecessors=False)
    return float(best[reached].min()), float(best.max()), choice


def _solve(
    m: _Arrays, tolerance: float, report: Report | None, discount: float = 1e-7
) -> tuple[np.ndarray, float, float, int]:
    """Policy iteration on the process discounted at ``discount`` per second (a policy
    optimal for small enough discounts is gain-optimal); its values, centred, give the
    bracket of :func:`_bracket`. Returns (values, least, most, iterations)."""
    n = len(m.states)
    weight = np.exp(-discount * m.seconds)
    # rewards less the gain estimate per discounted second: the same policies, and
    # values of the size of the bias rather than of gain / discount
    lost = -np.expm1(-discount * m.seconds) / discount
    p = scipy.sparse.diags(weight) @ m.p
    policy = m.first[:-1].copy()  # the first choice of each state
    identity = scipy.sparse.identity(n, format="csr")
    gain, iteration = 0.0, 0
    seen: set[bytes] = set()
    while True:
        iteration += 1
        reward = m.reward - gain * lost
        v = scipy.sparse.linalg.spsolve((identity - p[policy]).tocsc(), reward[policy])
        q = reward + p @ v
        best = np.repeat(np.maximum.reduceat(q, m.first[:-1]), np.diff(m.first))
        hit = q >= best - 1e-12 * np.maximum(1.0, np.abs(best))
        firsts = np.minimum.reduceat(np.where(hit, np.arange(len(q)), len(q)), m.first[:-1])
        new = np.where(hit[policy], policy, firsts)
        h = v - v[0]
        low, high, _ = _bracket(m, h)
        if report is not None:
            report("iteration", iteration, (high - low) * 3600)
        # A policy met before: the iteration cycles among policies that tie to rounding
        # (seen with scipy 1.17's spsolve), so no choice improves on the last any more.
        cycling = new.tobytes() in seen
        if (
            (high - low) * 3600 <= tolerance
            or cycling
            or (np.array_equal(new, policy) and gain == low)
        ):
            return h, low, high, iteration
        seen.add(policy.tobytes())
        policy, gain = new, low


# ====================================================================== the optimum

#: The default event step (seconds): see the module's docstring and docs/results.md.
EVENT_STEP = 1.0
_FORMAT = 1  # of the cached files: raise it when the model changes
_SOLVED: dict[tuple[CellConfig, float, bool], Optimum] = {}


def cache_dir() -> Path:
    """Where solved optima are kept: ``$OMEGA_RM_CACHE``, else ``$XDG_CACHE_HOME/omega-rm``,
    else ``~/.cache/omega-rm``."""
    if os.environ.get("OMEGA_RM_CACHE"):
        return Path(os.environ["OMEGA_RM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "omega-rm"


def _key(config: CellConfig, event_step: float, failures: bool) -> tuple[CellConfig, float, bool]:
    """The fields the optimum does not read set to their defaults (arrivals, episode
    length, name), so that every evaluation of one cell shares one solution."""
    failures = failures and config.failures
    return solution_key(config, failures), event_step, failures


def full_information_optimum(
    config: CellConfig | None = None,
    event_step: float = EVENT_STEP,
    failures: bool | None = None,
    tolerance: float = 0.005,
    max_states: int = MAX_STATES,
    report: Report | None = None,
    cache: bool = True,
) -> Optimum:
    """The best long-run throughput (parts/h) of any policy that sees the whole state of
    ``config``'s cell, parts always waiting at the input (see the module's docstring).

    ``failures``: default the cell's own setting. ``tolerance``: the width of the
    bracket on the gain at which iteration stops (parts/h). Solved once per cell and
    kept in memory and, with ``cache``, in :func:`cache_dir` (a solve takes about two
    minutes for the thesis's cell). Raises :class:`~gantry.sim.bound.BoundUnavailable`
    where the cell has random processing times, several products, failures the model
    does not cover, or more than ``max_states`` states."""
    if not (event_step > 0 and math.isfinite(event_step)):
        raise BoundUnavailable(f"the event step must be a positive number, not {event_step!r}")
    if not tolerance > 0:
        raise BoundUnavailable(f"the tolerance must be positive, not {tolerance!r}")
    config = config or CellConfig()
    key = _key(config, event_step, config.failures if failures is None else failures)
    found = _SOLVED.get(key)
    if found is not None:
        return found
    model = _Model(key[0], event_step, key[2])
    path = cache_dir() / f"optimum-{_digest(key)}.npz"
    if cache and path.exists():
        found = _load(path, model)
    if found is None:
        began = clock.perf_counter()
        arrays = _build(model, max_states, report)
        h, low, high, iterations = _solve(arrays, tolerance, report)
        found = Optimum(
            parts_per_hour=(low + high) / 2 * 3600,
            lower=low * 3600,
            upper=high * 3600,
            states=len(arrays.states),
            choices=len(arrays.action),
            iterations=iterations,
            seconds=clock.perf_counter() - began,
            tick=model.dt,
            event_step=event_step,
            failures=key[2],
            index=arrays.index,
            values=h,
        )
        if cache:
            _store(path, found)
    _SOLVED[key] = found
    return found


def _digest(key: tuple[CellConfig, float, bool]) -> str:
    return hashlib.sha256(repr((_FORMAT, key)).encode()).hexdigest()[:16]


def _store(path: Path, optimum: Optimum) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    states = np.array(list(optimum.index), dtype=np.int64)
    numbers = np.array(
        [optimum.parts_per_hour, optimum.lower, optimum.upper, optimum.seconds, optimum.tick]
    )
    counts = np.array([optimum.states, optimum.choices, optimum.iterations])
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as f:
            np.savez(f, states=states, values=optimum.values, numbers=numbers, counts=counts)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _load(path: Path, model: _Model) -> Optimum | None:
    """The cached optimum, or None where the file cannot be read (it is then solved
    again and rewritten)."""
    try:
        with np.load(path) as data:
            states, values = data["states"], data["values"]
            numbers, counts = data["numbers"], data["counts"]
    except (OSError, ValueError, KeyError):
        return None
    index = {tuple(int(x) for x in row): k for k, row in enumerate(states.tolist())}
    if len(index) != len(values) or model.start() not in index:
        return None
    return Optimum(
        parts_per_hour=float(numbers[0]),
        lower=float(numbers[1]),
        upper=float(numbers[2]),
        states=int(counts[0]),
        choices=int(counts[1]),
        iterations=int(counts[2]),
        seconds=float(numbers[3]),
        tick=float(numbers[4]),
        event_step=model.event_step,
        failures=any(model.failing),
        index=index,
        values=values,
    )


# ====================================================================== the policy


@functools.cache
def _model_of(key: tuple[CellConfig, float, bool]) -> _Model:
    return _Model(*key)


class FullInformationPolicy:
    """Plays :func:`full_information_optimum` in the simulator. It reads what the
    observation hides (each station's processing left, the time since a failure: the
    repair phase is weighted by its posterior given that time), so its throughput is
    no yardstick a learned policy could be asked to reach: it is an upper bound's
    policy. In each decision it takes the action, among those the cell allows now, with
    the best value in the model; where the cell differs from the model (no part waiting
    at the input) that is the best one the cell allows. A state the model never reached
    (a remaining time off its grid) is matched to the nearest one; failing that the
    decision is ``fallback``'s (the registered policy's: greedy), counted in
    ``fallbacks``."""

    def __init__(
        self,
        config: CellConfig | None = None,
        event_step: float = EVENT_STEP,
        report: Report | None = None,
        fallback: Callable[[GantryCell], int] | None = None,
    ) -> None:
        config = config or CellConfig()
        self.optimum = full_information_optimum(config, event_step, report=report)
        self.model = _model_of(_key(config, event_step, config.failures))
        self.gain = self.optimum.parts_per_hour / 3600
        self.fallback = fallback or _first_allowed
        self.fallbacks = 0
        # shared by every policy of this solution (a policy is made anew per episode)
        self._known = self.optimum.known

    def __call__(self, cell: GantryCell) -> int:
        candidates = self._states(cell)
        if candidates is None:
            self.fallbacks += 1
            return self.fallback(cell)
        scores: dict[int, float] = {}
        for state, weight in candidates:
            for a, value in self._values(state).items():
                scores[a] = scores.get(a, 0.0) + weight * value
        allowed = [a for a in scores if (cell.verdict(a)[0] == OK) == (a != cell.location)]
        if not allowed:
            self.fallbacks += 1
            return self.fallback(cell)
        return max(allowed, key=lambda a: scores[a])

    def _values(self, state: State) -> dict[int, float]:
        """Each allowed action's value in the model (the error: a move to where it is)."""
        found = self._known.get(state)
        if found is None:
            values, index = self.optimum.values, self.optimum.index
            found = {}
            for action, seconds, reward, outcomes in self.model.choices(state):
                future = sum(p * values[index[s]] for s, p in outcomes)
                found[state[0] if action < 0 else action] = reward - self.gain * seconds + future
            self._known[state] = found
        return found

    def _states(self, cell: GantryCell) -> list[tuple[State, float]] | None:
        model, lay = self.model, self.model.lay
        options: list[list[tuple[int, float]]] = []
        for i, status in enumerate(cell.stations):
            if status == S_EMPTY:
                options.append([(EMPTY, 1.0)])
            elif status == S_COMPLETED:
                options.append([(COMPLETED - lay.station_contents[i].index(cell.parts[i]), 1.0)])
            elif status == S_IN_PROGRESS:
                part = lay.station_contents[i].index(cell.parts[i])
                left = max(1, round(cell.hidden(i) / model.dt))
                options.append([(left * model.held[i] + part, 1.0)])
            else:
                _lam, mu, k = model.rates[i]
                if not k:
                    return None
                x = mu * cell.hidden(i)
                weights = [x**j / math.factorial(j) for j in range(k)]
                total = sum(weights)
                options.append([(FAILED - j, w / total) for j, w in enumerate(weights)])
        head = (cell.location, *cell.grippers)
        found: list[tuple[State, float]] = []
        for combo in itertools.product(*options):
            stations = tuple(c for c, _ in combo)
            state = self._nearest(head, stations)
            if state is None:
                return None
            found.append((state, math.prod(w for _, w in combo)))
        return found

    def _nearest(self, head: State, stations: State) -> State | None:
        """The reached state nearest to ``head + stations`` in processing time left."""
        index, held = self.optimum.index, self.model.held
        busy = [i for i, s in enumerate(stations) if s > 0]
        shifts = _shifts(self.model.step + 1, len(busy))
        for shift in shifts:
            moved = list(stations)
            for i, d in zip(busy, shift, strict=True):
                left = moved[i] // held[i] + d
                if left < 1:
                    break
                moved[i] = left * held[i] + moved[i] % held[i]
            else:
                state = (*head, *moved)
                if state in index:
                    return state
        return None


@functools.cache
def _shifts(reach: int, stations: int) -> list[tuple[int, ...]]:
    """Shifts of ``stations`` remaining times by up to ``reach`` ticks, nearest first."""
    return sorted(
        itertools.product(range(-reach, reach + 1), repeat=stations),
        key=lambda d: (sum(abs(x) for x in d), d),
    )


def _first_allowed(cell: GantryCell) -> int:
    return next(a for a in range(cell.config.n_actions) if cell.verdict(a)[0] == OK)
