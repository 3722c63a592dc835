"""The learners ``gantry-train`` can use: adding one is one entry of :data:`LEARNERS`.

Light on purpose (the parsers read it before numpy or torch load): a learner names its
learner class (an :class:`rl.learner.Learner`) and its model loader by module path,
imported when a run starts."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import gymnasium as gym
    from numpy.typing import NDArray

    from gantry.experiments.settings import RunSettings
    from rl.learner import Learner

#: ``forward(observation) -> Q-values`` and whether the agent acts only among the mask.
Loaded = tuple[Callable[[Any], "NDArray[Any]"], bool]


@dataclass(frozen=True)
class LearnerSpec:
    """A learner of the cell: its class (an :class:`rl.learner.Learner`, which
    :class:`rl.trainer.Trainer`'s loop trains), the file its run keeps as the
    application model, and how that file is loaded."""

    help: str
    #: "module:Class" of the learner
    learner: str
    #: the application model's file in the run folder (the learner's ``model_file``)
    model_file: str
    #: "module:function" ``(out, settings, env) -> (forward, masked)`` (``settings``:
    #: the run's :class:`~gantry.experiments.settings.RunSettings`)
    loader: str
    #: what it changes in the approach's preset
    preset_changes: Mapping[str, Any] = field(default_factory=dict)
    #: options it does not take: (the option as a user writes it, whether a run spec
    #: and its resume flag give it)
    refuses: tuple[tuple[str, Callable[[Any, bool], bool]], ...] = ()


#: What ``--learner tabular`` changes in the approach's preset: epsilon falls per action
#: (no replay memory to fill first) and the greedy policy is selected on review episodes.
TABULAR: dict[str, Any] = {
    "alpha": 0.1,
    "epsilon_decay_actions": 1_000_000,
    "select": "evaluate",
    "select_every": 10,
}

LEARNERS: dict[str, LearnerSpec] = {
    "dqn": LearnerSpec(
        help="the DQN of rl.dqn (the thesis's)",
        learner="rl.dqn:DQNLearner",
        model_file="application_model.pt",
        loader="gantry.experiments.learners:load_network",
    ),
    "tabular": LearnerSpec(
        help="SMDP Q-learning on the cell's finite observations (adjusted only)",
        learner="rl.qlearning:TabularLearner",
        model_file="application_model.npz",
        loader="gantry.experiments.learners:load_table",
        preset_changes=TABULAR,
        refuses=(
            ("--preset auto", lambda spec, resume: spec.preset == "auto" and not resume),
            ("--double-dqn", lambda spec, resume: bool(spec.double_dqn)),
        ),
    ),
}


def _named(path: str) -> Any:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def learner_class(learner: str) -> type[Learner]:
    cls: type[Learner] = _named(LEARNERS[learner].learner)
    return cls


def load_application(
    learner: str, out: Path, settings: RunSettings, env: gym.Env[Any, int]
) -> Loaded:
    """The run's application model, as its learner loads it."""
    loaded: Loaded = _named(LEARNERS[learner].loader)(out, settings, env)
    return loaded


def refused(learner: str, spec: Any, resume: bool = False) -> str | None:
    """Why a run spec (:class:`gantry.experiments.spec.RunSpec`) does not fit ``learner``
    (an option it does not take), or None."""
    for option, given in LEARNERS[learner].refuses:
        if given(spec, resume):
            takers = [n for n, s in LEARNERS.items() if option not in dict(s.refuses)]
            return f"{option} is for --learner {', '.join(takers)}"
    return None


def load_network(out: Path, settings: RunSettings, env: gym.Env[Any, int]) -> Loaded:
    import numpy as np

    from rl.dqn import load_model

    config = settings.dqn
    space = env.observation_space
    assert space.shape is not None
    inputs, actions = int(space.shape[0]), int(env.action_space.n)  # type: ignore[attr-defined]
    net = load_model(out / LEARNERS["dqn"].model_file, inputs, actions, config)
    return (lambda obs: net.forward(np.asarray(obs, np.float32)[None])[0]), config.acts_masked


def load_table(out: Path, settings: RunSettings, env: gym.Env[Any, int]) -> Loaded:
    from rl.qlearning import load_table as read

    table = read(out / LEARNERS["tabular"].model_file)
    return table.values_of, False
