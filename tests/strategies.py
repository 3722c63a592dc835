"""Hypothesis strategies for random automata, conditions and lassos."""

from __future__ import annotations

from hypothesis import strategies as st

from automata import (
    Buchi,
    CoBuchi,
    Condition,
    DeterministicOmegaAutomaton,
    EmersonLei,
    Fin,
    Inf,
    Lasso,
    Muller,
    NondeterministicOmegaAutomaton,
    Parity,
    Rabin,
    Streett,
)

ALPHABET = ("a", "b")


def state_names(n: int) -> list[str]:
    return [f"q{i}" for i in range(n)]


@st.composite
def lassos(draw: st.DrawFn, alphabet: tuple[str, ...] = ALPHABET) -> Lasso:
    symbol = st.sampled_from(alphabet)
    prefix = draw(st.lists(symbol, max_size=4))
    cycle = draw(st.lists(symbol, min_size=1, max_size=4))
    return Lasso(prefix, cycle)


@st.composite
def conditions(draw: st.DrawFn, states: list[str], kind: str | None = None) -> Condition:
    subset = st.frozensets(st.sampled_from(states))
    kind = kind or draw(
        st.sampled_from(["buchi", "cobuchi", "muller", "rabin", "streett", "parity", "el"])
    )
    if kind == "buchi":
        return Buchi(draw(subset))
    if kind == "cobuchi":
        return CoBuchi(draw(subset))
    if kind == "muller":
        return Muller(
            draw(st.lists(st.frozensets(st.sampled_from(states), min_size=1), max_size=4))
        )
    if kind == "rabin":
        return Rabin(draw(st.lists(st.tuples(subset, subset), max_size=3)))
    if kind == "streett":
        return Streett(draw(st.lists(st.tuples(subset, subset), max_size=3)))
    if kind == "parity":
        return Parity(
            {q: draw(st.integers(0, 4)) for q in states},
            order=draw(st.sampled_from(["min", "max"])),
            kind=draw(st.sampled_from(["even", "odd"])),
        )
    formula = Inf(draw(subset)) & Fin(draw(subset)) | Inf(draw(subset))
    return EmersonLei(formula)


@st.composite
def deterministic_automata(
    draw: st.DrawFn, kind: str | None = None, max_states: int = 5, complete: bool = False
) -> DeterministicOmegaAutomaton:
    n = draw(st.integers(1, max_states))
    states = state_names(n)
    transitions: dict[str, dict[str, str]] = {}
    for q in states:
        row = {}
        for a in ALPHABET:
            if complete or draw(st.integers(0, 9)) > 0:
                row[a] = draw(st.sampled_from(states))
        transitions[q] = row
    return DeterministicOmegaAutomaton(
        states=states,
        alphabet=ALPHABET,
        transitions=transitions,
        initial="q0",
        condition=draw(conditions(states, kind)),
    )


@st.composite
def nondeterministic_buchi(draw: st.DrawFn, max_states: int = 4) -> NondeterministicOmegaAutomaton:
    n = draw(st.integers(1, max_states))
    states = state_names(n)
    transitions = {
        q: {a: draw(st.frozensets(st.sampled_from(states), max_size=2)) for a in ALPHABET}
        for q in states
    }
    return NondeterministicOmegaAutomaton(
        states=states,
        alphabet=ALPHABET,
        transitions=transitions,
        initial=draw(st.frozensets(st.sampled_from(states), min_size=1, max_size=2)),
        condition=Buchi(draw(st.frozensets(st.sampled_from(states)))),
    )


def all_lassos(
    max_prefix: int, max_cycle: int, alphabet: tuple[str, ...] = ALPHABET
) -> list[Lasso]:
    import itertools

    found = set()
    for p in range(max_prefix + 1):
        for c in range(1, max_cycle + 1):
            for prefix in itertools.product(alphabet, repeat=p):
                for cycle in itertools.product(alphabet, repeat=c):
                    found.add(Lasso(prefix, cycle))
    return sorted(found, key=repr)


def assert_emptiness_is_right(
    automaton: DeterministicOmegaAutomaton | NondeterministicOmegaAutomaton, lassos: list[Lasso]
) -> None:
    """The witness of ``find_accepted`` is accepted; an empty language accepts none of
    ``lassos``."""
    witness = automaton.find_accepted()
    if witness is None:
        assert not any(automaton.accepts(w) for w in lassos)
    else:
        assert automaton.accepts(witness)
