"""Diagrams of the automata core's classes, for notebooks and files."""

from __future__ import annotations

import pytest

from automata import (
    DFA,
    Buchi,
    DeterministicOmegaAutomaton,
    Mealy,
    Moore,
    NondeterministicOmegaAutomaton,
    Parity,
    Rabin,
)
from automata.render import has_dot

AB = {"a", "b"}


def test_dfa_draws_final_states_as_double_circles() -> None:
    dfa = DFA(
        states={"even", "odd"},
        alphabet=AB,
        transitions={"even": {"a": "odd", "b": "even"}, "odd": {"a": "even", "b": "odd"}},
        initial="even",
        final={"odd"},
    )
    source = dfa.to_graphviz().source
    assert "label=odd shape=doublecircle" in source
    assert "label=even shape=doublecircle" not in source
    assert 'label="a"' in source or "label=a" in source


def test_symbols_to_one_target_share_one_edge() -> None:
    automaton = DeterministicOmegaAutomaton(
        states={"q"},
        alphabet=AB,
        transitions={"q": {"a": "q", "b": "q"}},
        initial="q",
        condition=Buchi({"q"}),
    )
    assert automaton.to_graphviz().source.count("q0 -> q0") == 1
    assert 'label="a, b"' in automaton.to_graphviz().source


def test_parity_priorities_and_rabin_pairs_are_drawn() -> None:
    parity = DeterministicOmegaAutomaton(
        states={"s", "t"},
        alphabet={"a"},
        transitions={"s": {"a": "t"}, "t": {"a": "s"}},
        initial="s",
        condition=Parity({"s": 1, "t": 2}, order="max", kind="even"),
    )
    assert 'label="t : 2"' in parity.to_graphviz().source
    assert "parity max even" in parity.to_graphviz().source
    rabin = NondeterministicOmegaAutomaton(
        states={"s", "t"},
        alphabet={"a"},
        transitions={"s": {"a": {"s", "t"}}},
        initial={"s", "t"},
        condition=Rabin([({"s"}, {"t"})]),
    )
    source = rabin.to_graphviz().source
    assert "Rabin pairs" in source and "{s}, {t}" in source
    assert source.count("shape=point") == 2  # two initial states


def test_transducers_show_their_outputs() -> None:
    mealy = Mealy(
        states={"q"},
        input_alphabet={"a"},
        output_alphabet={1},
        transitions={"q": {"a": ("q", 1)}},
        initial="q",
    )
    assert 'label="a / 1"' in mealy.to_graphviz().source
    moore = Moore(
        states={"q"},
        input_alphabet={"a"},
        output_alphabet={"x"},
        transitions={"q": {"a": "q"}},
        outputs={"q": "x"},
        initial="q",
    )
    assert 'label="q / x"' in moore.to_graphviz().source


@pytest.mark.skipif(not has_dot(), reason="Graphviz's dot is not installed")
def test_notebooks_get_svg() -> None:
    dfa = DFA(states={"q"}, alphabet={"a"}, transitions={}, initial="q", final=set())
    svg = dfa._repr_svg_()
    assert svg is not None and svg.lstrip().startswith(("<?xml", "<svg", "<!--"))


def test_states_that_are_sets_draw_as_one_state() -> None:
    # a subset construction's states: a target that is a frozenset is one state
    one, two = frozenset({1}), frozenset({1, 2})
    dfa = DFA(
        states={one, two},
        alphabet={"a"},
        transitions={one: {"a": two}, two: {"a": one}},
        initial=one,
        final={two},
    )
    source = dfa.to_graphviz().source
    assert "q0 -> q1" in source and "q1 -> q0" in source
    assert 'label="{1,2}" shape=doublecircle' in source
