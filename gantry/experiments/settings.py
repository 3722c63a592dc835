"""A run's ``settings.json`` as data: :class:`RunSettings`, made once from the run's
:class:`~gantry.experiments.spec.RunSpec` (its preset, options and budget resolved into
one :class:`rl.dqn.DQNConfig`), written when the run starts, and read back, checked, by
``--resume``, ``gantry-eval``, the sweeps and the comparisons."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gantry.experiments.learners import LEARNERS
from gantry.experiments.spec import APPROACHES, SpecError
from gantry.sim.cellfile import run_cell
from gantry.sim.config import CellConfig
from rl.checkpoint import write_text_atomic
from rl.dqn import DQNConfig, check_config

FILE = "settings.json"


@dataclass(frozen=True)
class RunSettings:
    """What a run is, as its folder keeps it."""

    approach: str
    preset: str
    crm: str
    #: every training parameter, the budget (``episodes``, ``actions``) included
    dqn: DQNConfig
    learner: str = "dqn"
    #: the wall-clock budget, if any
    minutes: float | None = None
    #: gantry's part of the auto rule (gantry.experiments.presets): masks without dead ends
    deadlock_guard: bool = False
    #: the machine remembers each stage's load order (gantry.rm.machine.cell_machine)
    load_order: bool = False
    #: the cell file's source and text (None: the thesis's cell)
    cell: Mapping[str, str] | None = None
    #: where the settings were read from, for the messages (not part of the run)
    where: str = field(default=FILE, compare=False, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The layout of settings.json."""
        data: dict[str, Any] = {
            "approach": self.approach,
            "preset": self.preset,
            "crm": self.crm,
            "learner": self.learner,
            "minutes": self.minutes,
            "deadlock_guard": self.deadlock_guard,
            "load_order": self.load_order,
            "dqn": dataclasses.asdict(self.dqn),
        }
        if self.cell is not None:
            data["cell"] = dict(self.cell)
        return data

    def write(self, out: Path) -> None:
        write_text_atomic(out / FILE, json.dumps(self.to_json(), indent=2))

    def cell_config(self) -> CellConfig:
        """The cell the run trains on (read from the kept text, checked again)."""
        return run_cell({"cell": None if self.cell is None else dict(self.cell)}, self.where)

    def with_budget(self, episodes: int, actions: int, minutes: float | None) -> RunSettings:
        """The same run with another budget (a resumed run that is extended)."""
        config = dataclasses.replace(self.dqn, episodes=episodes, actions=actions)
        return dataclasses.replace(self, dqn=config, minutes=minutes)

    @classmethod
    def read(cls, out: Path) -> RunSettings:
        """The settings of the run in ``out``; :class:`SpecError` names the file and
        the key where they cannot be read (older runs lack some keys: their defaults)."""
        path = out / FILE
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise SpecError(f"{path} cannot be read: {error.strerror or error}") from None
        except ValueError as error:
            raise SpecError(f"{path} cannot be read: not JSON ({error})") from None
        return cls.from_json(data, str(path))

    @classmethod
    def from_json(cls, data: Any, where: str = FILE) -> RunSettings:
        """Settings from settings.json's content, checked key by key."""

        def bad(key: str, message: str) -> SpecError:
            return SpecError(f"{where} cannot be read: {key}: {message}")

        if not isinstance(data, dict):
            raise SpecError(f"{where} cannot be read: not a JSON object")
        for key in ("approach", "preset", "dqn"):
            if key not in data:
                raise bad(key, "missing")
        if data["approach"] not in APPROACHES:
            raise bad(
                "approach", f"must be one of {', '.join(APPROACHES)}, not {data['approach']!r}"
            )
        learner = data.get("learner", "dqn")
        if learner not in LEARNERS:
            raise bad("learner", f"must be one of {', '.join(LEARNERS)}, not {learner!r}")
        for key, kinds in (("preset", str), ("crm", str), ("minutes", (int, float, type(None)))):
            if key in data and not isinstance(data[key], kinds):
                raise bad(key, f"not a {getattr(kinds, '__name__', 'number')}: {data[key]!r}")
        for key in ("deadlock_guard", "load_order"):
            if not isinstance(data.get(key, False), bool):
                raise bad(key, f"not true or false: {data[key]!r}")
        if data.get("load_order") and data["approach"] == "basic":
            raise bad("load_order", "the basic approach has no reward machine")
        cell = data.get("cell")
        if cell is not None and not (
            isinstance(cell, dict) and all(isinstance(v, str) for v in cell.values())
        ):
            raise bad("cell", "must hold the cell file's source and text")
        return cls(
            approach=data["approach"],
            preset=data["preset"],
            crm=data.get("crm", "thesis"),
            dqn=_config(data["dqn"], bad),
            learner=learner,
            minutes=data.get("minutes"),
            deadlock_guard=data.get("deadlock_guard", False),
            load_order=data.get("load_order", False),
            cell=cell,
            where=where,
        )


def _config(values: Any, bad: Any) -> DQNConfig:
    if not isinstance(values, dict):
        raise bad("dqn", "not a JSON object")
    known = {f.name for f in dataclasses.fields(DQNConfig)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise bad(f"dqn.{unknown[0]}", "not a DQNConfig field")
    try:
        config = DQNConfig(**values)
        check_config(config)
    except (TypeError, ValueError) as error:
        raise bad("dqn", str(error)) from None
    return config
