"""Emptiness and lasso acceptance on random 10,000-state deterministic automata.

Run: ``python benchmarks/bench_automata.py [--states N] [--seed S]``. Prints the
best of three timings per operation (construction excluded).
"""

from __future__ import annotations

import argparse
import random
import time
from collections.abc import Callable

from automata import DeterministicOmegaAutomaton, Lasso, Muller, Rabin

ALPHABET = ("a", "b", "c")


def random_automaton(
    n: int, rng: random.Random, condition_kind: str
) -> DeterministicOmegaAutomaton:
    states = list(range(n))
    transitions = {q: {a: rng.randrange(n) for a in ALPHABET} for q in states}
    if condition_kind.startswith("muller"):
        # "muller-empty": nine random sets (almost surely not realisable); "muller": plus
        # the states of one real cycle, so that a witness exists.
        # Nine random sets (almost surely not realisable) and one real cycle's states.
        table = [frozenset(rng.sample(states, rng.randint(2, 50))) for _ in range(9)]
        q, seen, order = 0, {}, []
        for _ in range(n + 1):
            if q in seen:
                break
            seen[q] = len(order)
            order.append(q)
            q = transitions[q][rng.choice(ALPHABET)]
        if condition_kind == "muller":
            table.append(frozenset(order[seen[q] :]))
        condition: Muller | Rabin = Muller(table)
    else:
        condition = Rabin(
            (frozenset(rng.sample(states, n // 10)), frozenset(rng.sample(states, n // 100)))
            for _ in range(5)
        )
    return DeterministicOmegaAutomaton(
        states=states, alphabet=ALPHABET, transitions=transitions, initial=0, condition=condition
    )


def fresh_copy(automaton: DeterministicOmegaAutomaton) -> DeterministicOmegaAutomaton:
    """An equal automaton without the cached graph, so timings include building it."""
    return DeterministicOmegaAutomaton(
        states=automaton.states,
        alphabet=automaton.alphabet,
        transitions=automaton.transitions,
        initial=automaton.initial,
        condition=automaton.condition,
    )


def best_of(runs: int, function: Callable[[], object]) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(runs):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    word = Lasso(
        [rng.choice(ALPHABET) for _ in range(1000)], [rng.choice(ALPHABET) for _ in range(100)]
    )
    for kind in ("muller", "muller-empty", "rabin"):
        automaton = random_automaton(args.states, rng, kind)
        empty_time, witness = best_of(3, lambda a=automaton: fresh_copy(a).find_accepted())
        accept_time, accepted = best_of(3, lambda a=automaton: a.accepts(word))
        status = "empty" if witness is None else f"witness accepted={automaton.accepts(witness)}"
        print(
            f"{kind:12s} {args.states} states: emptiness {empty_time:.3f} s ({status}); "
            f"lasso acceptance {accept_time:.4f} s (accepted={accepted})"
        )


if __name__ == "__main__":
    main()
