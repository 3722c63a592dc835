"""The numpy train step computes what the eager PyTorch step computes."""

from typing import Any

import numpy as np
import pytest
import torch
from numpy.typing import NDArray

from gantry.experiments.presets import thesis_preset
from rl import DQNConfig
from rl.dqn import layout
from rl.mlp import Adam, Gradients, init_like_torch, masked_max
from rl.torch_reference import TorchReference


def fixed_batch(n: int = 288, inputs: int = 22, actions: int = 9) -> dict[str, NDArray[Any]]:
    rng = np.random.default_rng(5)
    return {
        "inputs": (rng.random((n, inputs)) < 0.3).astype(np.float32),
        "next_inputs": (rng.random((n, inputs)) < 0.3).astype(np.float32),
        "actions": rng.integers(0, actions, n),
        "rewards": rng.choice([0.0, 1.0, 2.0, 5.0, -1.0], n).astype(np.float32),
        "terminals": rng.random(n) < 0.1,
        "durations": rng.uniform(1.0, 45.0, n).astype(np.float32),
        "next_masks": rng.random((n, actions)) < 0.7,
    }


def numpy_target(config: DQNConfig, net: Any, target: Any, batch: dict[str, Any]) -> Any:
    masks = batch["next_masks"] if config.approach == "basic" else None
    if config.double_dqn:
        next_q = target.forward(batch["next_inputs"])
        choice = (
            np.where(masks, net.forward(batch["next_inputs"]), -np.inf).argmax(1)
            if (masks is not None)
            else net.forward(batch["next_inputs"]).argmax(1)
        )
        if masks is not None and config.mask == "multiply":
            next_q = next_q * masks
        best = next_q[np.arange(len(choice)), choice]
    else:
        best = masked_max(target.forward(batch["next_inputs"]), masks, config.mask)
    discount = np.power(np.float32(config.gamma), batch["durations"])
    return (batch["rewards"] + np.where(batch["terminals"], 0.0, discount * best)).astype(
        np.float32
    )


CONFIGS = [
    DQNConfig(),
    DQNConfig(loss="huber"),
    DQNConfig(double_dqn=True),
    DQNConfig(approach="basic", mask="multiply"),
    DQNConfig(approach="basic", mask="neg-inf", double_dqn=True),
    DQNConfig(hidden_layers=2, relu_layers=2, hidden_units=16),
]


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: f"{c.approach}-{c.loss}-{c.mask}")
def test_loss_and_gradients_equal_pytorch(config: DQNConfig) -> None:
    torch.set_num_threads(1)
    batch = fixed_batch()
    net = init_like_torch(layout(22, 9, config), seed=1)
    # A target network apart from the online one, as in training.
    target = net.copy()
    target.flat += np.random.default_rng(2).normal(0, 0.05, target.flat.shape).astype(np.float32)
    reference = TorchReference(net, config)
    reference.target.load_state_dict(
        {k: torch.from_numpy(v) for k, v in target.state_dict().items()}
    )
    reference_loss = reference.loss(batch)
    reference_loss.backward()  # type: ignore[no-untyped-call]
    gradients = Gradients(net.layout)
    loss = gradients.loss_and_backward(
        net,
        batch["inputs"],
        batch["actions"],
        numpy_target(config, net, target, batch),
        config.loss,
    )
    assert loss == pytest.approx(float(reference_loss.detach()), rel=1e-5)
    np.testing.assert_allclose(gradients.flat, reference.gradients(), rtol=1e-5, atol=1e-6)


def test_adam_steps_equal_pytorch() -> None:
    torch.set_num_threads(1)
    config = DQNConfig()
    batch = fixed_batch()
    net = init_like_torch(layout(22, 9, config), seed=3)
    reference = TorchReference(net, config)
    gradients, adam = Gradients(net.layout), Adam(net.flat, lr=config.learning_rate)
    target = net.copy()
    for _ in range(20):
        reference.train_step(batch)
        gradients.loss_and_backward(
            net, batch["inputs"], batch["actions"], numpy_target(config, net, target, batch)
        )
        adam.step(gradients.flat)
    np.testing.assert_allclose(net.flat, reference.parameters(), rtol=1e-4, atol=1e-5)
    assert not np.allclose(net.flat, target.flat)  # the parameters did move


def test_a_diverged_loss_stops_training_with_a_message(tmp_path: Any) -> None:
    from rl.dqn import TrainingDiverged
    from rl.trainer import Trainer
    from tests.test_rl import gantry_env, small_config

    trainer = Trainer(gantry_env(), small_config(min_replay=50), tmp_path)
    trainer.learner.q.flat[:] = np.inf
    with pytest.raises(TrainingDiverged, match="diverged"):
        trainer.train()


def test_the_network_saves_in_pytorchs_format(tmp_path: Any) -> None:
    from rl.dqn import load_model, q_network, save_model

    config = DQNConfig()
    net = init_like_torch(layout(22, 9, config), seed=4)
    save_model(net, tmp_path / "m.pt")
    module = q_network(22, 9, config)
    module.load_state_dict(torch.load(tmp_path / "m.pt"))
    x = fixed_batch()["inputs"]
    np.testing.assert_allclose(
        module(torch.as_tensor(x)).detach().numpy(), net.forward(x), rtol=1e-5
    )
    assert np.array_equal(load_model(tmp_path / "m.pt", 22, 9, config).flat, net.flat)


def test_add_many_wraps_like_add() -> None:
    from rl import ReplayMemory

    one, many = ReplayMemory(5, 2, 3), ReplayMemory(5, 2, 3)
    rows = np.arange(14, dtype=np.float32).reshape(7, 2)
    for i, row in enumerate(rows):
        one.add(row, i % 3, float(i), row + 1, i % 2 == 0, 1.0 + i)
    many.add_many(
        rows[:3],
        np.arange(3) % 3,
        np.arange(3, dtype=np.float32),
        rows[:3] + 1,
        np.arange(3) % 2 == 0,
        1.0 + np.arange(3, dtype=np.float32),
    )
    many.add_many(
        rows[3:],
        np.arange(3, 7) % 3,
        np.arange(3, 7, dtype=np.float32),
        rows[3:] + 1,
        np.arange(3, 7) % 2 == 0,
        1.0 + np.arange(3, 7, dtype=np.float32),
    )
    for name in ("inputs", "next_inputs", "actions", "rewards", "terminals", "durations"):
        assert np.array_equal(getattr(one, name), getattr(many, name)), name
    assert (one.position, one.size, one.filled_count, one.added) == (
        many.position,
        many.size,
        many.filled_count,
        many.added,
    )


def test_basic_model2_has_no_mask_anywhere(tmp_path: Any) -> None:
    """The thesis's basicModel2 may choose invalid actions: they are errors."""
    import gymnasium as gym

    from rl.trainer import Trainer
    from tests.test_rl import read_metrics, small_config

    config = thesis_preset("basic", "basicModel2")
    assert config.mask == "none"
    small = small_config(approach="basic", mask="none", episodes=1)
    Trainer(gym.make("gantry/Cell-v0"), small, tmp_path).train()
    assert read_metrics(tmp_path)[0]["errors"] > 0
