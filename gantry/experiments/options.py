"""The options of a run: the parsers of ``gantry-train``, ``gantry-eval`` and
``gantry-machine``.

Built with argparse alone: ``--help`` and usage errors answer before numpy, torch,
sympy or the simulator are imported (:mod:`gantry.experiments.training` does the work).
"""

from __future__ import annotations

import argparse

from gantry.experiments.spec import APPROACHES, CELL_HELP, add_arguments

__all__ = ["APPROACHES", "CELL_HELP", "eval_parser", "machine_parser", "train_parser"]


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
    add_arguments(parser)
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
    parser.add_argument(
        "--load-order",
        action="store_true",
        help="the machine also remembers the order in which each stage's stations were "
        "loaded (gantry-train --load-order)",
    )
    return parser
