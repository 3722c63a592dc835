"""The thesis's two reward-machine approaches beyond the gantry cell, on the office world.

1. ``--part episodic``: the original approach (an episode ends in F) against the
   adjusted one (the task machine with δ_f from each terminal state back to its initial
   state, so that the episode goes on; entering F is terminal for learning only) on the
   four episodic tasks. Every 2,000 steps the greedy policy is scored on the episodic
   task itself, from the start cell, the same way for both: optimal steps / its steps
   when it completes the task, else 0.
2. ``--part muller``: the thesis's open question (chapter 11), whether a policy solves
   the continuing patrol exactly when its run meets 𝓕. Snapshots every 5,000 steps of
   every seed of both approaches are run greedily for 5,000 steps (adjusted semantics,
   so a broken decoration forwards to a fresh round); each gives its rounds per step,
   divided by the optimal round's, and whether the inf-set of the run's second half is
   the 𝓕 set (the world and the policy are deterministic, so the run is a lasso and the
   second half shows its cycle exactly).

3. ``--part ltl``: the continuing patrol from the formula :data:`PATROL` (``from_ltl``)
   against the hand-written ``office_patrol_forever.rm``, both trained with the same
   learner and seeds. Every 2,500 steps each snapshot runs greedily for 5,000 steps on
   its own machine (adjusted semantics) and is scored the same way from the labels it
   sees: rounds per step, a round being a visit to all of a, b, c and d since the last
   round (the formula's meaning; for a policy that patrols in order it is the
   hand-written machine's round), divided by the optimal round's.

Run: ``python benchmarks/office_approaches.py --part episodic|muller|ltl [--seeds 10]
[--steps 100000] [--learner crm] [--workers 2] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from rewardmachines import RewardMachine, from_ltl
from rewardmachines.dsl import parse, to_dsl
from rl.domains import office
from rl.rm_agents import LEARNERS, AgentConfig, Training, greedy_episode, train
from rl.wrapper import RewardMachineEnv

EPISODIC = ("coffee", "mail", "coffee-mail", "patrol")
#: The continuing patrol as a formula: a, b, c, d in this order, again and again, and
#: never a decoration (the office world's labels name it ``decoration``).
PATROL = "G F (a & F (b & F (c & F d))) & G !decoration"
SEEKS = frozenset({"a", "b", "c", "d"})


def restarting(machine: RewardMachine) -> RewardMachine:
    """The episodic machine with δ_f from every terminal state to the initial one."""
    lines = [to_dsl(machine)]
    lines += [f"{u} ~> {machine.initial} : else / 0" for u in sorted(machine.terminal)]
    return parse("\n".join(lines))


def shortest(start: office.Cell, goal: office.Cell) -> int:
    """Steps of the shortest route that steps on no decoration."""
    queue, seen = deque([(start, 0)]), {start}
    while queue:
        cell, d = queue.popleft()
        if cell == goal:
            return d
        for a in range(4):
            nxt = office.move(cell, a)
            if nxt not in seen and office.OBJECTS.get(nxt) != "decoration":
                seen.add(nxt)
                queue.append((nxt, d + 1))
    raise ValueError(f"{goal} cannot be reached from {start}")


def optimal_steps(task: str) -> int:
    from rl.domains.model import greedy_steps, optimal_q

    machine = office.office_machine(task)
    steps = greedy_steps(office.model(), machine, optimal_q(office.model(), machine, 0.9))
    assert steps is not None
    return steps


def episodic_job(job: tuple[str, str, str, int, int, int]) -> dict[str, Any]:
    task, approach, learner, seed, steps, best = job
    machine = office.office_machine(task)
    crm = "thesis" if learner.startswith("crm") else None
    if approach == "original":
        env = RewardMachineEnv(
            office.OfficeWorld(), machine, office.labelling, mode="original", crm=crm
        )
    else:
        env = RewardMachineEnv(
            office.OfficeWorld(), restarting(machine), office.labelling, mode="adjusted", crm=crm
        )
    judge = RewardMachineEnv(office.OfficeWorld(), machine, office.labelling, mode="original")
    config = AgentConfig(learner=learner, steps=steps, seed=seed)
    scores: list[float] = []

    def score(_: int, training: Training) -> None:
        episode = greedy_episode(judge, training, config, seed=0)
        scores.append(best / episode.length if episode.reward > 0 else 0.0)

    train(env, config, every=2000, on_tick=score)
    return {"task": task, "approach": approach, "seed": seed, "scores": scores}


def muller_job(job: tuple[str, str, int, int]) -> list[dict[str, Any]]:
    approach, learner, seed, steps = job
    machine = office.office_machine("patrol-forever")
    crm = "thesis" if learner.startswith("crm") else None
    env = RewardMachineEnv(office.OfficeWorld(), machine, office.labelling, mode=approach, crm=crm)
    judge = RewardMachineEnv(
        office.OfficeWorld(horizon=5000), machine, office.labelling, mode="adjusted"
    )
    config = AgentConfig(learner=learner, steps=steps, seed=seed)
    found: list[dict[str, Any]] = []

    def snapshot(done: int, training: Training) -> None:
        episode = greedy_episode(judge, training, config, seed=0)
        meets, inf = judge.meets_muller_condition()
        found.append(
            {
                "approach": approach,
                "seed": seed,
                "steps": done,
                "rounds_per_step": episode.reward / episode.length,
                "breaks": judge.passed_terminal,
                "meets": meets,
                "inf_set": sorted(inf),
            }
        )

    train(env, config, every=5000, on_tick=snapshot)
    return found


def patrol_labels(u: str, s: Any, action: int, s_next: Any) -> set[str]:
    """The office world's labels that the formula's machine knows."""
    return office.labelling(u, s, action, s_next) & (SEEKS | {"decoration"})


def ltl_job(job: tuple[str, str, int, int]) -> list[dict[str, Any]]:
    source, learner, seed, steps = job
    if source == "formula":
        machine, labelling = from_ltl(PATROL), patrol_labels
    else:
        machine, labelling = office.office_machine("patrol-forever"), office.labelling
    crm = "thesis" if learner.startswith("crm") else None
    env = RewardMachineEnv(office.OfficeWorld(), machine, labelling, mode="adjusted", crm=crm)
    judge = RewardMachineEnv(office.OfficeWorld(horizon=5000), machine, labelling, mode="adjusted")
    config = AgentConfig(learner=learner, steps=steps, seed=seed)
    found: list[dict[str, Any]] = []

    def snapshot(done: int, training: Training) -> None:
        judge.reset(seed=0)
        rounds, seen, length, done_episode = 0, set(), 0, False
        while not done_episode:
            key = (judge.env_observation.tobytes(), judge.machine_index[judge.u])
            values = training.table.get(key, [config.q_init] * int(judge.action_space.n))
            _, _, terminated, truncated, info = judge.step(values.index(max(values)))
            seen |= info["label"] & SEEKS
            if seen == SEEKS:
                rounds, seen = rounds + 1, set()
            length += 1
            done_episode = terminated or truncated
        found.append(
            {
                "source": source,
                "seed": seed,
                "steps": done,
                "rounds_per_step": rounds / length,
                "breaks": judge.passed_terminal,
            }
        )

    train(env, config, every=2500, on_tick=snapshot)
    return found


def ltl_report(results: list[dict[str, Any]], learner: str) -> str:
    best = 1 / optimal_round()
    lines = [
        f"learner {learner}; the patrol from `{PATROL}` against office_patrol_forever.rm; "
        f"rounds per step as a share of the optimal round's ({optimal_round()} steps), "
        "median over the seeds",
        "",
        "| machine | states | steps until the median share is ≥ 0.9 | each seed's first "
        "≥ 0.9: median [lowest, highest] | seeds ≥ 0.9 at the end | "
        "median share at 25k / 50k / 100k steps |",
        "|---|---|---|---|---|---|",
    ]
    sizes = {
        "formula": len(from_ltl(PATROL).states),
        "hand-written": len(office.office_machine("patrol-forever").states),
    }
    for source in ("formula", "hand-written"):
        rows = [r for r in results if r["source"] == source]
        seeds = sorted({r["seed"] for r in rows})
        steps = sorted({r["steps"] for r in rows})
        share = {(r["seed"], r["steps"]): r["rounds_per_step"] / best for r in rows}
        median = {k: statistics.median(share[s, k] for s in seeds) for k in steps}
        first = next((k for k in steps if median[k] >= 0.9), None)
        end = sum(share[s, steps[-1]] >= 0.9 for s in seeds)
        firsts = [next((k for k in steps if share[s, k] >= 0.9), None) for s in seeds]
        reached = [k for k in firsts if k is not None]
        each = (
            f"{statistics.median(reached):.0f} [{min(reached)}, {max(reached)}]"
            + (f", {len(firsts) - len(reached)} never" if len(reached) < len(firsts) else "")
            if reached
            else "never"
        )
        at = " / ".join(f"{median[k]:.2f}" for k in (25_000, 50_000, 100_000) if k in median)
        lines.append(
            f"| {source} | {sizes[source]} | {first or 'not reached'} | {each} | "
            f"{end}/{len(seeds)} | {at} |"
        )
    return "\n".join(lines) + "\n"


def ltl_plot(results: list[dict[str, Any]], path: Path) -> None:
    """The two machines' median share over the seeds against steps, with the range."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    best = 1 / optimal_round()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for source, style in (("formula", "-"), ("hand-written", "--")):
        rows = [r for r in results if r["source"] == source]
        steps = sorted({r["steps"] for r in rows})
        by = {k: [r["rounds_per_step"] / best for r in rows if r["steps"] == k] for k in steps}
        median = [statistics.median(by[k]) for k in steps]
        ax.plot(steps, median, style, label=f"{source} (median; band: all seeds)")
        ax.fill_between(steps, [min(by[k]) for k in steps], [max(by[k]) for k in steps], alpha=0.2)
    ax.axhline(0.9, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("training steps")
    ax.set_ylabel("rounds per step / optimal")
    ax.set_title(
        f"office patrol, {len({r['seed'] for r in results})} seeds: formula vs hand-written"
    )
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def optimal_round() -> int:
    return sum(
        shortest(a, b)
        for a, b in [((1, 1), (1, 7)), ((1, 7), (10, 7)), ((10, 7), (10, 1)), ((10, 1), (1, 1))]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--part", choices=["episodic", "muller", "ltl"], required=True)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--learner", choices=LEARNERS, default="crm")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("out/office"))
    args = parser.parse_args()
    if args.seeds < 1 or args.steps < 5000 or args.workers < 1:
        parser.error("--seeds and --workers must be at least 1, --steps at least 5000")
    args.out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(args.workers) as pool:
        if args.part == "episodic":
            best = {task: optimal_steps(task) for task in EPISODIC}
            jobs = [
                (task, approach, args.learner, seed, args.steps, best[task])
                for task in EPISODIC
                for approach in ("original", "adjusted")
                for seed in range(args.seeds)
            ]
            results = list(pool.map(episodic_job, jobs))
            report = episodic_report(results, args.learner)
        elif args.part == "ltl":
            ljobs = [
                (source, args.learner, seed, args.steps)
                for source in ("formula", "hand-written")
                for seed in range(args.seeds)
            ]
            results = [r for rows in pool.map(ltl_job, ljobs) for r in rows]
            report = ltl_report(results, args.learner)
            ltl_plot(results, args.out / f"ltl-{args.learner}.png")
        else:
            mjobs = [
                (approach, args.learner, seed, args.steps)
                for approach in ("adjusted", "original")
                for seed in range(args.seeds)
            ]
            results = [r for rows in pool.map(muller_job, mjobs) for r in rows]
            report = muller_report(results, args.learner)
    name = f"{args.part}-{args.learner}"
    (args.out / f"{name}.json").write_text(json.dumps(results, indent=1))
    (args.out / f"{name}.md").write_text(report)
    print(report)


