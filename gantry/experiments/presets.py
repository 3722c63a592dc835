"""``--preset auto``: training settings that follow from the cell, and the greedy rule
as the guide and the yardstick of every run.

The rule (docs/results.md, "A preset for any cell"), measured on the cell itself with
the greedy dispatching rule on the first review episode:

- ``A``: greedy's actions per delivered part; ``A0``: the same on the thesis's cell.
- ε falls linearly over ``30,000 · max(1, A / A0)`` actions (the ``fast`` preset's
  30,000 on the thesis's cell), and exploration follows the greedy rule half of the
  time, so that the memory holds good experiences from the first episode; and every
  real experience is labelled with greedy's action, which the network learns with
  DQfD's large-margin loss (margin 0.8), its weight falling from 1 to 0 over twice
  the exploration's length: a greedy-cloned start that the TD targets take over.
- Every approach acts only among the actions that are no error and bootstraps only
  over those (the basic approach's ``mask="neg-inf"``; the reward-machine approaches'
  ``act_mask``, each experience with its own machine state's allowed actions).
- The reward-machine approaches see the machine state as each gripper's content
  (``machine_input="features"``, the basic approach's encoding of the grippers, so
  that what is learnt for one gripper combination carries over to others) and learn
  from the real experience alone (``crm_samples=1``): on the three-products cell, after
  exploration ended, the review throughput swung between 3 and 67 parts/h (mean 27 to
  38) with 9 counterfactual experiences per action, thesis or exact, and held at 49 to
  72 (mean 67 to 68) without them.
- A livelock is ``max(20, 4 · A)`` actions without a positive reward. In use (not in
  the model selection's review), the application policy hands a model that has gone
  that long without a delivery or a change of the grippers to the greedy rule until one
  happens (``gantry.experiments.training.LearnedPolicy``).
- Every approach's masks refuse the loads after which the cell is stuck for good
  (``gantry.sim.cell.dead_end``; ``deadlock_guard`` in settings.json, set by ``gantry-train``).
- Model selection plays 20 review episodes every 10 episodes, each paired against
  greedy on the same episodes; the five best models of these reviews are kept as
  candidates, and when training ends each plays 100 further review episodes (paired
  against greedy too): the best on those (mean - 2 se) is the application model. The
  best of many 20-episode reviews is partly luck, and its review overstates it.
- Without ``--episodes``, ``--minutes`` or ``--actions``, the budget is five times
  the exploration's length in actions, and a run whose kept model does not beat greedy
  on its review episodes when that budget is spent learns again from scratch for up to
  as many actions (``extension_actions``, ``extension_restart``: new initial values,
  an empty memory, exploration and demonstrations from their start), and where that
  fails too, once more from another seed (``extension_attempts=2``), keeping its kept
  model until a new one beats it, and ends with the first review whose kept model
  beats greedy: a run that beats greedy in time ends where it would without it. A
  budget the user gives holds as it is (unless ``--set extension_actions=N``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import gymnasium as gym

from gantry.sim.config import CellConfig
from gantry.sim.env import GantryEnv
from gantry.sim.evaluation import Baseline, cell_of, play
from gantry.sim.policies import GreedyPolicy
from rl.dqn import Approach, DQNConfig
from rl.seeds import review_seeds

#: Each approach's presets from the thesis (and ``fast``, found here).
PRESETS: dict[str, tuple[str, ...]] = {
    "adjusted": ("thesis", "fast"),
    "original": ("thesis", "origRM1", "origRM2"),
    "basic": ("thesis", "basicModel2"),
}
#: ``--preset fast`` of the adjusted approach: chosen by the sweep in docs/results.md
#: ("A preset that learns quickly") on review episodes, never on validation episodes.
FAST = DQNConfig(
    approach="adjusted",
    memory_size=50_000,
    min_replay=2_000,
    epsilon_decay_actions=30_000,
    double_dqn=True,
    select="evaluate",
    select_every=10,
    review_episodes=5,
)


def thesis_preset(approach: Approach, variant: str = "thesis") -> DQNConfig:
    """``adjusted`` (variant ``fast``: learns within minutes, see docs/results.md);
    ``original`` (``origRM1``: decay 0.999, the default; ``origRM2``: 0.998);
    ``basic`` (``basicModel2``: the adjusted approach's parameters, no mask)."""
    if approach not in PRESETS:
        raise ValueError(f"unknown approach {approach!r}; choose from {', '.join(PRESETS)}")
    if variant not in PRESETS[approach]:
        raise ValueError(
            f"preset {variant!r} is not one of the {approach} approach's: "
            f"{', '.join(PRESETS[approach])}"
        )
    if approach == "adjusted":
        if variant == "fast":
            return FAST
        return DQNConfig(approach="adjusted")
    if approach == "original":
        decay = 0.998 if variant == "origRM2" else 0.999
        return DQNConfig(approach="original", epsilon_decay=decay)
    if variant == "basicModel2":
        return DQNConfig(approach="basic", mask="none")
    return DQNConfig(
        approach="basic",
        memory_size=50_000,
        batch_size=64,
        epsilon_decay=0.9995,
        target_update_episodes=10,
        mask="multiply",
    )


#: Each approach's presets: the thesis's and ``auto``.
PRESET_NAMES: dict[str, tuple[str, ...]] = {a: (*p, "auto") for a, p in PRESETS.items()}
#: The fast preset's exploration on the thesis's cell, in actions.
BASE_EXPLORATION = 30_000
#: The counterfactual sample that keeps an action's cost flat (the thesis's cell's
#: machine states): bench_cells.py's measure of sampled CRM.
MAX_EXPERIENCES = 9
#: The auto preset's experiences per action for the reward-machine approaches: the real one.
AUTO_EXPERIENCES = 1
GUIDE_PROBABILITY = 0.5
REVIEW_EPISODES = 20
#: The reviews' best models that training's end confirms, on as many further review
#: episodes as validation has.
CONFIRM_CANDIDATES = 5
CONFIRM_EPISODES = 100
#: The extensions a run whose kept model does not beat greedy may take, each learning
#: again from scratch from a seed of its own.
EXTENSION_ATTEMPTS = 2


def check_preset(approach: str, preset: str) -> str | None:
    """Why ``preset`` is not one of ``approach``'s, or None."""
    if preset in PRESET_NAMES.get(approach, ()):
        return None
    return (
        f"preset {preset!r} is not one of the {approach} approach's: "
        f"{', '.join(PRESET_NAMES.get(approach, ()))}"
    )


@functools.cache
def actions_per_part(cell: CellConfig) -> float:
    """Greedy's actions per delivered part on the first review episode of ``cell``."""
    result = play(Baseline("greedy", cell), cell, review_seeds(1)[0])
    return result.actions / max(result.delivered, 1)


def auto_config(approach: str, cell: CellConfig) -> DQNConfig:
    """``--preset auto`` for ``approach`` on ``cell`` (the rule in the module's text)."""
    a = actions_per_part(cell)
    scale = max(1.0, a / actions_per_part(CellConfig()))
    exploration = int(round(BASE_EXPLORATION * scale, -3))
    settings: dict[str, Any] = {
        "approach": approach,
        "epsilon_decay_actions": exploration,
        "guide_probability": GUIDE_PROBABILITY,
        "demonstration_weight": 1.0,
        "demonstration_decay_actions": 2 * exploration,
        "livelock_actions": max(20, math.ceil(4 * a)),
        "review_episodes": REVIEW_EPISODES,
        "confirm_candidates": CONFIRM_CANDIDATES,
        "confirm_episodes": CONFIRM_EPISODES,
        "extension_actions": 5 * exploration,
        "extension_restart": True,
        "extension_attempts": EXTENSION_ATTEMPTS,
    }
    if approach == "basic":
        settings["mask"] = "neg-inf"
    else:
        settings.update(crm_samples=AUTO_EXPERIENCES, machine_input="features", act_mask=True)
    return dataclasses.replace(FAST, **settings)


def auto_budget(config: DQNConfig) -> int:
    """The auto preset's default budget in actions."""
    return 5 * config.epsilon_decay_actions


def greedy_guide(env: gym.Env[Any, int], info: dict[str, Any]) -> int:
    """The greedy rule's action in the cell behind ``env`` (exploration's guide)."""
    return GreedyPolicy()(cell_of(env))


def greedy_reference(cell: CellConfig, episodes: int) -> list[float]:
    """Greedy's throughput on each of the ``episodes`` review episodes, through the
    evaluation's code path (the review env resets the same cell with the same seeds)."""
    greedy = Baseline("greedy", cell)
    env = GantryEnv(cell)
    return [play(greedy, cell, seed, env).throughput for seed in review_seeds(episodes)]
