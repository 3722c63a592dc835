"""The eager PyTorch train step that the numpy step (:mod:`rl.mlp`) replaced, kept as
the reference it is tested against (``tests/test_mlp.py``) and benchmarked against
(``benchmarks/bench_train_step.py``)."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from rl.dqn import DQNConfig, q_network
from rl.mlp import MLP


class TorchReference:
    """Online and target networks and Adam, in PyTorch, started from ``start``."""

    def __init__(self, start: MLP, config: DQNConfig) -> None:
        sizes = start.layout.sizes
        self.config = config
        self.q = q_network(sizes[0], sizes[-1], config)
        self.q.load_state_dict({k: torch.from_numpy(v) for k, v in start.state_dict().items()})
        self.target = copy.deepcopy(self.q)
        self.optimizer = torch.optim.Adam(self.q.parameters(), lr=config.learning_rate, fused=True)

    def loss(self, batch: dict[str, NDArray[Any]]) -> torch.Tensor:
        c = self.config
        inputs = torch.as_tensor(batch["inputs"])
        next_inputs = torch.as_tensor(batch["next_inputs"])
        actions = torch.as_tensor(batch["actions"])
        rewards = torch.as_tensor(batch["rewards"])
        terminals = torch.as_tensor(batch["terminals"])
        durations = torch.as_tensor(batch["durations"])
        next_masks = torch.as_tensor(batch["next_masks"])
        masked = c.approach == "basic" and c.mask != "none"
        with torch.no_grad():
            next_q = self.target(next_inputs)
            if masked:
                if c.mask == "multiply":
                    next_q = next_q * next_masks
                else:
                    next_q = next_q.masked_fill(~next_masks, -float("inf"))
            if c.double_dqn:
                online = self.q(next_inputs)
                if masked:
                    online = online.masked_fill(~next_masks, -float("inf"))
                best = next_q.gather(1, online.argmax(1, keepdim=True)).squeeze(1)
            else:
                best = next_q.max(1).values
            discount = (
                c.gamma**durations if c.time_discount else torch.full_like(durations, c.gamma)
            )
            target = rewards + torch.where(terminals, torch.zeros_like(best), discount * best)
        predicted = self.q(inputs).gather(1, actions.unsqueeze(1)).squeeze(1)
        loss_fn = nn.functional.mse_loss if c.loss == "mse" else nn.functional.smooth_l1_loss
        return loss_fn(predicted, target)

    def train_step(self, batch: dict[str, NDArray[Any]]) -> float:
        loss = self.loss(batch)
        self.optimizer.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        self.optimizer.step()
        return float(loss.detach())

    def gradients(self) -> NDArray[np.float32]:
        """The last step's gradients, flat, in the numpy network's layout."""
        parts = [p.grad.detach().numpy().ravel() for p in self.q.parameters() if p.grad is not None]
        return np.concatenate(parts).astype(np.float32)

    def parameters(self) -> NDArray[np.float32]:
        parts = [p.detach().numpy().ravel() for p in self.q.parameters()]
        return np.concatenate(parts).astype(np.float32)
