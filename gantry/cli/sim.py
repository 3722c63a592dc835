"""Run baseline policies on the cell and summarise them (``gantry-sim``)."""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from collections.abc import Sequence

from gantry.experiments.options import CELL_HELP
from gantry.sim.bound import MAX_BOUND_STATES
from gantry.sim.cellfile import load_cell
from gantry.sim.config import CellConfig, ConfigError
from gantry.sim.evaluation import Baseline, EpisodeResult, paired, play
from gantry.sim.policies import BASELINES, POLICIES
from gantry.sim.progress import Progress
from rl.seeds import Stream, episode_seeds


def run_episode(config: CellConfig, policy_name: str, seed: int) -> EpisodeResult:
    """One episode of ``config.episode_length`` seconds; same seed, same result."""
    return play(Baseline(policy_name, config, seed), config, seed)


def summarise(episodes: Sequence[EpisodeResult]) -> dict[str, tuple[float, float]]:
    def mean_sd(values: list[float]) -> tuple[float, float]:
        return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else 0.0

    return {
        "throughput per hour": mean_sd([e.throughput for e in episodes]),
        "actions per episode": mean_sd([float(e.actions) for e in episodes]),
        "errors per episode": mean_sd([float(e.errors) for e in episodes]),
        "failures per episode": mean_sd([float(e.failures) for e in episodes]),
    }


