"""The RL layer: a reward-machine wrapper for any Gymnasium environment, counterfactual
experiences (thesis CRM and exact CRM), one training loop (``Trainer``) over a learner
interface (``Learner``) that the DQN and tabular Q-learning implement.

Names are imported on first use, so that ``import rl.seeds`` (say) stays light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rl.deep_agents import DeepAgent, DeepConfig
    from rl.dqn import DQNConfig, DQNLearner
    from rl.errors import RLError
    from rl.learner import Learner
    from rl.qlearning import (
        QLearningConfig,
        QTable,
        TabularLearner,
        greedy_episode,
        train_q_learning,
    )
    from rl.replay import ReplayMemory
    from rl.trainer import Rate, Trainer
    from rl.wrapper import ExactCounterfactuals, Experience, RewardMachineEnv

_WHERE = {
    "DeepAgent": "rl.deep_agents",
    "DeepConfig": "rl.deep_agents",
    "DQNConfig": "rl.dqn",
    "DQNLearner": "rl.dqn",
    "Learner": "rl.learner",
    "Rate": "rl.trainer",
    "Trainer": "rl.trainer",
    "RLError": "rl.errors",
    "TabularLearner": "rl.qlearning",
    "QLearningConfig": "rl.qlearning",
    "QTable": "rl.qlearning",
    "greedy_episode": "rl.qlearning",
    "train_q_learning": "rl.qlearning",
    "ReplayMemory": "rl.replay",
    "ExactCounterfactuals": "rl.wrapper",
    "Experience": "rl.wrapper",
    "RewardMachineEnv": "rl.wrapper",
}

__all__ = [
    "DQNConfig",
    "DQNLearner",
    "DeepAgent",
    "DeepConfig",
    "ExactCounterfactuals",
    "Experience",
    "Learner",
    "QLearningConfig",
    "QTable",
    "RLError",
    "Rate",
    "ReplayMemory",
    "RewardMachineEnv",
    "TabularLearner",
    "Trainer",
    "greedy_episode",
    "train_q_learning",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'rl' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)
