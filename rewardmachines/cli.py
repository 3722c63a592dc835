"""The command-line tools ``rm-check`` and ``rm-render``."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

# The commands import the reward-machine layer (sympy, networkx) only once their
# arguments are parsed, so that --help answers at once.
if TYPE_CHECKING:
    from automata import Lasso
    from rewardmachines.checks import CheckReport
    from rewardmachines.machine import RewardMachine

EXIT_OK, EXIT_FAILED, EXIT_UNREADABLE = 0, 1, 2


def load_machine(path: str, fmt: str) -> RewardMachine:
    if fmt == "reference" or (fmt == "auto" and Path(path).suffix == ".txt"):
        import warnings

        from rewardmachines.reference import ReferenceFormatWarning, load_reference

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ReferenceFormatWarning)
            machine = load_reference(path)
        for warning in caught:
            print(f"warning: {warning.message}", file=sys.stderr)
        return machine
    from rewardmachines.dsl import load

    return load(path)


def _report_error(error: Exception) -> None:
    from rewardmachines.errors import DSLError

    print(f"error: {error}", file=sys.stderr)
    if isinstance(error, DSLError) and error.excerpt():
        print(error.excerpt(), file=sys.stderr)


def _describe(machine: RewardMachine) -> str:
    title = machine.name or "reward machine"
    forwards = len(machine.forwarding_transitions())
    extra = f" ({forwards} δ_f)" if forwards else ""
    return (
        f"{title}: {machine.kind}, {len(machine.states)} states, "
        f"{len(machine.propositions)} propositions, {len(machine.transitions)} transitions{extra}"
    )


def decide_word(
    machine: RewardMachine, word: tuple[frozenset[str], ...] | Lasso
) -> dict[str, object]:
    """Run ``word`` and decide its acceptance (thesis 8.2)."""
    from automata import Lasso, NondeterminismError
    from rewardmachines.words import format_valuation_word

    base: dict[str, object] = {
        "word": format_valuation_word(word),
        "kind": "lasso" if isinstance(word, Lasso) else "finite",
    }
    falls_off = {
        **base,
        "run": None,
        "accepted": False,
        "reason": "the run falls off the machine (no transition matches)",
    }
    try:
        return _decide(machine, word, base, falls_off)
    except NondeterminismError as error:
        return {**base, "run": None, "accepted": False, "reason": f"the run is not unique: {error}"}


def _decide(
    machine: RewardMachine,
    word: tuple[frozenset[str], ...] | Lasso,
    base: dict[str, object],
    falls_off: dict[str, object],
) -> dict[str, object]:
    from automata import Lasso

    if isinstance(word, Lasso):
        run = machine.lasso_run(word)
        if run is None:
            return falls_off
        inf = sorted((str(u) for u in run.infinity_set()), key=machine.states.index)
        accepted = frozenset(inf) in machine.accepting
        return {
            **base,
            "run": {"prefix": list(run.prefix), "cycle": list(run.cycle)},
            "inf_set": inf,
            "accepted": accepted,
            "reason": "inf-set is in 𝓕" if accepted else "inf-set is not in 𝓕",
        }
    finite = machine.run(word)
    if finite is None:
        return falls_off
    accepted = finite.ends_in_terminal
    return {
        **base,
        "run": list(finite.states),
        "passed_terminal": [
            {"state": u, "step": i} for u, i in zip(finite.passed, finite.passed_at, strict=True)
        ],
        "return": sum(finite.rewards),
        "accepted": accepted,
        "reason": "the last step enters F" if accepted else "the last step does not enter F",
    }


#: A check's text line is cut beyond this many characters (a generated machine's witness
#: runs to thousands); ``--json`` keeps every detail whole.
DETAIL_LIMIT = 500


def _short(detail: str) -> str:
    if len(detail) <= DETAIL_LIMIT:
        return detail
    cut = detail.rfind(" ", 0, DETAIL_LIMIT)  # at a word (a valuation) boundary
    head = detail[: cut if cut > 0 else DETAIL_LIMIT]
    return f"{head} ... ({len(detail):,} characters in all; --json gives them whole)"


def _print_text(report: CheckReport, decision: dict[str, object] | None) -> None:
    print(_describe(report.machine))
    for result in report.results:
        print(f"  {result.status:4s}  {result.name}: {_short(result.detail)}")
    print(
        "well-formed"
        if report.well_formed
        else f"not well-formed: {len(report.failures())} check(s) failed"
    )
    if decision is None:
        return
    print(f"word: {decision['word']}")
    run = decision["run"]
    if run is None:
        print(f"rejected: {decision['reason']}")
        return
    if isinstance(run, dict):
        prefix = " -> ".join(run["prefix"])
        cycle = " -> ".join(run["cycle"])
        print(f"run: {prefix + ' -> ' if prefix else ''}({cycle})^w")
        print("inf-set: {" + ", ".join(decision["inf_set"]) + "}")  # type: ignore[arg-type]
    else:
        print("run: " + " -> ".join(run))  # type: ignore[arg-type]
        passed = decision["passed_terminal"]
        assert isinstance(passed, list)
        if passed:
            events = ", ".join(f"{p['state']} (step {p['step']})" for p in passed)
            print(f"passed terminal states: {events}")
        print(f"return: {decision['return']:g}")
    print(("accepted: " if decision["accepted"] else "rejected: ") + str(decision["reason"]))


def rm_check(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="rm-check",
        description="Check that a reward machine is well-formed and decide acceptance of words. "
        "Exit 0: well-formed (and the word accepted); 1: a check failed or the word is "
        "rejected; 2: unreadable input.",
    )
    parser.add_argument("machine", help="a reward machine file (.rm; .txt: the reference format)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--word",
        help="a finite word '{a,b} {} {c}' or a lasso '{a} ({b} {c})^w' of valuations",
    )
    parser.add_argument("--format", choices=["auto", "dsl", "reference"], default="auto")
    args = parser.parse_args(argv)
    from automata import AutomatonError
    from rewardmachines.checks import check
    from rewardmachines.words import parse_valuation_word

    try:
        machine = load_machine(args.machine, args.format)
        word = (
            parse_valuation_word(args.word, machine.propositions, path="--word")
            if args.word is not None
            else None
        )
        report = check(machine)
        decision = decide_word(machine, word) if word is not None else None
    except (AutomatonError, OSError) as error:
        _report_error(error)
        return EXIT_UNREADABLE
    if args.json:
        payload = report.to_json()
        if decision is not None:
            payload["word"] = decision
        print(json.dumps(payload, indent=2, ensure_ascii=False))
    else:
        _print_text(report, decision)
    ok = report.well_formed and (decision is None or bool(decision["accepted"]))
    return EXIT_OK if ok else EXIT_FAILED


def rm_render(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="rm-render",
        description="Draw a reward machine: F double-circled, δ_f dashed, 𝓕 sets coloured. "
        "Exit 0 on success, 2 when the machine cannot be read or drawn.",
    )
    parser.add_argument("machine", help="a reward machine file (.rm; .txt: the reference format)")
    parser.add_argument(
        "-o", "--output", required=True, help="out.svg, out.png, out.pdf or out.dot"
    )
    parser.add_argument("--full-labels", action="store_true", help="show whole guard formulas")
    parser.add_argument("--format", choices=["auto", "dsl", "reference"], default="auto")
    args = parser.parse_args(argv)
    from automata import AutomatonError

    folder = Path(args.output).parent
    if not folder.is_dir():
        parser.error(f"--output {args.output}: the folder {folder} does not exist")
    try:
        from rewardmachines.render import render

        machine = load_machine(args.machine, args.format)
        path = render(machine, args.output, full_labels=args.full_labels)
    except (AutomatonError, OSError) as error:
        _report_error(error)
        return EXIT_UNREADABLE
    print(f"wrote {path}")
    return EXIT_OK


def _entry(function: object) -> None:
    try:
        code = function()  # type: ignore[operator]
        sys.stdout.flush()
    except KeyboardInterrupt:
        code = 130
    except BrokenPipeError:
        # The reader closed the pipe (`rm-check --json m.rm | head -1`): stop quietly.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    except Exception as error:  # pragma: no cover - defensive
        from rewardmachines.errors import RewardMachineError

        if not isinstance(error, RewardMachineError):
            raise
        _report_error(error)
        code = EXIT_UNREADABLE
    sys.exit(code)


def check_main() -> None:
    _entry(rm_check)


def render_main() -> None:
    _entry(rm_render)
