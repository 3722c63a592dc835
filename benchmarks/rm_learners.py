"""Learning curves of the six reward-machine learners on the office and craft worlds'
tasks, in the published protocol (Toro Icarte et al., JAIR 2022): 100,000 steps, epsilon 0.1,
lr 0.5, gamma 0.9, initial Q 2.0; every 1,000 steps the mean of reward/length over the
last 100 episodes, divided by the epsilon-greedy optimal policy's (value iteration on
the product of cells and machine states, 10,000 episodes).

Run: ``python benchmarks/rm_learners.py [--domain office|craft] [--maps 1 2 ...]
[--seeds 10] [--steps 100000] [--workers 2] [--tasks ...] [--out DIR]``. On the craft
world every seed runs on every map given (the published runs: maps 1-10). Writes
curves.csv, summary.md and <domain>_learners.png into DIR (default ``out/<domain>``), and
prints the summary.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from rewardmachines import RewardMachine
from rl.domains import craft, office
from rl.domains.model import DeterministicModel, epsilon_greedy_reward_per_step, optimal_q
from rl.rm_agents import LEARNERS, AgentConfig, train
from rl.wrapper import RewardMachineEnv

DATA = Path(__file__).parent / "data"
#: the task of each domain's published single-task curves, and their file
PUBLISHED = {
    "office": ("coffee-mail", DATA / "published_office_single.csv"),
    "craft": ("gem", DATA / "published_craft_single.csv"),
}
WINDOW = 100
TICKS = {"office": 1000, "craft": 10_000}  # the published curves' resolution


def world(domain: str, map_id: int) -> tuple[DeterministicModel, object]:
    if domain == "office":
        return office.model(), office.OfficeWorld()
    env = craft.CraftWorld(map_id)
    return env.map.model(), env


def machine_of(domain: str, task: str, rule: str = "ours") -> RewardMachine:
    if domain == "office":
        return office.office_machine(task, rule)
    return craft.craft_machine(task)


def optimum(job: tuple[str, int, str, str]) -> float:
    domain, map_id, task, rule = job
    model, _ = world(domain, map_id)
    machine = machine_of(domain, task, rule)
    q = optimal_q(model, machine, 0.9, tolerance=1e-6)
    return epsilon_greedy_reward_per_step(
        model, machine, q, epsilon=0.1, episodes=10_000, horizon=1000, seed=12345
    )


def curve(
    job: tuple[str, int, str, str, int, int, float, str],
) -> tuple[str, str, int, list[float]]:
    domain, map_id, task, learner, seed, steps, best, rule = job
    _, base = world(domain, map_id)
    labelling = office.labelling if domain == "office" else base.labelling  # type: ignore[attr-defined]
    env = RewardMachineEnv(
        base,  # type: ignore[arg-type]
        machine_of(domain, task, rule),
        labelling,
        mode="original",
        crm="thesis" if learner.startswith("crm") else None,
    )
    episodes = train(env, AgentConfig(learner=learner, steps=steps, seed=seed)).episodes
    tick_size = TICKS[domain]
    points, window, i = [], [], 0
    for tick in range(tick_size, steps + 1, tick_size):
        while i < len(episodes) and episodes[i].end <= tick:
            window.append(episodes[i].reward / episodes[i].length)
            i += 1
        recent = window[-WINDOW:]
        points.append(sum(recent) / len(recent) / best if recent else 0.0)
    return task, learner, seed * 100 + map_id, points


def first_at(points: list[float], level: float, tick: int) -> int | None:
    return next(((k + 1) * tick for k, p in enumerate(points) if p >= level), None)


def published_curves(domain: str) -> dict[str, list[tuple[float, float]]]:
    """learner -> (thousand steps, median normalised reward) of the published runs."""
    rows: dict[str, list[tuple[float, float]]] = {}
    with PUBLISHED[domain][1].open() as handle:
        for row in csv.DictReader(line for line in handle if not line.startswith("#")):
            rows.setdefault(row["learner"], []).append(
                (float(row["thousand_steps"]), float(row["p50"]))
            )
    return rows


def published_steps_to_90(domain: str) -> dict[str, int | None]:
    return {
        a: next((int(k * 1000) for k, p in points if p >= 0.9), None)
        for a, points in published_curves(domain).items()
    }


DEFAULT_TASKS = {"office": ["coffee", "mail", "coffee-mail", "patrol"], "craft": ["gem"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--domain", choices=["office", "craft"], default="office")
    parser.add_argument("--maps", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6, 7, 8, 9, 10])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--tasks", nargs="+")
    parser.add_argument("--out", type=Path)
    parser.add_argument(
        "--rule",
        choices=office.RULES,
        default="ours",
        help="office: what a decoration does ('published': the published code's rule, "
        "which pays the goal's reward in a task's last machine state)",
    )
    args = parser.parse_args()
    domain, tick = args.domain, TICKS[args.domain]
    if args.seeds < 1 or args.steps < tick or args.workers < 1:
        parser.error(f"--seeds and --workers must be at least 1, --steps at least {tick}")
    if args.rule != "ours" and domain != "office":
        parser.error("--rule is for the office world")
    tasks = args.tasks or DEFAULT_TASKS[domain]
    maps = args.maps if domain == "craft" else [0]
    try:  # unknown tasks and maps fail here, before any training
        for task in tasks:
            machine_of(domain, task, args.rule)
        for k in maps:
            world(domain, k)
    except ValueError as error:
        parser.error(str(error))
    out = args.out or Path("out") / domain
    out.mkdir(parents=True, exist_ok=True)
    cases = [(domain, k, task, args.rule) for k in maps for task in tasks]
    with ProcessPoolExecutor(args.workers) as pool:
        best = dict(zip(cases, pool.map(optimum, cases), strict=True))
        jobs = [
            (
                domain,
                k,
                task,
                learner,
                seed,
                args.steps,
                best[(domain, k, task, args.rule)],
                args.rule,
            )
            for task in tasks
            for learner in LEARNERS
            for seed in range(args.seeds)
            for k in maps
        ]
        results = list(pool.map(curve, jobs))
    with (out / "curves.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["task", "learner", "run", "steps", "normalised_reward"])
        for task, learner, run, points in results:
            for k, p in enumerate(points):
                writer.writerow([task, learner, run, (k + 1) * tick, f"{p:.4f}"])
    paper_task = PUBLISHED[domain][0]
    published = published_steps_to_90(domain)
    lines = [
        "optimal reward per step (epsilon 0.1): "
        + ", ".join(f"{t} (map {k}) {v:.4f}" for (_, k, t, _), v in best.items())
        + ("" if args.rule == "ours" else f" (rule: {args.rule})"),
        "",
        "| task | learner | steps to 90 % (median curve) | runs reaching 90 % "
        f"| final: median [p25, p75] | published, {paper_task}: steps to 90 % |",
        "|---|---|---|---|---|---|",
    ]
    for task in tasks:
        for learner in LEARNERS:
            runs = [p for t, a, _, p in results if t == task and a == learner]
            median = [statistics.median(col) for col in zip(*runs, strict=True)]
            final = sorted(r[-1] for r in runs)
            q = statistics.quantiles(final, n=4) if len(final) > 1 else [final[0]] * 3
            reached = sum(first_at(r, 0.9, tick) is not None for r in runs)
            at = first_at(median, 0.9, tick)
            paper = published.get(learner) if task == paper_task else None
            lines.append(
                f"| {task} | {learner} | {at if at else 'not within ' + str(args.steps)} | "
                f"{reached}/{len(runs)} | {q[1]:.2f} [{q[0]:.2f}, {q[2]:.2f}] | "
                f"{(paper if paper else 'not reached') if task == paper_task else ''} |"
            )
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(results, tasks, domain, out / f"{domain}_learners.png")


def plot(
    results: list[tuple[str, str, int, list[float]]], tasks: list[str], domain: str, path: Path
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tick = TICKS[domain]
    figure, axes = plt.subplots(1, len(tasks), figsize=(4 * len(tasks), 3.4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for learner in LEARNERS:
            runs = [p for t, a, _, p in results if t == task and a == learner]
            columns = list(zip(*runs, strict=True))
            x = [(k + 1) * tick / 1000 for k in range(len(columns))]
            q = [statistics.quantiles(c, n=4) if len(c) > 1 else [c[0]] * 3 for c in columns]
            (line,) = ax.plot(x, [v[1] for v in q], label=learner)
            ax.fill_between(
                x, [v[0] for v in q], [v[2] for v in q], alpha=0.2, color=line.get_color()
            )
        title = task
        if task == PUBLISHED[domain][0]:  # the published single task: its medians, dashed
            published = published_curves(domain)
            limit = x[-1] if x else 0
            for line in ax.get_lines()[: len(LEARNERS)]:
                points = [(k, p) for k, p in published.get(str(line.get_label()), []) if k <= limit]
                ax.plot(
                    [k for k, _ in points],
                    [p for _, p in points],
                    linestyle="--",
                    linewidth=0.8,
                    color=line.get_color(),
                )
            title = f"{task} (dashed: published)"
        ax.set_title(title)
        ax.set_xlabel("training steps (thousands)")
        ax.set_ylim(-0.05, 1.15)
    axes[0][0].set_ylabel("normalised reward (median, quartiles)")
    axes[0][-1].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
