"""What a training run is: one typed specification, built by ``gantry-train``'s parser and
by sweep files alike, and given to :func:`gantry.experiments.training.train`.

Each field's metadata is its command-line option (flag, help, choices): the parser is
made from it (:func:`add_arguments`), a sweep file's keys and their types are its
fields, and the options a resumed run may not change are its run fields. Light on
purpose: the parsers read it before numpy or torch load.
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from gantry.errors import GantryError
from gantry.experiments.learners import LEARNERS

APPROACHES = ("adjusted", "original", "basic")
CELL_HELP = (
    "the cell: a cell file (TOML, see docs/gantry.md) or a shipped cell's name: thesis, "
    "running-example, three-stations, flow-line, flow-shop, large (default: thesis)"
)
#: The budget fields: exactly one bounds a run (``auto``: at most one).
BUDGETS = ("episodes", "minutes", "actions")


class SpecError(GantryError):
    """A run specification that cannot be trained; the message names the option."""


def _option(help: str | None = None, choices: Callable[[], Any] | None = None) -> dict[str, Any]:
    return {"help": help, "choices": choices}


@dataclass(frozen=True)
class RunSpec:
    """gantry-train's options as data (``dqn``: the DQNConfig fields that ``--set``
    overrides, values already typed)."""

    approach: str = field(default="adjusted", metadata=_option(choices=lambda: APPROACHES))
    cell: str | None = field(default=None, metadata=_option(CELL_HELP))
    preset: str = field(
        default="thesis",
        metadata=_option(
            "adjusted: thesis, fast; original: thesis, origRM1, origRM2; basic: thesis, "
            "basicModel2; every approach: auto, settings that follow from the cell (see "
            "docs/results.md)"
        ),
    )
    crm: str = field(default="thesis", metadata=_option(choices=lambda: ("thesis", "exact")))
    episodes: int | None = field(default=None, metadata=_option())
    minutes: float | None = field(
        default=None, metadata=_option("stop after this much wall-clock time")
    )
    actions: int | None = field(
        default=None,
        metadata=_option(
            "stop with the episode in which the run's actions reach this (the same model "
            "at any speed or load; --preset auto's default: five times its exploration)"
        ),
    )
    seed: int = field(default=0, metadata=_option())
    double_dqn: bool = field(default=False, metadata=_option())
    load_order: bool = field(
        default=False,
        metadata=_option(
            "the reward machine also remembers the order in which each stage's stations "
            "were loaded, which the observation does not show (not for --approach basic)"
        ),
    )
    select: str | None = field(
        default=None,
        metadata=_option(
            "model selection: the thesis's review of training episodes, or the greedy "
            "policy on fixed review episodes (default: the preset's)",
            lambda: ("review", "evaluate"),
        ),
    )
    learner: str = field(
        default="dqn",
        metadata=_option(
            "; ".join(f"{name}: {spec.help}" for name, spec in LEARNERS.items()),
            lambda: list(LEARNERS),
        ),
    )
    dqn: Mapping[str, Any] = field(default_factory=dict, metadata=_option())

    @classmethod
    def from_args(cls, args: argparse.Namespace, dqn: Mapping[str, Any]) -> RunSpec:
        """The spec of parsed gantry-train arguments (``dqn``: its ``--set`` items, typed)."""
        values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if f.name != "dqn"}
        return cls(**values, dqn=dict(dqn))

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> RunSpec:
        """The spec of a sweep point's values (checked by the sweep file's reader)."""
        found: dict[str, Any] = {k: (dict(v) if k == "dqn" else v) for k, v in values.items()}
        return cls(**found)

    @property
    def budget(self) -> RunSpec:
        """Only this spec's budget (what a resumed run may change)."""
        return RunSpec(**{b: getattr(self, b) for b in BUDGETS})


def flag(name: str) -> str:
    """A field's command-line option."""
    return "--set" if name == "dqn" else "--" + name.replace("_", "-")


#: The fields a resumed run keeps from its settings.json (everything but the budget).
RUN_FIELDS = tuple(f.name for f in dataclasses.fields(RunSpec) if f.name not in BUDGETS)


def kinds() -> dict[str, type]:
    """Each field's value type (``int | None`` is ``int``), as sweep files check them."""
    hints = typing.get_type_hints(RunSpec)
    found: dict[str, type] = {}
    for f in dataclasses.fields(RunSpec):
        if f.name == "dqn":
            continue
        hint = hints[f.name]
        if isinstance(hint, types.UnionType):
            hint = next(a for a in typing.get_args(hint) if a is not type(None))
        found[f.name] = hint
    return found


def choices() -> dict[str, Any]:
    """The fields whose values are one of a list, and the list."""
    return {
        f.name: f.metadata["choices"]()
        for f in dataclasses.fields(RunSpec)
        if f.metadata.get("choices") is not None
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """gantry-train's options for the spec's fields (the budgets exclusive)."""
    budget = None
    kind = kinds()
    for f in dataclasses.fields(RunSpec):
        name, meta = f.name, f.metadata
        extra: dict[str, Any] = {}
        if meta.get("help"):
            extra["help"] = meta["help"]
        if meta.get("choices") is not None:
            extra["choices"] = list(meta["choices"]())
        if name == "dqn":
            parser.add_argument(
                "--set",
                action="append",
                default=[],
                metavar="FIELD=VALUE",
                help="override one of the preset's DQNConfig fields (VALUE in JSON: 0.0003, "
                'true, "huber"); repeatable',
            )
        elif kind[name] is bool:
            parser.add_argument(flag(name), action="store_true", **extra)
        elif name in BUDGETS:
            if budget is None:
                budget = parser.add_mutually_exclusive_group()
            budget.add_argument(flag(name), type=kind[name], **extra)
        else:
            default = f.default
            if kind[name] is str and default is None:
                parser.add_argument(flag(name), **extra)
            else:
                parser.add_argument(flag(name), type=kind[name], default=default, **extra)
