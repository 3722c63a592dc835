"""HOA as LTL translators write it: transition-based acceptance, implicit and state labels."""

from __future__ import annotations

import itertools
from collections.abc import Callable

from hypothesis import given, settings
from hypothesis import strategies as st

from automata import DeterministicOmegaAutomaton, Lasso, read_hoa
from tests.examples import examples

A, B, AB, NONE = frozenset({"a"}), frozenset({"b"}), frozenset({"a", "b"}), frozenset()
LETTERS = [NONE, A, B, AB]

TGBA_IMPLICIT = """HOA: v1
name: "GFa & GFb"
States: 1
Start: 0
acc-name: generalized-Buchi 2
Acceptance: 2 (Inf(0) & Inf(1))
AP: 2 "a" "b"
--BODY--
State: 0
  0       /* !a  & !b */
  0 {0}   /*  a  & !b */
  0 {1}   /* !a  &  b */
  0 {0 1} /*  a  &  b */
--END--
"""

TGBA_EXPLICIT = """HOA: v1
States: 1
Start: 0
Acceptance: 2 Inf(0) & Inf(1)
AP: 3 "a" "b" "c"
Alias: @a 0
Alias: @b 1
--BODY--
State: 0
[!@a & !@b] 0
[@a & !@b] 0 {0}
[!@a & @b] 0 {1}
[@a & @b] 0 {0 1}
--END--
"""

# GFa with state labels and two start states, and the same language transition-based.
STATE_LABELS = """HOA: v1
States: 2
Start: 0
Start: 1
acc-name: Buchi
Acceptance: 1 Inf(0)
AP: 1 "a"
--BODY--
State: [0] 0 {0}
  0 1
State: [!0] 1
  0 1
--END--
"""

MOVED_LABELS = """HOA: v1
States: 3
Start: 0
acc-name: Buchi
Acceptance: 1 Inf(0)
AP: 1 "a"
--BODY--
State: 0
 [0] 1
 [!0] 2
State: 1
 [0] 1 {0}
 [!0] 2 {0}
State: 2
 [0] 1
 [!0] 2
--END--
"""

# GFa | G(b <-> Xa): marks on states 2 and 3, then the same marks on their transitions.
MIXED_STATE = """HOA: v1
Start: 0
acc-name: Buchi
Acceptance: 1 Inf(0)
AP: 2 "a" "b"
--BODY--
State: 0
 [t] 1
 [1] 2
 [!1] 3
State: 1 "GFa"
 [0] 1 {0}
 [!0] 1
State: 2 {0}
 [0&1] 2
 [0&!1] 3
State: 3 {0}
 [!0&1] 2
 [!0&!1] 3
--END--
"""
MIXED_TRANSITIONS = (
    MIXED_STATE.replace("State: 2 {0}", "State: 2")
    .replace("State: 3 {0}", "State: 3")
    .replace("[0&1] 2\n", "[0&1] 2 {0}\n")
    .replace("[0&!1] 3\n", "[0&!1] 3 {0}\n")
    .replace("[!0&1] 2\n", "[!0&1] 2 {0}\n")
    .replace("[!0&!1] 3\n", "[!0&!1] 3 {0}\n")
)

lassos = st.builds(
    Lasso,
    st.lists(st.sampled_from(LETTERS), max_size=4),
    st.lists(st.sampled_from(LETTERS), min_size=1, max_size=4),
)


def test_transition_based_generalised_buchi_with_implicit_labels() -> None:
    automaton = read_hoa(TGBA_IMPLICIT)
    assert automaton.accepts(Lasso([], [A, B]))
    assert automaton.accepts(Lasso([NONE], [AB]))
    assert not automaton.accepts(Lasso([AB, AB], [A]))
    assert not automaton.accepts(Lasso([], [NONE, B]))


@given(lassos)
def test_implicit_and_explicit_labels_agree(word: Lasso) -> None:
    implicit = read_hoa(TGBA_IMPLICIT)
    explicit = read_hoa(TGBA_EXPLICIT)
    # the explicit file has a third proposition c that neither formula reads
    with_c = word.map(lambda s: s | {"c"})
    expected = any("a" in s for s in word.cycle) and any("b" in s for s in word.cycle)
    assert implicit.accepts(word) == expected
    assert explicit.accepts(word) == explicit.accepts(with_c) == expected


@given(lassos)
def test_state_labels_are_labels_on_outgoing_transitions(word: Lasso) -> None:
    word = word.map(lambda s: s - {"b"})
    expected = any("a" in s for s in word.cycle)
    assert read_hoa(STATE_LABELS).accepts(word) == expected
    assert read_hoa(MOVED_LABELS).accepts(word) == expected


@given(lassos)
def test_state_marks_are_marks_on_outgoing_transitions(word: Lasso) -> None:
    assert read_hoa(MIXED_STATE).accepts(word) == read_hoa(MIXED_TRANSITIONS).accepts(word)


def test_uniform_transition_marks_stay_on_the_states() -> None:
    automaton = read_hoa(MOVED_LABELS)
    assert automaton.states == {0, 1, 2}
    assert automaton.condition.states() == {1}


def test_a_state_with_marks_on_some_edges_is_split_by_entering_marks() -> None:
    automaton = read_hoa(TGBA_IMPLICIT)
    assert automaton.states == {(0, ()), (0, (0,)), (0, (1,)), (0, (0, 1))}


