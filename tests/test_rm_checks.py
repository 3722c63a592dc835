import pytest
import sympy

from automata import Lasso
from rewardmachines import RewardMachine, Transition, builtin, check, parse
from rewardmachines.checks import FAIL, PASS, SKIP
from rewardmachines.formulas import holds

HEADER = "propositions a, b\ninitial s\n"
CONTINUING = HEADER + "terminal E\naccept {s, t}\n"


def status(machine: RewardMachine, name: str) -> str:
    return check(machine).result(name).status


def test_shipped_machines_pass_as_what_they_are() -> None:
    assert builtin("running-example").kind == "continuing"
    assert builtin("running-example-continuing").kind == "continuing without δ_f"
    assert builtin("running-example-episodic").kind == "episodic"
    assert builtin("gantry").kind == "continuing"
    for name in (
        "running-example",
        "running-example-continuing",
        "running-example-episodic",
        "gantry",
    ):
        report = check(builtin(name))
        assert report.well_formed, [r.detail for r in report.failures()]


def test_fig_8_1_without_forwarding_is_flagged_not_failed() -> None:
    result = check(builtin("running-example-continuing")).result("forwarding δ_f")
    assert result.status == SKIP
    assert "Algorithm 3" in result.detail


def test_determinism_witness() -> None:
    machine = parse(HEADER + "s -> s : a\ns -> s : a | b\n")
    result = check(machine).result("determinism")
    assert result.status == FAIL
    assert isinstance(result.witness, frozenset)
    assert holds(sympy.Symbol("a"), result.witness)


def test_determinism_respects_assume() -> None:
    overlapping = HEADER + "s -> s : a\ns -> s : b\ns -> s : !a & !b\n"
    assert status(parse(overlapping), "determinism") == FAIL
    assert status(parse(overlapping + "assume !(a & b)\n"), "determinism") == PASS


def test_completeness_witness() -> None:
    result = check(parse(HEADER + "s -> s : a\n")).result("completeness")
    assert result.status == FAIL
    assert result.witness is not None and "a" not in result.witness  # type: ignore[operator]


def test_reachability_witness() -> None:
    result = check(parse(HEADER + "states s, t\ns -> s : true\nt -> s : true\n")).result(
        "reachability"
    )
    assert result.status == FAIL and result.witness == ["t"]


def test_cycle_of_two_states() -> None:
    machine = parse(HEADER + "terminal E\naccept {s}\ns -> s : !a\ns -> E : a\nE ~> s : true\n")
    assert status(machine, "continuing: cycle of two or more states") == FAIL


def test_accepting_set_must_stay_reachable() -> None:
    # Once in t the run never comes back to {s, u}: a suffix that ends the task (8.1).
    machine = parse(
        HEADER + "terminal E\naccept {s, u}\n"
        "s -> u : a\nu -> s : a\ns -> t : !a\nu -> E : !a\nt -> t : true\nE ~> s : true\n"
    )
    result = check(machine).result("continuing: an 𝓕 set stays reachable")
    assert result.status == FAIL and result.witness == "t"


def test_accepting_set_must_be_a_possible_inf_set() -> None:
    # s and t never reach each other without leaving the set through u.
    machine = parse(
        HEADER + "terminal E\naccept {s, t}\n"
        "s -> u : a\nu -> t : a\nt -> s : a\ns -> E : !a\nu -> E : !a\nt -> E : !a\n"
        "E ~> s : true\n"
    )
    result = check(machine).result("acceptance: 𝓕 sets are possible inf-sets")
    assert result.status == FAIL and "cannot be reached" in result.detail


def test_the_first_impossible_accepting_set_in_sort_order_is_named() -> None:
    # Both {s, t} and {s, u} fail; the report must not depend on set iteration order.
    machine = parse(
        HEADER + "terminal E\naccept {s, u}\naccept {s, t}\n"
        "s -> E : true\nt -> E : true\nu -> E : true\nE ~> s : true\n"
    )
    result = check(machine).result("acceptance: 𝓕 sets are possible inf-sets")
    assert result.status == FAIL
    assert result.witness == frozenset({"s", "t"}) and "{s, t}" in result.detail


