import re
from pathlib import Path

import pytest
import sympy
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from automata import Lasso, NondeterminismError, read_hoa
from rewardmachines import (
    AssumeViolation,
    RewardMachine,
    RewardMachineError,
    Transition,
    builtin,
    parse,
)
from rewardmachines.dsl import load, to_dsl
from rewardmachines.formulas import valuations as all_valuations
from tests.examples import examples
from tests.rm_strategies import machines, valuations

LE, LFU, LFP = "Loader empty", "Loader filled (unprocessed)", "Loader filled (processed)"


@pytest.fixture
def running() -> RewardMachine:
    return builtin("running-example")


def test_step_follows_algorithm_4(running: RewardMachine) -> None:
    # Lines 11-12: δ_u and δ_r.
    step = running.step(LE, {"filled_unprocessed"})
    assert (step.target, step.reward, step.terminal, step.passed) == (LFU, 1.0, False, None)
    # Entering F is terminal; lines 34-37: δ_f forwards on σ⁺, the forwarding pays 0.
    step = running.step(
        LFU, {"filled_unprocessed", "error"}, forward_valuation={"filled_unprocessed"}
    )
    assert step.terminal and step.passed == "Error" and step.reached == "Error"
    assert step.target == LFU and step.forwarded
    assert step.reward == 0.0
    # σ⁺ decides where δ_f forwards, not σ.
    assert running.step(LFU, {"filled_unprocessed", "error"}, {"empty"}).target == LE


def test_episodic_machine_stays_in_F() -> None:
    episodic = builtin("running-example-episodic")
    step = episodic.step(LFP, {"empty", "finished"})
    assert (step.target, step.reward, step.terminal, step.forwarded) == (
        "Finished",
        5.0,
        True,
        False,
    )


def test_delta_and_forward_are_separate(running: RewardMachine) -> None:
    assert running.delta(LFP, {"empty", "finished"}) == (LE, 5.0)
    assert running.forward("Error", {"filled_processed"}) == LFP
    with pytest.raises(RewardMachineError, match="terminal state 'Error'"):
        running.delta("Error", {"empty"})
    with pytest.raises(RewardMachineError, match="only defined on terminal states"):
        running.forward(LE, {"empty"})


def test_falling_off_is_not_terminal() -> None:
    machine = parse("initial s\nterminal F\ns -> F : a\ns -> s : b & !a\n")
    assert machine.delta("s", set()) is None
    with pytest.raises(RewardMachineError, match=r"no transition for \{\}"):
        machine.step("s", set())
    assert not machine.accepts([set()])


def test_nondeterminism_is_reported() -> None:
    machine = parse("initial s\ns -> s : a / 1\ns -> t : a | b / 2\n")
    with pytest.raises(NondeterminismError, match=r"both hold for \{a\}"):
        machine.delta("s", {"a"})


def test_finite_and_infinite_acceptance(running: RewardMachine) -> None:
    # 8.2: a finite word is accepted iff its run ends in F ...
    assert running.accepts([{"empty"}, {"empty", "error"}])
    assert not running.accepts([{"filled_unprocessed"}])
    # ... an infinite one iff its inf-set is in 𝓕.
    cycle = [
        frozenset({"filled_unprocessed"}),
        frozenset({"empty"}),
        frozenset({"filled_processed"}),
        frozenset({"empty", "finished"}),
    ]
    assert running.accepts(Lasso([], cycle))
    assert running.inf_set(Lasso([], cycle)) == {LE, LFU, LFP}
    # Only LE and LFP recur: not in 𝓕 (the thesis's example in 8.2).
    assert not running.accepts(Lasso([], cycle[2:]))
    # Errors forever: Error recurs, which no 𝓕 set holds.
    assert not running.accepts(Lasso([], [frozenset({"empty", "error"})]))


def test_run_records_passed_terminal_states(running: RewardMachine) -> None:
    run = running.run(
        [{"filled_unprocessed"}, {"error", "filled_unprocessed"}, {"filled_unprocessed"}]
    )
    assert run is not None
    # Error is passed on the second step (δ_f forwards on the same letter), never stayed in.
    assert run.states == (LE, LFU, LFU, LFU)
    assert run.passed == ("Error",) and run.passed_at == (2,)
    assert run.rewards == (1.0, 0.0, 0.0)
    assert not run.ends_in_terminal


