"""An upper bound on the steady-state throughput of the cell without failures.

Relaxation: parts are always available at IN (more input can only help) and stations
never fail. The rest is the deterministic cell: in ticks that divide every time of the
configuration exactly, a state is (location, gripper contents, each station empty,
completed or processing with so many ticks left). From each state the edges are every
action that is not an error (waits last until the next station finishes), plus one
"idle for error_time" edge standing for any error. The best throughput of any policy is
then the maximum ratio deliveries / time over the cycles of this finite graph, found
exactly by Howard's policy iteration and checked on the cycle it returns.

Assumption (see docs/gantry.md): idling other than waiting for a station and the
1-second error delays never raises throughput.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

from gantry.errors import GantryError
from gantry.sim.config import CellConfig

EMPTY_STATION, COMPLETED = -1, -2

State = tuple[int, ...]  # (location, *grippers, *stations)


@dataclass(frozen=True)
class Bound:
    parts_per_hour: float
    cycle_seconds: float
    cycle_deliveries: int
    cycle: tuple[tuple[State, str], ...]
    states: int
    edges: int


class BoundUnavailable(GantryError):
    """The bound cannot be computed for this cell (the message says why)."""


#: The bound's graph is refused beyond this many states (raise it with ``max_states``).
MAX_BOUND_STATES = 500_000


def grid_tick(values: Sequence[float]) -> Fraction:
    """The largest tick that divides every one of ``values`` (seconds) exactly."""
    fractions = [Fraction(str(v)) for v in values if v > 0]
    numerator = math.gcd(*(f.numerator for f in fractions))
    denominator = math.lcm(*(f.denominator for f in fractions))
    return Fraction(numerator, denominator)


def cell_times(config: CellConfig) -> list[float]:
    """Every fixed duration of a cell with constant processing: rides, loads, unloads,
    processing, the error's idle."""
    return [
        *config.segment_times,
        *config.load_times,
        *config.unload_times,
        *(s.processing.params[0] for s in config.layout.stations),
        config.error_time,
    ]


def _tick(config: CellConfig) -> Fraction:
    return grid_tick(cell_times(config))


def advance_stations(stations: Sequence[int], d: int, held: Sequence[int]) -> list[int]:
    """The stations' codes after ``d`` ticks of processing (a processing station is
    ``ticks_left * held + k``; it completes as ``COMPLETED - k``; other codes stay)."""
    result = []
    for i, s in enumerate(stations):
        if s > 0:
            left, k = divmod(s, held[i])
            s = COMPLETED - k if left <= d else (left - d) * held[i] + k
        result.append(s)
    return result


#: ``report(stage, count)``: the bound's search telling how far it got ("states"
#: expanded so far, every 20,000; then each "iteration" of the policy iteration).
Report = Callable[[str, int], None]


def report_to_stderr(stage: str, count: int) -> None:
    """A :data:`Report` that says on standard error how far the search got (it takes a
    minute or more on the larger cells)."""
    what = f"{count:,} states expanded" if stage == "states" else f"iteration {count}"
    print(f"throughput bound: {what}", file=sys.stderr, flush=True)


