"""When a run first beat the greedy rule, by its own model selection: the first review
(the greedy policy on the fixed review episodes, ``select = "evaluate"``) whose mean
throughput exceeds the greedy rule's on the same review episodes, and the training time
until then (the episodes' own wall clock). Run:
``python benchmarks/time_to_greedy.py RUN_DIR ...``
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

from gantry.experiments.settings import RunSettings
from gantry.sim.evaluation import Baseline, play
from rl.seeds import episode_seeds


def first_beat(run: Path) -> tuple[str, float, str]:
    settings = RunSettings.read(run)
    cell = settings.cell_config()
    seeds = episode_seeds("review", settings.dqn.review_episodes)
    greedy = Baseline("greedy", cell)
    env = greedy.make_env(cell)
    target = statistics.fmean(play(greedy, cell, s, env).throughput for s in seeds)
    seconds = 0.0
    for line in (run / "metrics.jsonl").read_text().splitlines():
        row = json.loads(line)
        seconds += row["wall_seconds"]
        if row.get("review_throughput", -1.0) > target:
            return cell.name, target, f"episode {row['episode']}, {seconds / 60:.1f} min"
    return cell.name, target, f"not within {seconds / 60:.1f} min"


if __name__ == "__main__":
    print("| run | cell | greedy on the review episodes /h | first review above it |")
    print("|---|---|---|---|")
    for folder in sys.argv[1:]:
        name, target, when = first_beat(Path(folder))
        print(f"| {Path(folder).name} | {name} | {target:.2f} | {when} |")