def episodic_report(results: list[dict[str, Any]], learner: str) -> str:
    lines = [
        f"learner {learner}; greedy score on the episodic task (1 = the shortest route)",
        "",
        "| task | approach | steps until the median score is 1 | seeds optimal at the end | "
        "median score at 20k / 50k / 100k steps |",
        "|---|---|---|---|---|",
    ]
    for task in EPISODIC:
        for approach in ("original", "adjusted"):
            runs = [r["scores"] for r in results if r["task"] == task and r["approach"] == approach]
            median = [statistics.median(c) for c in zip(*runs, strict=True)]
            first = next((2000 * (k + 1) for k, m in enumerate(median) if m >= 1.0), None)
            at = [
                median[k // 2000 - 1] for k in (20_000, 50_000, 100_000) if k // 2000 <= len(median)
            ]
            optimal = sum(r[-1] >= 1.0 for r in runs)
            lines.append(
                f"| {task} | {approach} | {first if first else 'not reached'} | "
                f"{optimal}/{len(runs)} | {' / '.join(f'{m:.2f}' for m in at)} |"
            )
    return "\n".join(lines) + "\n"


def muller_report(results: list[dict[str, Any]], learner: str) -> str:
    best = 1 / optimal_round()
    table: dict[tuple[bool, str], int] = {}
    for r in results:
        share = r["rounds_per_step"] / best
        kind = (
            "solves (≥ 90 %)" if share >= 0.9 else "partly (0-90 %)" if share > 0 else "no rounds"
        )
        table[(r["meets"], kind)] = table.get((r["meets"], kind), 0) + 1
    kinds = ["solves (≥ 90 %)", "partly (0-90 %)", "no rounds"]
    lines = [
        f"learner {learner}; {len(results)} policies; optimal round {1 / best:.0f} steps",
        "",
        "| run meets 𝓕 | " + " | ".join(kinds) + " |",
        "|---|" + "---|" * len(kinds),
    ]
    for meets in (True, False):
        lines.append(
            f"| {'yes' if meets else 'no'} | "
            + " | ".join(str(table.get((meets, k), 0)) for k in kinds)
            + " |"
        )
    broke = [r for r in results if r["meets"] and r["breaks"] > 0]
    lines += ["", f"policies meeting 𝓕 that still break decorations: {len(broke)}"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
