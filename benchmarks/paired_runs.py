"""Two trained runs of the same cell against each other on the same validation
episodes: how much of a difference between two approaches on one seed is the
validation episodes' noise (docs/results.md, "A longer budget").

Run: ``python benchmarks/paired_runs.py [--episodes 100] A_RUN B_RUN [A_RUN B_RUN ...]``
with pairs of run folders (each with its application model and settings.json, as
gantry-train leaves them). Prints A − B per pair, paired on the first ``--episodes``
validation episodes (gantry-eval's), with its standard error, then the mean over pairs
and the mean standard error.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from gantry.experiments.training import LearnedPolicy
from gantry.sim.evaluation import paired, play_all
from rl.seeds import episode_seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args()
    if len(args.runs) % 2:
        parser.error("the run folders come in pairs: A_RUN B_RUN ...")
    if args.episodes < 2:
        parser.error(f"--episodes must be at least 2, not {args.episodes}")
    seeds = episode_seeds("validation", args.episodes)
    differences, errors = [], []
    for a_run, b_run in zip(args.runs[::2], args.runs[1::2], strict=True):
        a, b = LearnedPolicy(a_run), LearnedPolicy(b_run)
        if a.cell != b.cell:
            raise SystemExit(f"{a_run} and {b_run} were trained on different cells")
        result = paired(play_all(a, a.cell, seeds), play_all(b, b.cell, seeds))
        differences.append(result.mean_difference)
        errors.append(result.standard_error)
        print(f"{a_run.name} − {b_run.name}: {result.text()}")
    print(
        f"mean over {len(differences)} pairs {statistics.fmean(differences):+.2f}, "
        f"mean standard error {statistics.fmean(errors):.2f}"
    )


if __name__ == "__main__":
    main()