def sim_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gantry-sim",
        description="Run baseline policies on the gantry cell, all on the same episodes.",
    )
    parser.add_argument(
        "--policy",
        choices=sorted(POLICIES),
        action="append",
        help="repeat to compare several, paired against the first (default: greedy)",
    )
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument(
        "--seed",
        type=int,
        help="episode i uses seed S + i (default: the validation episodes gantry-eval uses; "
        "with --hours, the long-run episodes)",
    )
    parser.add_argument("--hours", type=float, help="episode length in hours (default 20 minutes)")
    parser.add_argument("--no-failures", action="store_true", help="stations never fail")
    parser.add_argument("--cell", help=CELL_HELP)
    parser.add_argument(
        "--grippers", type=int, choices=[1, 2], help="the thesis's cell with 1 or 2 grippers"
    )
    parser.add_argument(
        "--bound-limit",
        type=int,
        default=MAX_BOUND_STATES,
        help="with --bound, --optimum or the policies optimal-cycle and full-information: the "
        f"most states the bound's graph or the optimum's model may have (default "
        f"{MAX_BOUND_STATES:,})",
    )
    parser.add_argument(
        "--optimum",
        action="store_true",
        help="print the full-information optimum of the cell with its failures and without "
        "(a minute or two the first time, then cached; the policy full-information plays it)",
    )
    parser.add_argument(
        "--bound",
        action="store_true",
        help="print the cell's capacity bound (any cell, at once) and the exact throughput "
        "bound without failures (where its graph is within --bound-limit)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = sim_parser()
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.seed is not None and args.seed < 0:
        parser.error("--seed must be non-negative")
    if args.hours is not None and not (args.hours > 0 and args.hours < float("inf")):
        parser.error(f"--hours must be a positive number, not {args.hours}")
    if args.cell is not None and args.grippers is not None:
        parser.error("--grippers is for the thesis's cell; a cell file sets its own grippers")
    if args.bound_limit < 1:
        parser.error(f"--bound-limit must be at least 1, not {args.bound_limit}")
    policies: list[str] = args.policy or ["greedy"]
    config = _config(args, parser)
    if not _bounds(args, config, policies):
        return 2
    _play(args, config, policies)
    return 0


def _config(args: argparse.Namespace, parser: argparse.ArgumentParser) -> CellConfig:
    """The cell the arguments ask for (a bad cell file is the parser's error)."""
    try:
        if args.cell is not None:
            config = load_cell(args.cell)
        else:
            config = CellConfig(grippers=args.grippers or 2)
        config = dataclasses.replace(config, failures=config.failures and not args.no_failures)
        if args.hours is not None:
            config = dataclasses.replace(config, episode_length=args.hours * 3600.0)
    except ConfigError as error:
        parser.error(f"--cell: {error}" if args.cell is not None else str(error))
    return config


def _bounds(args: argparse.Namespace, config: CellConfig, policies: list[str]) -> bool:
    """Print the bounds asked for and solve what the policies play; False (after saying
    why) where a policy cannot play the cell."""
    exact = None
    if args.bound:
        from gantry.sim.bound import (
            BoundUnavailable,
            capacity_bound,
            capacity_text,
            relaxed_bound,
            report_to_stderr,
        )

        print(capacity_text(capacity_bound(config)))
        try:
            exact = relaxed_bound(config, args.bound_limit, report_to_stderr)
        except BoundUnavailable as error:
            print(f"exact throughput bound without failures: not computed ({error})")
    if args.optimum and not _optimum(config, args.bound_limit):
        return False
    for name in policies:
        if not _prepare(name, config, args.bound_limit):
            return False
    if args.bound and exact is not None:
        print(
            f"throughput bound without failures: {exact.parts_per_hour:.2f} parts/h "
            f"({exact.cycle_deliveries} parts per {exact.cycle_seconds:.3f} s cycle of "
            f"{len(exact.cycle)} actions; {exact.states} states searched)"
        )
    return True


def _play(args: argparse.Namespace, config: CellConfig, policies: list[str]) -> None:
    """Play every policy on the same episodes; print each summary and the pairs."""
    if args.seed is not None:
        seeds = [args.seed + i for i in range(args.episodes)]
        where = f"seeds {args.seed}..{args.seed + args.episodes - 1}"
    else:
        stream: Stream = "long-run" if args.hours is not None else "validation"
        seeds = episode_seeds(stream, args.episodes)
        where = f"the first {args.episodes} {stream} episodes"
    hours = config.episode_length / 3600
    failures = "on" if config.failures else "off"
    results: dict[str, list[EpisodeResult]] = {}
    for name in policies:
        progress = Progress(args.episodes, unit="episode", description=name, every=1)
        episodes: list[EpisodeResult] = []
        for seed in seeds:
            episodes.append(run_episode(config, name, seed))
            mean = statistics.fmean(e.throughput for e in episodes)
            progress.update(postfix={"throughput": f"{mean:.1f}/h"})
        progress.close()
        results[name] = episodes
        print(
            f"policy {name}: {args.episodes} episode(s) of {hours:g} h, {where}, "
            f"failures {failures}"
        )
        for label, (mean, sd) in summarise(episodes).items():
            print(f"  {label:22s} {mean:9.2f}  (sd {sd:.2f})")
        delivered = sum(e.delivered > 0 for e in episodes)
        print(f"  episodes with a delivery {100 * delivered / len(episodes):8.1f} %")
    first = policies[0]
    for name in policies[1:]:
        print(f"{name} against {first}, paired: {paired(results[name], results[first]).text()}")


def _prepare(name: str, config: CellConfig, limit: int) -> bool:
    """Solve what the policy ``name`` plays (its registered ``prepare``) within ``limit``
    states; False (after saying why) where it cannot play the cell."""
    from gantry.sim.bound import BoundUnavailable

    prepare = BASELINES[name].prepare
    if prepare is None:
        return True
    try:
        prepare(config, limit)
    except BoundUnavailable as error:
        print(
            f"error: the policy {name} cannot play the cell {config.name!r}: {error}",
            file=sys.stderr,
        )
        return False
    return True


def _optimum(config: CellConfig, limit: int) -> bool:
    """Print the full-information optimum with the cell's failures and without; False
    (after saying why) where the cell has none."""
    from gantry.sim.bound import BoundUnavailable
    from gantry.sim.optimum import full_information_optimum, report_to_stderr

    cases = [True, False] if config.failures else [False]
    for failures in cases:
        try:
            o = full_information_optimum(
                config, failures=failures, max_states=limit, report=report_to_stderr
            )
        except BoundUnavailable as error:
            print(
                f"error: no full-information optimum for the cell {config.name!r}: {error}",
                file=sys.stderr,
            )
            return False
        print(
            f"full-information optimum {'with' if o.failures else 'without'} failures: "
            f"{o.parts_per_hour:.3f} parts/h (bracket [{o.lower:.3f}, {o.upper:.3f}]; "
            f"{o.states:,} states, event step {o.event_step:g} s; it sees the hidden "
            "state: an upper bound on any policy acting on the observation)"
        )
    return True