def test_f_and_accepting_sets_disjoint() -> None:
    machine = RewardMachine(
        states=["s", "E"],
        propositions=["a"],
        initial="s",
        terminal={"E"},
        accepting=[["s", "E"]],
        transitions=[Transition("s", "s", sympy.true), Transition("E", "s", forwarding=True)],
    )
    result = check(machine).result("acceptance: F and 𝓕 disjoint")
    assert result.status == FAIL and result.witness == "E"


def test_forwarding_rules() -> None:
    base = CONTINUING + "s -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\n"
    assert status(parse(base + "E ~> s : true / 0\n"), "forwarding δ_f") == PASS
    pays = check(parse(base + "E ~> s : true / 3\n")).result("forwarding δ_f")
    assert pays.status == FAIL and "pays 3" in pays.detail

    def two_terminal_states(*forwards: Transition) -> RewardMachine:
        a = sympy.Symbol("a")
        return RewardMachine(
            states=["s", "t", "E", "G"],
            propositions=["a"],
            initial="s",
            terminal={"E", "G"},
            accepting=[["s", "t"]],
            transitions=[
                Transition("s", "t", a),
                Transition("t", "s", sympy.true),
                Transition("s", "E", ~a),
                *forwards,
            ],
        )

    into_f = two_terminal_states(
        Transition("E", "G", forwarding=True), Transition("G", "s", forwarding=True)
    )
    assert "leads into F" in check(into_f).result("forwarding δ_f").detail
    partial = two_terminal_states(Transition("E", "s", forwarding=True))
    assert "'G' has no δ_f" in check(partial).result("forwarding δ_f").detail
    # With two paying δ_f the first in transition order is named.
    both_pay = two_terminal_states(
        Transition("G", "s", reward=2, forwarding=True),
        Transition("E", "s", reward=5, forwarding=True),
    )
    assert "'G' ~> 's' pays 2" in check(both_pay).result("forwarding δ_f").detail


def test_the_first_terminal_state_without_forwarding_in_state_order_is_named() -> None:
    a = sympy.Symbol("a")
    machine = RewardMachine(
        states=["s", "H", "G", "E"],
        propositions=["a"],
        initial="s",
        terminal={"E", "G", "H"},
        accepting=[["s"]],
        transitions=[
            Transition("s", "s", a),
            Transition("s", "E", ~a),
            Transition("H", "s", forwarding=True),
        ],
    )
    result = check(machine).result("forwarding δ_f")
    assert result.status == FAIL and result.witness == "G"


def test_episodic_checks() -> None:
    machine = parse(HEADER + "terminal F\ns -> s : !a\ns -> F : a / 1\n")
    report = check(machine)
    assert report.well_formed
    word = report.result("language non-empty").witness
    assert machine.accepts(word)  # type: ignore[arg-type]
    stuck = parse(HEADER + "terminal F\nstates s, t, F\ns -> t : a\ns -> F : !a\nt -> t : true\n")
    assert status(stuck, "episodic: F stays reachable") == FAIL


def test_empty_language_is_reported() -> None:
    machine = parse(CONTINUING + "s -> s : true\nt -> t : true\nE ~> s : true\n")
    assert status(machine, "language non-empty") == FAIL


@pytest.mark.parametrize("name", ["running-example", "gantry"])
def test_nonemptiness_witness_is_accepted(name: str) -> None:
    machine = builtin(name)
    witness = check(machine).result("language non-empty").witness
    assert isinstance(witness, Lasso)
    assert machine.accepts(witness)


def test_report_json() -> None:
    payload = check(builtin("running-example")).to_json()
    assert payload["well_formed"] is True
    assert payload["kind"] == "continuing"
    assert {c["status"] for c in payload["checks"]} <= {PASS, SKIP}  # type: ignore[union-attr, index]
