"""The DQN's multilayer perceptron in numpy: forward pass, the loss's gradients by hand
and Adam, with every parameter a view into one flat array.

The network is tiny (about 4,000 parameters), so an eager PyTorch step spends its time
on per-operation overhead, not arithmetic. Here a train step is a few dozen numpy
calls on preallocated buffers; ``tests/test_mlp.py`` checks the loss, the gradients
and Adam against PyTorch on fixed batches.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float32]
Loss = Literal["mse", "huber"]


@dataclass(frozen=True)
class Layout:
    """Layer sizes, which layers are followed by a ReLU, and the PyTorch state-dict
    names of each layer (``nn.Sequential`` numbers ReLUs too)."""

    sizes: tuple[int, ...]  # inputs, hidden..., outputs
    relu: tuple[bool, ...]  # one per linear layer
    names: tuple[str, ...]  # one per linear layer, e.g. "0", "2", "4", "6", "7"

    @staticmethod
    def of(
        inputs: int, outputs: int, hidden_layers: int, hidden_units: int, relu_layers: int
    ) -> Layout:
        sizes = (inputs, *([hidden_units] * hidden_layers), outputs)
        relu = (*(i < relu_layers for i in range(hidden_layers)), False)
        names, index = [], 0
        for has_relu in relu:
            names.append(str(index))
            index += 2 if has_relu else 1
        return Layout(sizes, relu, tuple(names))

    @property
    def parameters(self) -> int:
        return sum((a + 1) * b for a, b in zip(self.sizes, self.sizes[1:], strict=False))


class MLP:
    """Parameters of one network: ``flat`` holds them all; ``weights[i]`` (out, in) and
    ``biases[i]`` are views into it, in PyTorch's layout."""

    def __init__(self, layout: Layout, flat: Array | None = None) -> None:
        self.layout = layout
        self.flat = np.zeros(layout.parameters, np.float32) if flat is None else flat
        if self.flat.shape != (layout.parameters,) or self.flat.dtype != np.float32:
            raise ValueError(f"flat parameters must be float32 of shape ({layout.parameters},)")
        self.weights, self.biases = _views(self.flat, layout)

    def copy(self) -> MLP:
        return MLP(self.layout, self.flat.copy())

    def load(self, other: MLP) -> None:
        self.flat[:] = other.flat

    def forward(self, x: Array, activations: list[Array] | None = None) -> Array:
        """The outputs; ``activations``, if given, receives the input and every layer's
        output (what the backward pass needs)."""
        h = np.asarray(x, np.float32)
        if activations is not None:
            activations.append(h)
        for w, b, relu in zip(self.weights, self.biases, self.layout.relu, strict=True):
            h = h @ w.T
            h += b
            if relu:
                np.maximum(h, 0.0, out=h)
            if activations is not None:
                activations.append(h)
        return h

    def state_dict(self) -> dict[str, Array]:
        """PyTorch ``nn.Sequential`` names (``"0.weight"``, ...), copies."""
        result: dict[str, Array] = {}
        for name, w, b in zip(self.layout.names, self.weights, self.biases, strict=True):
            result[f"{name}.weight"] = w.copy()
            result[f"{name}.bias"] = b.copy()
        return result

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """From :meth:`state_dict` or a PyTorch module's state dict (tensors)."""
        for name, w, b in zip(self.layout.names, self.weights, self.biases, strict=True):
            for key, target in ((f"{name}.weight", w), (f"{name}.bias", b)):
                if key not in state:
                    raise KeyError(f"state dict has no {key!r}")
                value = np.asarray(_numpy(state[key]), np.float32)
                if value.shape != target.shape:
                    raise ValueError(f"{key}: shape {value.shape}, expected {target.shape}")
                target[...] = value


def _numpy(value: Any) -> Any:
    return value.detach().cpu().numpy() if hasattr(value, "detach") else value


def _views(flat: Array, layout: Layout) -> tuple[list[Array], list[Array]]:
    weights, biases, offset = [], [], 0
    for a, b in zip(layout.sizes, layout.sizes[1:], strict=False):
        weights.append(flat[offset : offset + a * b].reshape(b, a))
        offset += a * b
        biases.append(flat[offset : offset + b])
        offset += b
    return weights, biases


class Adam:
    """PyTorch's Adam (no weight decay, no amsgrad) on one flat parameter array."""

    def __init__(
        self,
        params: Array,
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ) -> None:
        self.params, self.lr, self.betas, self.eps = params, lr, betas, eps
        self.m = np.zeros_like(params)
        self.v = np.zeros_like(params)
        self.steps = 0
        self._tmp = np.zeros_like(params)

    def step(self, grad: Array) -> None:
        b1, b2 = self.betas
        self.steps += 1
        m, v, tmp = self.m, self.v, self._tmp
        m *= b1
        m += (1.0 - b1) * grad
        v *= b2
        np.multiply(grad, grad, out=tmp)
        tmp *= 1.0 - b2
        v += tmp
        bias1 = 1.0 - b1**self.steps
        bias2 = 1.0 - b2**self.steps
        np.sqrt(v, out=tmp)
        tmp /= np.float32(np.sqrt(bias2))
        tmp += np.float32(self.eps)
        np.divide(m, tmp, out=tmp)
        tmp *= np.float32(self.lr / bias1)
        self.params -= tmp

    def state_dict(self) -> dict[str, Any]:
        return {"m": self.m.copy(), "v": self.v.copy(), "steps": self.steps}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.m[:] = state["m"]
        self.v[:] = state["v"]
        self.steps = int(state["steps"])


