"""Edge cases of the formal core (automata and reward machines) that the other test
files leave out: boundaries, messages and rarely taken branches, each found by a
surviving mutant of `make mutation` (docs/testing.md)."""

from __future__ import annotations

import pytest

from automata import Buchi, DeterministicOmegaAutomaton, parse_lasso


def test_a_one_state_automaton_with_a_self_loop_is_complete() -> None:
    automaton = DeterministicOmegaAutomaton(
        states={"p"},
        alphabet={"a"},
        transitions={"p": {"a": "p"}},
        initial="p",
        condition=Buchi({"p"}),
    )
    assert automaton.is_complete()
    assert automaton.realizable_inf_sets() == {frozenset({"p"})}


def test_the_dfa_of_an_incomplete_machine_keeps_every_letter_it_defines() -> None:
    from rewardmachines import parse

    one = parse("propositions a, b, c\ninitial s\ns -> s : a & b & c / 1\n").to_dfa()
    assert list(one.transitions["s"]) == [frozenset({"a", "b", "c"})]
    seven = parse("propositions a, b, c\ninitial s\ns -> s : !(a & b & c)\n").to_dfa()
    assert len(seven.transitions["s"]) == 7


def test_successors_of_mixed_types_and_missing_rows() -> None:
    from automata import NondeterministicOmegaAutomaton

    automaton = NondeterministicOmegaAutomaton(
        states={0, "x"},
        alphabet={"a", "b"},
        transitions={0: {"a": {0, "x"}}},
        initial={0},
        condition=Buchi({0}),
    )
    witness = automaton.find_accepted()
    assert witness is not None and automaton.accepts(witness)
    assert str(witness) == "(a)^w"
    assert automaton.realizable_inf_sets() == {frozenset({0})}
    # "b" has no edge out of 0, and "x" has no row: both runs die
    assert not automaton.accepts(parse_lasso("(a b)^w"))


def test_formulas_print_as_they_read() -> None:
    from automata import And, Fin, Inf, Or

    assert repr(Inf({"b", "a"})) == "Inf({'a', 'b'})"
    assert repr(Fin({2, 1})) == "Fin({1, 2})"
    assert repr(And(())) == "t" and repr(Or(())) == "f"
    nested = Or((And((Fin({"a"}), Inf({"b"}))), Inf({"c"}), And((Inf({"d"}),))))
    assert repr(nested) == "(Fin({'a'}) & Inf({'b'})) | Inf({'c'}) | Inf({'d'})"
    assert repr(And((Or((Inf({"a"}), Fin({"b"}))), Or((Inf({"c"}),))))) == (
        "(Inf({'a'}) | Fin({'b'})) & Inf({'c'})"
    )


def test_a_parity_condition_tells_each_state_its_priority() -> None:
    from automata import Parity

    condition = Parity({"q0": 0, "q1": 3})
    assert [condition.priority(q) for q in ("q0", "q1", "q2")] == [0, 3, None]


# A run that stays in the terminal state F (no δ_f matches "a") goes on out of F with
# δ_f on the next letter: t, the only 𝓕 set, is reached only that way.
STAYS_IN_F = (
    "propositions a\ninitial s\nterminal F\naccept {t}\nstates s, F, t\n"
    "s -> F : a\ns -> s : !a\nF ~> t : !a\nt -> t : true\n"
)
# Entering F on "a" always forwards to s (δ_f covers "a"), so no run stays in F and the
# δ_f to u (on "!a & b") is never taken; δ_f is incomplete only on letters that never
# enter F.
NEVER_STAYS = (
    "propositions a, b\ninitial s\nterminal F\naccept {u}\nstates s, F, u\n"
    "s -> F : a\ns -> s : !a\nF ~> s : a\nF ~> u : !a & b\nu -> u : true\n"
)


