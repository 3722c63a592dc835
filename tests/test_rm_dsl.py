import contextlib
from pathlib import Path

import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from rewardmachines import (
    BUILTIN,
    DSLError,
    RewardMachine,
    RewardMachineError,
    builtin,
    load,
    parse,
    parse_formula,
    to_dsl,
)
from rewardmachines.library import builtin_path
from tests.examples import examples
from tests.rm_strategies import machines

MINIMAL = """propositions a, b
states s, t
initial s
s -> t : a / 1
t -> s : else
"""


def test_minimal_machine() -> None:
    m = parse(MINIMAL)
    assert m.states == ("s", "t")
    assert m.kind == "episodic"
    assert m.delta("s", {"a"}) == ("t", 1.0)
    assert m.delta("t", {"a"}) == ("s", 0.0)


def test_inferred_states_and_propositions() -> None:
    m = parse('initial "A b"\n"A b" -> c : x & !y / 2\nc -> "A b" : y\n')
    assert m.states == ("A b", "c")
    assert m.propositions == ("x", "y")


def test_formula_syntax() -> None:
    a, b, c = sympy.symbols("a b c")
    assert parse_formula("a -> b -> c") == sympy.Implies(a, sympy.Implies(b, c))
    assert parse_formula("a & b | c") == sympy.Or(sympy.And(a, b), c)
    assert parse_formula("!(a <-> b)") == sympy.Not(sympy.Equivalent(a, b))
    assert parse_formula("true & a") == a
    assert parse_formula("empty(g1) & error") == sympy.And(
        sympy.Symbol("empty(g1)"), sympy.Symbol("error")
    )


# (text, expected message, line, column)
BAD_INPUTS = [
    (  # six tokens fit, all shown
        "propositions a\ninitial s\ns -> s : \n",
        "the text ends too early; expected '!' or '(' or 'else' or 'false' or 'true' or a name",
        3,
        10,
    ),
    (  # more than six: the first six and "..."
        "propositions a\ninitial s\n3\n",
        "unexpected '3'; expected ',' or '->' or ':' or '}' or '~>' or a name or ...",
        3,
        1,
    ),
    (  # keywords are named as they are spelled, in quotes
        "states s, t\ninitial s }\n",
        "unexpected '}'; expected 'accept' or 'assume' or 'initial' or 'name' or "
        "'propositions' or 'states' or ...",
        2,
        11,
    ),
    (
        "propositions a, b\ninitial s\nassume !(a 3\n",
        "unexpected '3'; expected '&' or ')' or '->' or '/' or '<->' or '|' or ...",
        3,
        12,
    ),
    (
        "states s\ninitial s\ns -> s : a &\n",
        "the text ends too early; expected '!' or '(' or 'false' or 'true' or a name",
        3,
        13,
    ),
    (
        "states s\ninitial s\ns -> s : a & / 1\n",
        "unexpected '/'; expected '!' or '(' or a name",
        3,
        14,
    ),
    ("states s\ninitial s\ns -> s : a @ b\n", "unexpected character '@'", 3, 12),
    ("states s\ninitial t\n", "unknown state 't' (not in 'states')", 2, 9),
    (
        "propositions a\ninitial s\ns -> s : b\n",
        "unknown proposition 'b' (not in 'propositions')",
        3,
        10,
    ),
    ("states s, s\ninitial s\n", "state 's' is declared twice", 1, 11),
    ("propositions a, a\ninitial s\n", "proposition 'a' is declared twice", 1, 17),
    ("initial s\ninitial s\n", "'initial' is declared twice (first on line 1)", 2, 1),
    ("s -> s : true\n", "missing 'initial' declaration", 1, 1),
    (
        "initial s\nterminal s\ns -> s : true\n",
        "terminal state 's' has no δ_u transitions; use '~>' for its forwarding (δ_f)",
        3,
        3,
    ),
    (
        "initial s\nt ~> s : true\n",
        "'~>' (forwarding, δ_f) must leave a terminal state; 't' is not terminal",
        2,
        3,
    ),
    (
        "initial s\ns -> s : else\ns -> s : else\n",
        "state 's' already has an 'else' transition",
        3,
        10,
    ),
    ("initial s\ns -> s : a / 1e999\n", "reward '1e999' is not a finite number", 2, 14),
    ('initial "s\n', "unexpected character '\"'", 1, 9),
    ('initial s\ns -> "" : true\n', "a state name cannot be empty", 2, 6),
    ('states a, ""\ninitial a\n', "a state name cannot be empty", 1, 11),
    (
        "initial s\ns -> s : a & (" + "(" * 200 + "a" + ")" * 201 + "\n",
        "formula nested too deeply (more than 100 levels of parentheses and '!')",
        2,
        114,
    ),
    (
        "initial s\ns -> s : " + "!" * 300 + "a\n",
        "formula nested too deeply (more than 100 levels of parentheses and '!')",
        2,
        110,
    ),
    ("initial s\naccept {}\n", "unexpected '}'; expected a name or a quoted name", 2, 9),
    ("initial s\ns -> s : a / x\n", "unexpected 'x'; expected a number", 2, 14),
    ('name "a"\nname "b"\ninitial s\n', "'name' is declared twice (first on line 1)", 2, 1),
    (
        "propositions a\npropositions b\ninitial s\n",
        "'propositions' is declared twice (first on line 1)",
        2,
        1,
    ),
    ("states s\nstates s\ninitial s\n", "'states' is declared twice (first on line 1)", 2, 1),
    (
        "initial s\nterminal t\ns -> t : true\nt ~> s : else\nt ~> s : else\n",
        "state 't' already has an 'else' transition",
        5,
        10,
    ),
]


