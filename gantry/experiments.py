"""The thesis's experiment on the gantry cell: train, evaluate and compare the three
approaches (``gantry-train``, ``gantry-eval``, ``gantry-compare``). This module is the
experiment code that joins ``gantry``, ``rewardmachines`` and ``rl``."""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from gantry.cell import GRIPPER_NAMES, CellState, GantryCell, action_names
from gantry.config import CellConfig
from gantry.counterfactual import GantryCounterfactuals
from gantry.env import GantryEnv
from gantry.labelling import GantryLabelling
from rewardmachines import builtin
from rl import DQNConfig, RewardMachineEnv, Trainer
from rl.dqn import q_network

APPROACHES = ("adjusted", "original", "basic")


def make_env(
    approach: str, crm: str = "thesis", config: CellConfig | None = None
) -> gym.Env[Any, int]:
    """The environment an approach learns on: the cell with the two-gripper machine
    (grippers carried by the machine) or, for ``basic``, the plain cell (grippers seen)."""
    config = config or CellConfig()
    if approach == "basic":
        return GantryEnv(config, include_grippers=True)
    cell = GantryEnv(config, include_grippers=False)
    labelling = GantryLabelling(config)
    return RewardMachineEnv(
        cell,
        builtin("gantry" if config.grippers == 2 else "running-example"),
        labelling,
        mode="adjusted" if approach == "adjusted" else "original",
        crm=crm,  # type: ignore[arg-type]
        exact=GantryCounterfactuals(cell, labelling) if crm == "exact" else None,
        state_of=lambda obs, info: info["state"],
    )


#: The states of the thesis's Fig. 9.10-9.12, whose Q-values training records: the
#: initial state; at IN with a part waiting, one gripper holding an unprocessed part and
#: both stations busy (loading again leads to an error a few steps later); the same with
#: station A failed (loading is right: B will take the part).
PROBE_STATES = {
    "initial": CellState(0.0, "IN", False, 0, ("empty", "empty"), ("empty", "empty"), 0),
    "loaded, both busy": CellState(
        0.0, "IN", True, 1, ("empty", "unprocessed"), ("in_progress", "in_progress"), 0
    ),
    "loaded, A failed": CellState(
        0.0, "IN", True, 1, ("empty", "unprocessed"), ("failed", "in_progress"), 0
    ),
}


def probe_inputs(env: gym.Env[Any, int]) -> dict[str, np.ndarray[Any, Any]]:
    """The network inputs of :data:`PROBE_STATES` for an environment of :func:`make_env`
    (two grippers; none for other cells)."""
    cell = env.env if isinstance(env, RewardMachineEnv) else env
    assert isinstance(cell, GantryEnv)
    if cell.config.grippers != 2:
        return {}
    if not isinstance(env, RewardMachineEnv):
        return {name: cell.encode(state) for name, state in PROBE_STATES.items()}
    labelling = GantryLabelling(cell.config)
    return {
        name: env.observation_of(
            cell.encode(state),
            labelling.machine_state(tuple(GRIPPER_NAMES.index(g) for g in state.grippers)),
        )
        for name, state in PROBE_STATES.items()
    }


# ====================================================================== training


def train_main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="gantry-train", description="Train an approach on the cell."
    )
    parser.add_argument("--approach", choices=APPROACHES, default="adjusted")
    parser.add_argument(
        "--preset", default="thesis", help="thesis, origRM1, origRM2 or basicModel2"
    )
    parser.add_argument("--crm", choices=["thesis", "exact"], default="thesis")
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument("--episodes", type=int)
    budget.add_argument("--minutes", type=float, help="stop after this much wall-clock time")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--double-dqn", action="store_true")
    parser.add_argument("--out", required=True)
    parser.add_argument("--resume", action="store_true", help="continue from --out's checkpoint")
    args = parser.parse_args(argv)
    out = Path(args.out)
    config = dataclasses.replace(
        DQNConfig.preset(args.approach, args.preset), seed=args.seed, double_dqn=args.double_dqn
    )
    episodes = args.episodes if args.episodes is not None else (10**9 if args.minutes else 8700)
    config = dataclasses.replace(config, episodes=episodes)
    settings = {
        "approach": args.approach,
        "preset": args.preset,
        "crm": args.crm,
        "dqn": dataclasses.asdict(config),
    }
    if args.resume:
        if not (out / "checkpoint.pt").exists():
            parser.error(f"--resume: no checkpoint in {out}")
        saved = json.loads((out / "settings.json").read_text())
        settings = saved
        config = DQNConfig(
            **{**saved["dqn"], "episodes": episodes if args.episodes else saved["dqn"]["episodes"]}
        )
    else:
        if (out / "checkpoint.pt").exists():
            parser.error(
                f"{out} holds a run already; pass --resume to continue it or choose another --out"
            )
        out.mkdir(parents=True, exist_ok=True)
        (out / "settings.json").write_text(json.dumps(settings, indent=2))
    torch.set_num_threads(1)
    env = make_env(settings["approach"], settings["crm"])
    trainer = Trainer(env, config, out, probes=probe_inputs(env))
    if args.resume:
        trainer.resume()
    deadline = time.monotonic() + args.minutes * 60 if args.minutes else None
    started = time.monotonic()

    def report(record: dict[str, Any]) -> None:
        if deadline is not None and time.monotonic() >= deadline:
            trainer.stop_requested = True
        if record["episode"] % 10 == 0 or trainer.stop_requested:
            print(
                f"episode {record['episode']:5d}  throughput {record['throughput']:6.1f}/h  "
                f"epsilon {record['epsilon']:.3f}  experiences {record['experiences_total']:,}  "
                f"{time.monotonic() - started:6.0f} s",
                flush=True,
            )

    trainer.train(on_episode=report)
    print(f"stopped after episode {trainer.episode}; application model and checkpoint in {out}")
    return 0


