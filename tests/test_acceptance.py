import pytest
from hypothesis import given
from hypothesis import strategies as st

from automata import (
    Buchi,
    CoBuchi,
    Condition,
    EmersonLei,
    Fin,
    Inf,
    InvalidConditionError,
    Muller,
    Parity,
    Rabin,
    Streett,
)
from tests.strategies import conditions, state_names

STATES = state_names(4)
inf_sets = st.frozensets(st.sampled_from(STATES), min_size=1)


def test_buchi_and_cobuchi() -> None:
    assert Buchi({"q1"}).accepts({"q0", "q1"})
    assert not Buchi({"q1"}).accepts({"q0"})
    assert CoBuchi({"q1"}).accepts({"q0"})
    assert not CoBuchi({"q1"}).accepts({"q1", "q2"})


def test_muller_is_exact() -> None:
    condition = Muller([{"q0", "q1"}])
    assert condition.accepts({"q0", "q1"})
    assert not condition.accepts({"q0"})
    assert not condition.accepts({"q0", "q1", "q2"})


def test_rabin_and_streett_pairs() -> None:
    rabin = Rabin([({"q0"}, {"q1"})])
    assert rabin.accepts({"q1", "q2"})
    assert not rabin.accepts({"q0", "q1"})
    streett = Streett([({"q0"}, {"q1"})])
    assert streett.accepts({"q2"})
    assert streett.accepts({"q0", "q1"})
    assert not streett.accepts({"q0", "q2"})


@pytest.mark.parametrize(
    ("order", "kind", "inf", "expected"),
    [
        ("min", "even", {"q0", "q1"}, True),  # priorities 0, 1 -> min 0
        ("min", "odd", {"q0", "q1"}, False),
        ("max", "even", {"q0", "q1"}, False),  # max 1
        ("max", "odd", {"q0", "q1"}, True),
        ("max", "even", {"q2"}, True),  # priority 2
    ],
)
def test_parity(order: str, kind: str, inf: set[str], expected: bool) -> None:
    condition = Parity({"q0": 0, "q1": 1, "q2": 2}, order=order, kind=kind)  # type: ignore[arg-type]
    assert condition.accepts(inf) is expected


def test_parity_rejects_bad_priorities() -> None:
    with pytest.raises(InvalidConditionError, match="q0"):
        Parity({"q0": -1})
    with pytest.raises(InvalidConditionError, match="order"):
        Parity({"q0": 1}, order="middle")  # type: ignore[arg-type]


def test_muller_table_cannot_hold_the_empty_set() -> None:
    with pytest.raises(InvalidConditionError, match="empty"):
        Muller([set()])


def test_formula_operators() -> None:
    formula = Inf({"q0"}) & Fin({"q1"}) | Inf({"q2"})
    assert formula.holds(frozenset({"q0"}))
    assert not formula.holds(frozenset({"q0", "q1"}))
    assert formula.holds(frozenset({"q2", "q1"}))


@given(conditions(STATES), inf_sets)
def test_formula_agrees_with_condition(condition: Condition, inf: frozenset[str]) -> None:
    universe = frozenset(STATES)
    assert condition.formula(universe).holds(inf) == condition.accepts(inf)


@given(conditions(STATES), inf_sets)
def test_dnf_agrees_with_formula(condition: Condition, inf: frozenset[str]) -> None:
    formula = condition.formula(frozenset(STATES))
    by_dnf = any(
        fin.isdisjoint(inf) and all(not s.isdisjoint(inf) for s in infs)
        for fin, infs in formula.dnf()
    )
    assert by_dnf == formula.holds(inf)


@given(conditions(STATES), inf_sets)
def test_dual_flips(condition: Condition, inf: frozenset[str]) -> None:
    assert condition.dual(frozenset(STATES)).accepts(inf) != condition.accepts(inf)


@given(conditions(STATES), inf_sets)
def test_rejecting_sink(condition: Condition, inf: frozenset[str]) -> None:
    extended = condition.with_rejecting_sink("sink")
    assert extended.accepts(inf) == condition.accepts(inf)
    assert not extended.accepts({"sink"})


@pytest.mark.parametrize("order", ["min", "max"])
@pytest.mark.parametrize("kind", ["even", "odd"])
@pytest.mark.parametrize("priorities", [{}, {"q0": 0}, {"q0": 1}, {"q0": 2, "q1": 5}])
def test_a_parity_sink_rejects_for_every_order_and_kind(
    order: str, kind: str, priorities: dict[str, int]
) -> None:
    condition = Parity(priorities, order=order, kind=kind)  # type: ignore[arg-type]
    extended = condition.with_rejecting_sink("sink")
    assert not extended.accepts({"sink"})
    for inf in ({"q0"}, {"q1"}, {"q0", "q1"}):
        assert extended.accepts(inf) == condition.accepts(inf)
    assert isinstance(extended, Parity)
    assert (extended.order, extended.kind) == (order, kind)


def test_emerson_lei_condition() -> None:
    condition = EmersonLei(Inf({"q0"}) & Inf({"q1"}))
    assert condition.accepts({"q0", "q1"})
    assert not condition.accepts({"q0"})
    assert condition.states() == {"q0", "q1"}


@pytest.mark.parametrize("kind", [Rabin, Streett])
def test_the_states_of_pairs_are_the_union_of_all_their_sets(kind: type[Rabin | Streett]) -> None:
    condition = kind([({"a"}, {"b"}), ({"c"}, set()), (set(), {"a", "d"})])
    assert condition.states() == {"a", "b", "c", "d"}
    assert kind([]).states() == frozenset()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (
            ({"q0": 1}, {"order": "middle"}),
            "parity order must be 'min' or 'max', not 'middle'",
        ),
        (({"q0": 1}, {"kind": "neither"}), "parity kind must be 'even' or 'odd', not 'neither'"),
        (
            ([("q0", 1)], {}),
            "parity priorities must be a mapping from state to int, got list",
        ),
        (({"q0": -1}, {}), "state 'q0': priority must be a non-negative int, not -1"),
        (({"q0": True}, {}), "state 'q0': priority must be a non-negative int, not True"),
        (({"q0": 1.0}, {}), "state 'q0': priority must be a non-negative int, not 1.0"),
    ],
)
def test_parity_constructor_messages(
    arguments: tuple[object, dict[str, str]], message: str
) -> None:
    priorities, options = arguments
    with pytest.raises(InvalidConditionError) as caught:
        Parity(priorities, **options)  # type: ignore[arg-type]
    assert str(caught.value) == message


def test_priority_zero_is_allowed_and_kept() -> None:
    condition = Parity({"q0": 0, "q1": 3}, order="max", kind="odd")
    assert condition.priority_map() == {"q0": 0, "q1": 3}
    assert (condition.order, condition.kind) == ("max", "odd")
