"""The gantry cell's configuration: every number of the thesis's cell, and every choice
the thesis leaves open, as a documented field (see docs/gantry.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal

POSITIONS = ("IN", "A", "B", "OUT")
WaitRule = Literal["here", "anywhere", "never"]


class ConfigError(ValueError):
    """An invalid :class:`CellConfig` value; the message names the field."""


@dataclass(frozen=True)
class CellConfig:
    """The production cell of thesis 9.1.2. Times in seconds.

    Thesis values: ``segment_times`` (Table 9.1), ``load_times``/``unload_times``,
    ``interarrival_low``/``interarrival_high``, ``mtbf``, ``mttr``, ``repair_erlang_k``,
    ``wait_timeout``, ``episode_length``. Assumptions (the thesis is silent or
    ambiguous): ``processing_time``, ``error_time``, ``wait_rule``,
    ``first_arrival_random``.
    """

    #: 2: the H-loader of the experiment; 1: the I-loader of the running example.
    grippers: int = 2
    #: Ride times IN-A, A-B, B-OUT; rides are symmetric and add up along the row.
    segment_times: tuple[float, float, float] = (1.95, 2.775, 1.525)
    #: Load and unload times per gripper (gripper 1 first), the same at every position.
    load_times: tuple[float, ...] = (5.8, 6.5)
    unload_times: tuple[float, ...] = (4.8, 5.0)
    #: Inter-arrival times at IN are uniform on [low, high); parts queue without bound.
    interarrival_low: float = 5.0
    interarrival_high: float = 40.0
    #: Assumption: the first part arrives after one inter-arrival time (the cell starts empty).
    first_arrival_random: bool = True
    #: Assumption: deterministic processing time (not given by the thesis).
    processing_time: float = 20.0
    #: Failures: time to failure ~ Exponential(mtbf) of *working* time; repair ~
    #: Erlang(k, mean mttr); the part on a failed station is lost at repair.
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

    def __post_init__(self) -> None:
        if self.grippers not in (1, 2):
            raise ConfigError(
                f"grippers: must be 1 (I-loader) or 2 (H-loader), not {self.grippers!r}"
            )
        for name in ("load_times", "unload_times"):
            value = getattr(self, name)
            if len(value) < self.grippers:
                raise ConfigError(
                    f"{name}: needs one time per gripper ({self.grippers}), got {value!r}"
                )
            object.__setattr__(self, name, tuple(float(v) for v in value[: self.grippers]))
        if len(self.segment_times) != 3:
            raise ConfigError(
                f"segment_times: needs 3 ride times (IN-A, A-B, B-OUT), got {self.segment_times!r}"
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

    def ride_time(self, a: int, b: int) -> float:
        """Ride time between positions ``a`` and ``b`` (indices into POSITIONS)."""
        lo, hi = min(a, b), max(a, b)
        return float(sum(self.segment_times[lo:hi]))

    @property
    def n_actions(self) -> int:
        return 5 + 2 * self.grippers


def _positive(name: str, value: object) -> None:
    if (
        not isinstance(value, int | float)
        or isinstance(value, bool)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ConfigError(f"{name}: must be a positive number, not {value!r}")
