"""How the cost of every part grows with the cell (docs/results.md, "How cost grows").

Two families of generated cells, both with the thesis's gantry (two grippers) and
times: one stage of k parallel stations (k = 1..6), and s stages of two stations each
in series (s = 1..4), one product. Per cell: states of the generated reward machine and
the time to generate and check it; simulator steps per second (random actions); steps
per second of the adjusted approach's environment (the reward-machine wrapper with the
thesis's CRM) and its experiences per action, the same with sampled CRM (at most 9
experiences per action) and with ``--preset auto``'s (the real experience alone, with
each next state's allowed actions recorded, the machine state as features and the
deadlock guard's masks); the size and solve time of the bound's
graph (refused beyond --bound-limit states). Run:
``python benchmarks/bench_cells.py [--out docs/figures/cell_scaling.png] [--only shipped]``.
"""

from __future__ import annotations

import argparse
import random
import time
from typing import Any

from gantry.experiments.presets import AUTO_EXPERIENCES, MAX_EXPERIENCES
from gantry.experiments.training import make_env
from gantry.rm.machine import cell_machine
from gantry.sim.bound import BoundUnavailable, throughput_bound
from gantry.sim.cell import GantryCell
from gantry.sim.cellfile import load_cell, shipped_cells
from gantry.sim.config import CellConfig, Distribution, Failure, Stage, Station
from rewardmachines import check
from rl import RewardMachineEnv

STEPS = 20_000
FAILURE = Failure(Distribution.exponential(570.0), Distribution.erlang(2, 30.0))


def cell(stations_per_stage: list[int], grippers: int = 2) -> CellConfig:
    names = [chr(ord("A") + i) for i in range(sum(stations_per_stage))]
    stages, k = [], 0
    for s, count in enumerate(stations_per_stage):
        stages.append(Stage(f"s{s + 1}", tuple(names[k : k + count])))
        k += count
    return CellConfig(
        name=f"{'+'.join(map(str, stations_per_stage))}, {grippers} gr.",
        grippers=grippers,
        load_times=(5.8, 6.5, 6.5)[:grippers],
        unload_times=(4.8, 5.0, 5.0)[:grippers],
        positions=("IN", *names, "OUT"),
        segment_times=(1.95, *([2.775] * (len(names) - 1)), 1.525),
        stations=tuple(Station(n, Distribution.constant(20.0), FAILURE) for n in names),
        stages=tuple(stages),
    )


def rate(step: Any, reset: Any, actions: list[int]) -> float:
    start = time.perf_counter()
    for a in actions:
        if step(a):
            reset()
    return len(actions) / (time.perf_counter() - start)


def measure(config: CellConfig, bound_limit: int) -> dict[str, Any]:
    row: dict[str, Any] = {
        "cell": config.name,
        "stations": len(config.layout.stations),
        "stages": len(config.layout.stages),
        "grippers": config.grippers,
    }
    t = time.perf_counter()
    machine = cell_machine(config)
    row["machine states"] = len(machine.states)
    row["generate s"] = time.perf_counter() - t
    t = time.perf_counter()
    assert check(machine).well_formed
    row["check s"] = time.perf_counter() - t
    rng = random.Random(0)
    actions = [rng.randrange(config.n_actions) for _ in range(STEPS)]
    sim = GantryCell(config, seed=1)
    row["sim steps/s"] = rate(lambda a: sim.step(a).truncated, sim.reset, actions)
    env = make_env("adjusted", "thesis", config)
    env.reset(seed=1)
    experiences: list[int] = []

    def env_step(a: int) -> bool:
        _, _, _, truncated, info = env.step(a)
        experiences.append(len(info["experiences"]))
        return bool(truncated)

    row["env steps/s"] = rate(env_step, lambda: env.reset(), actions[: STEPS // 4])
    row["experiences/action"] = sum(experiences) / len(experiences)
    assert isinstance(env, RewardMachineEnv)
    env.sample_counterfactuals(MAX_EXPERIENCES)
    env.reset(seed=1)
    row["sampled env steps/s"] = rate(env_step, lambda: env.reset(), actions[: STEPS // 4])
    # the auto preset's own environment: grippers as features, dead-end loads masked
    env = make_env("adjusted", "thesis", config, "features", deadlock_guard=True)
    assert isinstance(env, RewardMachineEnv)
    env.sample_counterfactuals(AUTO_EXPERIENCES)
    env.record_masks()
    env.reset(seed=1)
    row["auto env steps/s"] = rate(env_step, lambda: env.reset(), actions[: STEPS // 4])
    t = time.perf_counter()
    try:
        bound = throughput_bound(config, max_states=bound_limit)
        row["bound states"] = bound.states
        row["bound parts/h"] = f"{bound.parts_per_hour:.2f}"
    except BoundUnavailable as error:
        row["bound states"] = f"> {bound_limit:,}" if "more than" in str(error) else "random"
        row["bound parts/h"] = "-"
    row["bound s"] = time.perf_counter() - t
    return row


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:,.0f}" if value >= 100 else f"{value:.2f}"
    return str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write the plot here (PNG)")
    parser.add_argument("--bound-limit", type=int, default=500_000)
    parser.add_argument(
        "--only", choices=["parallel", "stages", "grippers", "shipped"], help="one family"
    )
    args = parser.parse_args()
    if args.out and args.only:
        parser.error("--out draws the parallel and stages families: leave out --only")
    families: dict[str, list[CellConfig]] = {
        "parallel": [cell([k]) for k in range(1, 7)],
        "stages": [cell([2] * s) for s in range(1, 5)],
        "grippers": [cell([2, 2], g) for g in (1, 2, 3)],
        "shipped": [load_cell(name) for name in shipped_cells()],
    }
    if args.only:
        families = {args.only: families[args.only]}
    rows: dict[str, list[dict[str, Any]]] = {}
    keys = None
    for family, configs in families.items():
        rows[family] = []
        for config in configs:
            row = measure(config, args.bound_limit)
            rows[family].append(row)
            if keys is None:
                keys = list(row)
                print("| family | " + " | ".join(keys) + " |")
                print("|---" * (len(keys) + 1) + "|")
            cells = [_text(v) for v in row.values()]
            print(f"| {family} | " + " | ".join(cells) + " |", flush=True)
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for ax, (family, x_key) in zip(
            axes, (("parallel", "stations"), ("stages", "stages")), strict=True
        ):
            data = rows[family]
            x = [r[x_key] for r in data]
            for key in ("sim steps/s", "env steps/s", "machine states", "experiences/action"):
                ax.plot(x, [r[key] for r in data], marker="o", label=key)
            ax.set_yscale("log")
            ax.set_xlabel(
                f"{x_key} ({'one stage' if family == 'parallel' else 'two stations each'})"
            )
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle("How cost grows with the cell (2 grippers, one product)")
        fig.tight_layout()
        fig.savefig(args.out, dpi=120)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
