"""rm-check's checks on the gantry machine and on a generated 200-state, 16-proposition
machine. Run: ``python benchmarks/bench_checks.py [--states N] [--propositions P]``."""

from __future__ import annotations

import argparse
import random
import time

import sympy

from rewardmachines import RewardMachine, Transition, builtin, check


def generated_machine(n_states: int, n_props: int, seed: int) -> RewardMachine:
    """Each state splits on two random propositions (four guards that partition 2^P)
    and a third decides an error; the first guard continues a ring through all states
    (so that they form one SCC), the others go anywhere; Error forwards to u0."""
    rng = random.Random(seed)
    props = [f"p{i}" for i in range(n_props)]
    states = [f"u{i}" for i in range(n_states)]
    symbols = [sympy.Symbol(p) for p in props]
    transitions = []
    for i, u in enumerate(states):
        a, b, e = rng.sample(symbols, 3)
        targets = [states[(i + 1) % n_states]] + [rng.choice(states) for _ in range(3)]
        for guard, target in zip((a & b, a & ~b, ~a & b, ~a & ~b), targets, strict=True):
            transitions.append(Transition(u, target, guard & ~e, rng.randint(0, 5)))
        transitions.append(Transition(u, "Error", e, 0))
    transitions.append(Transition("Error", states[0], sympy.true, 0, forwarding=True))
    return RewardMachine(
        name=f"generated {n_states} states",
        states=[*states, "Error"],
        propositions=props,
        initial=states[0],
        terminal={"Error"},
        accepting=[states],
        transitions=transitions,
    )


def timed(machine: RewardMachine) -> tuple[float, bool]:
    start = time.perf_counter()
    report = check(machine)
    return time.perf_counter() - start, report.well_formed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, default=200)
    parser.add_argument("--propositions", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    gantry_time, gantry_ok = timed(builtin("gantry"))
    print(
        f"gantry machine (10 states, 9 propositions): {gantry_time:.3f} s, well-formed={gantry_ok}"
    )
    machine = generated_machine(args.states, args.propositions, args.seed)
    big_time, big_ok = timed(machine)
    print(
        f"generated machine ({args.states} states, {args.propositions} propositions, "
        f"{len(machine.transitions)} transitions): {big_time:.3f} s, well-formed={big_ok}"
    )


if __name__ == "__main__":
    main()
