"""DQN with counterfactual experiences, readable top to bottom (after CleanRL's dqn.py).

One loop trains the thesis's three approaches (gantry-cell.md, "three learning
approaches"): ``adjusted`` and ``original`` learn on a :class:`RewardMachineEnv` from
every non-terminal machine state's experience; ``basic`` learns on the plain
environment, choosing and bootstrapping only over the actions its mask allows.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import random
import signal
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from rl.checkpoint import load, save_atomic
from rl.replay import ReplayMemory
from rl.wrapper import RewardMachineEnv

Approach = Literal["adjusted", "original", "basic"]


@dataclass(frozen=True)
class DQNConfig:
    """Training parameters; the presets give the thesis's values (Tables 9.4, 9.7, 9.11)."""

    approach: Approach = "adjusted"
    episodes: int = 100
    memory_size: int = 450_000
    min_replay: int = 10_000
    batch_size: int = 288
    epsilon_start: float = 1.0
    epsilon_decay: float = 0.998  # per episode, once the memory has been full
    min_epsilon: float = 0.001
    target_update_episodes: int = 7
    train_probability: float = 0.66
    gamma: float = 0.99
    time_discount: bool = True  # gamma ** duration
    loss: Literal["mse", "huber"] = "mse"
    double_dqn: bool = False
    hidden_layers: int = 4
    hidden_units: int = 32
    relu_layers: int = 3  # the thesis: four hidden layers, three of them ReLU
    #: Not given by the thesis: Adam with this learning rate (our choice).
    learning_rate: float = 1e-3
    #: basic approach: "multiply" (the thesis's multiply layer: masked Q-values become 0)
    #: or "neg-inf" (masked Q-values are -inf: never chosen, never bootstrapped).
    mask: Literal["multiply", "neg-inf"] = "neg-inf"
    seed: int = 0
    checkpoint_every: int = 25  # episodes
    #: ...but not sooner than this after the last checkpoint: the original approach's
    #: first 27,000 episodes last a few milliseconds each, and a checkpoint holds the
    #: whole replay memory (about 100 MB).
    checkpoint_min_seconds: float = 60.0
    #: Record the Q-values of the probe states every this many episodes (the thesis's
    #: Fig. 9.10-9.12 take every 25th episode).
    probe_every: int = 25

    @staticmethod
    def preset(approach: Approach, variant: str = "thesis") -> DQNConfig:
        """``adjusted``; ``original`` (variant ``origRM1``: decay 0.999, default;
        ``origRM2``: 0.998); ``basic`` (variant ``basicModel2``: the adjusted approach's
        parameters, no mask layer)."""
        if approach == "adjusted":
            return DQNConfig(approach="adjusted")
        if approach == "original":
            decay = 0.998 if variant == "origRM2" else 0.999
            return DQNConfig(approach="original", epsilon_decay=decay)
        if variant == "basicModel2":
            return DQNConfig(approach="basic", mask="neg-inf")
        return DQNConfig(
            approach="basic",
            memory_size=50_000,
            batch_size=64,
            epsilon_decay=0.9995,
            target_update_episodes=10,
            mask="multiply",
        )


def q_network(inputs: int, outputs: int, config: DQNConfig) -> nn.Sequential:
    layers: list[nn.Module] = []
    size = inputs
    for i in range(config.hidden_layers):
        layers.append(nn.Linear(size, config.hidden_units))
        if i < config.relu_layers:
            layers.append(nn.ReLU())
        size = config.hidden_units
    layers.append(nn.Linear(size, outputs))
    return nn.Sequential(*layers)