def test_rabin_example_with_transition_marks() -> None:
    text = """HOA: v1
States: 2
Start: 0
acc-name: Rabin 1
Acceptance: 2 (Fin(0) & Inf(1))
AP: 2 "a" "b"
properties: deterministic
--BODY--
State: 0 "a U b"
  [0 & !1] 0 {0}
  [1] 1 {0}
State: 1
  [t] 1 {1}
--END--
"""
    automaton = read_hoa(text)
    assert isinstance(automaton, DeterministicOmegaAutomaton)
    assert automaton.accepts(Lasso([A, A, B], [NONE]))
    assert not automaton.accepts(Lasso([], [A]))
    assert not automaton.accepts(Lasso([NONE], [B]))


def _tb_accepts(
    delta: list[list[int]], marks: list[list[frozenset[int]]], acceptance: str, word: Lasso
) -> bool:
    """Transition-based acceptance of a deterministic complete automaton, computed on
    the transitions directly (the oracle)."""
    code = {NONE: 0, A: 1, B: 2, AB: 3}
    q = 0
    for s in word.prefix:
        q = delta[q][code[s]]
    seen: dict[int, int] = {}
    starts: list[int] = []
    while q not in seen:
        seen[q] = len(starts)
        starts.append(q)
        for s in word.cycle:
            q = delta[q][code[s]]
    inf: set[int] = set()
    for r in starts[seen[q] :]:
        for s in word.cycle:
            inf |= marks[r][code[s]]
            r = delta[r][code[s]]
    return ACCEPTANCES[acceptance](inf)


ACCEPTANCES: dict[str, Callable[[set[int]], bool]] = {
    "Inf(0)": lambda inf: 0 in inf,
    "Fin(0) & Inf(1)": lambda inf: 0 not in inf and 1 in inf,
    "Inf(0) & Inf(1)": lambda inf: {0, 1} <= inf,
    "Fin(0) | Inf(1)": lambda inf: 0 not in inf or 1 in inf,
}


@settings(max_examples=examples(60))
@given(
    st.integers(1, 4).flatmap(
        lambda n: st.tuples(
            st.lists(
                st.lists(st.integers(0, n - 1), min_size=4, max_size=4), min_size=n, max_size=n
            ),
            st.lists(
                st.lists(st.frozensets(st.integers(0, 1)), min_size=4, max_size=4),
                min_size=n,
                max_size=n,
            ),
        )
    ),
    st.sampled_from(sorted(ACCEPTANCES)),
    st.booleans(),
    st.lists(lassos, min_size=1, max_size=5),
)
def test_transition_marks_keep_the_language(
    automaton: tuple[list[list[int]], list[list[frozenset[int]]]],
    acceptance: str,
    implicit: bool,
    words: list[Lasso],
) -> None:
    delta, marks = automaton
    body = []
    for q, (row, row_marks) in enumerate(zip(delta, marks, strict=True)):
        body.append(f"State: {q}")
        for code, (r, m) in enumerate(zip(row, row_marks, strict=True)):
            label = (
                "" if implicit else f"[{'' if code & 1 else '!'}0 & {'' if code & 2 else '!'}1] "
            )
            sig = " {" + " ".join(map(str, sorted(m))) + "}" if m else ""
            body.append(f"{label}{r}{sig}")
    text = (
        f"HOA: v1\nStates: {len(delta)}\nStart: 0\nAcceptance: 2 {acceptance}\n"
        'AP: 2 "a" "b"\nproperties: deterministic\n--BODY--\n' + "\n".join(body) + "\n--END--\n"
    )
    read = read_hoa(text)
    for word in words:
        assert read.accepts(word) == _tb_accepts(delta, marks, acceptance, word)


def test_many_edges_per_state_are_all_read() -> None:
    edges = "\n".join(
        f"[{'&'.join(('' if c >> j & 1 else '!') + str(j) for j in range(3))}] 0" for c in range(8)
    )
    text = (
        'HOA: v1\nStates: 1\nStart: 0\nAcceptance: 0 t\nAP: 3 "a" "b" "c"\n'
        f"--BODY--\nState: 0\n{edges}\n--END--\n"
    )
    automaton = read_hoa(text)
    letters = [
        frozenset(p for p, v in zip("abc", bits, strict=True) if v)
        for bits in itertools.product((0, 1), repeat=3)
    ]
    assert all(automaton.accepts(Lasso([], [x])) for x in letters)


SPOT_SPLIT = """HOA: v1
name: "GFa & GFb"
States: 3
Start: 0
AP: 2 "a" "b"
acc-name:
generalized-Buchi 2
Acceptance:
2 Inf(0)&Inf(1)
properties: trans-labels explicit-labels trans-acc complete
properties: deterministic
spot-state-player: 0 1 1
controllable-AP: 1
--BODY--
State: 0
[!0] 1
[0] 2
State: 1
[!1] 0
[1] 0 {1}
State: 2
[!1] 0 {0}
[1] 0 {0 1}
--END--
"""


@given(lassos)
def test_a_translator_file_with_headers_over_lines_and_tool_headers(word: Lasso) -> None:
    automaton = read_hoa(SPOT_SPLIT)
    assert isinstance(automaton, DeterministicOmegaAutomaton)
    # a is read at even positions, b at odd ones; both infinitely often. Two rounds of
    # the cycle see every (letter, parity) pair that recurs.
    start = len(word.prefix)
    rounds = list(word.cycle) * 2
    evens = [s for i, s in enumerate(rounds) if (start + i) % 2 == 0]
    odds = [s for i, s in enumerate(rounds) if (start + i) % 2 == 1]
    expected = any("a" in s for s in evens) and any("b" in s for s in odds)
    assert automaton.accepts(word) == expected