ISSUE_MACHINE = """
propositions p, q, e
states A, B, E
initial A
terminal E
accept {A, B}
A -> B : p & !e / 1
A -> A : !p & !e / 0
B -> A : q & !e / 2
B -> B : !q & !e / 0
A -> E : e / 0
B -> E : e / -1
E ~> A : !p
E ~> B : p
"""


def test_one_run_semantics_for_step_run_accepts_and_words() -> None:
    machine = parse(ISSUE_MACHINE)
    word = [{"p"}, {"e"}, {"p"}, {"q"}]
    run = machine.run(word)
    assert run is not None
    assert run.states == ("A", "B", "A", "B", "A") and sum(run.rewards) == 3
    assert run.passed == ("E",) and run.passed_at == (2,)
    u, total = "A", 0.0
    for letter in word:
        step = machine.step(u, letter)
        u, total = step.target, total + step.reward
    assert (u, total) == ("A", 3.0)
    # A lasso that passes E infinitely often: E is never in the inf-set.
    lasso = Lasso([frozenset({"p"})], [frozenset({"e", "q"}), frozenset({"p"}), frozenset({"q"})])
    assert machine.inf_set(lasso) == {"A", "B"} and machine.accepts(lasso)
    # A finite word is accepted iff its last step enters F.
    assert machine.accepts([{"p"}, {"e"}]) and not machine.accepts([{"p"}, {"e"}, {"p"}])
    assert machine.to_dfa().accepts([frozenset({"p"}), frozenset({"e"})])
    assert not machine.to_dfa().accepts([frozenset({"p"}), frozenset({"e"}), frozenset({"p"})])


@pytest.mark.slow
@settings(max_examples=examples(200), deadline=None)
@given(machines(), st.data())
def test_run_and_accepts_equal_repeated_steps(machine: RewardMachine, data: st.DataObject) -> None:
    props = list(machine.propositions)
    word = data.draw(st.lists(valuations(props), max_size=6))
    try:
        machine.to_muller_automaton(alphabet=all_valuations(props))
        dfa = machine.to_dfa()
    except (NondeterminismError, RewardMachineError):
        assume(False)  # overlapping guards (outside assume, too): no single run
        return
    run = machine.run(word)
    u, states, rewards, passed = machine.initial, [machine.initial], [], []
    for letter in word:
        if u in machine.terminal:
            target = machine.forward(u, letter)
            if target is None:
                assert run is None
                return
            u = target
            rewards.append(0.0)
        else:
            if machine.delta(u, letter) is None:
                assert run is None
                return
            step = machine.step(u, letter)
            u = step.target
            rewards.append(step.reward)
            if step.terminal:
                passed.append(step.reached)
        states.append(u)
    assert run is not None
    assert (run.states, run.rewards, run.passed) == (tuple(states), tuple(rewards), tuple(passed))
    assert machine.accepts(word) == (bool(word) and run.passed_at[-1:] == (len(word),))
    if all(frozenset(v) in dfa.alphabet for v in word):  # the DFA's alphabet is assume's
        assert dfa.accepts([frozenset(v) for v in word]) == machine.accepts(word)


@pytest.mark.slow
@settings(max_examples=examples(150), deadline=None)
@given(machines(), st.data())
def test_accepts_agrees_with_the_muller_automaton(
    machine: RewardMachine, data: st.DataObject
) -> None:
    props = list(machine.propositions)
    word = Lasso(
        data.draw(st.lists(valuations(props), max_size=3)),
        data.draw(st.lists(valuations(props), min_size=1, max_size=3)),
    )
    try:
        automaton = machine.to_muller_automaton(alphabet=all_valuations(props))
    except (NondeterminismError, RewardMachineError):
        assume(False)  # overlapping guards (outside assume, too): no deterministic automaton
        return
    assert machine.accepts(word) == automaton.accepts(word)


