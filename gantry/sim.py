"""Run baseline policies on the cell and summarise them (``gantry-sim``)."""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

from gantry.cell import GantryCell
from gantry.config import CellConfig, ConfigError
from gantry.policies import POLICIES, make_policy


@dataclass(frozen=True)
class EpisodeStats:
    throughput_per_hour: float
    actions: int
    errors: int
    failures: int
    delivered: int


def run_episode(config: CellConfig, policy_name: str, seed: int) -> EpisodeStats:
    """One episode of ``config.episode_length`` seconds; same seed, same result."""
    cell = GantryCell(config, seed=seed)
    policy = make_policy(policy_name, seed)
    actions = errors = 0
    while True:
        outcome = cell.step(policy(cell))
        actions += 1
        errors += outcome.error > 0
        if outcome.truncated:
            break
    return EpisodeStats(
        throughput_per_hour=cell.delivered * 3600.0 / config.episode_length,
        actions=actions,
        errors=errors,
        failures=cell.failure_count,
        delivered=cell.delivered,
    )


def summarise(episodes: Sequence[EpisodeStats]) -> dict[str, tuple[float, float]]:
    def mean_sd(values: list[float]) -> tuple[float, float]:
        return statistics.fmean(values), statistics.pstdev(values) if len(values) > 1 else 0.0

    return {
        "throughput per hour": mean_sd([e.throughput_per_hour for e in episodes]),
        "actions per episode": mean_sd([float(e.actions) for e in episodes]),
        "errors per episode": mean_sd([float(e.errors) for e in episodes]),
        "failures per episode": mean_sd([float(e.failures) for e in episodes]),
    }


class _Progress:
    """A one-line progress bar on stderr, shown only when the run takes a while."""

    def __init__(self, total: int) -> None:
        self.total, self.start, self.shown = total, time.monotonic(), False

    def update(self, done: int, throughput: float) -> None:
        elapsed = time.monotonic() - self.start
        if elapsed < 1.0 or not sys.stderr.isatty():
            return
        width = 30
        filled = int(width * done / self.total)
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} episodes, "
            f"mean throughput {throughput:6.1f}/h"
        )
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="gantry-sim", description="Run a baseline policy on the gantry cell."
    )
    parser.add_argument("--policy", choices=sorted(POLICIES), default="greedy")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0, help="episode i uses seed + i")
    parser.add_argument("--hours", type=float, help="episode length in hours (default 20 minutes)")
    parser.add_argument("--no-failures", action="store_true", help="stations never fail")
    parser.add_argument("--grippers", type=int, choices=[1, 2], default=2)
    parser.add_argument(
        "--bound", action="store_true", help="print the exact throughput bound without failures"
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    try:
        config = CellConfig(grippers=args.grippers, failures=not args.no_failures)
        if args.hours is not None:
            config = dataclasses.replace(config, episode_length=args.hours * 3600.0)
    except ConfigError as error:
        parser.error(str(error))
    if args.bound:
        from gantry.bound import throughput_bound

        bound = throughput_bound(dataclasses.replace(config, failures=False))
        print(
            f"throughput bound without failures: {bound.parts_per_hour:.2f} parts/h "
            f"({bound.cycle_deliveries} parts per {bound.cycle_seconds:.3f} s cycle of "
            f"{len(bound.cycle)} actions; {bound.states} states searched)"
        )
    progress = _Progress(args.episodes)
    results: list[EpisodeStats] = []
    for i in range(args.episodes):
        results.append(run_episode(config, args.policy, args.seed + i))
        progress.update(i + 1, statistics.fmean(e.throughput_per_hour for e in results))
    progress.close()
    hours = config.episode_length / 3600
    failures = "on" if config.failures else "off"
    last_seed = args.seed + args.episodes - 1
    print(
        f"policy {args.policy}: {args.episodes} episode(s) of {hours:g} h, "
        f"seeds {args.seed}..{last_seed}, failures {failures}"
    )
    for name, (mean, sd) in summarise(results).items():
        print(f"  {name:22s} {mean:9.2f}  (sd {sd:.2f})")
    delivered = sum(e.delivered > 0 for e in results)
    print(f"  episodes with a delivery {100 * delivered / len(results):8.1f} %")
    return 0


def cli() -> None:
    sys.exit(main())
