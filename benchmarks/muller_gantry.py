"""The thesis's open question (chapter 11) on the gantry cell: does a policy solve the
task exactly when its run meets 𝓕?

The thesis's cell, both reward-machine approaches with the fast preset's parameters,
several seeds; every ``--every`` episodes of training, the online network's greedy
policy plays one long episode (``--hours`` of cell time, failures on, the long-run seed
stream) through the evaluation's code path (gantry.sim.evaluation.play), on the continuing
cell with its machine. Each snapshot gives its throughput, paired with the greedy rule's
on the very same episode, and whether the inf-set of its trace's second half is in 𝓕.

Run: ``python benchmarks/muller_gantry.py [--approaches adjusted original] [--seeds 5]
[--episodes 1000] [--every 100] [--hours 10] [--workers 2] [--out DIR]``; writes
muller.json and muller.md into DIR (default ``out/muller-gantry``). The original
approach's episodes end at the first error, so it needs many more of them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import gymnasium as gym

from gantry.experiments.presets import FAST
from gantry.experiments.training import THROUGHPUT, make_env
from gantry.sim.config import CellConfig
from gantry.sim.evaluation import Baseline, play
from rl.seeds import episode_seed
from rl.trainer import Trainer
from rl.wrapper import RewardMachineEnv


class Snapshot:
    """The trainer's online network, acting greedily (an EvalPolicy)."""

    name = "agent"

    def __init__(self, trainer: Trainer) -> None:
        self.trainer = trainer

    def make_env(self, config: CellConfig) -> gym.Env[Any, int]:
        return make_env("adjusted", None, config)

    def start(self) -> None:
        pass

    def act(self, env: gym.Env[Any, int], obs: Any, info: dict[str, Any]) -> int:
        return self.trainer.act(obs, self.trainer._mask(info), greedy=True)


def job(task: tuple[str, int, int, int, float]) -> list[dict[str, Any]]:
    approach, seed, episodes, every, hours = task
    cell = CellConfig()
    long = dataclasses.replace(cell, episode_length=hours * 3600.0)
    run_seed = episode_seed("long-run", 0)
    greedy = play(Baseline("greedy", long), long, run_seed).throughput
    config = dataclasses.replace(
        FAST, approach=approach, seed=seed, episodes=episodes, checkpoint_every=10**9
    )
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as out:
        trainer = Trainer(make_env(approach, "thesis", cell), config, out, score=THROUGHPUT)
        agent = Snapshot(trainer)

        def snapshot(record: dict[str, Any]) -> None:
            if (record["episode"] + 1) % every:
                return
            env = agent.make_env(long)
            result = play(agent, long, run_seed, env)
            assert isinstance(env, RewardMachineEnv)
            meets, inf = env.meets_muller_condition()
            rows.append(
                {
                    "approach": approach,
                    "seed": seed,
                    "episodes": record["episode"] + 1,
                    "throughput": result.throughput,
                    "greedy": greedy,
                    "errors": result.errors,
                    "meets": meets,
                    "inf_set": sorted(inf),
                }
            )

        trainer.train(on_episode=snapshot)
    return rows


def report(rows: list[dict[str, Any]]) -> str:
    kinds = ["at least greedy", "some parts, below greedy", "no parts"]

    def kind(r: dict[str, Any]) -> str:
        if r["throughput"] >= r["greedy"]:
            return kinds[0]
        return kinds[1] if r["throughput"] > 0 else kinds[2]

    lines = [
        f"{len(rows)} policies; greedy rule on the same episode: {rows[0]['greedy']:.2f}/h",
        "",
        "| approach | run meets 𝓕 | " + " | ".join(kinds) + " |",
        "|---|---|" + "---|" * len(kinds),
    ]
    for approach in sorted({r["approach"] for r in rows}):
        for meets in (True, False):
            counts = [
                sum(
                    1
                    for r in rows
                    if r["approach"] == approach and r["meets"] == meets and kind(r) == k
                )
                for k in kinds
            ]
            lines.append(
                f"| {approach} | {'yes' if meets else 'no'} | "
                + " | ".join(str(c) for c in counts)
                + " |"
            )
    meeting = [r["throughput"] for r in rows if r["meets"]]
    missing = [r["throughput"] for r in rows if not r["meets"]]
    if meeting and missing:
        lines += [
            "",
            f"throughput when the run meets 𝓕: {min(meeting):.1f}-{max(meeting):.1f}/h; "
            f"when it does not: {min(missing):.1f}-{max(missing):.1f}/h",
        ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--approaches", nargs="+", choices=["adjusted", "original"], default=["adjusted"]
    )
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--hours", type=float, default=10.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("out/muller-gantry"))
    args = parser.parse_args()
    if min(args.seeds, args.episodes, args.every, args.workers) < 1 or not args.hours > 0:
        parser.error("--seeds, --episodes, --every, --workers and --hours must be positive")
    args.out.mkdir(parents=True, exist_ok=True)
    tasks = [
        (approach, seed, args.episodes, args.every, args.hours)
        for approach in args.approaches
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [r for part in pool.map(job, tasks) for r in part]
    (args.out / "muller.json").write_text(json.dumps(rows, indent=1))
    text = report(rows)
    (args.out / "muller.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