def test_conversions(running: RewardMachine) -> None:
    mealy = running.to_mealy()
    word = [frozenset({"filled_unprocessed"}), frozenset({"empty"})]
    assert mealy.transduce(word) == (1.0, 2.0)
    dfa = running.to_dfa()
    assert dfa.accepts([frozenset({"empty", "error"})])
    hoa = running.to_hoa()
    automaton = read_hoa(hoa)
    lasso = Lasso([], [*word, frozenset({"filled_processed"}), frozenset({"empty", "finished"})])
    assert automaton.accepts(lasso) == running.accepts(lasso) is True


def test_cross_product_and_product_step(running: RewardMachine) -> None:
    assert running.cross_product(["IN", "OUT"]) == [
        (s, u) for s in ["IN", "OUT"] for u in (LE, LFU, LFP)
    ]

    def labelling(u: str, s: object, a: object, s2: object) -> set[str]:
        if a == "bad":
            return {"error", "empty"}
        return {"filled_unprocessed"} if u == LE else {"empty"}

    assert running.product_step(labelling, ("IN", LE), "load", "IN") == (("IN", LFU), 1.0, False)
    assert running.product_step(labelling, ("IN", LE), "bad", "IN") == (("IN", LE), 0.0, True)


T = Transition
ELSE = {"otherwise": True}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"initial": "nowhere"}, "initial state: unknown state 'nowhere'"),
        ({"states": ["s", "s"]}, "state 's' is declared twice"),
        ({"states": ["s", ""]}, "a state name must be a non-empty string, not ''"),
        ({"propositions": ["a", "a"]}, "proposition 'a' is declared twice"),
        ({"propositions": [3]}, "a proposition name must be a non-empty string, not 3"),
        ({"terminal": ["x"]}, "terminal state: unknown state 'x'"),
        ({"accepting": [["x"]]}, "accepting set 1: unknown state 'x'"),
        ({"accepting": [["s"], []]}, "accepting set 2 is empty"),
        (
            {"transitions": [T("s", "s", sympy.Symbol("zz"))]},
            "transition 's' -> 's': unknown proposition 'zz'",
        ),
        (
            {"transitions": [T("s", "s", "a")]},
            "transition 's' -> 's': a guard must be a sympy Boolean formula, not 'a'",
        ),
        (
            {"transitions": [T("q", "s", sympy.true)]},
            "transition 'q' -> 's': source: unknown state 'q'",
        ),
        (
            {"transitions": [T("s", "q", sympy.true)]},
            "transition 's' -> 'q': target: unknown state 'q'",
        ),
        (
            {"transitions": [T("s", "s", sympy.true, "1")]},  # type: ignore[arg-type]
            "transition 's' -> 's': reward must be a number, not '1'",
        ),
        (
            {"transitions": [T("s", "s", sympy.true, True)]},
            "transition 's' -> 's': reward must be a number, not True",
        ),
        (
            {"transitions": [T("s", "s", sympy.true, float("nan"))]},
            "transition 's' -> 's': reward must be finite, not nan",
        ),
        (
            {"transitions": [T("s", "s", forwarding=True)]},
            "transition 's' -> 's': a forwarding (δ_f) transition must leave a terminal state",
        ),
        (
            {"states": ["s", "t"], "terminal": ["t"], "transitions": [T("t", "s", sympy.true)]},
            "transition 't' -> 's': terminal state 't' has no δ_u transitions "
            "(write a forwarding transition '~>' for δ_f)",
        ),
        (
            {"states": ["s", "t"], "transitions": [T("s", "s", **ELSE), T("s", "t", **ELSE)]},
            "state 's' has two 'else' transitions",
        ),
        ({"assume": 3}, "assume: a guard must be a sympy Boolean formula, not 3"),
        ({"assume": sympy.Symbol("z")}, "assume: unknown proposition 'z'"),
    ],
)
def test_constructor_validation(kwargs: dict[str, object], message: str) -> None:
    arguments: dict[str, object] = {
        "states": ["s"],
        "propositions": ["a"],
        "initial": "s",
        "transitions": [],
    }
    arguments.update(kwargs)
    with pytest.raises(RewardMachineError) as raised:
        RewardMachine(**arguments)  # type: ignore[arg-type]
    assert str(raised.value) == message


