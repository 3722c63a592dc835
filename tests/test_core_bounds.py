"""Limits and rare paths of the formal core: the largest input still allowed and the
refusal one step past it, the smallest input, input cut off at its last token, a guard
nothing satisfies, an unreachable state in the way. Each test kills a mutant that
survived `make mutation` (docs/testing.md)."""

from __future__ import annotations

import pytest

from automata import (
    Buchi,
    ConversionError,
    DeterministicOmegaAutomaton,
    HOAError,
    Rabin,
    read_hoa,
)
from automata.convert import to_parity
from automata.omega import MAX_ENUMERATED_SCC
from rewardmachines import DSLError, parse, parse_formula
from rewardmachines.checks import accepted_lasso, accepted_word, check
from tests.test_core_edges import STAYS_IN_F


def ring(size: int) -> DeterministicOmegaAutomaton:
    return DeterministicOmegaAutomaton(
        states=set(range(size)),
        alphabet={"a"},
        transitions={i: {"a": (i + 1) % size} for i in range(size)},
        initial=0,
        condition=Buchi({0}),
    )


def test_an_scc_of_the_limit_size_is_still_enumerated() -> None:
    # A ring's only cycle is the whole ring: every proper subset is cut somewhere.
    assert MAX_ENUMERATED_SCC == 14
    assert ring(MAX_ENUMERATED_SCC).realizable_inf_sets() == {frozenset(range(14))}


def test_an_scc_past_the_enumeration_limit_is_refused_with_its_size() -> None:
    with pytest.raises(ConversionError) as caught:
        ring(MAX_ENUMERATED_SCC + 1).realizable_inf_sets()
    assert str(caught.value) == (
        "an SCC of 15 states is too large to enumerate its sub-cycles (limit 14); "
        "convert to parity instead"
    )


def test_a_hoa_file_without_states_reads_as_an_automaton_without_states() -> None:
    automaton = read_hoa("HOA: v1\nAcceptance: 0 t\n--BODY--\n--END--\n")
    assert automaton.states == frozenset() and automaton.initial_states() == frozenset()
    assert automaton.is_empty()


def test_a_hoa_file_that_stops_after_a_state_number_misses_its_end() -> None:
    with pytest.raises(HOAError) as caught:
        read_hoa("HOA: v1\nStart: 0\nAcceptance: 0 t\n--BODY--\nState: 0")
    assert str(caught.value) == "line 5: missing --END--"


def test_an_empty_formula_ends_too_early_at_its_first_column() -> None:
    with pytest.raises(DSLError) as caught:
        parse_formula("")
    assert str(caught.value) == (
        "<string>:1:1: the text ends too early; expected '!' or '(' or 'false' or 'true' or a name"
    )


def test_a_bad_first_character_is_named() -> None:
    with pytest.raises(DSLError) as caught:
        parse("@")
    assert str(caught.value) == "<string>:1:1: unexpected character '@'"


def test_the_witness_functions_build_their_own_analysis_when_given_none() -> None:
    machine = parse(STAYS_IN_F)
    lasso = accepted_lasso(machine)
    assert lasso is not None and machine.accepts(lasso)
    word = accepted_word(machine)
    assert word == (frozenset({"a"}),) and machine.accepts(word)


def test_a_forwarding_guard_nothing_satisfies_is_no_step_of_a_run() -> None:
    # The run starts in F and stays there: F ~> t is never taken, so t is never reached.
    machine = parse(
        "propositions a\ninitial F\nterminal F\naccept {t}\nstates F, t\n"
        "F ~> t : a & !a\nt -> t : true\n"
    )
    report = check(machine)
    assert report.result("language non-empty").status == "fail"
    assert report.result("reachability").detail == "not reachable from 'F': 't'"


def test_an_unreachable_state_does_not_end_the_search_for_a_dead_end() -> None:
    # x is unreachable and comes before y, which can never get back to the accepting {s}.
    machine = parse(
        "propositions a\ninitial s\naccept {s}\nstates s, x, y\n"
        "s -> s : !a\ns -> y : a\ny -> y : true\nx -> x : true\n"
    )
    result = check(machine).result("continuing: an 𝓕 set stays reachable")
    assert result.status == "fail" and result.detail.startswith("from 'y' no accepting")


def test_the_finite_witness_is_a_shortest_word_into_f() -> None:
    # s -> m -> F is the first path by name, s -> t the shorter one.
    machine = parse(
        "propositions a\ninitial s\nterminal F, t\nstates s, m, F, t\n"
        "s -> m : a\ns -> t : !a\nm -> F : true\nF ~> s : true\nt ~> s : true\n"
    )
    assert accepted_word(machine) == (frozenset(),)


def test_to_parity_passes_its_state_limit_to_the_latest_appearance_record() -> None:
    # Two Rabin pairs that form no chain: no direct construction, so the record.
    automaton = DeterministicOmegaAutomaton(
        states={"p", "q"},
        alphabet={"a", "b"},
        transitions={"p": {"a": "q", "b": "p"}, "q": {"a": "p", "b": "q"}},
        initial="p",
        condition=Rabin([({"p"}, {"q"}), ({"q"}, {"p"})]),
    )
    assert len(to_parity(automaton, max_states=4).states) == 4
    with pytest.raises(ConversionError, match="grows past 3 states"):
        to_parity(automaton, max_states=3)


def test_a_sparse_row_in_a_large_alphabet_keeps_its_symbols() -> None:
    # Past 4 * (row length) + 8 letters a row's symbols are sorted from the row itself.
    letters = [f"a{i:02}" for i in range(20)]
    automaton = DeterministicOmegaAutomaton(
        states={"p", "q"},
        alphabet=letters,
        transitions={"p": {"a07": "q", "a03": "q"}, "q": {"a11": "p"}},
        initial="p",
        condition=Buchi({"p"}),
    )
    assert automaton.graph.edges["p", "q"]["symbol"] == "a03"
    witness = automaton.find_accepted()
    assert witness is not None and automaton.accepts(witness)
    assert witness.prefix + witness.cycle == ("a03", "a11")
