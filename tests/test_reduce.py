"""Smaller parity automata (automata.reduce) and the breakpoint construction
(automata.determinise.weak_table) keep the language."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from automata import (
    Buchi,
    ConversionError,
    DeterministicOmegaAutomaton,
    NondeterministicOmegaAutomaton,
    Parity,
)
from automata.determinise import determinise, weak_table
from automata.reduce import reduce_parity
from tests.examples import examples
from tests.strategies import ALPHABET, all_lassos, deterministic_automata, nondeterministic_buchi

LASSOS = all_lassos(2, 4)


@st.composite
def min_even_parity(draw: st.DrawFn) -> DeterministicOmegaAutomaton:
    """A deterministic automaton, partial or not, with min-even priorities."""
    shape = draw(deterministic_automata(kind="buchi", max_states=8))
    priorities = {q: draw(st.integers(0, 9)) for q in sorted(shape.states)}
    return DeterministicOmegaAutomaton(
        states=shape.states,
        alphabet=shape.alphabet,
        transitions=shape.transitions,
        initial=shape.initial,
        condition=Parity(priorities, order="min", kind="even"),
    )


@settings(max_examples=examples(200), deadline=None)
@given(min_even_parity())
def test_reduced_automaton_accepts_the_same_lassos(automaton: DeterministicOmegaAutomaton) -> None:
    reduced = reduce_parity(automaton)
    assert reduced.is_complete()
    assert reduced.initial == 0 and reduced.states == frozenset(range(len(reduced.states)))
    # never more than the reachable states and the two sinks
    assert len(reduced.states) <= len(automaton.reachable_states()) + 2
    for word in LASSOS:
        assert reduced.accepts(word) == automaton.accepts(word), word
    # reducing again finds nothing more to merge
    assert len(reduce_parity(reduced).states) == len(reduced.states)


@pytest.mark.slow
@settings(max_examples=examples(150), deadline=None)
@given(nondeterministic_buchi(max_states=4))
def test_reduced_determinisation_accepts_the_same_lassos(
    automaton: NondeterministicOmegaAutomaton,
) -> None:
    reduced = reduce_parity(determinise(automaton))
    for word in LASSOS:
        assert reduced.accepts(word) == automaton.accepts(word), word


def _from_table(automaton: NondeterministicOmegaAutomaton) -> DeterministicOmegaAutomaton | None:
    table = weak_table(automaton)
    return None if table is None else DeterministicOmegaAutomaton.from_table(table)


@pytest.mark.slow
@settings(max_examples=examples(300), deadline=None)
@given(nondeterministic_buchi(max_states=4))
def test_breakpoint_construction_of_a_weak_automaton_keeps_the_language(
    automaton: NondeterministicOmegaAutomaton,
) -> None:
    deterministic = _from_table(automaton)
    if deterministic is None:  # not weak: Safra's construction is for it
        return
    for word in LASSOS:
        assert deterministic.accepts(word) == automaton.accepts(word), word


def test_weak_and_not_weak() -> None:
    a, b = ALPHABET
    # "eventually always a" is weak: a waiting part (no cycle accepts), an accepting one
    fg = NondeterministicOmegaAutomaton(
        states=["wait", "stay"],
        alphabet=ALPHABET,
        transitions={"wait": {a: {"wait", "stay"}, b: {"wait"}}, "stay": {a: {"stay"}}},
        initial=["wait"],
        condition=Buchi(["stay"]),
    )
    deterministic = _from_table(fg)
    assert deterministic is not None
    # two states: the last letter was b (a breakpoint), or a run has stayed on a since
    assert len(reduce_parity(deterministic).states) == 2
    # "infinitely often a": one part with an accepting and a rejecting cycle
    gf = NondeterministicOmegaAutomaton(
        states=["seen", "not"],
        alphabet=ALPHABET,
        transitions={q: {a: {"seen"}, b: {"not"}} for q in ("seen", "not")},
        initial=["not"],
        condition=Buchi(["seen"]),
    )
    assert weak_table(gf) is None


def test_only_min_even_parity_is_reduced() -> None:
    automaton = DeterministicOmegaAutomaton(
        states=["q"],
        alphabet=ALPHABET,
        transitions={"q": {a: "q" for a in ALPHABET}},
        initial="q",
        condition=Parity({"q": 1}, order="max", kind="odd"),
    )
    with pytest.raises(ConversionError, match="min-even"):
        reduce_parity(automaton)


def test_a_determinised_patrol_keeps_its_verdicts() -> None:
    """A case where Moore's blocks by the priorities as given beat those by the
    normalised ones: the blocks must then keep the given priorities."""
    from automata import Lasso
    from automata.ltl import to_buchi

    buchi = to_buchi("G F (a & F (b & F (c & F d))) & G !n")
    reduced = reduce_parity(determinise(buchi))
    a, b, c, d, n = (frozenset({x}) for x in "abcdn")
    for word in (
        Lasso([], [a, b, c, d]),
        Lasso([], [a, b, c]),
        Lasso([n], [a, b, c, d]),
        Lasso([a, b], [d, c, b, a]),
        Lasso([], [a, frozenset(), b, c, d, d]),
    ):
        assert reduced.accepts(word) == buchi.accepts(word), word
