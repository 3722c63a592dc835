"""The learner interface: what :class:`rl.trainer.Trainer`'s loop needs of whatever
learns Q-values from experiences. The DQN (:class:`rl.dqn.DQNLearner`) and the tabular
learner (:class:`rl.qlearning.TabularLearner`) implement it; the loop (acting,
exploration, counterfactual experiences, model selection, checkpoints, metrics) is
the same for both."""

from __future__ import annotations

import random
from abc import ABC, abstractmethod
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from rl.dqn import DQNConfig

#: A step's experiences as network inputs, one row each: inputs, actions, rewards, next
#: inputs (zeros where terminal), terminal flags, durations.
Rows = tuple[
    NDArray[np.float32],
    NDArray[np.int64],
    NDArray[np.float32],
    NDArray[np.float32],
    NDArray[np.bool_],
    NDArray[np.float32],
]


class Learner(ABC):
    """Q-values of network inputs, learned from the experiences the loop adds.

    It keeps two sets of values: the online ones it learns and acts by, and the
    application model, a copy the loop's model selection keeps (:meth:`keep`). It
    shares the loop's random sources, so that a seed gives one run."""

    #: The application model's file in the run folder.
    model_file: ClassVar[str]

    def __init__(
        self,
        config: DQNConfig,
        input_size: int,
        n_actions: int,
        rng: random.Random,
        np_rng: np.random.Generator,
    ) -> None:
        self.config, self.input_size, self.n_actions = config, input_size, n_actions
        self.rng, self.np_rng = rng, np_rng
        self.start()

    @abstractmethod
    def start(self) -> None:
        """Make the learner's initial values and state from ``self.config`` (ValueError
        names a setting it cannot take)."""

    @abstractmethod
    def q_values(self, inputs: NDArray[np.float32]) -> NDArray[np.float32]:
        """The online Q-values of a batch of inputs."""

    @abstractmethod
    def add(
        self, rows: Rows, experts: NDArray[np.int64] | None, masks: NDArray[np.bool_] | None
    ) -> None:
        """Take a step's experiences; ``experts``: the guide's action per row (-1:
        none); ``masks``: the actions each next state allows (None: all)."""

    def learn(self, demonstration_weight: float, episode: int) -> float | None:
        """Learn after a step (``episode`` names it in errors); the loss, or None where
        nothing was learned. The default learns in :meth:`add` already."""
        return None

    def end_of_period(self) -> None:
        """The loop's period ends (every ``target_update_episodes``): the DQN updates
        its target network; learners that bootstrap from themselves do nothing."""
        return None

    @abstractmethod
    def restart(self, seed: int) -> None:
        """Learn again from the initial values of ``seed`` (an empty memory, no steps
        taken), keeping the application model."""

    @abstractmethod
    def keep(self) -> None:
        """Keep the online values as the application model."""

    @abstractmethod
    def snapshot(self) -> Any:
        """A copy of the online values (a candidate model), for :meth:`restore`."""

    @abstractmethod
    def restore(self, snapshot: Any) -> None:
        """The online values become ``snapshot``'s (a candidate played, or kept)."""

    @abstractmethod
    def save(self, folder: Path) -> None:
        """Write the application model to ``folder / model_file`` (atomically)."""

    @property
    @abstractmethod
    def experiences(self) -> int:
        """How many experiences it has taken."""

    @property
    def memory_fills(self) -> int:
        """How many times a replay memory has been filled (0: none to fill)."""
        return 0

    @property
    def gradient_steps(self) -> int:
        return 0

    def memory_statistics(self, env_columns: int) -> dict[str, Any] | None:
        """A replay memory's statistics (None: no memory, or an empty one)."""
        return None

    @abstractmethod
    def state(self) -> dict[str, Any]:
        """What a checkpoint holds of it."""

    @abstractmethod
    def load_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`state`'s result."""
