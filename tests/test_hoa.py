import pytest
from hypothesis import given, settings

from automata import (
    Buchi,
    DeterministicOmegaAutomaton,
    EmersonLei,
    HOAError,
    NondeterministicOmegaAutomaton,
    Parity,
    Rabin,
    parse_lasso,
    read_hoa,
    write_hoa,
)
from tests.strategies import deterministic_automata, nondeterministic_buchi


@settings(max_examples=150)
@given(deterministic_automata())
def test_round_trip_deterministic(automaton: DeterministicOmegaAutomaton) -> None:
    assert read_hoa(write_hoa(automaton)) == automaton


@settings(max_examples=80)
@given(nondeterministic_buchi())
def test_round_trip_nondeterministic(automaton: NondeterministicOmegaAutomaton) -> None:
    assert read_hoa(write_hoa(automaton)) == automaton


def test_powerset_alphabet_uses_propositions() -> None:
    v = [frozenset(), frozenset({"p"}), frozenset({"q"}), frozenset({"p", "q"})]
    automaton = DeterministicOmegaAutomaton(
        states={"s", "t"},
        alphabet=v,
        transitions={"s": {x: ("t" if "p" in x else "s") for x in v}, "t": {x: "s" for x in v}},
        initial="s",
        condition=Parity({"s": 1, "t": 2}, order="max", kind="even"),
    )
    text = write_hoa(automaton)
    assert 'AP: 2 "p" "q"' in text
    assert "acc-name: parity max even 3" in text
    assert read_hoa(text) == automaton


SPOT_STYLE = """HOA: v1
name: "GFa"
States: 2
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc complete deterministic
--BODY--
State: 0
[!0] 0
[0] 1
State: 1 {0}
[!0] 0
[0] 1
--END--
"""


def test_reads_a_spot_style_file() -> None:
    automaton = read_hoa(SPOT_STYLE)
    assert isinstance(automaton, DeterministicOmegaAutomaton)
    assert automaton.condition == Buchi({1})
    a, none = frozenset({"a"}), frozenset()
    assert automaton.accepts(parse_lasso("x (y)^w").map(lambda s: a if s == "y" else none))
    assert not automaton.accepts(parse_lasso("(x)^w").map(lambda s: none))


def test_generic_acceptance_becomes_emerson_lei() -> None:
    text = SPOT_STYLE.replace("acc-name: Buchi\n", "").replace(
        "Acceptance: 1 Inf(0)", "Acceptance: 2 Inf(0) & Fin(1)"
    )
    automaton = read_hoa(text)
    assert isinstance(automaton.condition, EmersonLei)


def test_rabin_header() -> None:
    automaton = read_hoa(
        SPOT_STYLE.replace("acc-name: Buchi", "acc-name: Rabin 1")
        .replace("Acceptance: 1 Inf(0)", "Acceptance: 2 (Fin(0) & Inf(1))")
        .replace("State: 1 {0}", "State: 1 {1}")
    )
    assert automaton.condition == Rabin([(frozenset(), {1})])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty input"),
        ("HOA: v2\n--BODY--\n--END--", "HOA: v1"),
        (SPOT_STYLE.replace("--END--", ""), "missing --END--"),
        (SPOT_STYLE.replace("[0] 1\nState: 1", "[0] 7\nState: 1"), "out of range"),
        (SPOT_STYLE.replace("[!0] 0\n[0] 1\nState: 1", "[!0 0\nState: 1"), "line"),
        (SPOT_STYLE.replace("[0] 1\nState: 1", "[3] 1\nState: 1"), "proposition 3"),
        (SPOT_STYLE.replace("[!0] 0\n[0] 1\nState: 1", "0\nState: 1"), "implicit labels"),
        (SPOT_STYLE.replace("Acceptance: 1 Inf(0)", "Acceptance: 1 Inf(4)"), "set 4"),
    ],
)
def test_bad_hoa(text: str, message: str) -> None:
    with pytest.raises(HOAError, match=message):
        read_hoa(text)


@pytest.mark.parametrize("order", ["min", "max"])
@pytest.mark.parametrize("kind", ["even", "odd"])
@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_the_written_parity_formula_is_the_parity_condition(order: str, kind: str, n: int) -> None:
    """Writer and reader share the canonical formula, so a round trip cannot check it:
    here it is checked against the definition, for every set of marks seen infinitely
    often (never empty: an automaton gives every state a priority)."""
    import itertools

    from automata.hoa import _parity_formula, _shape, _tokenize

    formula = _shape(_tokenize(_parity_formula(order, kind, n)), n)
    good = 0 if kind == "even" else 1
    for size in range(1, n + 1):
        for inf in itertools.combinations(range(n), size):
            decisive = (min if order == "min" else max)(inf)
            assert formula.holds(frozenset(inf)) == (decisive % 2 == good), (inf, formula)


