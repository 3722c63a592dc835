"""The options of a run: the parsers of ``gantry-train``, ``gantry-eval`` and
``gantry-machine``.

Built with argparse alone: ``--help`` and usage errors answer before numpy, torch,
sympy or the simulator are imported (:mod:`gantry.experiments.training` does the work).
"""

from __future__ import annotations

import argparse

from gantry.experiments.learners import LEARNERS

APPROACHES = ("adjusted", "original", "basic")
CELL_HELP = (
    "the cell: a cell file (TOML, see docs/gantry.md) or a shipped cell's name: thesis, "
    "running-example, three-stations, flow-line, flow-shop, large (default: thesis)"
)


def extra_missing(option: str, module: str, extra: str) -> str | None:
    """Why ``option`` cannot work here (``module`` of the optional ``extra`` is not
    installed), or ``None``."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        return f"{option} needs the optional extra: pip install 'omega-rm[{extra}]'"
    return None


def train_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gantry-train", description="Train an approach on the cell.", allow_abbrev=False
    )
    parser.add_argument("--approach", choices=APPROACHES, default="adjusted")
    parser.add_argument("--cell", help=CELL_HELP)
    parser.add_argument(
        "--preset",
        default="thesis",
        help="adjusted: thesis, fast; original: thesis, origRM1, origRM2; basic: thesis, "
        "basicModel2; every approach: auto, settings that follow from the cell (see "
        "docs/results.md)",
    )
    parser.add_argument("--crm", choices=["thesis", "exact"], default="thesis")
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument("--episodes", type=int)
    budget.add_argument("--minutes", type=float, help="stop after this much wall-clock time")
    budget.add_argument(
        "--actions",
        type=int,
        help="stop with the episode in which the run's actions reach this (the same model "
        "at any speed or load; --preset auto's default: five times its exploration)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--double-dqn", action="store_true")
    parser.add_argument(
        "--select",
        choices=["review", "evaluate"],
        help="model selection: the thesis's review of training episodes, or the greedy "
        "policy on fixed review episodes (default: the preset's)",
    )
    parser.add_argument(
        "--learner",
        choices=list(LEARNERS),
        default="dqn",
        help="; ".join(f"{name}: {spec.help}" for name, spec in LEARNERS.items()),
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one of the preset's DQNConfig fields (VALUE in JSON: 0.0003, true, "
        '"huber"); repeatable',
    )
    parser.add_argument("--out", required=True)
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue from --out's checkpoint, with its settings (a new --episodes or "
        "--minutes may extend it)",
    )
    parser.add_argument(
        "--tensorboard",
        action="store_true",
        help="also log each episode to OUT/tensorboard (needs omega-rm[tensorboard]); "
        "metrics.jsonl stays the record",
    )
    return parser


def eval_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gantry-eval",
        description="Evaluate a trained application model beside the baselines, on the same "
        "episodes.",
    )
    parser.add_argument("dir")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--hours", type=float, default=10.0)
    parser.add_argument(
        "--full-information",
        action="store_true",
        help="also play the full-information optimum (it sees the hidden state: an upper "
        "bound, not a rule; solved in a minute or two the first time, then cached)",
    )
    return parser


def machine_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gantry-machine",
        description="Write the reward machine generated for a cell as a .rm file "
        "(check it with rm-check, draw it with rm-render).",
    )
    parser.add_argument("cell", help=CELL_HELP.removeprefix("the cell: "))
    parser.add_argument("-o", "--output", help="the .rm file to write (default: print it)")
    parser.add_argument("--force", action="store_true", help="replace an existing --output")
    return parser
