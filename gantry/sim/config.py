"""The gantry cell's configuration: every number of the thesis's cell, and every choice
the thesis leaves open, as a documented field (see docs/gantry.md).

A :class:`CellConfig` describes any cell of its kind: positions along one rail, an input
and an output conveyor, stations grouped into stages (one stage of two stations is the
thesis's cell; several stages make a flexible flow shop), product types with their
routes through the stages, and a gantry with 1 to 3 grippers. Left out, ``stations``,
``stages`` and ``products`` default to the thesis's: one station per position between
the conveyors, described by the shorthand fields ``processing_time``, ``mtbf``,
``mttr`` and ``repair_erlang_k``, all in one stage, one product. :attr:`CellConfig.layout`
is the compiled form the simulator runs on. Cells are also read from TOML files
(:mod:`gantry.sim.cellfile`).
"""

from __future__ import annotations

import functools
import math
import random
import re
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Literal, TypeGuard

from gantry.errors import GantryError

POSITIONS = ("IN", "A", "B", "OUT")
WaitRule = Literal["here", "anywhere", "never"]
NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
MAX_GRIPPERS = 3


class ConfigError(GantryError):
    """An invalid :class:`CellConfig` value; the message names the field."""


DISTRIBUTIONS = {"constant": 1, "uniform": 2, "triangular": 3, "exponential": 1, "erlang": 2}


@dataclass(frozen=True)
class Distribution:
    """A duration's distribution: ``constant(v)``, ``uniform(low, high)``,
    ``triangular(low, mode, high)``, ``exponential(mean)`` or ``erlang(k, mean)``."""

    kind: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.kind not in DISTRIBUTIONS:
            raise ConfigError(f"must be one of {', '.join(DISTRIBUTIONS)}, not {self.kind!r}")
        params = tuple(self.params)
        if len(params) != DISTRIBUTIONS[self.kind]:
            raise ConfigError(
                f"{self.kind} takes {DISTRIBUTIONS[self.kind]} number(s), got {list(params)!r}"
            )
        for v in params:
            if not is_number(v) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"{self.kind}: needs finite non-negative numbers, not {v!r}")
        if self.kind == "uniform" and not params[0] < params[1]:
            raise ConfigError(f"uniform: needs low < high, got {list(params)!r}")
        if self.kind == "triangular" and not params[0] <= params[1] <= params[2]:
            raise ConfigError(f"triangular: needs low <= mode <= high, got {list(params)!r}")
        if self.kind == "triangular" and params[0] == params[2]:
            raise ConfigError(f"triangular: needs low < high, got {list(params)!r}")
        if self.kind == "erlang" and (params[0] != int(params[0]) or params[0] < 1):
            raise ConfigError(f"erlang: k must be a positive integer, not {params[0]!r}")
        if self.kind in ("exponential", "erlang") and params[-1] <= 0:
            raise ConfigError(f"{self.kind}: the mean must be positive, not {params[-1]!r}")
        object.__setattr__(self, "params", tuple(float(v) for v in params))

    @classmethod
    def constant(cls, value: float) -> Distribution:
        return cls("constant", (value,))

    @classmethod
    def uniform(cls, low: float, high: float) -> Distribution:
        return cls("uniform", (low, high))

    @classmethod
    def exponential(cls, mean: float) -> Distribution:
        return cls("exponential", (mean,))

    @classmethod
    def erlang(cls, k: int, mean: float) -> Distribution:
        return cls("erlang", (k, mean))

    def sample(self, rng: random.Random) -> float:
        # The draws (and their order) are the thesis cell's: same seed, same trajectory.
        p = self.params
        if self.kind == "constant":
            return p[0]
        if self.kind == "uniform":
            return p[0] + (p[1] - p[0]) * rng.random()
        if self.kind == "triangular":
            return rng.triangular(p[0], p[2], p[1])
        if self.kind == "exponential":
            return rng.expovariate(1.0 / p[0])
        k = int(p[0])
        rate = k / p[1]
        return sum(rng.expovariate(rate) for _ in range(k))

    @property
    def mean(self) -> float:
        p = self.params
        if self.kind == "uniform":
            return (p[0] + p[1]) / 2
        if self.kind == "triangular":
            return sum(p) / 3
        return p[-1]

    @property
    def low(self) -> float:
        """The least value it takes (0 for exponential and Erlang)."""
        return self.params[0] if self.kind in ("constant", "uniform", "triangular") else 0.0

    def __str__(self) -> str:
        numbers = ", ".join(f"{v:g}" for v in self.params)
        return f"{self.kind}({numbers})"


