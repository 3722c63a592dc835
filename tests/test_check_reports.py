"""rm-check's reports, whole: every check's name, status, detail and witness for the
shipped machines and for one machine that fails each check, against the reports kept
in tests/data/check_reports/ (rewrite them with
``python -m tests.test_check_reports --write`` after a deliberate change, and read the
diff)."""

from __future__ import annotations

import io
import json
import sys
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from automata import Lasso
from rewardmachines import RewardMachine, builtin, check, parse
from rewardmachines.cli import _print_text, decide_word
from rewardmachines.words import parse_valuation_word

DATA = Path(__file__).parent / "data" / "check_reports"
HEADER = "propositions a, b\ninitial s\n"
CONTINUING = HEADER + "terminal E\naccept {s, t}\n"

MACHINES: dict[str, str] = {
    "overlapping-guards": HEADER + "s -> s : a\ns -> s : a | b\n",
    "incomplete": HEADER + "s -> s : a\n",
    "unreachable": HEADER + "states s, t\ns -> s : true\nt -> s : true\n",
    "no-cycle": HEADER + "terminal E\naccept {s}\ns -> s : !a\ns -> E : a\nE ~> s : true\n",
    # a transient start before the 𝓕 cycle: the sets stay reachable from every state
    "transient-start": "propositions a\ninitial go\nterminal E\naccept {s, t}\n"
    "go -> s : true\ns -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\nE ~> s : true\n",
    "accepting-set-lost": HEADER + "terminal E\naccept {s, t}\nstates s, t, u, E\n"
    "s -> t : a\nt -> s : a\ns -> u : !a\nt -> u : !a\nu -> u : true\nE ~> s : true\n",
    "impossible-inf-set": HEADER + "terminal E\naccept {s, t}\n"
    "s -> s : a\ns -> t : !a\nt -> t : true\nE ~> s : true\n",
    "terminal-in-accept": HEADER + "terminal E\naccept {s, E}\ns -> s : !a\ns -> E : a\n"
    "E ~> s : true\n",
    "forwarding-pays": CONTINUING + "s -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\n"
    "E ~> s : true / 3\n",
    "forwarding-into-F": CONTINUING + "s -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\n"
    "E ~> E : true\n",
    "episodic-stuck": HEADER + "terminal F\nstates s, t, F\ns -> t : a\ns -> F : !a\n"
    "t -> t : true\n",
    "episodic-with-forwarding": HEADER + "terminal F\ns -> s : !a\ns -> F : a / 1\nF ~> s : true\n",
    "empty-language": CONTINUING + "s -> s : true\nt -> t : true\nE ~> s : true\n",
    "forwarding-overlap": CONTINUING + "s -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\n"
    "E ~> s : a\nE ~> t : a | b\nE ~> s : !a & !b\n",
    "forwarding-incomplete": CONTINUING + "s -> t : a\nt -> s : a\ns -> s : !a\nt -> E : !a\n"
    "E ~> s : a\n",
    # a guard no valuation satisfies, before the transitions that make the cycle
    "unsatisfiable-guard": "propositions a\ninitial s\nterminal E\naccept {s, t}\n"
    "s -> E : a & !a\ns -> t : a\nt -> s : true\ns -> s : !a\nE ~> s : true\n",
    "single-state-no-loop": "propositions a\ninitial s\naccept {s}\nstates s, t\n"
    "s -> t : true\nt -> s : true\n",
    "dead-end": "propositions a\ninitial s\nstates s, t\ns -> t : true\n",
    # D has no δ_f (the δ_f check says so; completeness skips it and goes on to t)
    "forwarding-missing": "propositions a, b\ninitial s\nterminal E, D\naccept {s}\n"
    "states s, D, E, t\ns -> s : !a\ns -> E : a & b\ns -> D : a & !b\nt -> t : a\n"
    "E ~> s : true\n",
    # 𝓕 sets that leave out part of the only cycle: six states are named in full, seven
    # are cut short
    "six-of-eight": "propositions a\ninitial t0\naccept {t0, t1, t2, t3, t4, t5}\n"
    + "".join(f"t{i} -> t{(i + 1) % 8} : true\n" for i in range(8)),
    "seven-of-eight": "propositions a\ninitial t0\naccept {t0, t1, t2, t3, t4, t5, t6}\n"
    + "".join(f"t{i} -> t{(i + 1) % 8} : true\n" for i in range(8)),
}
BUILTINS = ("running-example", "running-example-continuing", "running-example-episodic", "gantry")
WORDS = {
    "running-example": "({filled_unprocessed} {empty} {filled_processed} {empty,finished})^w",
    "running-example-episodic": "{filled_unprocessed} {empty} {filled_processed} {empty,finished}",
}


def machine_of(name: str) -> RewardMachine:
    return builtin(name) if name in BUILTINS else parse(MACHINES[name], path=name)


def report_text(name: str) -> str:
    """The JSON report and rm-check's text, as rm-check prints them."""
    machine = machine_of(name)
    report = check(machine)
    decision = None
    if name in WORDS:
        decision = decide_word(
            machine, parse_valuation_word(WORDS[name], machine.propositions, path="--word")
        )
    payload = report.to_json()
    if decision is not None:
        payload["word"] = decision
    text = io.StringIO()
    with redirect_stdout(text):
        _print_text(report, decision)
    return json.dumps(payload, indent=1, ensure_ascii=False) + "\n\n" + text.getvalue()


NAMES = [*BUILTINS, *MACHINES]


@pytest.mark.parametrize("name", NAMES)
def test_the_report_is_the_kept_one(name: str) -> None:
    kept = (DATA / f"{name}.txt").read_text(encoding="utf-8")
    assert report_text(name) == kept


def test_every_check_fails_somewhere_and_passes_somewhere() -> None:
    seen: dict[str, set[str]] = {}
    for name in NAMES:
        for result in check(machine_of(name)).results:
            seen.setdefault(result.name, set()).add(result.status)
    for check_name, statuses in seen.items():
        assert "pass" in statuses, check_name
        assert "fail" in statuses or check_name.startswith("forwarding"), (check_name, statuses)


@pytest.mark.parametrize("name", [n for n in NAMES if n != "gantry"])
def test_the_sat_backend_gives_the_same_verdicts(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Past the truth-table limit the checks solve their guards with SAT: the same
    status for every check, and every witness it gives is one the machine accepts."""
    import rewardmachines.formulas as formulas

    tabulated = check(machine_of(name))
    monkeypatch.setattr(formulas, "MAX_TRUTH_TABLE_PROPOSITIONS", 0)
    machine = machine_of(name)
    assert not machine.valuation_space().tabulated
    solved = check(machine)
    assert [(r.name, r.status) for r in solved.results] == [
        (r.name, r.status) for r in tabulated.results
    ]
    witness = solved.result("language non-empty").witness
    if isinstance(witness, Lasso):
        assert machine.accepts(witness)


if __name__ == "__main__" and "--write" in sys.argv:
    DATA.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        (DATA / f"{name}.txt").write_text(report_text(name), encoding="utf-8")
        print("wrote", DATA / f"{name}.txt")