# ====================================================================== evaluation


class GreedyAgent:
    """The application model acting greedily (``basic``: among allowed actions)."""

    def __init__(self, out: Path) -> None:
        settings = json.loads((out / "settings.json").read_text())
        self.approach = settings["approach"]
        # In use the cell goes on after an error, so every reward-machine policy is
        # evaluated on the continuing (adjusted) wrapper, whichever mode trained it.
        self.eval_approach = "basic" if self.approach == "basic" else "adjusted"
        self.config = DQNConfig(**settings["dqn"])
        env = make_env(self.eval_approach, "thesis")
        assert isinstance(env.observation_space, gym.spaces.Box)
        self.net = q_network(int(env.observation_space.shape[0]), 9, self.config)
        self.net.load_state_dict(torch.load(out / "application_model.pt"))
        self.net.eval()

    def act(self, obs: np.ndarray[Any, Any], mask: np.ndarray[Any, Any] | None) -> int:
        with torch.no_grad():
            q = self.net(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))[0].numpy()
        if mask is not None:
            q = np.where(mask.astype(bool), q, -np.inf)
        return int(np.argmax(q))


def evaluate(
    out: Path, episodes: int = 100, long_hours: float = 10.0, seed: int = 10_000
) -> dict[str, Any]:
    agent = GreedyAgent(out)
    results: dict[str, Any] = {"approach": agent.approach}

    def run(
        config: CellConfig, run_seed: int
    ) -> tuple[float, list[str], list[int], int, gym.Env[Any, int]]:
        env = make_env(agent.eval_approach, "thesis", config)
        obs, info = env.reset(seed=run_seed)
        trace: list[str] = []
        actions: list[int] = []
        errors = 0
        done = False
        while not done:
            mask = info.get("action_mask") if agent.approach == "basic" else None
            action = agent.act(obs, mask)
            obs, _, terminated, truncated, info = env.step(action)
            actions.append(action)
            errors += info.get("error") is not None
            if isinstance(env, RewardMachineEnv):
                trace.append(env.u)
            done = terminated or truncated
        cell = env.unwrapped.cell  # type: ignore[attr-defined]
        return cell.delivered * 3600.0 / max(cell.time, 1e-9), trace, actions, errors, env

    throughputs = [run(CellConfig(), seed + i)[0] for i in range(episodes)]
    results["episodes"] = {
        "n": episodes,
        "throughput_mean": statistics.fmean(throughputs),
        "throughput_sd": statistics.pstdev(throughputs),
    }
    long = CellConfig(episode_length=long_hours * 3600.0)
    tp, trace, _, errors, env = run(long, seed - 1)
    results["long_run"] = {"hours": long_hours, "throughput": tp, "errors": errors}
    if isinstance(env, RewardMachineEnv):
        meets, inf = env.meets_muller_condition()
        results["long_run"]["meets_muller"] = meets
        results["long_run"]["inf_set_of_tail"] = sorted(inf)
    # The policy's cycle without failures, parts always waiting.
    steady = CellConfig(
        failures=False, interarrival_low=0.0, interarrival_high=4.0, episode_length=3 * 3600.0
    )
    _, trace, actions, _, env = run(steady, seed - 2)
    results["cycle"] = _cycle_lengths(env, actions, trace)
    results["scenarios"] = {
        name: _scenario(agent, stations)
        for name, stations in (("A fails", (0,)), ("B fails", (1,)), ("both fail", (0, 1)))
    }
    return results


