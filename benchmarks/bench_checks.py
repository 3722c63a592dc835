"""Parsing and rm-check's checks: the gantry machine, and a generated machine of 201
states, 16 propositions and 3,401 transitions written in the language (parsed from its
text, then checked), and the refusal of absurdly nested formulas.
Run: ``python benchmarks/bench_checks.py [--states N] [--propositions P]``."""

from __future__ import annotations

import argparse
import itertools
import random
import time

import sympy

from rewardmachines import DSLError, RewardMachine, Transition, builtin, check, parse, to_dsl
from rewardmachines.dsl import parse_formula


def generated_machine(n_states: int, n_props: int, seed: int) -> RewardMachine:
    """Each state splits on four random propositions (sixteen guards that partition
    2^P) unless a fifth signals an error; the first guard continues a ring through all
    states (so that they form one SCC), the others go anywhere; Error forwards to u0.
    200 states give 201 states and 3,401 transitions."""
    rng = random.Random(seed)
    props = [f"p{i}" for i in range(n_props)]
    states = [f"u{i}" for i in range(n_states)]
    symbols = [sympy.Symbol(p) for p in props]
    transitions = []
    for i, u in enumerate(states):
        *split, e = rng.sample(symbols, 5)
        targets = [states[(i + 1) % n_states]] + [rng.choice(states) for _ in range(15)]
        cubes = itertools.product((True, False), repeat=4)
        for bits, target in zip(cubes, targets, strict=True):
            guard = sympy.And(*(s if b else ~s for s, b in zip(split, bits, strict=True)), ~e)
            transitions.append(Transition(u, target, guard, rng.randint(0, 5)))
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
    text = to_dsl(generated_machine(args.states, args.propositions, args.seed))
    best_parse = best_check = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        machine = parse(text)
        best_parse = min(best_parse, time.perf_counter() - start)
        check_time, ok = timed(machine)
        best_check = min(best_check, check_time)
    print(
        f"generated machine ({len(machine.states)} states, {args.propositions} propositions, "
        f"{len(machine.transitions)} transitions, {len(text):,} characters), best of 3: "
        f"parse {best_parse:.3f} s + check {best_check:.3f} s = "
        f"{best_parse + best_check:.3f} s, well-formed={ok}"
    )
    for nested in ("a & (" * 100_000, "!" * 100_000 + "a"):
        start = time.perf_counter()
        try:
            parse_formula(nested)
        except DSLError as error:
            message = str(error)
        print(f"{nested[:6]!r}... refused in {time.perf_counter() - start:.4f} s: {message}")


if __name__ == "__main__":
    main()
