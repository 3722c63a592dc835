"""Malformed HOA input gives an HOAError with its line, never another exception."""

import os
import subprocess
import sys

import pytest

from automata import HOAError, read_hoa

HEAD = 'HOA: v1\nAP: 1 "p"\nAcceptance: 1 Inf(0)\n'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("--BODY--\n--END--\n", "expected 'HOA: v1' before --BODY--"),
        (HEAD + "Start: 7\n--BODY--\nState: 0 {0}\n[0] 0\n--END--\n", "Start: state 7 is out"),
        (HEAD + "--BODY--\nState: 0 {0}\n[0] 3\n--END--\n", "state 3 is out of range"),
        (
            HEAD
            + "Start: 0\nAlias: @a @b\nAlias: @b @a\n--BODY--\nState: 0 {0}\n[@a] 0\n--END--\n",
            "defined through itself",
        ),
        (
            HEAD
            + "Start: 0\n--BODY--\nState: 0\n["
            + "(" * 5000
            + "0"
            + ")" * 5000
            + "] 0\n--END--\n",
            "nested too deeply",
        ),
        (
            "HOA: v1\nStates: 1\nStart: 0\nAP: 22 "
            + " ".join(f'"p{i}"' for i in range(22))
            + "\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[t] 0\n--END--\n",
            "at most 16 propositions",
        ),
    ],
)
def test_malformed_hoa_is_an_hoa_error(text: str, message: str) -> None:
    with pytest.raises(HOAError, match=message):
        read_hoa(text)


def test_rabin_name_with_too_few_sets_is_read_by_its_formula() -> None:
    text = (
        'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "p"\nacc-name: Rabin 2\n'
        "Acceptance: 2 Fin(0) & Inf(1)\n--BODY--\nState: 0 {1}\n[t] 0\n--END--\n"
    )
    automaton = read_hoa(text)
    assert automaton.find_accepted() is not None


def test_written_hoa_does_not_depend_on_the_hash_seed() -> None:
    program = "from rewardmachines import builtin; print(builtin('gantry').to_hoa())"
    outputs = {
        subprocess.run(
            [sys.executable, "-c", program],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "PYTHONHASHSEED": seed},
        ).stdout
        for seed in ("1", "2", "3")
    }
    assert len(outputs) == 1