def _cycle_lengths(env: gym.Env[Any, int], actions: list[int], trace: list[str]) -> dict[str, Any]:
    """The period of the steady tail's actions and of its machine states, and (the
    thesis's "twelve actions in the reward machine") how many actions pass between
    re-entries into one machine state within a period."""
    tail = actions[len(actions) // 2 :]
    env_cycle = _period(tail)
    machine_tail = trace[len(trace) // 2 :]
    machine_cycle = _period(machine_tail) if trace else None
    cycle: dict[str, Any] = {"environment_actions": env_cycle, "machine_actions": machine_cycle}
    if machine_cycle is not None:
        assert isinstance(env, RewardMachineEnv)
        cycle.update(_returns(machine_tail, machine_cycle, env.machine.initial))
    return cycle


def _returns(trace: Sequence[str], period: int, preferred: str) -> dict[str, Any]:
    """Actions between successive entries into ``preferred`` (else the period's first
    state) over one period; a self-loop is not an entry."""
    window = list(trace[: 2 * period + 1])
    state = preferred if preferred in window[:period] else window[0]
    entries = [i for i in range(1, len(window)) if window[i] == state != window[i - 1]]
    gaps = [b - a for a, b in itertools.pairwise(entries)]
    total, returns = 0, []
    for gap in gaps:  # one period's worth of returns
        if total >= period:
            break
        returns.append(gap)
        total += gap
    return {"return_state": state, "returns": returns}


def _period(sequence: Sequence[object]) -> int | None:
    n = len(sequence)
    for p in range(1, n // 3 + 1):
        if all(sequence[i] == sequence[i + p] for i in range(n - p)):
            return p
    return None


def _scenario(agent: GreedyAgent, stations: tuple[int, ...]) -> str:
    """Fail the given stations after a warm-up and report the policy's next actions."""
    env = make_env(agent.eval_approach, "thesis", CellConfig(failures=False))
    obs, info = env.reset(seed=77)
    for _ in range(60):
        mask = info.get("action_mask") if agent.approach == "basic" else None
        obs, _, _, _, info = env.step(agent.act(obs, mask))
    cell: GantryCell = env.unwrapped.cell  # type: ignore[attr-defined]
    for i in stations:
        cell.fail_station(i, repair_after=60.0)
    obs = _refresh(env)
    names = action_names(2)
    taken, delivered_before = [], cell.delivered
    for _ in range(12):
        mask = env.unwrapped.action_masks() if agent.approach == "basic" else None  # type: ignore[attr-defined]
        action = agent.act(obs, mask)
        obs, _, _, _, info = env.step(action)
        taken.append(names[action] + (" (error)" if info.get("error") else ""))
    return (
        f"next actions: {', '.join(taken)}; delivered {cell.delivered - delivered_before} meanwhile"
    )


def _refresh(env: gym.Env[Any, int]) -> np.ndarray[Any, Any]:
    """The observation after the scenario changed the cell behind the environment's back."""
    base = env.unwrapped
    assert isinstance(base, GantryEnv)
    fresh = base.encode(base.cell.state())
    if isinstance(env, RewardMachineEnv):
        return env.observation_of(fresh, env.u)
    return fresh


def eval_main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="gantry-eval", description="Evaluate a trained application model."
    )
    parser.add_argument("dir")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--hours", type=float, default=10.0)
    args = parser.parse_args(argv)
    out = Path(args.dir)
    if not (out / "application_model.pt").exists():
        print(
            f"error: {out}: no application_model.pt (train with gantry-train first)",
            file=sys.stderr,
        )
        return 2
    results = evaluate(out, args.episodes, args.hours)
    (out / "evaluation.json").write_text(json.dumps(results, indent=2))
    e, long = results["episodes"], results["long_run"]
    print(f"{out}: {results['approach']}")
    mean, sd = e["throughput_mean"], e["throughput_sd"]
    print(f"  {e['n']} twenty-minute episodes: {mean:.2f} parts/h (sd {sd:.2f})")
    print(f"  {long['hours']:g} h run: {long['throughput']:.2f} parts/h, {long['errors']} errors")
    if "meets_muller" in long:
        tail = ", ".join(long["inf_set_of_tail"])
        print(f"  trace meets 𝓕: {long['meets_muller']} (inf-set of the tail: {tail})")
    c = results["cycle"]
    env_len, machine_len = c["environment_actions"], c["machine_actions"]
    print(f"  cycle: {env_len} environment actions, {machine_len} machine actions")
    if c.get("returns"):
        print(f"  re-entries into {c['return_state']} after {c['returns']} actions")
    for name, text in results["scenarios"].items():
        print(f"  {name}: {text}")
    return 0


def train_cli() -> None:
    sys.exit(train_main())


def eval_cli() -> None:
    sys.exit(eval_main())
