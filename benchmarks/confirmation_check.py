"""The model the review alone would have kept, on the validation episodes.

Run: ``python benchmarks/confirmation_check.py SWEEP_DIR`` on a sweep's folder (its
points' checkpoints hold the candidates' values) before archiving it. Training under
``confirm_candidates`` is the training without it (the candidates are copies, played
after training), and the review's choice is the first candidate (the best review,
the earliest of equals). So a run gives both rules' kept models from one training,
and each point gets ``review_best.json``: the review's choice paired against greedy on
the very validation episodes ``gantry-eval`` plays (where the confirmation kept
another candidate; else the file says it kept the same one).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from gantry.experiments.settings import RunSettings
from gantry.experiments.training import LearnedPolicy
from gantry.sim.evaluation import Baseline, paired, play
from rl.checkpoint import load
from rl.dqn import layout
from rl.mlp import init_like_torch
from rl.seeds import episode_seeds

FILE = "review_best.json"


def review_best(point: Path, episodes: int = 100) -> dict[str, Any] | None:
    """The review's choice of ``point`` paired against greedy (None: no confirmation)."""
    selection = json.loads((point / "selection.json").read_text())
    confirmation = selection.get("confirmation")
    if confirmation is None:
        return None
    first = confirmation["candidates"][0]
    result: dict[str, Any] = {"kept_episode": first["kept_episode"]}
    if confirmation["chosen"] == 0:
        return {**result, "same_as_kept": True}
    values = np.asarray(load(point / "checkpoint.pt")["candidates"][0]["values"], np.float32)
    agent = _agent(point, values)
    cell = agent.cell
    greedy = Baseline("greedy", cell)
    seeds = episode_seeds("validation", episodes)
    played = {}
    for name, policy in (("agent", agent), ("greedy", greedy)):
        env = policy.make_env(cell)
        played[name] = [play(policy, cell, seed, env) for seed in seeds]
    against = paired(played["agent"], played["greedy"]).as_dict()
    return {**result, "same_as_kept": False, "paired_greedy": against}


def _agent(point: Path, values: np.ndarray[Any, Any]) -> LearnedPolicy:
    """The run's policy (its guard, masks, environment) acting by ``values`` instead of
    its application model."""
    agent = LearnedPolicy(point)
    space = agent.make_env(agent.cell).observation_space
    assert space.shape is not None
    net = init_like_torch(
        layout(int(space.shape[0]), agent.cell.n_actions, RunSettings.read(point).dqn), 0
    )
    net.flat[:] = values
    agent.forward = lambda obs: net.forward(np.asarray(obs, np.float32)[None])[0]
    return agent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--episodes", type=int, default=100, help="validation episodes")
    args = parser.parse_args()
    for point in sorted(p for p in args.sweep.iterdir() if (p / "selection.json").exists()):
        if (point / FILE).exists():
            continue
        result = review_best(point, args.episodes)
        if result is None:
            continue
        (point / FILE).write_text(json.dumps(result, indent=2))
        paired = result.get("paired_greedy")
        figure = "the same model" if paired is None else f"{paired['mean_difference']:+.2f}"
        print(f"{point.name}: review's choice (episode {result['kept_episode']}): {figure}")


if __name__ == "__main__":
    main()