def test_written_hoa_text_for_each_condition_kind() -> None:
    """The whole text, as other tools read it: acc-name, Acceptance and the marks."""
    p = frozenset({"p"})
    none: frozenset[str] = frozenset()
    transitions = {"a": {p: "b", none: "a"}, "b": {p: "a", none: "b"}}

    def text(condition: object) -> str:
        automaton = DeterministicOmegaAutomaton(
            states={"a", "b"},
            alphabet={p, none},
            transitions=transitions,
            initial="a",
            condition=condition,  # type: ignore[arg-type]
        )
        return write_hoa(automaton, name="two")

    body = '--BODY--\nState: 0 "a"{}\n[!0] 0\n[0] 1\nState: 1 "b"{}\n[!0] 1\n[0] 0\n--END--\n'
    head = 'HOA: v1\nname: "two"\nStates: 2\nStart: 0\nAP: 1 "p"\n'
    props = "properties: state-acc explicit-labels trans-labels deterministic\n"
    cases = [
        (Buchi({"b"}), "acc-name: Buchi\nAcceptance: 1 Inf(0)\n", ("", " {0}")),
        (Rabin([({"a"}, {"b"})]), "acc-name: Rabin 1\nAcceptance: 2 (Fin(0)&Inf(1))\n",
         (" {0}", " {1}")),
        (
            Parity({"a": 1, "b": 2}, order="max", kind="odd"),
            "acc-name: parity max odd 3\n"
            "Acceptance: 3 Fin(2) & (Inf(1) | (Fin(0)))\n",
            (" {1}", " {2}"),
        ),
    ]  # fmt: skip
    for condition, acceptance, (mark_a, mark_b) in cases:
        assert text(condition) == head + acceptance + props + body.format(mark_a, mark_b)


def test_alphabets_other_than_a_power_set_are_coded_in_binary() -> None:
    x, xy = frozenset({"x"}), frozenset({"x", "y"})
    some_sets = DeterministicOmegaAutomaton(
        states={"q"},
        alphabet={x, xy},
        transitions={"q": {x: "q", xy: "q"}},
        initial="q",
        condition=Buchi({"q"}),
    )
    text = write_hoa(some_sets)
    assert 'AP: 1 "s0"\nomega-rm-alphabet: "{x}" "{x,y}"\n' in text
    assert text.endswith('State: 0 "q" {0}\n[!0] 0\n[0] 0\n--END--\n')
    one_letter = DeterministicOmegaAutomaton(
        states={"q"}, alphabet={"z"}, transitions={"q": {"z": "q"}}, initial="q",
        condition=Buchi({"q"}),
    )  # fmt: skip
    text = write_hoa(one_letter)
    assert 'AP: 0\nomega-rm-alphabet: "z"\n' in text and "[t] 0\n" in text
    assert read_hoa(text) == one_letter
    with pytest.raises(HOAError) as raised:
        write_hoa(some_sets, propositions=["x"])
    assert str(raised.value) == "symbol {x,y} is not a set of the propositions given (x)"


@pytest.mark.parametrize(
    "acceptance",
    [
        "acc-name: parity min even 1\nAcceptance: 1 Fin(0)\n",  # not the name's formula
        "acc-name: parity least even 1\nAcceptance: 1 Inf(0)\n",  # no such order
        "acc-name: parity min even 2\nAcceptance: 1 Inf(0)\n",  # more priorities than sets
        "acc-name: parity min even 1\nAcceptance: 1 Inf(0)\n",  # state 1 has no priority
        "acc-name: Rabin 1\nAcceptance: 2 Inf(1) & Fin(0)\n",  # not the canonical order
        "acc-name: Streett 2\nAcceptance: 2 Fin(0) | Inf(1)\n",  # promises four sets
    ],
)
def test_an_acc_name_its_formula_does_not_match_is_read_by_the_formula(acceptance: str) -> None:
    """The formula decides; the name is only a shortcut when it agrees."""
    text = (
        'HOA: v1\nStates: 2\nStart: 0\nAP: 1 "p"\n' + acceptance
        + "--BODY--\nState: 0 {0}\n[0] 1\n[!0] 0\nState: 1 {1}\n[t] 0\n--END--\n"
    )  # fmt: skip
    if "Acceptance: 1" in acceptance:
        text = text.replace("State: 1 {1}", "State: 1")
    assert isinstance(read_hoa(text).condition, EmersonLei)


def test_hoa_without_an_ap_header_reads_one_letter() -> None:
    automaton = read_hoa(
        "HOA: v1\nStates: 1\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[t] 0\n"
        "--END--\n"
    )
    assert automaton.alphabet == {frozenset()}
    assert automaton.find_accepted() is not None
