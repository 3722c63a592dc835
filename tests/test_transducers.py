import pytest
from hypothesis import given
from hypothesis import strategies as st

from automata import IncompleteError, InvalidSymbolError, Mealy, Moore, NondeterminismError


def parity_moore() -> Moore:
    return Moore(
        states={"even", "odd"},
        input_alphabet={0, 1},
        output_alphabet={"E", "O"},
        transitions={"even": {0: "even", 1: "odd"}, "odd": {0: "odd", 1: "even"}},
        outputs={"even": "E", "odd": "O"},
        initial="even",
    )


def test_moore_transduce() -> None:
    assert parity_moore().transduce([1, 1, 0, 1]) == ("E", "O", "E", "E", "O")


@given(st.lists(st.sampled_from([0, 1]), max_size=12))
def test_moore_to_mealy(word: list[int]) -> None:
    moore = parity_moore()
    assert moore.to_mealy().transduce(word) == moore.transduce(word)[1:]


def test_mealy_from_transitions_rejects_nondeterminism() -> None:
    with pytest.raises(NondeterminismError, match="state 's' has two transitions on 'a'"):
        Mealy.from_transitions(
            transitions=[("s", "a", "s", 0), ("s", "a", "t", 1)],
            initial="s",
        )


def test_mealy_completeness() -> None:
    mealy = Mealy.from_transitions(
        transitions=[("s", "a", "t", 1), ("t", "a", "s", 0), ("t", "b", "t", 0)], initial="s"
    )
    assert not mealy.is_complete()
    assert mealy.missing_transitions() == [("s", "b")]
    with pytest.raises(IncompleteError, match="state 's' has no transition on 'b'"):
        mealy.require_complete()
    assert mealy.transduce("aba") == (1, 0, 0)
    with pytest.raises(IncompleteError, match="'s'"):
        mealy.transduce("b")


def test_moore_needs_every_output() -> None:
    with pytest.raises(IncompleteError, match="'odd' has no output"):
        Moore(
            states={"even", "odd"},
            input_alphabet={0},
            output_alphabet={"E"},
            transitions={},
            outputs={"even": "E"},
            initial="even",
        )


def test_output_outside_output_alphabet() -> None:
    with pytest.raises(InvalidSymbolError, match="output 2"):
        Mealy(
            states={"s"},
            input_alphabet={"a"},
            output_alphabet={0, 1},
            transitions={"s": {"a": ("s", 2)}},
            initial="s",
        )