@pytest.mark.parametrize(("text", "message", "line", "column"), BAD_INPUTS)
def test_bad_input_names_its_place(text: str, message: str, line: int, column: int) -> None:
    with pytest.raises(DSLError) as info:
        parse(text, path="m.rm")
    error = info.value
    assert str(error) == f"m.rm:{line}:{column}: {message}"
    assert (error.line, error.column) == (line, column), str(error)
    assert str(error).startswith(f"m.rm:{line}:{column}: ")
    assert "\n" not in str(error)
    if error.source_line is not None:
        assert error.excerpt().splitlines()[1].index("^") == column - 1 + 4


def test_missing_file() -> None:
    with pytest.raises(DSLError, match=r"no-such\.rm: no such file"):
        load("no-such.rm")


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_builtin_round_trip(name: str) -> None:
    machine = builtin(name)
    assert parse(to_dsl(machine)) == machine
    assert load(builtin_path(name)) == machine


@pytest.mark.slow
@settings(max_examples=examples(150))
@given(machines())
def test_print_then_parse_gives_an_equal_machine(machine: RewardMachine) -> None:
    assert parse(to_dsl(machine)) == machine


TOKENS = st.sampled_from(
    [
        "initial",
        "states",
        "terminal",
        "accept",
        "assume",
        "propositions",
        "name",
        "->",
        "~>",
        ":",
        "/",
        "{",
        "}",
        ",",
        "(",
        ")",
        "!",
        "&",
        "|",
        "<->",
        "else",
        "true",
        "s",
        "t",
        "a",
        '"q r"',
        "1",
        "-2.5",
        "\n",
        " ",
        "#c\n",
        "@",
        '"',
    ]
)


@settings(max_examples=examples(300))
@given(st.one_of(st.text(max_size=60), st.lists(TOKENS, max_size=25).map(" ".join)))
def test_parser_raises_only_its_own_error(text: str) -> None:
    with contextlib.suppress(DSLError):
        parse(text)