@pytest.mark.parametrize("tabulated", [True, False])
def test_runs_go_on_out_of_a_terminal_state_they_stay_in(
    tabulated: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rewardmachines.formulas as formulas
    from automata import Lasso
    from rewardmachines import check, parse

    if not tabulated:
        monkeypatch.setattr(formulas, "MAX_TRUTH_TABLE_PROPOSITIONS", 0)
    machine = parse(STAYS_IN_F)
    report = check(machine)
    assert report.result("continuing: an 𝓕 set stays reachable").status == "pass"
    witness = report.result("language non-empty").witness
    assert isinstance(witness, Lasso) and machine.accepts(witness)
    assert machine.run(witness.prefix + witness.cycle).states[-1] == "t"  # type: ignore[union-attr]

    never = parse(NEVER_STAYS)
    never_report = check(never)
    assert never_report.result("language non-empty").status == "fail"
    assert never_report.result("continuing: an 𝓕 set stays reachable").status == "fail"


def test_conditions_over_states_of_mixed_types_have_one_formula() -> None:
    from automata import Muller

    condition = Muller([{0, "x"}, {"x"}])
    assert repr(condition.formula()) == (
        "(Inf({'x'}) & Fin({0})) | (Inf({'x'}) & Inf({0}) & Fin({}))"
    )


def test_a_muller_formula_lists_its_sets_by_size_then_by_name() -> None:
    from automata import Muller

    names = ["e", "c", "a", "d", "b"]
    formula = Muller([{q} for q in names] + [{"a", "b"}]).formula()
    shown = [repr(part) for part in formula.args]  # type: ignore[attr-defined]
    assert [s.split(")")[0] for s in shown] == [
        "Inf({'a'}",
        "Inf({'b'}",
        "Inf({'c'}",
        "Inf({'d'}",
        "Inf({'e'}",
        "Inf({'a'}",
    ]
    assert shown[-1].startswith("Inf({'a'}) & Inf({'b'}) & Fin(")


def test_printing_lists_accepting_sets_in_the_order_of_their_states() -> None:
    from rewardmachines import parse, to_dsl

    names = ["s0", "s1", "s2", "s3", "s4"]
    text = (
        "states "
        + ", ".join(names)
        + "\ninitial s0\n"
        + "".join(f"accept {{{q}}}\n" for q in reversed(names))
        + "".join(f"{q} -> {q} : true\n" for q in names)
    )
    printed = to_dsl(parse(text))
    assert [line for line in printed.splitlines() if line.startswith("accept")] == [
        f"accept {{{q}}}" for q in names
    ]


def test_a_parser_built_afresh_reads_machines_and_formulas(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import sympy

    import rewardmachines.dsl as dsl

    # the parser is built once per process; here it is built again in the test
    monkeypatch.setattr(dsl, "_PARSER", None)
    machine = dsl.parse("propositions a, b\ninitial s\ns -> t : a & !b / 2\nt -> s : else\n")
    assert machine.delta("s", {"a"}) == ("t", 2.0)
    assert dsl.parse_formula("a -> !(b | a)") == sympy.Implies(
        sympy.Symbol("a"), sympy.Not(sympy.Or(sympy.Symbol("b"), sympy.Symbol("a")))
    )
    assert dsl._PARSER is not None


@pytest.mark.parametrize(
    ("formula", "column"),
    [
        # a formula that starts with its nesting: nothing before it resets the count
        ("!" * 101 + "a", 101),
        ("(" * 101 + "a" + ")" * 101, 101),
        # closed parentheses give back one level each
        ("(" * 50 + "(a) & " + "(" * 51 + "b" + ")" * 51 + ")" * 50, 107),
    ],
)
def test_nesting_is_counted_from_the_first_character(formula: str, column: int) -> None:
    from rewardmachines import DSLError, parse_formula

    with pytest.raises(DSLError) as caught:
        parse_formula(formula)
    assert "nested too deeply" in caught.value.message
    assert (caught.value.line, caught.value.column) == (1, column)


def test_nesting_up_to_the_limit_from_the_first_character_is_read() -> None:
    from rewardmachines import parse_formula

    assert str(parse_formula("(" * 100 + "a" + ")" * 100 + " & !b")) == "a & ~b"


def test_an_error_on_the_first_line_shows_that_line() -> None:
    from rewardmachines import DSLError, parse

    with pytest.raises(DSLError) as caught:
        parse("initial s s\n")
    assert (caught.value.line, caught.value.source_line) == (1, "initial s s")


def test_steps_tell_where_they_came_from_what_they_read_and_what_they_passed() -> None:
    from rewardmachines import RewardMachineError, parse
    from rewardmachines.machine import Step

    machine = parse(STAYS_IN_F)
    a, none = frozenset({"a"}), frozenset()
    assert machine.step("s", none) == Step("s", none, "s", 0.0, terminal=False)
    assert machine.step("s", a) == Step("s", a, "F", 0.0, terminal=True, passed="F")
    assert machine.step("s", a, none) == Step(
        "s", a, "t", 0.0, terminal=True, passed="F", forwarded=True
    )
    # out of a terminal state the run is in, δ_f reads the letter and pays nothing
    assert machine.advance("F", none) == Step("F", none, "t", 0.0, terminal=False)
    assert machine.advance("F", a) is None
    incomplete = parse("propositions a\ninitial s\ns -> s : a\n")
    with pytest.raises(RewardMachineError) as caught:
        incomplete.step("s", none)
    assert str(caught.value) == "state 's' has no transition for {} (the machine is incomplete)"
    with pytest.raises(RewardMachineError, match=r"^forward: unknown state 'G'$"):
        machine.forward("G", none)


def test_overlapping_guards_are_named_in_their_order() -> None:
    from automata import NondeterminismError
    from rewardmachines import AssumeViolation, parse

    machine = parse("propositions a, b\ninitial s\ns -> s : a\ns -> s : b / 1\n")
    with pytest.raises(NondeterminismError) as caught:
        machine.step("s", {"a", "b"})
    assert str(caught.value) == "state 's': guards 'a' and 'b' both hold for {a,b}"
    assumed = parse("propositions a, b\ninitial s\nassume !(a & b)\ns -> s : a\ns -> s : b\n")
    with pytest.raises(AssumeViolation) as violated:
        assumed.step("s", {"a", "b"})
    assert str(violated.value) == (
        "state 's': the valuation {a,b} breaks the machine's assume (!(a & b)), under which "
        "its guards are disjoint; 'a' and 'b' both hold"
    )