class _Relaxed:
    """The relaxed cell of :func:`throughput_bound` as a graph: its states' edges."""

    def __init__(self, c: CellConfig) -> None:
        lay = c.layout
        self.lay, self.tick = lay, _tick(c)
        self.seg = [self.ticks(t) for t in c.segment_times]
        self.load = [self.ticks(t) for t in c.load_times]
        self.unload = [self.ticks(t) for t in c.unload_times]
        self.proc = [self.ticks(s.processing.params[0]) for s in lay.stations]
        self.err = self.ticks(c.error_time)
        self.n = c.grippers
        # parts a station may hold
        self.held = [len(contents) for contents in lay.station_contents]
        # Station encoding: EMPTY_STATION; COMPLETED - k (holding its k-th possible part);
        # or ticks_left * held + k while processing it.

    def ticks(self, seconds: float) -> int:
        value = Fraction(str(seconds)) / self.tick
        assert value.denominator == 1
        return int(value)

    def ride(self, a: int, b: int) -> int:
        return sum(self.seg[min(a, b) : max(a, b)])

    def advance(self, stations: tuple[int, ...], d: int) -> list[int]:
        return advance_stations(stations, d, self.held)

    def start(self) -> State:
        return (self.lay.input, *([0] * self.n), *([EMPTY_STATION] * len(self.lay.stations)))

    def successors(self, state: State) -> list[tuple[State, int, int, str]]:
        lay, n, advance = self.lay, self.n, self.advance
        loc, grippers, stations = state[0], list(state[1 : 1 + n]), state[1 + n :]
        result: list[tuple[State, int, int, str]] = []
        here = lay.station_at[loc]

        def add(
            name: str,
            d: int,
            new_loc: int,
            new_grippers: list[int],
            new_st: list[int],
            delivered: int,
        ) -> None:
            result.append(((new_loc, *new_grippers, *new_st), d, delivered, name))

        for target in range(len(lay.positions)):
            if target != loc:
                d = self.ride(loc, target)
                add(f"move {lay.positions[target]}", d, target, grippers, advance(stations, d), 0)
        for g in range(n):
            self._handle(g, loc, here, grippers, stations, add)
        busy = [s // self.held[i] for i, s in enumerate(stations) if s > 0]
        if busy:
            d = min(busy)
            add("wait", d, loc, grippers, advance(stations, d), 0)
        add("idle (error)", self.err, loc, grippers, advance(stations, self.err), 0)
        return result

    def _handle(
        self,
        g: int,
        loc: int,
        here: int,
        grippers: list[int],
        stations: tuple[int, ...],
        add: Callable[[str, int, int, list[int], list[int], int], None],
    ) -> None:
        """The loads and unloads of gripper ``g``."""
        lay, advance = self.lay, self.advance
        load, unload = self.load, self.unload
        content = grippers[g]
        if content == 0:
            if loc == lay.input:
                for start in lay.start_content:  # the relaxation: any product
                    new = list(grippers)
                    new[g] = start
                    add(f"load gripper {g + 1}", load[g], loc, new, advance(stations, load[g]), 0)
            elif here >= 0 and stations[here] <= COMPLETED:
                st = advance(stations, load[g])
                new = list(grippers)
                new[g] = lay.station_contents[here][COMPLETED - stations[here]]
                st[here] = EMPTY_STATION
                add(f"load gripper {g + 1}", load[g], loc, new, st, 0)
        elif loc == lay.output and lay.finished[content]:
            new = list(grippers)
            new[g] = 0
            add(f"unload gripper {g + 1}", unload[g], loc, new, advance(stations, unload[g]), 1)
        elif (
            here >= 0
            and stations[here] == EMPTY_STATION
            and lay.next_stage[content] == lay.station_stage[here]
        ):
            new = list(grippers)
            new[g] = 0
            st = advance(stations, unload[g])
            k = lay.station_contents[here].index(lay.processed[content])
            st[here] = self.proc[here] * self.held[here] + k
            add(f"unload gripper {g + 1}", unload[g], loc, new, st, 0)


def throughput_bound(
    config: CellConfig | None = None,
    max_states: int = MAX_BOUND_STATES,
    report: Report | None = None,
) -> Bound:
    """The exact maximum throughput of the relaxed cell (parts per hour).

    With several products the relaxation also lets the gantry choose the type of each
    part it takes at the input (so the bound ignores the products' shares). Raises
    :class:`BoundUnavailable` where a station's processing time is random, or where the
    graph would exceed ``max_states`` states.
    """
    c = config or CellConfig()
    lay = c.layout
    random_stations = [s.name for s in lay.stations if s.processing.kind != "constant"]
    if random_stations:
        raise BoundUnavailable(
            f"the bound needs constant processing times; station(s) {', '.join(random_stations)} "
            "have random ones"
        )
    graph = _Relaxed(c)
    tick = graph.tick
    successors = graph.successors
    start = graph.start()
    index: dict[State, int] = {start: 0}
    nodes: list[State] = [start]
    out: list[list[tuple[int, int, int, str]]] = []
    queue = deque([start])
    while queue:
        state = queue.popleft()
        edges = []
        for succ, d, delivered, name in successors(state):
            if succ not in index:
                if len(nodes) >= max_states:
                    raise BoundUnavailable(
                        f"the bound's graph has more than {max_states:,} states "
                        f"({len(out):,} expanded so far); raise the limit to compute it"
                    )
                index[succ] = len(nodes)
                nodes.append(succ)
                queue.append(succ)
            edges.append((index[succ], d, delivered, name))
        out.append(edges)
        if report is not None and len(out) % 20_000 == 0:
            report("states", len(out))
    if report is not None:
        report("states", len(out))
    ratio, cycle = _howard(out, report)
    deliveries = sum(out[u][k][2] for u, k in cycle)
    duration = sum(out[u][k][1] for u, k in cycle)
    assert Fraction(deliveries, duration) == ratio
    seconds = float(duration * tick)
    return Bound(
        parts_per_hour=float(ratio / tick * 3600),
        cycle_seconds=seconds,
        cycle_deliveries=deliveries,
        cycle=tuple((nodes[u], out[u][k][3]) for u, k in cycle),
        states=len(nodes),
        edges=sum(len(e) for e in out),
    )


def relaxed_bound(
    config: CellConfig, max_states: int = MAX_BOUND_STATES, report: Report | None = None
) -> Bound:
    """:func:`throughput_bound` of ``config`` without failures, computed once per cell:
    the fields the bound does not read (failures, arrivals, episode length, name) are
    set to their defaults before the cache is asked, so that every evaluation
    configuration of one cell shares one computation. ``max_states`` guards only the
    computation: a bound once found (under any limit) is the cell's, so that
    ``gantry-sim --bound-limit`` also serves the optimal cycle the policy plays."""
    key = solution_key(config, failures=False)
    bound = _BOUNDS.get(key)
    if bound is None:
        bound = _BOUNDS[key] = throughput_bound(key, max_states, report)
    return bound


def solution_key(config: CellConfig, failures: bool) -> CellConfig:
    """``config`` with ``failures`` and with the fields a bound or optimum does not read
    (arrivals, episode length, name) set to their defaults: one key per cell for the
    caches of the solutions."""
    defaults = CellConfig()
    return dataclasses.replace(
        config,
        failures=failures,
        arrival=None,
        interarrival_low=defaults.interarrival_low,
        interarrival_high=defaults.interarrival_high,
        first_arrival_random=defaults.first_arrival_random,
        episode_length=defaults.episode_length,
        name=defaults.name,
    )


#: The bounds found so far, per cell (see :func:`relaxed_bound`).
_BOUNDS: dict[CellConfig, Bound] = {}


def _howard(
    out: list[list[tuple[int, int, int, str]]], report: Report | None = None
) -> tuple[Fraction, list[tuple[int, int]]]:
    """Maximum cycle ratio (deliveries / ticks) by Howard's policy iteration."""
    size = len(out)
    policy = [0] * size
    eps = 1e-9
    iteration = 0
    while True:
        iteration += 1
        if report is not None:
            report("iteration", iteration)
        # Evaluate: each node's policy path ends in a cycle with ratio eta.
        eta = [0.0] * size
        value = [0.0] * size
        done = [False] * size
        for root in range(size):
            if done[root]:
                continue
            path: list[int] = []
            position: dict[int, int] = {}
            v = root
            while not done[v] and v not in position:
                position[v] = len(path)
                path.append(v)
                v = out[v][policy[v]][0]
            if not done[v]:  # a new cycle
                loop = path[position[v] :]
                reward = sum(out[u][policy[u]][2] for u in loop)
                time = sum(out[u][policy[u]][1] for u in loop)
                ratio = reward / time
                head = loop[0]
                eta[head], value[head], done[head] = ratio, 0.0, True
                for u in reversed(loop[1:]):
                    w, d, r, _ = out[u][policy[u]]
                    eta[u], value[u], done[u] = ratio, r - ratio * d + value[w], True
            for u in reversed(path):
                if not done[u]:
                    w, d, r, _ = out[u][policy[u]]
                    eta[u], value[u], done[u] = eta[w], r - eta[w] * d + value[w], True
        changed = False
        for u in range(size):
            best_k, best_eta, best_value = policy[u], eta[u], value[u]
            for k, (w, d, r, _) in enumerate(out[u]):
                if eta[w] > best_eta + eps:
                    best_k, best_eta, best_value = k, eta[w], r - eta[w] * d + value[w]
                elif abs(eta[w] - best_eta) <= eps:
                    candidate = r - eta[w] * d + value[w]
                    if candidate > best_value + eps:
                        best_k, best_value = k, candidate
            if best_k != policy[u]:
                policy[u] = best_k
                changed = True
        if not changed:
            break
    best = max(range(size), key=lambda u: eta[u])
    seen: dict[int, int] = {}
    v = best
    order: list[int] = []
    while v not in seen:
        seen[v] = len(order)
        order.append(v)
        v = out[v][policy[v]][0]
    cycle = [(u, policy[u]) for u in order[seen[v] :]]
    reward = sum(out[u][k][2] for u, k in cycle)
    time = sum(out[u][k][1] for u, k in cycle)
    return Fraction(reward, time), cycle


# ====================================================================== capacity bound


@dataclass(frozen=True)
class CapacityBound:
    """An upper bound on the long-run throughput of any policy (parts per hour): the
    least of what the gantry, each stage and the arrivals allow (:func:`capacity_bound`)."""

    parts_per_hour: float
    #: deliveries per hour the gantry's own time allows
    gantry: float
    #: per stage: deliveries per hour its stations allow
    stages: dict[str, float]
    #: deliveries per hour the arrivals allow (the mean arrival rate)
    arrivals: float
    #: which of them is least: "gantry", "arrivals" or "stage NAME"
    binding: str
    #: whether the stations' failures were counted
    failures: bool


def capacity_bound(config: CellConfig | None = None, failures: bool | None = None) -> CapacityBound:
    """The capacity bound of a cell, in microseconds for any cell file: no state space.

    - The gantry is one resource. Each part of a product with ``r`` stages needs ``r + 1``
      loads and ``r + 1`` unloads (the least times of any gripper). Beside them it rides
      or waits, at least the more of two counts. Rides: a part crosses each segment of
      the line as its way from IN over its stages' stations to OUT does (the fewest
      crossings any choice of stations gives), the gantry carries at most one part per
      gripper across, and it crosses back as often. Visits: a visit to IN loads and one
      to OUT unloads at most one part per gripper, and each visit begins with a ride
      into its position (the shortest one there); picking a part from a station takes a
      visit of its own, or the gantry waits there through the processing (at least its
      least time), whichever is shorter. Products are weighted by their shares.
    - A station takes a part only after its last part was picked up: each part holds it
      for an unload, its processing and a load (mean times); with ``failures``, a
      failure every mean time to failure of working time costs a mean repair (the part
      lost at the repair is not even counted). A stage serves its share of the parts.
    - No more parts can leave than arrive: the mean arrival rate.

    ``failures``: default the cell's own setting. The gantry and stage bounds hold for
    every episode of a cell with constant processing times and no failures (less one
    ride into IN: the gantry starts there); with random times or failures, for the
    long-run mean."""
    config = config or CellConfig()
    failures = config.failures if failures is None else failures
    lay = config.layout
    load, unload = min(config.load_times), min(config.unload_times)
    gantry = 3600.0 / gantry_seconds(config, [p.share for p in lay.products])

    stage_bounds: dict[str, float] = {}
    for k, name in enumerate(lay.stage_names):
        share = sum(p.share for p in lay.products if name in p.route)
        if share == 0:
            continue
        rate = 0.0
        for i, station in enumerate(lay.stations):
            if lay.station_stage[i] != k:
                continue
            busy = station.processing.mean
            cycle = unload + busy + load
            if failures and station.failure is not None:
                cycle += busy * station.failure.repair.mean / station.failure.time_to_failure.mean
            rate += 3600.0 / cycle
        stage_bounds[name] = rate / share
    arrival_mean = lay.arrival.mean
    arrivals = 3600.0 / arrival_mean if arrival_mean > 0 else math.inf
    candidates = {"gantry": gantry, "arrivals": arrivals}
    candidates.update({f"stage {name}": rate for name, rate in stage_bounds.items()})
    binding = min(candidates, key=lambda key: candidates[key])
    return CapacityBound(
        parts_per_hour=candidates[binding],
        gantry=gantry,
        stages=stage_bounds,
        arrivals=arrivals,
        binding=binding,
        failures=failures,
    )


def capacity_text(bound: CapacityBound) -> str:
    """One line: the bound and what it is the least of."""
    parts = [f"gantry {bound.gantry:.2f}"]
    parts += [f"stage {name} {rate:.2f}" for name, rate in bound.stages.items()]
    parts.append(f"arrivals {bound.arrivals:.2f}")
    failures = "with failures" if bound.failures else "without failures"
    return (
        f"capacity bound {failures}: {bound.parts_per_hour:.2f} parts/h "
        f"(the least of {', '.join(parts)})"
    )


def gantry_seconds(config: CellConfig, parts: Sequence[float]) -> float:
    """The least time the gantry needs to deliver ``parts[k]`` parts of each product
    ``k`` (:func:`capacity_bound`'s gantry count). An episode of ``T`` seconds from the
    empty cell that delivers them has ``T`` + the ride from the first position to the
    last at least this (that ride: the gantry starts at IN and may end anywhere)."""
    lay = config.layout
    load, unload = min(config.load_times), min(config.unload_times)
    n, grippers = len(lay.positions), config.grippers

    def ride_in(p: int) -> float:
        return min(lay.ride[q][p] for q in range(n) if q != p)

    handling = visits = 0.0
    crossings = [0.0] * (n - 1)  # per segment: the crossings of the parts
    for count, product in zip(parts, lay.products, strict=True):
        stages = [lay.stage_names.index(s) for s in product.route]
        handling += count * (len(stages) + 1) * (load + unload)
        seconds = (ride_in(lay.input) + ride_in(lay.output)) / grippers
        places = []
        for k in stages:
            stations = [i for i in range(len(lay.stations)) if lay.station_stage[i] == k]
            seconds += min(
                min(ride_in(lay.station_position[i]), lay.stations[i].processing.low)
                for i in stations
            )
            places.append({lay.station_position[i] for i in stations})
        visits += count * seconds
        for e in range(n - 1):
            crossings[e] += count * _switches(e, lay.input, places, lay.output)
    total = sum(parts)
    low, high = sorted((lay.input, lay.output))
    rides = 0.0
    for e, t in enumerate(config.segment_times):
        # a gantry crossing carries at most one part per gripper, and the gantry crosses
        # each way as often (± 1): twice the more frequent direction's parts
        rides += t * (crossings[e] + total * (low <= e < high)) / grippers
    return handling + max(rides, visits)


def _switches(segment: int, start: int, places: list[set[int]], end: int) -> int:
    """The fewest crossings of the segment after position ``segment`` on a way from
    ``start`` through one position of each of ``places`` to ``end``."""

    def side(p: int) -> int:
        return int(p > segment)

    cost = {side(start): 0}
    for options in [*places, {end}]:
        sides = {side(p) for p in options}
        cost = {b: min(c + (a != b) for a, c in cost.items()) for b in sides}
    return min(cost.values())
