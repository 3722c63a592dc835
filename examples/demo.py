"""The main job in small: a tour of the automata core on built-in examples.

Run with ``make demo``.
"""

from __future__ import annotations

from automata import (
    Buchi,
    DeterministicOmegaAutomaton,
    Muller,
    NondeterministicOmegaAutomaton,
    parse_lasso,
    write_hoa,
)


def main() -> None:
    # (a+b)* b^ω — "eventually only b" — as a deterministic Muller automaton ...
    muller = DeterministicOmegaAutomaton(
        states={"last_a", "last_b"},
        alphabet={"a", "b"},
        transitions={
            "last_a": {"a": "last_a", "b": "last_b"},
            "last_b": {"a": "last_a", "b": "last_b"},
        },
        initial="last_a",
        condition=Muller([{"last_b"}]),
    )
    # ... and as a nondeterministic Büchi automaton that guesses when the b's begin.
    nba = NondeterministicOmegaAutomaton(
        states={"wait", "bs"},
        alphabet={"a", "b"},
        transitions={"wait": {"a": {"wait"}, "b": {"wait", "bs"}}, "bs": {"b": {"bs"}}},
        initial={"wait"},
        condition=Buchi({"bs"}),
    )
    print("(a+b)* b^ω as a deterministic Muller and a nondeterministic Büchi automaton")
    for text in ["a b (b)^w", "(a b)^w", "b b (a)^w", "(b)^w"]:
        word = parse_lasso(text)
        print(
            f"  {text:12s} Muller: {muller.accepts(word)!s:5s}  Büchi: {nba.accepts(word)!s:5s}"
            f"  run inf-set: {sorted(muller.inf_set(word) or ())}"
        )

    witness = muller.find_accepted()
    print(f"emptiness check: witness {witness} (accepted: {witness and muller.accepts(witness)})")
    complement = muller.complement()
    print(f"complement accepts (a b)^w: {complement.accepts(parse_lasso('(a b)^w'))}")

    parity = muller.to_parity()
    rabin = muller.to_rabin()
    print(
        f"conversions: parity (LAR) has {len(parity.states)} states, "
        f"Rabin {len(rabin.condition.pairs)} pair(s)"  # type: ignore[attr-defined]
    )
    print("\nHOA (v1) of the Muller automaton:\n")
    print(write_hoa(muller, name="eventually always b"))


if __name__ == "__main__":
    main()
