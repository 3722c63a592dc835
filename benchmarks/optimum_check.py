"""The full-information optimum against its policy in the real simulator.

Plays ``full-information`` (and, for comparison, ``optimal-cycle`` and ``greedy``) on
the same long-run episodes, once with the cell's own arrivals and once with a part
arriving every second (parts always waiting, as the model assumes), and prints each
mean with its standard error beside the computed gain::

    python benchmarks/optimum_check.py --hours 10 --episodes 10
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics

from gantry.sim.config import CellConfig, Distribution
from gantry.sim.evaluation import Baseline, play
from gantry.sim.optimum import full_information_optimum, report_to_stderr
from rl.seeds import episode_seeds

POLICIES = ("full-information", "optimal-cycle", "greedy")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=10.0)
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    if not args.hours > 0 or args.episodes < 2:
        parser.error("--hours must be positive and --episodes at least 2")
    cell = CellConfig(episode_length=args.hours * 3600)
    optimum = full_information_optimum(cell, report=report_to_stderr)
    print(f"computed gain {optimum.parts_per_hour:.3f} [{optimum.lower:.3f}, {optimum.upper:.3f}]")
    seeds = episode_seeds("long-run", args.episodes)
    saturated = dataclasses.replace(cell, arrival=Distribution.constant(1.0))
    for label, config in (("the cell's arrivals", cell), ("a part every second", saturated)):
        for name in POLICIES:
            runs = [play(Baseline(name, config, s), config, s).throughput for s in seeds]
            se = statistics.stdev(runs) / len(runs) ** 0.5
            print(f"{label:20s} {name:17s} {statistics.fmean(runs):8.3f} (se {se:.3f})")


if __name__ == "__main__":
    main()
