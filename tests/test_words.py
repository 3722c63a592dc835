import pytest
from hypothesis import given
from hypothesis import strategies as st

from automata import InvalidWordError, Lasso, format_lasso, parse_lasso, parse_word
from tests.strategies import lassos

symbols = st.lists(st.sampled_from("abc"), max_size=5)
cycles = st.lists(st.sampled_from("abc"), min_size=1, max_size=4)


def test_equal_omega_words_are_equal_lassos() -> None:
    u, v = ("a",), ("b", "c")
    assert Lasso(u, v) == Lasso(u + v, v) == Lasso(u, v + v)
    assert hash(Lasso(u, v)) == hash(Lasso(u + v + v, v + v + v))


def test_normal_form_is_shortest() -> None:
    lasso = Lasso(["a", "b", "a", "b"], ["a", "b", "a", "b"])
    assert lasso.prefix == ()
    assert lasso.cycle == ("a", "b")
    rolled = Lasso(["x", "c", "a"], ["b", "c", "a"])
    assert rolled.prefix == ("x",)
    assert rolled.cycle == ("c", "a", "b")


def test_different_words_differ() -> None:
    assert Lasso([], ["a", "b"]) != Lasso([], ["b", "a"])
    assert Lasso(["a"], ["b"]) != Lasso([], ["b"])


def test_empty_cycle_is_an_error() -> None:
    with pytest.raises(InvalidWordError, match="cycle"):
        Lasso(["a"], [])


@given(symbols, cycles, st.integers(0, 3), st.integers(1, 3))
def test_normal_form_law(prefix: list[str], cycle: list[str], unroll: int, repeat: int) -> None:
    base = Lasso(prefix, cycle)
    other = Lasso(prefix + cycle * unroll, cycle * repeat)
    assert base == other
    assert hash(base) == hash(other)
    assert base.take(30) == other.take(30)


@given(symbols, cycles)
def test_normal_form_keeps_the_word(prefix: list[str], cycle: list[str]) -> None:
    lasso = Lasso(prefix, cycle)
    n = len(prefix) + 3 * len(cycle)
    expected = (prefix + cycle * n)[:n]
    assert list(lasso.take(n)) == expected


@given(lassos())
def test_parse_inverts_format(lasso: Lasso) -> None:
    assert parse_lasso(format_lasso(lasso)) == lasso


def test_text_notation() -> None:
    assert parse_lasso("a b (c d)^w") == Lasso(["a", "b"], ["c", "d"])
    assert parse_lasso("(a)^ω") == Lasso([], ["a"])
    assert str(Lasso(["x"], ["y", "z"])) == "x (y z)^w"
    assert parse_word("a b c") == ("a", "b", "c")
    assert parse_word("ε") == ()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a b", "ends in"),
        ("a ()^w", "must not be empty"),
        ("a b)^w", "without a matching"),
        ("a (b^w", "expected"),
        ("a ( b (c) )^w", "unexpected"),
    ],
)
def test_bad_lasso_text(text: str, message: str) -> None:
    with pytest.raises(InvalidWordError, match=message):
        parse_lasso(text)


def test_symbols_that_cannot_be_printed() -> None:
    with pytest.raises(InvalidWordError, match="cannot be written"):
        format_lasso(Lasso(["a b"], ["c"]))
