"""Cells as TOML files: read (``load_cell``), validated into a :class:`CellConfig`, and
written (``dump_cell``). Every error names the file, the key and what is allowed.

The shipped cells lie in ``gantry/cells``; ``thesis.toml`` is the default cell. The
format (see docs/gantry.md)::

    name = "thesis"
    failures = true                 # false switches every station's failures off
    [rail]
    positions = ["IN", "A", "B", "OUT"]
    ride_times = [1.95, 2.775, 1.525]   # between neighbours; rides add up
    input = "IN"
    output = "OUT"
    [gantry]
    grippers = 2
    load_times = [5.8, 6.5]
    unload_times = [4.8, 5.0]
    [arrivals]
    interarrival = { uniform = [5.0, 40.0] }
    first_arrival_random = true
    [[stations]]
    name = "A"
    processing = { constant = 20.0 }
    failures = { time_to_failure = { exponential = 570.0 }, repair = { erlang = [2, 30.0] } }
    [[stages]]                      # optional: one stage of every station
    name = "process"
    stations = ["A", "B"]
    [[products]]                    # optional: one product through every stage
    name = "part"
    route = ["process"]
    share = 1.0
    [rewards]                       # optional: thesis Table 9.3
    [episode]
    length = 1200.0
    error_time = 1.0
    wait_rule = "here"
    wait_timeout = 45.0

A distribution is a table with one key: ``constant = v``, ``uniform = [low, high]``,
``triangular = [low, mode, high]``, ``exponential = mean`` or ``erlang = [k, mean]``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from gantry.sim.config import (
    DISTRIBUTIONS,
    CellConfig,
    ConfigError,
    Distribution,
    Failure,
    Product,
    Rewards,
    Stage,
    Station,
    is_number,
)

TOP = {"name", "failures", "rail", "gantry", "arrivals", "stations", "stages", "products",
       "rewards", "episode"}  # fmt: skip
SECTIONS = {
    "rail": {"positions", "ride_times", "input", "output"},
    "gantry": {"grippers", "load_times", "unload_times"},
    "arrivals": {"interarrival", "first_arrival_random"},
    "rewards": {"load_input", "unload_station", "load_station", "deliver"},
    "episode": {"length", "error_time", "wait_rule", "wait_timeout"},
}
REQUIRED = {
    "rail": {"positions", "ride_times"},
    "gantry": {"grippers", "load_times", "unload_times"},
}
STATION_KEYS = {"name", "processing", "failures"}
#: CellConfig's fields as the file names them (for errors the configuration finds).
FILE_KEYS = {
    "grippers": "gantry.grippers",
    "load_times": "gantry.load_times",
    "unload_times": "gantry.unload_times",
    "segment_times": "rail.ride_times",
    "positions": "rail.positions",
    "input": "rail.input",
    "output": "rail.output",
    "first_arrival_random": "arrivals.first_arrival_random",
    "error_time": "episode.error_time",
    "wait_rule": "episode.wait_rule",
    "wait_timeout": "episode.wait_timeout",
    "episode_length": "episode.length",
}


class CellFileError(ConfigError):
    """A cell file that cannot be read or does not describe a valid cell."""


def shipped_cells() -> dict[str, Path]:
    """The cell files that ship with the package: name (file stem) -> path."""
    folder = resources.files("gantry").joinpath("cells")
    return {
        Path(str(f)).stem: Path(str(f))
        for f in sorted(folder.iterdir(), key=lambda f: f.name)
        if f.name.endswith(".toml")
    }


def resolve_cell(name_or_path: str) -> Path:
    """A shipped cell's name (``thesis``, ``flow-shop``, ...) or a file's path."""
    shipped = shipped_cells()
    if name_or_path in shipped:
        return shipped[name_or_path]
    path = Path(name_or_path)
    if not path.exists():
        raise CellFileError(
            f"{name_or_path}: no such cell file, and not a shipped cell ({', '.join(shipped)})"
        )
    return path


def load_cell(source: str | Path) -> CellConfig:
    """The cell a TOML file (or a shipped cell's name) describes."""
    path, text = _read(str(source))
    return parse_cell(text, str(path))


def _read(source: str) -> tuple[Path, str]:
    """The file a cell's name or path stands for, and its text."""
    path = resolve_cell(source)
    try:
        return path, path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise CellFileError(f"{path}: cannot be read: {error}") from None


def parse_cell(text: str, where: str = "<cell>") -> CellConfig:
    """The cell a TOML text describes; ``where`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CellFileError(f"{where}: not valid TOML: {error}") from None
    return _Reader(where).cell(data)


class _Reader:
    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, key: str, message: str) -> CellFileError:
        return CellFileError(f"{self.where}: {key}: {message}")

    def keys(
        self,
        table: Any,
        key: str,
        allowed: set[str],
        required: frozenset[str] | set[str] = frozenset(),
    ) -> None:
        if not isinstance(table, dict):
            raise self.fail(key, f"must be a table, not {table!r}")
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise self.fail(
                f"{key}.{unknown[0]}" if key else unknown[0],
                f"unknown key; allowed: {', '.join(sorted(allowed))}",
            )
        missing = sorted(required - set(table))
        if missing:
            raise self.fail(f"{key}.{missing[0]}" if key else missing[0], "is required")

    def number(self, value: Any, key: str) -> float:
        if not is_number(value):
            raise self.fail(key, f"must be a number, not {value!r}")
        return float(value)

    def numbers(self, value: Any, key: str) -> tuple[float, ...]:
        if not isinstance(value, list):
            raise self.fail(key, f"must be a list of numbers, not {value!r}")
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))

    def names(self, value: Any, key: str) -> tuple[str, ...]:
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(key, f"must be a list of names, not {value!r}")
        return tuple(value)

    def text(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, not {value!r}")
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, not {value!r}")
        return value

    def distribution(self, value: Any, key: str) -> Distribution:
        allowed = ", ".join(DISTRIBUTIONS)
        if not isinstance(value, dict) or len(value) != 1:
            raise self.fail(key, f"must be a table with one key of {allowed}, not {value!r}")
        ((kind, params),) = value.items()
        if kind not in DISTRIBUTIONS:
            raise self.fail(f"{key}.{kind}", f"unknown distribution; allowed: {allowed}")
        numbers = (
            self.numbers(params, f"{key}.{kind}")
            if isinstance(params, list)
            else (self.number(params, f"{key}.{kind}"),)
        )
        try:
            return Distribution(kind, numbers)
        except ConfigError as error:
            raise self.fail(f"{key}.{kind}", str(error).removeprefix(f"{kind}: ")) from None

    def station(self, value: Any, key: str) -> Station:
        self.keys(value, key, STATION_KEYS, {"name", "processing"})
        failure = None
        raw = value.get("failures", False)
        if raw is not False:
            self.keys(raw, f"{key}.failures", {"time_to_failure", "repair"},
                      {"time_to_failure", "repair"})  # fmt: skip
            failure = Failure(
                self.distribution(raw["time_to_failure"], f"{key}.failures.time_to_failure"),
                self.distribution(raw["repair"], f"{key}.failures.repair"),
            )
        return Station(
            self.text(value["name"], f"{key}.name"),
            self.distribution(value["processing"], f"{key}.processing"),
            failure,
        )

    def tables(self, data: dict[str, Any], key: str) -> list[Any]:
        value = data[key]
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(key, f"must be an array of tables ([[{key}]]), not {value!r}")
        return value

    def stages(self, data: dict[str, Any]) -> tuple[Stage, ...]:
        stages = []
        for i, s in enumerate(self.tables(data, "stages")):
            self.keys(s, f"stages[{i}]", {"name", "stations"}, {"name", "stations"})
            stages.append(
                Stage(
                    self.text(s["name"], f"stages[{i}].name"),
                    self.names(s["stations"], f"stages[{i}].stations"),
                )
            )
        return tuple(stages)

    def products(self, data: dict[str, Any]) -> tuple[Product, ...]:
        products = []
        for i, p in enumerate(self.tables(data, "products")):
            self.keys(p, f"products[{i}]", {"name", "route", "share"}, {"name", "route"})
            products.append(
                Product(
                    self.text(p["name"], f"products[{i}].name"),
                    self.names(p["route"], f"products[{i}].route"),
                    self.number(p.get("share", 1.0), f"products[{i}].share"),
                )
            )
        return tuple(products)

    def cell(self, data: dict[str, Any]) -> CellConfig:
        self.keys(data, "", TOP)
        for section, allowed in SECTIONS.items():
            if section in data:
                self.keys(data[section], section, allowed, REQUIRED.get(section, set()))
        self.keys(data, "", TOP, {"rail", "gantry", "stations"})
        rail, gantry = data["rail"], data["gantry"]
        kwargs: dict[str, Any] = {
            "positions": self.names(rail["positions"], "rail.positions"),
            "segment_times": self.numbers(rail["ride_times"], "rail.ride_times"),
            "input": self.text(rail.get("input", "IN"), "rail.input"),
            "output": self.text(rail.get("output", "OUT"), "rail.output"),
        }
        grippers = gantry["grippers"]
        if not isinstance(grippers, int) or isinstance(grippers, bool):
            raise self.fail("gantry.grippers", f"must be 1, 2 or 3, not {grippers!r}")
        kwargs["grippers"] = grippers
        for name in ("load_times", "unload_times"):
            times = self.numbers(gantry[name], f"gantry.{name}")
            if len(times) != grippers:
                raise self.fail(
                    f"gantry.{name}", f"needs one time per gripper ({grippers}), got {list(times)}"
                )
            kwargs[name] = times
        if "name" in data:
            kwargs["name"] = self.text(data["name"], "name")
        if "failures" in data:
            kwargs["failures"] = self.boolean(data["failures"], "failures")
        arrivals = data.get("arrivals", {})
        if "interarrival" in arrivals:
            kwargs["arrival"] = self.distribution(arrivals["interarrival"], "arrivals.interarrival")
        if "first_arrival_random" in arrivals:
            kwargs["first_arrival_random"] = self.boolean(
                arrivals["first_arrival_random"], "arrivals.first_arrival_random"
            )
        kwargs["stations"] = tuple(
            self.station(s, f"stations[{i}]") for i, s in enumerate(self.tables(data, "stations"))
        )
        if "stages" in data:
            kwargs["stages"] = self.stages(data)
        if "products" in data:
            kwargs["products"] = self.products(data)
        if "rewards" in data:
            kwargs["rewards"] = Rewards(
                **{k: self.number(v, f"rewards.{k}") for k, v in data["rewards"].items()}
            )
        episode = data.get("episode", {})
        for key, field in (
            ("length", "episode_length"),
            ("error_time", "error_time"),
            ("wait_timeout", "wait_timeout"),
        ):
            if key in episode:
                kwargs[field] = self.number(episode[key], f"episode.{key}")
        if "wait_rule" in episode:
            kwargs["wait_rule"] = self.text(episode["wait_rule"], "episode.wait_rule")
        try:
            return CellConfig(**kwargs)
        except ConfigError as error:
            field, _, message = str(error).partition(": ")
            head = field.split("[")[0].split(".")[0]
            key = FILE_KEYS.get(head, head) + field[len(head) :]
            raise self.fail(key, message) from None


def run_cell(settings: dict[str, Any], where: str = "settings.json") -> CellConfig:
    """The cell a run trained on, from its settings (runs without one: the default)."""
    cell = settings.get("cell")
    if cell is None:
        return CellConfig()
    if not isinstance(cell, dict) or not isinstance(cell.get("toml"), str):
        raise CellFileError(f"{where}: cell: must hold the cell file's text")
    return parse_cell(cell["toml"], f"{where} (cell {cell.get('source', '?')})")


def cell_settings(source: str) -> tuple[dict[str, str], CellConfig]:
    """What a run's settings keep of ``--cell`` (where it came from and its text, so that
    the run can be evaluated and resumed even if the file changes or goes), and the
    cell: read once, and a bad file is refused before a run folder is made."""
    path, text = _read(source)
    return {"source": source, "toml": text}, parse_cell(text, str(path))


def dump_cell(config: CellConfig) -> str:
    """The TOML text of ``config`` (every value written out); ``parse_cell`` reads it
    back to a configuration with the same layout."""
    lay = config.layout

    def dist(d: Distribution) -> str:
        p = [_num(v) for v in d.params]
        value = p[0] if len(p) == 1 else "[" + ", ".join(p) + "]"
        if d.kind == "erlang":
            value = f"[{int(d.params[0])}, {p[1]}]"
        return f"{{ {d.kind} = {value} }}"

    def strings(values: tuple[str, ...]) -> str:
        return "[" + ", ".join(f'"{v}"' for v in values) + "]"

    def nums(values: tuple[float, ...]) -> str:
        return "[" + ", ".join(_num(v) for v in values) + "]"

    lines = [
        f'name = "{config.name}"',
        f"failures = {str(config.failures).lower()}",
        "",
        "[rail]",
        f"positions = {strings(config.positions)}",
        f"ride_times = {nums(config.segment_times)}",
        f'input = "{config.input}"',
        f'output = "{config.output}"',
        "",
        "[gantry]",
        f"grippers = {config.grippers}",
        f"load_times = {nums(config.load_times)}",
        f"unload_times = {nums(config.unload_times)}",
        "",
        "[arrivals]",
        f"interarrival = {dist(lay.arrival)}",
        f"first_arrival_random = {str(config.first_arrival_random).lower()}",
    ]
    for s in lay.stations:
        lines += ["", "[[stations]]", f'name = "{s.name}"', f"processing = {dist(s.processing)}"]
        if s.failure is not None:
            lines.append(
                f"failures = {{ time_to_failure = {dist(s.failure.time_to_failure)}, "
                f"repair = {dist(s.failure.repair)} }}"
            )
    for stage in lay.stages:
        lines += [
            "",
            "[[stages]]",
            f'name = "{stage.name}"',
            f"stations = {strings(stage.stations)}",
        ]
    for product in lay.products:
        lines += [
            "",
            "[[products]]",
            f'name = "{product.name}"',
            f"route = {strings(product.route)}",
            f"share = {_num(product.share)}",
        ]
    r = lay.rewards
    lines += [
        "",
        "[rewards]",
        f"load_input = {_num(r.load_input)}",
        f"unload_station = {_num(r.unload_station)}",
        f"load_station = {_num(r.load_station)}",
        f"deliver = {_num(r.deliver)}",
        "",
        "[episode]",
        f"length = {_num(config.episode_length)}",
        f"error_time = {_num(config.error_time)}",
        f'wait_rule = "{config.wait_rule}"',
        f"wait_timeout = {_num(config.wait_timeout)}",
    ]
    return "\n".join(lines) + "\n"


def _num(value: float) -> str:
    return repr(float(value))
