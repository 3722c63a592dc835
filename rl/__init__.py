"""The RL layer: a reward-machine wrapper for any Gymnasium environment, counterfactual
experiences (thesis CRM and exact CRM), DQN and tabular Q-learning."""

from rl.dqn import DQNConfig, Trainer
from rl.qlearning import QLearningConfig, QTable, greedy_episode, train_q_learning
from rl.replay import ReplayMemory
from rl.wrapper import ExactCounterfactuals, Experience, RewardMachineEnv

__all__ = [
    "DQNConfig",
    "ExactCounterfactuals",
    "Experience",
    "QLearningConfig",
    "QTable",
    "ReplayMemory",
    "RewardMachineEnv",
    "Trainer",
    "greedy_episode",
    "train_q_learning",
]