class Trainer:
    """Holds everything a run needs, so that it can be checkpointed and resumed."""

    def __init__(
        self,
        env: gym.Env[Any, int],
        config: DQNConfig,
        out: str | Path,
        throughput: Callable[[list[dict[str, Any]], float], float] | None = None,
        probes: Mapping[str, NDArray[np.float32]] | None = None,
    ) -> None:
        """``probes``: named network inputs whose Q-values the metrics record every
        ``config.probe_every`` episodes."""
        self.env, self.config, self.out = env, config, Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.throughput = throughput or _default_throughput
        torch.manual_seed(config.seed)
        self.rng = random.Random(config.seed)
        self.np_rng = np.random.default_rng(config.seed)
        space = env.observation_space
        assert isinstance(space, gym.spaces.Box)
        self.n_actions = int(env.action_space.n)  # type: ignore[attr-defined]
        self.input_size = int(space.shape[0])
        self.probes = {name: np.asarray(x, np.float32) for name, x in (probes or {}).items()}
        for name, x in self.probes.items():
            if x.shape != (self.input_size,):
                raise ValueError(
                    f"probe {name!r}: shape {x.shape}, the network takes ({self.input_size},)"
                )
        # The memory statistics group inputs by their environment part.
        self.env_columns = self.input_size
        if isinstance(env, RewardMachineEnv):
            self.env_columns -= len(env.machine_states)
        self.q = q_network(self.input_size, self.n_actions, config)
        self.target = copy.deepcopy(self.q)
        self.application = copy.deepcopy(self.q)
        # fused: one kernel per step instead of one per tensor, a third off each step
        self.optimizer = torch.optim.Adam(self.q.parameters(), lr=config.learning_rate, fused=True)
        self.memory = ReplayMemory(config.memory_size, self.input_size, self.n_actions)
        self.epsilon = config.epsilon_start
        self.episode = 0
        self.actions_total = 0
        self.review: list[float] = []  # throughputs since the last target update
        self.application_score = -float("inf")
        self.first_failure_episode: int | None = None
        self.first_fill_recorded = False
        self.stop_requested = False

    # ------------------------------------------------------------------ acting
    def _mask(self, info: dict[str, Any]) -> np.ndarray[Any, Any]:
        if self.config.approach == "basic" and "action_mask" in info:
            return np.asarray(info["action_mask"], dtype=bool)
        return np.ones(self.n_actions, dtype=bool)

    def act(
        self, obs: np.ndarray[Any, Any], mask: np.ndarray[Any, Any], greedy: bool = False
    ) -> int:
        allowed = np.flatnonzero(mask)
        if not greedy and self.rng.random() < self.epsilon:
            return int(allowed[self.rng.randrange(len(allowed))])
        with torch.no_grad():
            q = self.q(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))[0].numpy()
        q = np.where(mask, q, -np.inf)
        return int(np.argmax(q))

    # ------------------------------------------------------------------ learning
    def train_step(self) -> float:
        c = self.config
        batch = self.memory.sample(c.batch_size, self.np_rng)
        inputs = torch.as_tensor(batch["inputs"])
        next_inputs = torch.as_tensor(batch["next_inputs"])
        actions = torch.as_tensor(batch["actions"])
        rewards = torch.as_tensor(batch["rewards"])
        terminals = torch.as_tensor(batch["terminals"])
        durations = torch.as_tensor(batch["durations"])
        next_masks = torch.as_tensor(batch["next_masks"])
        with torch.no_grad():
            next_q = self.target(next_inputs)
            if c.approach == "basic":
                if c.mask == "multiply":
                    next_q = next_q * next_masks  # the thesis's multiply layer
                else:
                    next_q = next_q.masked_fill(~next_masks, -float("inf"))
            if c.double_dqn:
                online = self.q(next_inputs)
                if c.approach == "basic":
                    online = online.masked_fill(~next_masks, -float("inf"))
                best = next_q.gather(1, online.argmax(1, keepdim=True)).squeeze(1)
            else:
                best = next_q.max(1).values
            best = torch.where(torch.isfinite(best), best, torch.zeros_like(best))
            discount = (
                c.gamma**durations if c.time_discount else torch.full_like(durations, c.gamma)
            )
            target = rewards + torch.where(terminals, torch.zeros_like(best), discount * best)
        predicted = self.q(inputs).gather(1, actions.unsqueeze(1)).squeeze(1)
        loss_fn = nn.functional.mse_loss if c.loss == "mse" else nn.functional.smooth_l1_loss
        loss = loss_fn(predicted, target)
        self.optimizer.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        self.optimizer.step()
        return float(loss.detach())

    def remember(
        self,
        obs: np.ndarray[Any, Any],
        action: int,
        reward: float,
        next_obs: np.ndarray[Any, Any],
        info: dict[str, Any],
        terminated: bool,
    ) -> int:
        """Store the step's experiences; returns how many."""
        if self.config.approach == "basic":
            self.memory.add(
                obs,
                action,
                reward,
                next_obs,
                terminated,
                float(info.get("duration", 1.0)),
                self._mask(info),
            )
            return 1
        env = self.env
        assert isinstance(env, RewardMachineEnv)
        for e in info["experiences"]:
            u_in = env.observation_of(e.observation, env.machine_states[e.machine])
            if e.terminal:
                next_in = np.zeros(self.input_size, np.float32)
            else:
                next_in = env.observation_of(e.next_observation, env.machine_states[e.next_machine])
            self.memory.add(u_in, e.action, e.reward, next_in, e.terminal, e.duration)
        return len(info["experiences"])

    # ------------------------------------------------------------------ the loop
    def run_episode(self) -> dict[str, Any]:
        c = self.config
        start = time.perf_counter()
        obs, info = self.env.reset(seed=c.seed * 1_000_003 + self.episode)
        mask = self._mask(info)
        total = duration = 0.0
        steps = experiences = errors = 0
        infos: list[dict[str, Any]] = []
        losses: list[float] = []
        done = False
        while not done:
            action = self.act(obs, mask)
            next_obs, raw_reward, terminated, truncated, info = self.env.step(action)
            reward = float(raw_reward)
            experiences += self.remember(obs, action, reward, next_obs, info, terminated)
            if self.memory.size >= c.min_replay and self.rng.random() < c.train_probability:
                losses.append(self.train_step())
            if info.get("failures") and self.first_failure_episode is None:
                self.first_failure_episode = self.episode
            total += reward
            duration += float(info.get("duration", 1.0))
            errors += info.get("error") is not None
            steps += 1
            infos.append({"delivered": info.get("delivered", False)})
            obs, mask, done = next_obs, self._mask(info), terminated or truncated
        self.actions_total += steps
        score = self.throughput(infos, duration)
        self.review.append(score)
        if self.memory.filled_count > 0:
            self.epsilon = max(c.min_epsilon, self.epsilon * c.epsilon_decay)
        app_updated = False
        if (self.episode + 1) % c.target_update_episodes == 0:
            self.target.load_state_dict(self.q.state_dict())
            mean = float(np.mean(self.review))
            if mean > self.application_score:
                self.application.load_state_dict(self.q.state_dict())
                self.application_score, app_updated = mean, True
            self.review = []
        record: dict[str, Any] = {
            "episode": self.episode,
            "throughput": score,
            "return": total,
            "duration": duration,
            "steps": steps,
            "errors": errors,
            "actions_total": self.actions_total,
            "experiences_total": self.memory.added,
            "memory_fills": self.memory.filled_count,
            "epsilon": self.epsilon,
            "loss": float(np.mean(losses)) if losses else None,
            "first_failure_episode": self.first_failure_episode,
            "application_updated": app_updated,
            "wall_seconds": time.perf_counter() - start,
        }
        if isinstance(self.env, RewardMachineEnv):
            record["machine_states_visited"] = sorted(set(self.env.trace))
        if self.probes and self.episode % c.probe_every == 0:
            record["probe_q"] = self.probe_values()
        if self.memory.filled_count > 0 and not self.first_fill_recorded:
            self.write_memory_statistics("first_fill")
            self.first_fill_recorded = True
        self.episode += 1
        return record

    def probe_values(self) -> dict[str, list[float]]:
        """The Q-network's values of every action in each probe state."""
        names = list(self.probes)
        with torch.no_grad():
            q = self.q(torch.as_tensor(np.stack([self.probes[n] for n in names]))).numpy()
        return {n: [float(v) for v in q[i]] for i, n in enumerate(names)}

    def write_memory_statistics(self, moment: str) -> None:
        """Add the memory's statistics now, under ``moment``, to memory_stats.json."""
        path = self.out / "memory_stats.json"
        stats = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
        stats[moment] = {
            "episode": self.episode,
            **self.memory.statistics(self.env_columns),
        }
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(stats, indent=1), encoding="utf-8")
        tmp.replace(path)

    def train(
        self,
        episodes: int | None = None,
        on_episode: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        """Train until ``episodes`` in all (default: the config's); Ctrl-C stops after the
        current episode with a checkpoint (a second Ctrl-C aborts at once)."""
        goal = self.config.episodes if episodes is None else episodes
        previous = signal.getsignal(signal.SIGINT)

        def request_stop(signum: int, frame: object) -> None:
            if self.stop_requested:
                signal.signal(signal.SIGINT, previous)
                raise KeyboardInterrupt
            self.stop_requested = True
            print(
                "\nstopping after this episode (Ctrl-C again to abort without saving)", flush=True
            )

        signal.signal(signal.SIGINT, request_stop)
        try:
            last_save = time.monotonic()
            with (self.out / "metrics.jsonl").open("a", encoding="utf-8") as log:
                while self.episode < goal and not self.stop_requested:
                    record = self.run_episode()
                    log.write(json.dumps(record) + "\n")
                    log.flush()
                    if on_episode is not None:
                        on_episode(record)
                    due = (
                        self.episode % self.config.checkpoint_every == 0
                        and time.monotonic() - last_save >= self.config.checkpoint_min_seconds
                    )
                    if due or self.episode == goal:
                        self.save()
                        last_save = time.monotonic()
            if self.stop_requested:
                self.save()
            if self.memory.size:
                self.write_memory_statistics("end")
        finally:
            signal.signal(signal.SIGINT, previous)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        return {
            "config": dataclasses.asdict(self.config),
            "q": self.q.state_dict(),
            "target": self.target.state_dict(),
            "application": self.application.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "memory": self.memory.state_dict(),
            "epsilon": self.epsilon,
            "episode": self.episode,
            "actions_total": self.actions_total,
            "review": list(self.review),
            "application_score": self.application_score,
            "first_failure_episode": self.first_failure_episode,
            "first_fill_recorded": self.first_fill_recorded,
            "random": self.rng.getstate(),
            "numpy": self.np_rng.bit_generator.state,
            "torch": torch.get_rng_state(),
        }

    def save(self) -> Path:
        path = self.out / "checkpoint.pt"
        save_atomic(self.state_dict(), path)
        torch.save(self.application.state_dict(), self.out / "application_model.pt.tmp")
        (self.out / "application_model.pt.tmp").replace(self.out / "application_model.pt")
        return path

    def resume(self) -> None:
        """Continue exactly where the last checkpoint stopped; later log lines are cut."""
        state = load(self.out / "checkpoint.pt")
        self.q.load_state_dict(state["q"])
        self.target.load_state_dict(state["target"])
        self.application.load_state_dict(state["application"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.memory.load_state_dict(state["memory"])
        self.epsilon, self.episode = state["epsilon"], state["episode"]
        self.actions_total, self.review = state["actions_total"], list(state["review"])
        self.application_score = state["application_score"]
        self.first_failure_episode = state["first_failure_episode"]
        self.first_fill_recorded = state.get("first_fill_recorded", self.memory.filled_count > 0)
        self.rng.setstate(state["random"])
        self.np_rng.bit_generator.state = state["numpy"]
        torch.set_rng_state(state["torch"])
        log = self.out / "metrics.jsonl"
        if log.exists():
            lines = log.read_text(encoding="utf-8").splitlines()[: self.episode]
            tmp = log.with_suffix(".jsonl.tmp")
            tmp.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
            tmp.replace(log)


def _default_throughput(infos: list[dict[str, Any]], duration: float) -> float:
    """Deliveries per hour of simulated time (``info["delivered"]`` flags)."""
    delivered = sum(bool(i.get("delivered")) for i in infos)
    return delivered * 3600.0 / duration if duration > 0 else 0.0