def test_valuation_and_product_errors_name_the_proposition_and_state() -> None:
    machine = RewardMachine(
        states=["s", "t"], propositions=["a"], initial="s", transitions=[T("s", "s", sympy.true)]
    )
    with pytest.raises(RewardMachineError) as raised:
        machine.valuation({"a", "q"})
    assert str(raised.value) == "unknown proposition 'q' in a valuation"
    with pytest.raises(RewardMachineError) as raised:
        machine.product_step(lambda u, s, a, s2: {"a"}, (0, "t"), 0, 1)
    assert str(raised.value) == "state 't' has no transition for {a}"
    assert repr(machine) == "RewardMachine(2 states, 1 propositions, 1 transitions, episodic)"
    assert machine != 3 and machine.__eq__(3) is NotImplemented
    again = RewardMachine(
        states=["s", "t"], propositions=["a"], initial="s", transitions=[T("s", "s", sympy.true)]
    )
    assert machine == again and hash(machine) == hash(again)


def test_immutable(running: RewardMachine) -> None:
    with pytest.raises(AttributeError):
        running.initial = "Error"  # type: ignore[misc]


def test_guards_are_normalised() -> None:
    a, b = sympy.symbols("a b")
    machine = RewardMachine(
        states=["s"],
        propositions=["a", "b"],
        initial="s",
        transitions=[Transition("s", "s", sympy.Xor(a, b))],
    )
    assert machine.transitions[0].guard == sympy.Not(sympy.Equivalent(a, b))
    assert parse(to_dsl(machine)) == machine


def test_a_valuation_that_breaks_assume_is_named_as_such() -> None:
    machine = parse(
        "propositions a, b\nstates s\ninitial s\nassume !(a & b)\n"
        "s -> s : a / 1\ns -> s : b / 2\ns -> s : !a & !b / 0\n"
    )
    assert machine.delta("s", {"a"}) == ("s", 1.0)
    with pytest.raises(AssumeViolation, match=r"\{a,b\} breaks the machine's assume"):
        machine.delta("s", {"a", "b"})


def test_product_step_reads_the_forwarding_valuation_at_the_terminal_state() -> None:
    """σ⁺ = L(u_F, s, a, s'): the labelling is asked again, at the terminal state."""
    machine = parse(
        "propositions a, b\ninitial s\nterminal E\naccept {s, t}\n"
        "s -> E : a / 2\ns -> s : !a\nt -> t : true\nE ~> t : b\nE ~> s : !b\n"
    )
    asked: list[tuple[object, ...]] = []

    def labelling(u: object, s: object, a: object, s2: object) -> set[str]:
        asked.append((u, s, a, s2))
        return {"a"} if u == "s" else {"b"}

    assert machine.product_step(labelling, ("x", "s"), "go", "y") == (("y", "t"), 2.0, True)
    assert asked == [("s", "x", "go", "y"), ("E", "x", "go", "y")]
    asked.clear()
    assert machine.product_step(lambda u, s, a, s2: set(), ("x", "s"), "go", "y") == (
        ("y", "s"),
        0.0,
        False,
    )


def test_outgoing_pictures_and_exports_of_a_named_machine() -> None:
    machine = parse(
        "propositions a, b\ninitial s\nstates s, t\ns -> t : (a & b) | (a & !b) / 1\n"
        "s -> s : !a\nt -> t : true\n"
    )
    named = RewardMachine(
        states=machine.states, propositions=machine.propositions, initial="s",
        transitions=machine.transitions, name="two",
    )  # fmt: skip
    with pytest.raises(RewardMachineError) as raised:
        machine.outgoing("q")
    assert str(raised.value) == "outgoing: unknown state 'q'"
    assert named.to_hoa().startswith('HOA: v1\nname: "two"\n')
    assert repr(named).startswith("RewardMachine 'two'(")
    assert machine.to_mealy().states == frozenset({"s", "t"})
    assert machine.to_graphviz().source == machine.to_graphviz(full_labels=False).source
    assert machine.to_graphviz().source != machine.to_graphviz(full_labels=True).source


def test_a_transition_labels_itself_with_its_guard_or_else() -> None:
    machine = parse(
        "propositions a, b\ninitial s\ns -> t : a & !b / 1\ns -> s : else\nt -> s : true\n"
    )
    labels = {(t.source, t.target): t.label() for t in machine.transitions}
    assert labels == {("s", "t"): "a & !b", ("s", "s"): "else", ("t", "s"): "true"}