@pytest.mark.parametrize(
    "formula", ["!" * 5000 + "a", "(a & " * 3000 + "a" + ")" * 3000, "(" * 5000 + "a" + ")" * 5000]
)
def test_deep_nesting_never_crashes(formula: str) -> None:
    try:
        machine = parse("initial s\ns -> s : " + formula)
    except DSLError as error:
        assert "nested too deeply" in str(error)
    else:
        assert machine.states == ("s",)


def test_printer_refuses_unwritable_propositions() -> None:
    machine = RewardMachine(states=["s"], propositions=["has key"], initial="s", transitions=[])
    with pytest.raises(RewardMachineError) as caught:
        to_dsl(machine)
    assert str(caught.value) == (
        "proposition 'has key' cannot be written in the language "
        "(letters, digits and '_', optionally followed by '(args)'; no keywords)"
    )


@pytest.mark.parametrize("separator", ["\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029"])
def test_the_error_excerpt_is_the_line_the_parser_counts(separator: str) -> None:
    text = f"# a comment{separator}with a separator\npropositions p\nstates s\ninitial s\n"
    with pytest.raises(DSLError) as error:
        parse(text + "s -> s : p & ) / 0\n")
    assert error.value.line == 5
    assert error.value.source_line == "s -> s : p & ) / 0"


def test_an_unreadable_machine_file_is_an_error_with_its_path(tmp_path: Path) -> None:
    from rewardmachines import DSLError, load

    folder = tmp_path / "folder.rm"
    folder.mkdir()
    with pytest.raises(DSLError) as raised:
        load(folder)
    assert str(raised.value) == (
        f"{folder}: cannot read the file (IsADirectoryError: [Errno 21] Is a directory: '{folder}')"
    )
    latin = tmp_path / "latin.rm"
    latin.write_bytes("propositions caf\xe9\n".encode("latin-1"))
    with pytest.raises(DSLError) as raised:
        load(latin)
    assert str(raised.value).startswith(f"{latin}: cannot read the file (UnicodeDecodeError: ")
    assert raised.value.path == str(latin)


def test_a_formula_without_a_path_is_placed_in_string() -> None:
    from rewardmachines import DSLError
    from rewardmachines.dsl import parse_formula

    with pytest.raises(DSLError) as raised:
        parse_formula("a &")
    assert str(raised.value).startswith("<string>:1:")


def test_printing_keeps_the_declared_order_quotes_names_and_writes_large_rewards_exactly() -> None:
    source = (
        'name "say \\"hi\\" \\\\ there"\npropositions a, b\nstates z, y, D, C, "initial"\n'
        'initial z\nterminal D, C\naccept {y, z}\naccept {"initial", z}\nassume !(a & b)\n'
        "z -> y : a / 1000000000000000\ny -> z : b / 0.5\nz -> z : !a\ny -> y : !b\n"
        'z -> D : false\ny -> C : false\n"initial" -> "initial" : true\n'
        'z -> "initial" : false\nD ~> z : true\nC ~> y : true\n'
    )
    machine = parse(source, path="m.rm")
    assert machine.name == 'say "hi" \\ there'
    printed = to_dsl(machine)
    assert printed.split("\n\n")[0] == (
        'name "say \\"hi\\" \\\\ there"\npropositions a, b\nstates z, y, D, C, "initial"\n'
        'initial z\nterminal D, C\naccept {z, y}\naccept {z, "initial"}\nassume !(a & b)'
    )
    assert "z -> y : a / 1000000000000000.0\ny -> z : b / 0.5\n" in printed
    assert parse(printed) == machine


@pytest.mark.parametrize(
    "formula",
    [
        "(" * 100 + "a" + ")" * 100,
        "!" * 100 + "a",
        "(" * 50 + "!" * 50 + "a" + ")" * 50,
        # Closed parentheses and names end the nesting: many of them in a row are shallow.
        "(a) & " * 200 + "a",
        "!a & " * 200 + "!a",
    ],
)
def test_nesting_up_to_the_limit_is_read(formula: str) -> None:
    machine = parse("initial s\ns -> s : " + formula + "\n")
    assert machine.transitions[0].guard in (sympy.Symbol("a"), sympy.Not(sympy.Symbol("a")))


