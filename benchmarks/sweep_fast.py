"""The small sweep behind ``--preset fast`` (docs/results.md, "A preset that learns
quickly"): each candidate trains the adjusted approach for a few minutes on a seed of its
own, and its application model is scored on review episodes, never on validation ones.

Run: ``python benchmarks/sweep_fast.py [--sweep first|second] [--minutes 3] [--seed 10]
[--out out/sweep-fast]`` (two candidates at a time, one per core).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import statistics
from pathlib import Path
from typing import Any

from gantry.experiments.learners import TABULAR
from gantry.experiments.presets import FAST
from gantry.experiments.settings import RunSettings
from gantry.experiments.training import LearnedPolicy, run_training
from gantry.sim.config import CellConfig
from gantry.sim.evaluation import play
from rl.seeds import episode_seeds

#: The first sweep: the candidates around the starting point FAST.
FIRST: dict[str, dict[str, Any]] = {
    "fast": {},
    "epsilon 60k actions": {"epsilon_decay_actions": 60_000},
    "epsilon 15k actions": {"epsilon_decay_actions": 15_000},
    "memory 100k": {"memory_size": 100_000},
    "memory 20k": {"memory_size": 20_000},
    "learning rate 5e-4": {"learning_rate": 5e-4},
    "huber loss": {"loss": "huber"},
    "no double DQN": {"double_dqn": False},
}
#: The second: selection on more review episodes, and the tabular learner's epsilon.
SECOND: dict[str, dict[str, Any]] = {
    "review 10 episodes": {"review_episodes": 10},
    "review 20 episodes": {"review_episodes": 20},
    "review 20 episodes every 25": {"review_episodes": 20, "select_every": 25},
    "review 20, epsilon 60k": {"review_episodes": 20, "epsilon_decay_actions": 60_000},
    "tabular, epsilon 500k": {"learner": "tabular", "epsilon_decay_actions": 500_000},
    "tabular, epsilon 1M": {"learner": "tabular", "epsilon_decay_actions": 1_000_000},
}
SWEEPS = {"first": FIRST, "second": SECOND}
#: Review episodes for scoring the sweep: the review stream, past those that training's
#: own model selection plays.
SCORE_EPISODES = (1000, 50)


def run(job: tuple[str, dict[str, Any], Path, float, int]) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    name, change, out, minutes, seed = job
    change = dict(change)
    learner = change.pop("learner", "dqn")
    base = dataclasses.replace(FAST, **TABULAR) if learner == "tabular" else FAST
    config = dataclasses.replace(base, **change, seed=seed, episodes=10**9)
    settings = RunSettings(
        approach="adjusted",
        preset="fast",
        crm="thesis",
        dqn=config,
        learner=learner,
        minutes=minutes,
    )
    out.mkdir(parents=True, exist_ok=False)
    settings.write(out)
    run_training(out, settings, every=0)
    policy = LearnedPolicy(out)
    start, count = SCORE_EPISODES
    cell = CellConfig()
    env = policy.make_env(cell)
    scores = [
        play(policy, cell, s, env).throughput for s in episode_seeds("review", count, start=start)
    ]
    episodes = sum(1 for _ in (out / "metrics.jsonl").open())
    return {
        "candidate": name,
        "change": change,
        "review_mean": statistics.fmean(scores),
        "review_sd": statistics.stdev(scores),
        "episodes": episodes,
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--minutes", type=float, default=3.0)
    parser.add_argument("--seed", type=int, default=10)
    parser.add_argument("--out", default="out/sweep-fast")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sweep", choices=sorted(SWEEPS), default="first")
    args = parser.parse_args()
    root = Path(args.out)
    jobs = [
        (name, change, root / name.replace(" ", "_").replace(",", ""), args.minutes, args.seed)
        for name, change in SWEEPS[args.sweep].items()
    ]
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        rows = pool.map(run, jobs, chunksize=1)
    (root / "sweep.json").write_text(json.dumps(rows, indent=2))
    print(f"| candidate | review mean (sd), {SCORE_EPISODES[1]} episodes | episodes trained |")
    print("|---|---|---|")
    for row in sorted(rows, key=lambda r: -r["review_mean"]):
        print(
            f"| {row['candidate']} | {row['review_mean']:.2f} ({row['review_sd']:.2f}) "
            f"| {row['episodes']:,} |"
        )


if __name__ == "__main__":
    main()