@dataclass(frozen=True)
class Failure:
    """Failures of a station: time to failure over *working* time, and repair time."""

    time_to_failure: Distribution
    repair: Distribution


@dataclass(frozen=True)
class Station:
    """A station at the position of its name; ``failure=None``: it never fails."""

    name: str
    processing: Distribution
    failure: Failure | None = None


@dataclass(frozen=True)
class Stage:
    """One operation, done by any one of ``stations``."""

    name: str
    stations: tuple[str, ...]


@dataclass(frozen=True)
class Product:
    """A product type: its route (stage names, in the stages' order) and its share of
    the arrivals (relative to the other products')."""

    name: str
    route: tuple[str, ...]
    share: float = 1.0


@dataclass(frozen=True)
class Rewards:
    """The rewards of thesis Table 9.3, per kind of action."""

    load_input: float = 1.0
    unload_station: float = 2.0
    load_station: float = 1.0
    deliver: float = 5.0


@dataclass(frozen=True)
class CellConfig:
    """A production cell; the defaults are the cell of thesis 9.1.2. Times in seconds.

    Thesis values: ``segment_times`` (Table 9.1), ``load_times``/``unload_times``,
    ``interarrival_low``/``interarrival_high``, ``mtbf``, ``mttr``, ``repair_erlang_k``,
    ``wait_timeout``, ``episode_length``. Assumptions (the thesis is silent or
    ambiguous): ``processing_time``, ``error_time``, ``wait_rule``,
    ``first_arrival_random``.
    """

    #: 2: the H-loader of the experiment; 1: the I-loader of the running example; up to 3.
    grippers: int = 2
    #: Ride times between neighbouring positions; rides are symmetric and add up along
    #: the row.
    segment_times: tuple[float, ...] = (1.95, 2.775, 1.525)
    #: Load and unload times per gripper (gripper 1 first), the same at every position.
    load_times: tuple[float, ...] = (5.8, 6.5)
    unload_times: tuple[float, ...] = (4.8, 5.0)
    #: Inter-arrival times at IN are uniform on [low, high) (unless ``arrival`` is
    #: given); parts queue without bound.
    interarrival_low: float = 5.0
    interarrival_high: float = 40.0
    #: Assumption: the first part arrives after one inter-arrival time (the cell starts empty).
    first_arrival_random: bool = True
    #: Assumption: deterministic processing time (not given by the thesis).
    processing_time: float = 20.0
    #: Failures: time to failure ~ Exponential(mtbf) of *working* time; repair ~
    #: Erlang(k, mean mttr); the part on a failed station is lost at repair. ``False``
    #: switches every station's failures off.
    failures: bool = True
    mtbf: float = 570.0
    mttr: float = 30.0
    repair_erlang_k: int = 2
    #: Assumption: an error changes nothing but the clock, which advances this long.
    error_time: float = 1.0
    #: When waiting is an error. "here" (default): a load or unload is possible at the
    #: current position; "anywhere": possible at some position; "never".
    wait_rule: WaitRule = "here"
    #: A wait ends at the next observable change made by the cell, at the latest after this.
    wait_timeout: float = 45.0
    #: Simulated seconds per episode (a truncation: the task itself never ends).
    episode_length: float = 1200.0
    #: The positions along the rail, in order, and which are the conveyors.
    positions: tuple[str, ...] = POSITIONS
    input: str = "IN"
    output: str = "OUT"
    #: Stations, stages and products; None: the thesis's (see the module docstring).
    stations: tuple[Station, ...] | None = None
    stages: tuple[Stage, ...] | None = None
    products: tuple[Product, ...] | None = None
    #: The inter-arrival distribution; None: uniform(interarrival_low, interarrival_high).
    arrival: Distribution | None = None
    rewards: Rewards = Rewards()
    #: A name for reports (the cell file's ``name``).
    name: str = "thesis"

    def __post_init__(self) -> None:
        if not isinstance(self.grippers, int) or not 1 <= self.grippers <= MAX_GRIPPERS:
            raise ConfigError(
                f"grippers: must be 1 (I-loader), 2 (H-loader) or {MAX_GRIPPERS}, "
                f"not {self.grippers!r}"
            )
        for name in ("load_times", "unload_times"):
            value = getattr(self, name)
            if len(value) < self.grippers:
                raise ConfigError(
                    f"{name}: needs one time per gripper ({self.grippers}), got {value!r}"
                )
            object.__setattr__(self, name, tuple(float(v) for v in value[: self.grippers]))
        for name in ("positions", "segment_times"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if len(self.segment_times) != len(self.positions) - 1:
            raise ConfigError(
                f"segment_times: needs {len(self.positions) - 1} ride times, one between "
                f"each two neighbouring positions of {list(self.positions)}, "
                f"got {self.segment_times!r}"
            )
        numbers = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in ("segment_times", "load_times", "unload_times"):
            for v in numbers[name]:
                _positive(name, v)
        for name in (
            "processing_time",
            "error_time",
            "wait_timeout",
            "episode_length",
            "mtbf",
            "mttr",
        ):
            _positive(name, numbers[name])
        _positive("interarrival_high", self.interarrival_high)
        if not (0 <= self.interarrival_low < self.interarrival_high):
            raise ConfigError(
                "interarrival_low: must be in [0, interarrival_high), "
                f"got {self.interarrival_low!r}"
            )
        if not isinstance(self.repair_erlang_k, int) or self.repair_erlang_k < 1:
            raise ConfigError(
                f"repair_erlang_k: must be a positive int, not {self.repair_erlang_k!r}"
            )
        if self.wait_rule not in ("here", "anywhere", "never"):
            raise ConfigError(
                f"wait_rule: must be 'here', 'anywhere' or 'never', not {self.wait_rule!r}"
            )
        for name in ("load_input", "unload_station", "load_station", "deliver"):
            value = getattr(self.rewards, name)
            if not is_number(value) or not math.isfinite(value):
                raise ConfigError(f"rewards.{name}: must be a finite number, not {value!r}")
        object.__setattr__(self, "_layout", Layout(self))

    @property
    def layout(self) -> Layout:
        """The compiled cell (positions, stations, stages, products, contents)."""
        layout: Layout = self.__dict__["_layout"]
        return layout

    def ride_time(self, a: int, b: int) -> float:
        """Ride time between positions ``a`` and ``b`` (indices into ``positions``)."""
        return self.layout.ride[a][b]

    @property
    def n_actions(self) -> int:
        return len(self.positions) + 1 + 2 * self.grippers


class Layout:
    """A cell compiled for the simulator: integer indices for positions, stations,
    stages, products and gripper contents.

    Contents: 0 is an empty gripper; then, product by product, one content per number of
    stages done, from 0 (unprocessed) to the route's length (processed, to deliver). In
    the thesis's cell these are 0 empty, 1 unprocessed, 2 processed.
    """

    def __init__(self, config: CellConfig) -> None:
        c = config
        self._rail(c)
        self._stations(c)
        self._stages(c)
        self._products(c)
        self._contents()
        self.arrival = (
            c.arrival
            if c.arrival is not None
            else Distribution.uniform(c.interarrival_low, c.interarrival_high)
        )
        seg = c.segment_times
        self.ride = tuple(
            tuple(float(sum(seg[min(a, b) : max(a, b)])) for b in range(len(seg) + 1))
            for a in range(len(seg) + 1)
        )
        self.failures = c.failures
        self.rewards = c.rewards
        n = len(c.positions)
        self.n_moves = n
        self.grippers = c.grippers

    def _rail(self, c: CellConfig) -> None:
        self.positions = c.positions
        _names("positions", c.positions)
        for field in ("input", "output"):
            if getattr(c, field) not in c.positions:
                raise ConfigError(
                    f"{field}: must be one of the positions {list(c.positions)}, "
                    f"not {getattr(c, field)!r}"
                )
        if c.input == c.output:
            raise ConfigError(f"output: must differ from input ({c.input!r})")
        self.input = c.positions.index(c.input)
        self.output = c.positions.index(c.output)

    def _stations(self, c: CellConfig) -> None:
        stations = c.stations
        if stations is None:
            failure = Failure(
                Distribution.exponential(c.mtbf), Distribution.erlang(c.repair_erlang_k, c.mttr)
            )
            stations = tuple(
                Station(p, Distribution.constant(c.processing_time), failure)
                for p in c.positions
                if p not in (c.input, c.output)
            )
        else:
            shorthand = CellConfig.__dataclass_fields__
            for name in ("processing_time", "mtbf", "mttr", "repair_erlang_k"):
                if getattr(c, name) != shorthand[name].default:
                    raise ConfigError(
                        f"{name}: describes the default stations; with stations given, "
                        "set it per station"
                    )
        stations = tuple(stations)
        if not stations:
            raise ConfigError("stations: a cell needs at least one station")
        names = [s.name for s in stations]
        for i, s in enumerate(stations):
            if not isinstance(s, Station):
                raise ConfigError(f"stations[{i}]: must be a Station, not {s!r}")
            if s.name in (c.input, c.output) or s.name not in c.positions:
                raise ConfigError(
                    f"stations[{i}].name: must be a position other than the conveyors, "
                    f"not {s.name!r}"
                )
            if names.count(s.name) > 1:
                raise ConfigError(f"stations[{i}].name: {s.name!r} is given twice")
        missing = [p for p in c.positions if p not in (c.input, c.output) and p not in names]
        if missing:
            raise ConfigError(f"stations: positions {missing} have no station")
        self.stations = stations
        self.station_names = tuple(names)
        self.station_at = tuple(names.index(p) if p in names else -1 for p in c.positions)
        self.station_position = tuple(c.positions.index(n) for n in names)

    def _stages(self, c: CellConfig) -> None:
        names, stations = list(self.station_names), self.stations
        stages = c.stages if c.stages is not None else (Stage("process", tuple(names)),)
        stages = tuple(stages)
        if not stages:
            raise ConfigError("stages: a cell needs at least one stage")
        stage_names = [s.name for s in stages]
        _names("stages", stage_names, ".name")
        stage_of = [-1] * len(stations)
        for k, stage in enumerate(stages):
            if not stage.stations:
                raise ConfigError(f"stages[{k}].stations: a stage needs at least one station")
            for name in stage.stations:
                if name not in names:
                    raise ConfigError(
                        f"stages[{k}].stations: {name!r} is not a station; the stations are {names}"
                    )
                if stage_of[names.index(name)] >= 0:
                    raise ConfigError(f"stages[{k}].stations: station {name!r} is in two stages")
                stage_of[names.index(name)] = k
        unused = [names[i] for i, k in enumerate(stage_of) if k < 0]
        if unused:
            raise ConfigError(f"stages: stations {unused} are in no stage")
        self.stages = stages
        self.stage_names = tuple(stage_names)
        self.station_stage = tuple(stage_of)

    def _products(self, c: CellConfig) -> None:
        stage_names = list(self.stage_names)
        products = c.products if c.products is not None else (Product("part", tuple(stage_names)),)
        products = tuple(products)
        if not products:
            raise ConfigError("products: a cell needs at least one product")
        _names("products", [p.name for p in products], ".name")
        for k, product in enumerate(products):
            if not product.route:
                raise ConfigError(f"products[{k}].route: needs at least one stage")
            for step in product.route:
                if step not in stage_names:
                    raise ConfigError(
                        f"products[{k}].route: {step!r} is not a stage; the stages are "
                        f"{stage_names}"
                    )
            order = [stage_names.index(s) for s in product.route]
            if order != sorted(set(order)):
                raise ConfigError(
                    f"products[{k}].route: must follow the stages' order without repeats "
                    f"({stage_names}), got {list(product.route)}"
                )
            if not is_number(product.share) or not (0 < product.share < math.inf):
                raise ConfigError(
                    f"products[{k}].share: must be a positive number, not {product.share!r}"
                )
        self.products = products
        total = sum(p.share for p in products)
        if not math.isclose(total, 1.0, abs_tol=1e-9):
            terms = " + ".join(f"{p.share:g}" for p in products)
            raise ConfigError(f"products: the shares must sum to 1, not {total:g} ({terms})")
        shares, running = [], 0.0
        for product in products:
            running += product.share / total
            shares.append(running)
        self.cumulative_shares = tuple(shares)

    def _contents(self) -> None:
        products, stage_names = self.products, list(self.stage_names)
        stage_of, stations = self.station_stage, self.stations
        # Contents: (product, stages done); index 0 is "empty".
        contents: list[tuple[int, int]] = [(-1, 0)]
        for k, product in enumerate(products):
            contents += [(k, done) for done in range(len(product.route) + 1)]
        self.contents = tuple(contents)
        self.start_content = tuple(contents.index((k, 0)) for k in range(len(products)))
        self.next_stage = tuple(
            -1
            if p < 0 or done == len(products[p].route)
            else stage_names.index(products[p].route[done])
            for p, done in contents
        )
        self.finished = tuple(p >= 0 and done == len(products[p].route) for p, done in contents)
        self.processed = tuple(
            c_ + 1 if self.next_stage[c_] >= 0 else c_ for c_ in range(len(contents))
        )
        single = len(products) == 1
        self.content_names = ("empty", *(self._content_name(p, d, single) for p, d in contents[1:]))
        # The part on a completed station is the content it is picked up as.
        self.station_products = tuple(
            tuple(k for k, p in enumerate(products) if stage_names[stage_of[i]] in p.route)
            for i in range(len(stations))
        )
        self.station_contents = tuple(
            tuple(
                contents.index((k, products[k].route.index(stage_names[stage_of[i]]) + 1))
                for k in self.station_products[i]
            )
            for i in range(len(stations))
        )

    def product_of_content(self, name: str) -> int:
        """The product index of a content name (-1: empty or none)."""
        if not name or name == "empty":
            return -1
        return self.contents[self.content_names.index(name)][0]

    def _content_name(self, product: int, done: int, single: bool) -> str:
        route = self.products[product].route
        if done == 0:
            state = "unprocessed"
        elif done == len(route):
            state = "processed"
        else:
            state = f"after {route[done - 1]}"
        return state if single else f"{self.products[product].name} {state}"

    @functools.cached_property
    def is_thesis_shaped(self) -> bool:
        """IN, two stations, OUT in a row, one stage, one product, two grippers: what the
        scripted thesis policy and the probe states assume."""
        return (
            self.grippers == 2
            and len(self.positions) == 4
            and (self.input, self.output) == (0, 3)
            and len(self.stations) == 2
            and len(self.stages) == 1
            and len(self.products) == 1
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Layout) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _key(self) -> tuple[object, ...]:
        return (
            self.positions,
            self.input,
            self.output,
            self.stations,
            self.stages,
            tuple((p.name, p.route, p.share) for p in self.products),
            self.arrival,
            self.ride,
            self.failures,
            self.rewards,
        )


def _names(field: str, names: Sequence[object], item: str = "") -> None:
    """Every one of ``names`` a name (they become propositions and labels), none twice."""
    for i, name in enumerate(names):
        if not isinstance(name, str) or not NAME.match(name):
            raise ConfigError(
                f"{field}[{i}]{item}: must be a name (letters, digits, _), not {name!r}"
            )
    if len(set(names)) != len(names):
        raise ConfigError(f"{field}: names must differ, got {list(names)}")


def is_number(value: object) -> TypeGuard[int | float]:
    """An int or a float, not a bool."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _positive(name: str, value: object) -> None:
    if not is_number(value) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name}: must be a positive number, not {value!r}")
