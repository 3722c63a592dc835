"""The console entry points, and nothing else: each parses its arguments (``--help``
and usage errors answer before numpy, torch or sympy load) and runs its command's
``main`` through :func:`gantry.cli.run.run_command` (exit codes instead of
tracebacks)."""

from __future__ import annotations

from gantry.cli.run import run_command


def train_cli() -> None:
    from gantry.experiments.options import train_parser

    train_parser().parse_args()  # --help and usage errors end here, at once
    run_command("gantry.experiments.training", "train_main")


def eval_cli() -> None:
    from gantry.experiments.options import eval_parser

    eval_parser().parse_args()
    run_command("gantry.experiments.training", "eval_main")


def machine_cli() -> None:
    from gantry.experiments.options import machine_parser

    machine_parser().parse_args()
    run_command("gantry.cli.machine", "main")


def sim_cli() -> None:
    run_command("gantry.cli.sim", "main")


def compare_cli() -> None:
    run_command("gantry.experiments.compare", "main")


def sweep_cli() -> None:
    run_command("gantry.experiments.sweep", "main")
