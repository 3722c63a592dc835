"""LTL formulas (automata.ltl): parsing inverts printing, errors name their column, and
the truth on lassos agrees with the definitions of the operators read directly."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from automata import AutomatonError
from automata.errors import LTLSyntaxError
from automata.ltl import (
    FALSE,
    LTL,
    TRUE,
    Atom,
    Binary,
    Unary,
    format_ltl,
    holds,
    parse_ltl,
)
from automata.words import Lasso

ATOMS = ("a", "b", "c")
UNARY = ("!", "X", "F", "G")
BINARY = ("&", "|", "->", "<->", "xor", "U", "R", "W", "M")


def formulas(depth: int = 5) -> st.SearchStrategy[LTL]:
    leaves = st.sampled_from([*(Atom(a) for a in ATOMS), TRUE, FALSE])
    return st.recursive(
        leaves,
        lambda inner: st.one_of(
            st.builds(Unary, st.sampled_from(UNARY), inner),
            st.builds(Binary, st.sampled_from(BINARY), inner, inner),
        ),
        max_leaves=2**depth,
    ).filter(lambda f: f.depth() <= depth)


letters = st.frozensets(st.sampled_from(ATOMS))
lassos = st.builds(Lasso, st.lists(letters, max_size=3), st.lists(letters, min_size=1, max_size=3))


def bracketed(f: LTL) -> str:
    """Every operator in brackets: a second printer for the parser to agree with."""
    if isinstance(f, Unary):
        return f"({f.op} {bracketed(f.operand)})"
    if isinstance(f, Binary):
        return f"({bracketed(f.left)} {f.op} {bracketed(f.right)})"
    return format_ltl(f)


@settings(max_examples=300, deadline=None)
@given(formulas())
def test_parsing_inverts_printing(f: LTL) -> None:
    assert parse_ltl(format_ltl(f)) == f
    assert parse_ltl(bracketed(f)) == f


@pytest.mark.parametrize(
    ("text", "tree"),
    [
        ("G F a & X b U c", "((G (F a)) & ((X b) U c))"),
        ("a -> b <-> c", "(a -> (b <-> c))"),
        ("a U b U c", "(a U (b U c))"),
        ("a | b & c xor b", "(a | ((b & c) xor b))"),
        ("[]<>a || b && !c", "((G (F a)) | (b & (! c)))"),
        ("GFa", "(G (F a))"),
        ("F a U b", "((F a) U b)"),
        ('"Door" W 1', '("Door" W true)'),
        ("true R 0", "(true R false)"),
    ],
)
def test_binding_strengths_are_spots(text: str, tree: str) -> None:
    assert bracketed(parse_ltl(text)) == tree


@pytest.mark.parametrize(
    ("text", "column", "words"),
    [
        ("a &", 4, "ends too early"),
        ("(a | b", 7, "ends too early"),
        ("a b", 3, "unexpected 'b'"),
        ("A U b", 1, "atoms begin with a lower-case letter"),
        ("a U % b", 5, "unexpected character '%'"),
        ("  ", 1, "the formula is empty"),
        ("a\nb", 2, "one line"),
    ],
)
def test_errors_name_their_column(text: str, column: int, words: str) -> None:
    with pytest.raises(LTLSyntaxError) as caught:
        parse_ltl(text)
    assert caught.value.column == column and words in str(caught.value)
    assert isinstance(caught.value, AutomatonError) and str(caught.value).startswith(
        f"column {column}: "
    )


def at(f: LTL, w: Lasso, i: int) -> bool:
    return holds(f, w, i)


def positions(w: Lasso) -> range:
    """Enough positions: every later one repeats one of these."""
    return range(len(w.prefix) + len(w.cycle))


@settings(max_examples=300, deadline=None)
@given(formulas(4), formulas(4), lassos)
def test_truth_agrees_with_the_operators_definitions(f: LTL, g: LTL, w: Lasso) -> None:
    n = len(positions(w))
    for i in positions(w):
        assert at(Unary("!", f), w, i) == (not at(f, w, i))
        assert at(Unary("X", f), w, i) == at(f, w, i + 1)
        later = range(i, i + n)
        assert at(Unary("F", f), w, i) == any(at(f, w, j) for j in later)
        assert at(Unary("G", f), w, i) == all(at(f, w, j) for j in later)
        until = any(at(g, w, j) and all(at(f, w, k) for k in range(i, j)) for j in later)
        assert at(Binary("U", f, g), w, i) == until
        release = all(at(g, w, j) or any(at(f, w, k) for k in range(i, j)) for j in later)
        assert at(Binary("R", f, g), w, i) == release
        assert at(Binary("W", f, g), w, i) == (until or at(Unary("G", f), w, i))
        assert at(Binary("M", f, g), w, i) == at(Binary("U", g, Binary("&", f, g)), w, i)
        a, b = at(f, w, i), at(g, w, i)
        assert at(Binary("->", f, g), w, i) == (not a or b)
        assert at(Binary("<->", f, g), w, i) == (a == b)
        assert at(Binary("xor", f, g), w, i) == (a != b)


def test_a_patrol_formula_on_lassos() -> None:
    patrol = "G F (a & F (b & F (c & F d))) & G !n"
    visit = [{"a"}, {"b"}, {"c"}, {"d"}]
    assert holds(patrol, Lasso([], visit))
    assert not holds(patrol, Lasso([], [{"a"}, {"b"}, {"c"}]))
    assert not holds(patrol, Lasso([{"n"}], visit))
    assert holds(patrol, Lasso([{"n"}], visit), position=1)


def test_letters_must_be_sets_of_atom_names() -> None:
    with pytest.raises(AutomatonError, match="letter 0 of the lasso must be a set of atoms"):
        holds("a", Lasso(["a"], ["b"]))
    with pytest.raises(AutomatonError, match="atoms are names"):
        holds("a", Lasso([frozenset({1})], [frozenset()]))


# ---------------------------------------------------------------- to automata


@settings(max_examples=300, deadline=None)
@given(formulas(5), st.lists(lassos, min_size=1, max_size=4))
def test_the_buchi_automaton_accepts_exactly_where_the_formula_holds(
    f: LTL, words: list[Lasso]
) -> None:
    from automata.ltl import to_buchi

    automaton = to_buchi(f, atoms=ATOMS)
    for w in words:
        assert automaton.accepts(w) == holds(f, w), (format_ltl(f), w)


@settings(max_examples=100, deadline=None)
@given(formulas(3), st.lists(lassos, min_size=1, max_size=4))
def test_the_parity_automaton_accepts_the_same_words(f: LTL, words: list[Lasso]) -> None:
    from automata.ltl import to_parity

    automaton = to_parity(f, atoms=ATOMS)
    for w in words:
        assert automaton.accepts(w) == holds(f, w), (format_ltl(f), w)


@settings(max_examples=200, deadline=None)
@given(formulas(5), lassos)
def test_negation_normal_form_keeps_the_meaning(f: LTL, w: Lasso) -> None:
    from automata.ltl import negation_normal_form

    g = negation_normal_form(f)
    assert holds(g, w) == holds(f, w)
    ops = {n.op for n in _subformulas(g) if isinstance(n, Unary | Binary)}
    assert ops <= {"!", "X", "&", "|", "U", "R"}
    assert all(
        isinstance(n.operand, Atom) for n in _subformulas(g) if isinstance(n, Unary) and n.op == "!"
    )


def _subformulas(f: LTL) -> list[LTL]:
    if isinstance(f, Unary):
        return [f, *_subformulas(f.operand)]
    if isinstance(f, Binary):
        return [f, *_subformulas(f.left), *_subformulas(f.right)]
    return [f]


def test_translation_limits_are_errors() -> None:
    from automata import ConversionError
    from automata.ltl import to_buchi

    with pytest.raises(ConversionError, match="outside the alphabet's: \\['c'\\]"):
        to_buchi("a U c", atoms=["a"])
    many = " & ".join(f"F p{i}" for i in range(11))
    with pytest.raises(ConversionError, match="11 atoms"):
        to_buchi(many)


@settings(max_examples=200, deadline=None)
@given(formulas(3), formulas(3), lassos)
def test_recurrence_rewriting_keeps_the_meaning(g: LTL, h: LTL, w: Lasso) -> None:
    from automata.ltl import negation_normal_form, to_buchi

    chain = Unary("G", Unary("F", Binary("&", g, Unary("F", Unary("X", h)))))
    assert holds(negation_normal_form(chain), w) == holds(chain, w)
    assert to_buchi(chain, atoms=ATOMS).accepts(w) == holds(chain, w)
