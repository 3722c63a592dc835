"""The main job in small, on built-in defaults: the automata core; the thesis's reward
machines checked, decided and drawn; the adjusted approach trained from scratch on the
gantry cell (or ``DEMO_CELL``: a shipped cell's name or a cell file) with preset
``auto`` for its budget in actions (``DEMO_ACTIONS``, default the preset's: 150,000 on
the thesis's cell, the same model at any speed or load; or ``DEMO_MINUTES`` of wall clock)
and compared, paired on the same episodes, with the greedy rule and the optimal cycle.
Outputs go to ``out/``.

Run with ``make demo``.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

from automata import (
    Buchi,
    DeterministicOmegaAutomaton,
    Muller,
    NondeterministicOmegaAutomaton,
    parse_lasso,
    write_hoa,
)
from rewardmachines import builtin, check, parse_valuation_word
from rewardmachines.cli import decide_word
from rewardmachines.render import has_dot, render


def automata_tour() -> None:
    # (a+b)* b^ω — "eventually only b" — as a deterministic Muller automaton ...
    muller = DeterministicOmegaAutomaton(
        states={"last_a", "last_b"},
        alphabet={"a", "b"},
        transitions={
            "last_a": {"a": "last_a", "b": "last_b"},
            "last_b": {"a": "last_a", "b": "last_b"},
        },
        initial="last_a",
        condition=Muller([{"last_b"}]),
    )
    # ... and as a nondeterministic Büchi automaton that guesses when the b's begin.
    nba = NondeterministicOmegaAutomaton(
        states={"wait", "bs"},
        alphabet={"a", "b"},
        transitions={"wait": {"a": {"wait"}, "b": {"wait", "bs"}}, "bs": {"b": {"bs"}}},
        initial={"wait"},
        condition=Buchi({"bs"}),
    )
    print("(a+b)* b^ω as a deterministic Muller and a nondeterministic Büchi automaton")
    for text in ["a b (b)^w", "(a b)^w", "b b (a)^w", "(b)^w"]:
        word = parse_lasso(text)
        print(
            f"  {text:12s} Muller: {muller.accepts(word)!s:5s}  Büchi: {nba.accepts(word)!s:5s}"
            f"  run inf-set: {sorted(muller.inf_set(word) or ())}"
        )

    witness = muller.find_accepted()
    print(f"emptiness check: witness {witness} (accepted: {witness and muller.accepts(witness)})")
    complement = muller.complement()
    print(f"complement accepts (a b)^w: {complement.accepts(parse_lasso('(a b)^w'))}")

    parity = muller.to_parity()
    rabin = muller.to_rabin()
    print(
        f"conversions: parity (LAR) has {len(parity.states)} states, "
        f"Rabin {len(rabin.condition.pairs)} pair(s)"  # type: ignore[attr-defined]
    )
    print("\nHOA (v1) of the Muller automaton:\n")
    print(write_hoa(muller, name="eventually always b"))


def reward_machines(out: Path) -> None:
    for name in (
        "running-example-episodic",
        "running-example-continuing",
        "running-example",
        "gantry",
    ):
        machine = builtin(name)
        report = check(machine)
        failed = [r.name for r in report.failures()]
        verdict = "well-formed" if report.well_formed else f"FAILED {failed}"
        print(f"rm-check {name}: {machine.kind}, {len(machine.transitions)} transitions: {verdict}")
    gantry = builtin("gantry")
    word = parse_valuation_word(
        "({filled_unprocessed(g1),empty(g2)} {empty(g1),empty(g2)} "
        "{filled_processed(g1),empty(g2)} {empty(g1),finished(g1),empty(g2)})^w",
        gantry.propositions,
    )
    decision = decide_word(gantry, word)
    print(
        "gantry machine, gripper 1 alone loading, unloading, loading and delivering forever: "
        f"accepted={decision['accepted']}"
    )
    print(f"  inf-set: {decision['inf_set']} ({decision['reason']}: 𝓕 asks for all nine)")
    witness = check(gantry).result("language non-empty").witness
    print(f"  an accepted lasso has a cycle of {len(witness.cycle)} valuations")  # type: ignore[attr-defined]
    suffix = ".svg" if has_dot() else ".dot"
    for name in ("running-example", "gantry"):
        path = render(builtin(name), out / f"{name}{suffix}")
        print(f"drew {path}")


def demo_budget() -> list[str]:
    """gantry-train's budget: ``DEMO_ACTIONS`` (a positive integer), ``DEMO_MINUTES``
    (a positive number) or neither (the auto preset's own budget in actions)."""
    actions, minutes = os.environ.get("DEMO_ACTIONS", ""), os.environ.get("DEMO_MINUTES", "")
    if actions and minutes:
        raise SystemExit("error: set DEMO_ACTIONS or DEMO_MINUTES, not both")
    if actions:
        if not actions.isdigit() or int(actions) < 1:
            raise SystemExit(f"error: DEMO_ACTIONS must be a positive integer, not {actions!r}")
        return ["--actions", actions]
    if minutes:
        try:
            value = float(minutes)
        except ValueError:
            value = math.nan
        if not 0 < value < math.inf:
            raise SystemExit(
                f"error: DEMO_MINUTES must be a positive number of minutes, not {minutes!r}"
            )
        return ["--minutes", minutes]
    return []


def demo_cell() -> str | None:
    """``DEMO_CELL`` (default: the thesis's cell): a shipped cell's name or a cell file."""
    text = os.environ.get("DEMO_CELL", "")
    if not text:
        return None
    from gantry.sim.cellfile import load_cell
    from gantry.sim.config import ConfigError

    try:
        load_cell(text)
    except ConfigError as error:
        raise SystemExit(f"error: DEMO_CELL: {error}") from None
    return text


def gantry_training(out: Path) -> None:
    from gantry.experiments.training import eval_main, train_main

    budget = demo_budget()
    cell = demo_cell()
    run = out / ("demo-adjusted" if cell is None else f"demo-adjusted-{Path(cell).stem}")
    if run.exists():
        print(f"replacing {run} from the last demo (each demo trains from scratch)")
        shutil.rmtree(run)
    where = "the thesis's cell" if cell is None else f"the cell {cell}"
    told = " ".join(budget[1:]) + (" actions" if "--actions" in budget else " minute(s)")
    print(
        f"== training the adjusted approach from scratch on {where}, preset auto, "
        f"{told if budget else 'its budget in actions'} =="
    )
    argv = ["--approach", "adjusted", "--preset", "auto", *budget, "--seed", "0"]
    if cell is not None:
        argv += ["--cell", cell]
    code = train_main([*argv, "--out", str(run)])
    if code:
        raise SystemExit(code)
    print("== the application model beside the baselines (greedy, and where the cell has")
    print("   them the optimal cycle and the thesis's cycle) ==")
    print("   (the same 100 validation episodes and long runs for every policy)")
    eval_main([str(run)])


def main() -> None:
    demo_budget()  # bad settings end the demo before any work
    demo_cell()
    out = Path("out")
    out.mkdir(exist_ok=True)
    automata_tour()
    print("== reward machines ==")
    reward_machines(out)
    gantry_training(out)
    print(f"\noutputs are in {out.resolve()}: diagrams, demo-adjusted/ (metrics.jsonl,")
    print("checkpoint.pt, application_model.pt, evaluation.json)")


if __name__ == "__main__":
    main()