def test_delta_and_forward_refuse_the_wrong_kind_of_state() -> None:
    machine = builtin("running-example")
    terminal = sorted(machine.terminal)[0]
    other = next(u for u in machine.states if u not in machine.terminal)
    with pytest.raises(RewardMachineError) as raised:
        machine.delta(terminal, set())
    assert str(raised.value) == (
        f"δ_u is not defined on terminal state {terminal!r}; use forward()"
    )
    with pytest.raises(RewardMachineError) as raised:
        machine.forward(other, set())
    assert str(raised.value) == f"δ_f is only defined on terminal states, not {other!r}"
    with pytest.raises(RewardMachineError, match=r"^delta: unknown state 'nowhere'$"):
        machine.delta("nowhere", set())


def test_hoa_export_stops_at_the_truth_table_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    import rewardmachines.machine as module

    def machine(n: int) -> RewardMachine:
        return RewardMachine(
            states=["s"],
            propositions=[f"p{i}" for i in range(n)],
            initial="s",
            transitions=[Transition("s", "s", sympy.true)],
        )

    with pytest.raises(RewardMachineError) as raised:
        machine(17).to_hoa()
    assert str(raised.value) == (
        "HOA export enumerates up to 2^17 valuations; at most 16 propositions are supported"
    )
    # At the limit (a small one, so the table stays small) the export goes through.
    monkeypatch.setattr(module, "MAX_TRUTH_TABLE_PROPOSITIONS", 3)
    assert "AP: 3" in machine(3).to_hoa()
    with pytest.raises(RewardMachineError, match=r"2\^4 valuations; at most 3 propositions"):
        machine(4).to_hoa()


def test_mealy_keeps_a_state_without_transitions() -> None:
    machine = parse("propositions a\nstates s, idle\ninitial s\ns -> s : true / 1\n")
    mealy = machine.to_mealy()
    assert set(mealy.states) == {"s", "idle"}


def test_parse_places_its_errors_in_the_path_given() -> None:
    with pytest.raises(RewardMachineError, match=r"^<string>:2:"):
        parse("initial s\ns -> s : a &\n")
    with pytest.raises(RewardMachineError, match=r"^cell\.rm:2:"):
        parse("initial s\ns -> s : a &\n", path="cell.rm")


def test_product_step_asks_the_labelling_again_only_when_it_enters_f() -> None:
    machine = parse(
        "propositions a\ninitial s\nterminal t\naccept {s}\n"
        "s -> s : !a\ns -> t : a / 2\nt ~> s : true\n"
    )
    asked: list[str] = []

    def labelling(u: str, s: object, a: object, s2: object) -> set[str]:
        asked.append(u)
        return {"a"} if s2 == "y" else set()

    assert machine.product_step(labelling, ("x", "s"), "go", "x") == (("x", "s"), 0.0, False)
    assert asked == ["s"]
    assert machine.product_step(labelling, ("x", "s"), "go", "y") == (("y", "s"), 2.0, True)
    assert asked == ["s", "s", "t"]


def test_equal_machines_hash_equally_and_different_ones_spread() -> None:
    texts = [f"propositions a\ninitial s\ns -> s : a / {r}\ns -> s : !a\n" for r in range(8)]
    machines = [parse(t) for t in texts]
    assert hash(parse(texts[0])) == hash(machines[0])
    # all in one bucket would make sets and dicts of machines linear
    assert len({hash(m) for m in machines}) > 1


def test_load_reads_the_language_and_places_errors_in_the_file(tmp_path: Path) -> None:
    good = tmp_path / "good.rm"
    good.write_text("propositions a\ninitial s\ns -> s : a / 1\ns -> s : !a\n", encoding="utf-8")
    assert load(good) == parse(good.read_text(encoding="utf-8"))
    bad = tmp_path / "bad.rm"
    bad.write_text("initial s\ns -> s : a &\n", encoding="utf-8")
    with pytest.raises(RewardMachineError, match=rf"^{re.escape(str(bad))}:2:13: "):
        load(bad)
