"""Trained runs against greedy over more long runs with failures than gantry-eval
plays (docs/results.md, "A second test of the kept model"): one 10-hour run is one
episode, so its difference from greedy says little about a model on its own.

Run: ``python benchmarks/long_runs.py RUN [RUN ...] [--runs 5] [--hours 10]`` with run
folders as gantry-train leaves them (a sweep's points). The long runs are the long-run
stream's episodes 2 onwards (gantry-eval plays 0, with failures, and 1, without), each
played by the agent and by greedy; prints each run's differences, their mean and
standard error.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
from pathlib import Path

from gantry.experiments.training import LearnedPolicy
from gantry.sim.evaluation import Baseline, play
from rl.seeds import episode_seed


def differences(folder: Path, runs: int, hours: float) -> list[float]:
    """Agent − greedy in parts/h on each of ``runs`` long runs with failures."""
    agent = LearnedPolicy(folder)
    cell = dataclasses.replace(agent.cell, episode_length=hours * 3600.0, failures=True)
    greedy = Baseline("greedy", agent.cell)
    found = []
    for index in range(2, 2 + runs):
        seed = episode_seed("long-run", index)
        a = play(agent, cell, seed, agent.make_env(cell)).throughput
        g = play(greedy, cell, seed, greedy.make_env(cell)).throughput
        found.append(a - g)
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", type=Path, nargs="+")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--hours", type=float, default=10.0)
    args = parser.parse_args()
    if args.runs < 2:
        parser.error(f"--runs must be at least 2, not {args.runs}")
    if not args.hours > 0:
        parser.error(f"--hours must be positive, not {args.hours}")
    for folder in args.folders:
        d = differences(folder, args.runs, args.hours)
        se = statistics.stdev(d) / len(d) ** 0.5
        listed = ", ".join(f"{x:+.2f}" for x in d)
        print(f"{folder.name}: {listed}; mean {statistics.fmean(d):+.2f} (se {se:.2f})")


if __name__ == "__main__":
    main()
