"""Emptiness (``find_accepted``) of random deterministic automata over three letters,
one per condition kind, at several sizes. Run:
``python benchmarks/bench_emptiness.py [--states 10000 100000] [--seed S]``; prints the
best of three timings per automaton, the automaton built beforehand (each timing starts
from a fresh copy, so it includes building the search graph)."""

from __future__ import annotations

import argparse
import random
import time

from bench_automata import fresh_copy  # an equal automaton without its cached graphs

from automata import (
    Buchi,
    CoBuchi,
    Condition,
    DeterministicOmegaAutomaton,
    EmersonLei,
    Fin,
    Inf,
    Muller,
    Parity,
    Rabin,
    Streett,
)

ALPHABET = ("a", "b", "c")
KINDS = (
    "buchi",
    "cobuchi",
    "muller",
    "muller-complement",
    "muller-complement-scc",
    "rabin",
    "rabin-empty",
    "streett",
    "parity",
    "emerson-lei",
)


def _largest_scc(graph: dict[int, set[int]]) -> set[int]:
    import networkx as nx

    return max(nx.strongly_connected_components(nx.DiGraph(graph)), key=len)  # type: ignore[no-any-return]


def condition_of(
    kind: str,
    states: list[int],
    rng: random.Random,
    cycle: list[int],
    transitions: dict[int, dict[str, int]],
) -> Condition:
    n = len(states)

    def some(fraction: float) -> frozenset[int]:
        return frozenset(rng.sample(states, max(1, int(n * fraction))))

    if kind == "buchi":
        return Buchi(some(0.01))
    if kind == "cobuchi":
        return CoBuchi(some(0.1))
    if kind == "muller":
        # nine random sets (almost surely not realisable) and one real cycle's states
        return Muller([*(some(0.002) for _ in range(9)), frozenset(cycle)])
    if kind == "muller-complement":
        # the dual of the same table (what complement() gives when the realisable
        # inf-sets are too many to enumerate)
        return Muller([*(some(0.002) for _ in range(9)), frozenset(cycle)]).dual(states)
    if kind == "muller-complement-scc":
        # the dual of a table that holds the largest SCC and nine of its subsets: the
        # search must split that SCC
        graph = {q: set(transitions[q].values()) for q in states}
        big = sorted(_largest_scc(graph), key=str)
        return Muller(
            [
                frozenset(big),
                *(frozenset(rng.sample(big, max(1, len(big) // 2**k))) for k in range(1, 10)),
            ]
        ).dual(states)
    if kind == "rabin":
        return Rabin((some(0.1), some(0.01)) for _ in range(5))
    if kind == "rabin-empty":
        # nothing to visit infinitely often: every pair searches all SCCs in vain
        return Rabin((some(0.1), frozenset()) for _ in range(5))
    if kind == "streett":
        return Streett((some(0.1), some(0.01)) for _ in range(5))
    if kind == "parity":
        return Parity({q: rng.randint(0, 4) for q in states}, order="max", kind="even")
    return EmersonLei(Inf(some(0.01)) & Fin(some(0.1)) | Inf(some(0.01)))


def random_automaton(n: int, kind: str, rng: random.Random) -> DeterministicOmegaAutomaton:
    states = list(range(n))
    transitions = {q: {a: rng.randrange(n) for a in ALPHABET} for q in states}
    q, seen, order = 0, {}, []
    while q not in seen:
        seen[q] = len(order)
        order.append(q)
        q = transitions[q][rng.choice(ALPHABET)]
    return DeterministicOmegaAutomaton(
        states=states,
        alphabet=ALPHABET,
        transitions=transitions,
        initial=0,
        condition=condition_of(kind, states, rng, order[seen[q] :], transitions),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    args = parser.parse_args()
    print("| condition | " + " | ".join(f"{n:,} states" for n in args.states) + " |")
    print("|---|" + "---|" * len(args.states))
    for kind in args.kinds:
        cells = []
        for n in args.states:
            automaton = random_automaton(n, kind, random.Random(args.seed))
            best, witness = float("inf"), None
            for _ in range(3):
                copy = fresh_copy(automaton)
                start = time.perf_counter()
                witness = copy.find_accepted()
                best = min(best, time.perf_counter() - start)
            verdict = "empty" if witness is None else "witness"
            if witness is not None:
                assert automaton.accepts(witness), f"{kind}: the witness is not accepted"
            cells.append(f"{best:.2f} s ({verdict})")
        print(f"| {kind} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
