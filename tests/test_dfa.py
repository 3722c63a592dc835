import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from automata import DFA, InvalidStateError, InvalidSymbolError
from tests.examples import examples

ALPHABET = ("a", "b")


@st.composite
def dfas(draw: st.DrawFn, max_states: int = 5) -> DFA:
    n = draw(st.integers(1, max_states))
    states = [f"q{i}" for i in range(n)]
    transitions = {
        q: {a: draw(st.sampled_from(states)) for a in ALPHABET if draw(st.integers(0, 5)) > 0}
        for q in states
    }
    return DFA(
        states=states,
        alphabet=ALPHABET,
        transitions=transitions,
        initial="q0",
        final=draw(st.frozensets(st.sampled_from(states))),
    )


def words(max_length: int = 6) -> list[tuple[str, ...]]:
    return [w for n in range(max_length + 1) for w in itertools.product(ALPHABET, repeat=n)]


WORDS = words()


def ends_in_ab() -> DFA:
    return DFA(
        states={"s", "a", "ab"},
        alphabet=ALPHABET,
        transitions={
            "s": {"a": "a", "b": "s"},
            "a": {"a": "a", "b": "ab"},
            "ab": {"a": "a", "b": "s"},
        },
        initial="s",
        final={"ab"},
    )


def test_run_and_accept() -> None:
    dfa = ends_in_ab()
    assert dfa.run("aab") == ["s", "a", "a", "ab"]
    assert dfa.accepts("bab")
    assert not dfa.accepts("ba")
    assert not dfa.accepts("")


def test_unknown_symbol_is_named() -> None:
    with pytest.raises(InvalidSymbolError, match="'c'"):
        ends_in_ab().accepts("ac")


def test_validation() -> None:
    with pytest.raises(InvalidStateError, match="final state"):
        DFA(states={"s"}, alphabet=ALPHABET, transitions={}, initial="s", final={"t"})


def test_minimize_merges_equivalent_states() -> None:
    redundant = DFA(
        states={"s", "x", "y"},
        alphabet=("a",),
        transitions={"s": {"a": "x"}, "x": {"a": "y"}, "y": {"a": "x"}},
        initial="s",
        final={"x", "y"},
    )
    assert len(redundant.minimize().states) == 2


@settings(max_examples=examples(150))
@given(dfas())
def test_minimize_preserves_language(dfa: DFA) -> None:
    minimal = dfa.minimize()
    assert minimal.is_complete()
    for w in WORDS:
        assert minimal.accepts(w) == dfa.accepts(w)
    # Minimal means no two states are equivalent: minimising again changes nothing.
    assert len(minimal.minimize().states) == len(minimal.states)


@settings(max_examples=examples(100))
@given(dfas(), dfas())
def test_products_and_complement(left: DFA, right: DFA) -> None:
    both, either, neither = left & right, left | right, left.complement()
    for w in WORDS:
        assert both.accepts(w) == (left.accepts(w) and right.accepts(w))
        assert either.accepts(w) == (left.accepts(w) or right.accepts(w))
        assert neither.accepts(w) != left.accepts(w)


@settings(max_examples=examples(100))
@given(dfas())
def test_emptiness_witness(dfa: DFA) -> None:
    witness = dfa.find_accepted()
    if witness is None:
        assert not any(dfa.accepts(w) for w in WORDS)
    else:
        assert dfa.accepts(witness)
        assert all(not dfa.accepts(w) for w in WORDS if len(w) < len(witness))


@settings(max_examples=examples(100))
@given(dfas(), dfas())
def test_equivalence_counterexample(left: DFA, right: DFA) -> None:
    counterexample = left.counterexample(right)
    if counterexample is None:
        assert all(left.accepts(w) == right.accepts(w) for w in WORDS)
        assert left.minimize().states.__len__() == right.minimize().states.__len__()
    else:
        assert left.accepts(counterexample) != right.accepts(counterexample)


def test_completion_adds_a_rejecting_sink() -> None:
    partial = DFA(
        states={"s"}, alphabet=ALPHABET, transitions={"s": {"a": "s"}}, initial="s", final={"s"}
    )
    full = partial.complete()
    assert full.is_complete()
    assert len(full.states) == 2
    assert full.accepts("aa") and not full.accepts("ab")


def test_products_need_one_alphabet() -> None:
    other = DFA(states={"s"}, alphabet=("a", "c"), transitions={}, initial="s", final=())
    with pytest.raises(InvalidSymbolError, match="different alphabets"):
        ends_in_ab() & other