@pytest.mark.parametrize(
    ("formula", "column"),
    [
        ("(" * 101 + "a" + ")" * 101, 110),
        ("!" * 101 + "a", 110),
        ("(" * 50 + "!" * 51 + "a" + ")" * 50, 110),
        ("(a) & " * 150 + "(" * 101 + "a" + ")" * 101, 10 + 6 * 150 + 100),
    ],
)
def test_one_level_past_the_limit_is_an_error_at_that_level(formula: str, column: int) -> None:
    text = "initial s\n# (((( a comment is not nesting\ns -> s : " + formula + "\n"
    with pytest.raises(DSLError) as caught:
        parse(text)
    error = caught.value
    assert "nested too deeply (more than 100 levels" in error.message
    assert (error.line, error.column) == (3, column)


@pytest.mark.parametrize(
    ("text", "message", "line", "column", "source"),
    [
        (
            "initial s\r\ns -> t : a &\r\n",
            "the text ends too early; expected '!' or '(' or 'false' or 'true' or a name",
            2,
            13,
            "s -> t : a &",
        ),
        ("initial s\r\ns -> t : a & %\r\n", "unexpected character '%'", 2, 14, "s -> t : a & %"),
        (
            "initial s\r\n\r\ns -> s : " + "!" * 101 + "a\r\n",
            "formula nested too deeply (more than 100 levels of parentheses and '!')",
            3,
            110,
            "s -> s : " + "!" * 101 + "a",
        ),
    ],
)
def test_crlf_line_ends_are_not_part_of_the_error_excerpt(
    text: str, message: str, line: int, column: int, source: str
) -> None:
    with pytest.raises(DSLError) as caught:
        parse(text)
    error = caught.value
    assert (error.message, error.line, error.column, error.source_line) == (
        message,
        line,
        column,
        source,
    )


def test_printing_refuses_names_with_a_line_break() -> None:
    named = RewardMachine(
        name="two\nlines", states=["s"], propositions=[], initial="s", transitions=[]
    )
    with pytest.raises(RewardMachineError, match=r"^a machine name cannot hold a line break$"):
        to_dsl(named)
    state = RewardMachine(states=["s\nt"], propositions=[], initial="s\nt", transitions=[])
    with pytest.raises(RewardMachineError, match=r"^state name 's\\nt' cannot hold a line break$"):
        to_dsl(state)


def test_every_keyword_and_symbol_is_named_by_its_spelling() -> None:
    from lark.lexer import PatternStr

    from rewardmachines.dsl import _expected, _parser

    spelled = [t for t in _parser().terminals if isinstance(t.pattern, PatternStr)]
    assert {"TERMINAL", "ACCEPT", "ARROW", "EQUIV"} <= {t.name for t in spelled}
    for terminal in spelled:
        assert _expected([terminal.name]) == f"'{terminal.pattern.value}'"
    assert _expected(["IDENT", "STRING", "NUMBER", "$END"]) == (
        "a name or a number or a quoted name or the end of the file"
    )


def test_printing_writes_whole_rewards_without_a_fraction() -> None:
    text = "propositions a\ninitial s\n\ns -> s : a / 3\ns -> s : !a / -0.5\n"
    assert to_dsl(parse(text)) == "propositions a\nstates s\ninitial s\n" + text.split("\n", 2)[2]


def test_parse_places_its_errors_in_string_or_in_the_path_given() -> None:
    with pytest.raises(DSLError, match=r"^<string>:2:13: the text ends too early"):
        parse("initial s\ns -> s : a &\n")
    with pytest.raises(DSLError, match=r"^cell\.rm:2:13: the text ends too early"):
        parse("initial s\ns -> s : a &\n", path="cell.rm")
