"""The six reward-machine learners on Q-networks (rl.deep_agents) on an office-world
task; the networks see the agent's (x, y) coordinates (``--observation xy``) or a
one-hot of its cell (``one-hot``).

Every ``--tick`` steps the greedy policy plays one episode (the world is deterministic)
of at most ``--horizon`` steps; its normalised reward is the optimal policy's steps
(value iteration on the product of cells and machine states) over its own, 0 if it does
not finish the task.

Run: ``python benchmarks/deep_learners.py [--task coffee] [--observation xy|one-hot]
[--seeds 3] [--steps 60000] [--tick 3000] [--workers 1] [--out DIR]``. Writes curves.csv,
summary.md and deep_learners.png into DIR (default ``out/deep``), prints the summary.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

# One run per core: a multithreaded BLAS would take the other cores' time (and the
# seconds per run would depend on what else runs).
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

from rl.deep_agents import LEARNERS, DeepAgent, DeepConfig  # noqa: E402
from rl.domains import office  # noqa: E402
from rl.domains.grid import OneHotCell, cell_of  # noqa: E402
from rl.domains.model import greedy_steps, optimal_q  # noqa: E402
from rl.wrapper import RewardMachineEnv  # noqa: E402


def environment(task: str, horizon: int, crm: bool, observation: str) -> RewardMachineEnv:
    world = office.OfficeWorld(horizon=horizon)
    return RewardMachineEnv(
        OneHotCell(world) if observation == "one-hot" else world,
        office.office_machine(task),
        office.labelling,
        mode="original",
        crm="thesis" if crm else None,
        state_of=cell_of,
    )


def run(
    job: tuple[str, str, str, int, int, int, int, int],
) -> tuple[str, int, list[float], float]:
    task, observation, learner, seed, steps, tick, horizon, best = job
    agent = DeepAgent(
        environment(task, 1000, learner.startswith("crm"), observation),
        DeepConfig(learner=learner, steps=steps, seed=seed),
    )
    judge = environment(task, horizon, False, observation)
    points: list[float] = []

    def evaluate(_: int, trained: DeepAgent) -> None:
        episode = trained.greedy_episode(judge, seed=0)
        points.append(best / episode.length if episode.reward > 0 else 0.0)

    started = time.perf_counter()
    agent.train(every=tick, on_tick=evaluate)
    return learner, seed, points, time.perf_counter() - started


def first_at(points: list[float], level: float, tick: int) -> int | None:
    return next(((k + 1) * tick for k, p in enumerate(points) if p >= level), None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="coffee")
    parser.add_argument("--observation", choices=["xy", "one-hot"], default="xy")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--tick", type=int, default=3_000)
    parser.add_argument("--horizon", type=int, default=200)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("out") / "deep")
    args = parser.parse_args()
    if min(args.seeds, args.workers, args.tick, args.horizon) < 1 or args.steps < args.tick:
        parser.error("--seeds, --workers, --tick, --horizon must be at least 1, --steps >= --tick")
    try:
        machine = office.office_machine(args.task)
    except ValueError as error:
        parser.error(str(error))
    best = greedy_steps(office.model(), machine, optimal_q(office.model(), machine, 0.9))
    if best is None or best > args.horizon:
        parser.error(f"task {args.task!r} needs more than --horizon {args.horizon} steps")
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [
        (args.task, args.observation, learner, seed, args.steps, args.tick, args.horizon, best)
        for learner in LEARNERS
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run, jobs))
    with (args.out / "curves.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["task", "learner", "seed", "steps", "normalised_reward"])
        for learner, seed, points, _ in results:
            for k, p in enumerate(points):
                writer.writerow([args.task, learner, seed, (k + 1) * args.tick, f"{p:.4f}"])
    lines = [
        f"task {args.task}, observation {args.observation}: optimal policy {best} steps; "
        f"greedy episode every {args.tick} steps, {args.seeds} seeds, {args.steps} steps",
        "",
        "| learner | optimal from (median over seeds) | seeds optimal at the end "
        "| final: median [min, max] | seconds per run |",
        "|---|---|---|---|---|",
    ]
    for learner in LEARNERS:
        runs = [(p, s) for a, _, p, s in results if a == learner]
        reached = [first_at(p, 1.0, args.tick) for p, _ in runs]
        # a run's first optimal tick; a run that never gets there counts as beyond the budget
        at = statistics.median(r if r is not None else float("inf") for r in reached)
        final = [p[-1] for p, _ in runs]
        lines.append(
            f"| {learner} | {'not within ' + str(args.steps) if at == float('inf') else int(at)} "
            f"| {sum(f >= 1.0 for f in final)}/{len(runs)} | {statistics.median(final):.2f} "
            f"[{min(final):.2f}, {max(final):.2f}] | {statistics.fmean(s for _, s in runs):.0f} |"
        )
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(results, args.tick, f"{args.task}, {args.observation}", args.out / "deep_learners.png")


def plot(
    results: list[tuple[str, int, list[float], float]], tick: int, task: str, path: Path
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, ax = plt.subplots(figsize=(5.5, 3.4))
    for learner in LEARNERS:
        runs = [p for a, _, p, _ in results if a == learner]
        columns = list(zip(*runs, strict=True))
        x = [(k + 1) * tick / 1000 for k in range(len(columns))]
        (line,) = ax.plot(x, [statistics.median(c) for c in columns], label=learner)
        ax.fill_between(
            x, [min(c) for c in columns], [max(c) for c in columns], alpha=0.15,
            color=line.get_color(),
        )  # fmt: skip
    ax.set_title(f"office, {task}: Q-networks")
    ax.set_xlabel("training steps (thousands)")
    ax.set_ylabel("greedy policy, normalised (median, range)")
    ax.set_ylim(-0.05, 1.1)
    ax.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