class Gradients:
    """The gradient of a loss on the Q-values of the taken actions, for one network,
    into one flat array laid out like the network's parameters."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.flat = np.zeros(layout.parameters, np.float32)
        self.weights, self.biases = _views(self.flat, layout)
        self._ones = np.ones(0, np.float32)

    def loss_and_backward(
        self,
        net: MLP,
        inputs: Array,
        actions: NDArray[np.int64],
        target: Array,
        loss: Loss = "mse",
        experts: NDArray[np.int64] | None = None,
        margin: float = 0.8,
        weight: float = 1.0,
    ) -> float:
        """Mean loss between Q(inputs, actions) and ``target``; fills :attr:`flat`.
        With ``experts`` (an action per row, -1 where none), plus ``weight`` times the
        large-margin loss of learning from demonstrations (DQfD, Hester et al. 2018):
        max_a [Q(s, a) + margin·(a ≠ a_E)] − Q(s, a_E) on the rows that have one."""
        n = len(actions)
        activations: list[Array] = []
        h = net.forward(inputs, activations)
        rows = np.arange(n)
        diff = h[rows, actions] - target
        g = np.zeros_like(h)
        if loss == "mse":
            value = float(np.dot(diff, diff)) / n
            g[rows, actions] = diff * np.float32(2.0 / n)
        else:  # Huber with delta 1 (PyTorch's smooth_l1_loss with beta 1)
            a = np.abs(diff)
            value = float(np.where(a < 1.0, 0.5 * diff * diff, a - 0.5).sum()) / n
            g[rows, actions] = np.clip(diff, -1.0, 1.0) * np.float32(1.0 / n)
        if experts is not None and weight:
            value += self._margin(h, g, experts, margin, weight)
        ones = self._ones if len(self._ones) == n else np.ones(n, np.float32)
        self._ones = ones
        for i in range(len(net.weights) - 1, -1, -1):
            np.matmul(g.T, activations[i], out=self.weights[i])
            np.matmul(ones, g, out=self.biases[i])  # the column sums, cheaper than np.sum
            if i > 0:
                g = g @ net.weights[i]
                if self.layout.relu[i - 1]:
                    g *= activations[i] > 0
        return value

    @staticmethod
    def _margin(h: Array, g: Array, experts: NDArray[np.int64], margin: float, w: float) -> float:
        """The large-margin term's mean over the batch; adds its gradient to ``g``."""
        n = len(h)
        rows = np.flatnonzero(experts >= 0)
        if not len(rows):
            return 0.0
        expert = experts[rows]
        at = np.arange(len(rows))
        shifted = h[rows] + np.float32(margin)
        shifted[at, expert] -= np.float32(margin)
        best = shifted.argmax(axis=1)
        value = float((shifted[at, best] - h[rows, expert]).sum()) * w / n
        np.add.at(g, (rows, best), np.float32(w / n))
        np.add.at(g, (rows, expert), np.float32(-w / n))
        return value


def init_like_torch(layout: Layout, seed: int) -> MLP:
    """The parameters PyTorch's ``nn.Linear`` default initialisation gives under
    ``torch.manual_seed(seed)``, so that a run starts where the PyTorch path starts."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    layers: list[nn.Module] = []
    for a, b, relu in zip(layout.sizes, layout.sizes[1:], layout.relu, strict=False):
        layers.append(nn.Linear(a, b))
        if relu:
            layers.append(nn.ReLU())
    net = MLP(layout)
    net.load_state_dict(nn.Sequential(*layers).state_dict())
    return net


def masked_max(q: Array, masks: NDArray[np.bool_] | None, mode: str) -> Array:
    """Max over actions; ``mode`` "multiply" zeroes masked Q-values first (the thesis's
    multiply layer), "neg-inf" ignores them, "none" (or no masks) takes all."""
    if masks is None or mode == "none":
        best: Array = q.max(axis=1)
    elif mode == "multiply":
        best = (q * masks).max(axis=1)
    else:
        best = np.where(masks, q, -np.inf).max(axis=1).astype(np.float32)
    return best


def select(q: Array, masks: NDArray[np.bool_] | None, mode: str) -> NDArray[np.int64]:
    """Argmax over actions among the allowed ones (all with ``mode`` "none")."""
    chosen: NDArray[np.int64] = (
        q.argmax(axis=1)
        if masks is None or mode == "none"
        else np.where(masks, q, -np.inf).argmax(axis=1)
    )
    return chosen
