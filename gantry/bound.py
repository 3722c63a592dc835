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

import math
from collections import deque
from dataclasses import dataclass
from fractions import Fraction

from gantry.config import CellConfig

EMPTY_STATION, COMPLETED = -1, -2

State = tuple[int, ...]  # (location, *grippers, station A, station B)


@dataclass(frozen=True)
class Bound:
    parts_per_hour: float
    cycle_seconds: float
    cycle_deliveries: int
    cycle: tuple[tuple[State, str], ...]
    states: int
    edges: int


def _tick(config: CellConfig) -> Fraction:
    values = [
        *config.segment_times,
        *config.load_times,
        *config.unload_times,
        config.processing_time,
        config.error_time,
    ]
    fractions = [Fraction(str(v)) for v in values]
    numerator = math.gcd(*(f.numerator for f in fractions))
    denominator = math.lcm(*(f.denominator for f in fractions))
    return Fraction(numerator, denominator)


def throughput_bound(config: CellConfig | None = None) -> Bound:
    """The exact maximum throughput of the relaxed cell (parts per hour)."""
    c = config or CellConfig()
    tick = _tick(c)

    def ticks(seconds: float) -> int:
        value = Fraction(str(seconds)) / tick
        assert value.denominator == 1
        return int(value)

    seg = [ticks(t) for t in c.segment_times]
    load = [ticks(t) for t in c.load_times]
    unload = [ticks(t) for t in c.unload_times]
    proc, err = ticks(c.processing_time), ticks(c.error_time)
    n = c.grippers

    def ride(a: int, b: int) -> int:
        return sum(seg[min(a, b) : max(a, b)])

    def advance(stations: tuple[int, int], d: int) -> list[int]:
        return [COMPLETED if 0 < s <= d else (s - d if s > 0 else s) for s in stations]

    def successors(state: State) -> list[tuple[State, int, int, str]]:
        loc, grippers, stations = state[0], list(state[1 : 1 + n]), (state[-2], state[-1])
        result: list[tuple[State, int, int, str]] = []

        def add(
            name: str,
            d: int,
            new_loc: int,
            new_grippers: list[int],
            new_st: list[int],
            delivered: int,
        ) -> None:
            result.append(((new_loc, *new_grippers, *new_st), d, delivered, name))

        for target in range(4):
            if target != loc:
                d = ride(loc, target)
                add(
                    f"move {['IN', 'A', 'B', 'OUT'][target]}",
                    d,
                    target,
                    grippers,
                    advance(stations, d),
                    0,
                )
        for g in range(n):
            if grippers[g] == 0 and (
                loc == 0 or (loc in (1, 2) and stations[loc - 1] == COMPLETED)
            ):
                st = advance(stations, load[g])
                new = list(grippers)
                new[g] = 1 if loc == 0 else 2
                if loc in (1, 2):
                    st[loc - 1] = EMPTY_STATION
                add(f"load gripper {g + 1}", load[g], loc, new, st, 0)
            if grippers[g] == 2 and loc == 3:
                new = list(grippers)
                new[g] = 0
                add(f"unload gripper {g + 1}", unload[g], loc, new, advance(stations, unload[g]), 1)
            if grippers[g] == 1 and loc in (1, 2) and stations[loc - 1] == EMPTY_STATION:
                new = list(grippers)
                new[g] = 0
                st = advance(stations, unload[g])
                st[loc - 1] = proc
                add(f"unload gripper {g + 1}", unload[g], loc, new, st, 0)
        busy = [s for s in stations if s > 0]
        if busy:
            d = min(busy)
            add("wait", d, loc, grippers, advance(stations, d), 0)
        add("idle (error)", err, loc, grippers, advance(stations, err), 0)
        return result

    start: State = (0, *([0] * n), EMPTY_STATION, EMPTY_STATION)
    index: dict[State, int] = {start: 0}
    nodes: list[State] = [start]
    out: list[list[tuple[int, int, int, str]]] = []
    queue = deque([start])
    while queue:
        state = queue.popleft()
        edges = []
        for succ, d, delivered, name in successors(state):
            if succ not in index:
                index[succ] = len(nodes)
                nodes.append(succ)
                queue.append(succ)
            edges.append((index[succ], d, delivered, name))
        out.append(edges)
    ratio, cycle = _howard(out)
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


def _howard(out: list[list[tuple[int, int, int, str]]]) -> tuple[Fraction, list[tuple[int, int]]]:
    """Maximum cycle ratio (deliveries / ticks) by Howard's policy iteration."""
    size = len(out)
    policy = [0] * size
    eps = 1e-9
    while True:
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
