"""``RewardMachineEnv``: any Gymnasium environment plus a reward machine and a
labelling function L(u, s, a, s'), with counterfactual experiences (CRM)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from rewardmachines import RewardMachine, RewardMachineError

Labelling = Callable[[str, Any, int, Any], frozenset[str] | set[str]]
StateOf = Callable[[Any, dict[str, Any]], Any]
#: The actions allowed in structured env state ``s`` when the machine is in ``u``.
ActionMaskOf = Callable[[str, Any], Sequence[bool] | NDArray[np.bool_]]
Mode = Literal["adjusted", "original"]
CRMSource = Literal["thesis", "exact"]


class ExactCounterfactuals(Protocol):
    """An environment that can replay an action from a snapshot taken before the real
    step, with its machine-relevant part set as machine state ``u`` stands for."""

    def snapshot(self) -> object: ...

    def counterfactual_step(
        self, snapshot: object, action: int, machine_state: str
    ) -> tuple[Any, Any, dict[str, Any]]:
        """``(next observation, next structured state, info)`` of the replay."""
        ...


@dataclass(frozen=True)
class Experience:
    """One (possibly counterfactual) experience for learning. Machine states are
    indices into the machine's non-terminal states; ``next_machine`` is -1 when the
    experience enters F (``terminal``: no bootstrapping)."""

    observation: NDArray[np.float32]
    machine: int
    action: int
    reward: float
    next_observation: NDArray[np.float32]
    next_machine: int
    terminal: bool
    duration: float
    #: The actions allowed after the experience (None: not recorded, or terminal).
    next_mask: NDArray[np.bool_] | None = None


def _state_from_observation(observation: Any, info: dict[str, Any]) -> Any:
    return observation


class RewardMachineEnv(gym.Wrapper[NDArray[np.float32], int, Any, int]):
    """Observation: the environment's (a 1-D Box) followed by the machine state's
    encoding: a one-hot among U \\ F, or with ``state_features`` each state's own
    feature vector (for example the factors of a product machine, so that a network
    generalises across states that share them). Reward: δ_r. Two modes:

    - ``original`` (thesis Algorithm 3): entering F ends the episode (``terminated``);
    - ``adjusted`` (Algorithm 4): the experience entering F is terminal for learning
      (``info["rm_terminal"]``), δ_f forwards on σ⁺ = L(u_F, s, a, s') and the episode
      goes on; the forwarding pays 0.

    ``info`` carries ``rm_state``, ``rm_next_state``, ``label``, ``forwarded``,
    ``rm_terminal`` and, with ``crm`` set, ``experiences``: one per non-terminal machine
    state, the real one included, with ``crm="thesis"`` on the observed next state and
    with ``crm="exact"`` on the next state that really follows (needs ``exact``).
    ``crm_samples`` > 0 caps them: the real machine state's experience and
    ``crm_samples - 1`` other states drawn at random (seeded by ``reset(seed=...)``), so
    that a step's cost no longer grows with the machine.
    ``state_of(obs, info)`` gives the state L reads (default: the observation).
    """

    def __init__(
        self,
        env: gym.Env[Any, int],
        machine: RewardMachine,
        labelling: Labelling,
        *,
        mode: Mode = "adjusted",
        crm: CRMSource | None = None,
        exact: ExactCounterfactuals | None = None,
        state_of: StateOf | None = None,
        crm_samples: int = 0,
        state_features: Mapping[str, Sequence[float]] | None = None,
        action_mask_of: ActionMaskOf | None = None,
    ) -> None:
        super().__init__(env)
        if mode not in ("adjusted", "original"):
            raise ValueError(f"mode must be 'adjusted' or 'original', not {mode!r}")
        if crm == "exact" and exact is None:
            raise ValueError("crm='exact' needs an environment that replays (exact=...)")
        if mode == "adjusted" and machine.terminal and not machine.forwarding_transitions():
            raise RewardMachineError(
                "the adjusted mode needs δ_f out of the terminal states; use mode='original'"
            )
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError("RewardMachineEnv needs a 1-D Box observation space")
        self.machine = machine
        self.labelling = labelling
        self.mode = mode
        self.crm = crm
        self.exact = exact
        self.state_of = state_of or _state_from_observation
        self.machine_states = machine.non_terminal
        self.crm_samples = 0
        self.action_mask_of = action_mask_of
        self.masks_recorded = False
        self._crm_rng = np.random.default_rng(0)
        self.sample_counterfactuals(crm_samples)
        self.machine_index = {u: i for i, u in enumerate(self.machine_states)}
        #: One row per non-terminal machine state, then F's row of zeros (index -1).
        self.machine_encoding = _encoding(self.machine_states, state_features)
        self.encoded: Literal["one-hot", "features"] = (
            "one-hot" if state_features is None else "features"
        )
        self.observation_space = gym.spaces.Box(
            np.concatenate([space.low, self.machine_encoding.min(axis=0)]).astype(np.float32),
            np.concatenate([space.high, self.machine_encoding.max(axis=0)]).astype(np.float32),
            dtype=np.float32,
        )
        self.u = machine.initial
        self._state: Any = None
        self._env_obs: NDArray[np.float32] | None = None
        self.trace: list[str] = []
        self.passed_terminal = 0

    def sample_counterfactuals(self, samples: int) -> None:
        """At most ``samples`` experiences per step (0: one per non-terminal state)."""
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 0:
            raise ValueError(f"crm_samples must be a non-negative integer, not {samples!r}")
        self.crm_samples = samples

    def record_masks(self, on: bool = True) -> None:
        """Give each experience the actions allowed in its next state (for a masked
        bootstrap); needs ``action_mask_of``."""
        if on and self.action_mask_of is None:
            raise ValueError("recording action masks needs action_mask_of (the allowed actions)")
        self.masks_recorded = on

    def observation_of(self, env_obs: Any, u: str) -> NDArray[np.float32]:
        """The environment's observation and the encoding of ``u`` (zeros for u in F)."""
        code = self.machine_encoding[self.machine_index.get(u, -1)]
        return np.concatenate([np.asarray(env_obs, dtype=np.float32), code])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._crm_rng = np.random.default_rng(seed)
        self.u = self.machine.initial
        self._state = self.state_of(obs, info)
        self._env_obs = np.asarray(obs, dtype=np.float32)
        self.trace = [self.u]
        self.passed_terminal = 0
        info = dict(info, rm_state=self.u)
        return self.observation_of(obs, self.u), info

    def _delta(self, u: str, label: frozenset[str] | set[str]) -> tuple[str, float]:
        taken = self.machine.delta(u, label)
        if taken is None:
            raise RewardMachineError(
                f"machine state {u!r} has no transition for label {sorted(label)}"
            )
        return taken

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        s, u, env_obs = self._state, self.u, self._env_obs
        snapshot = self.exact.snapshot() if self.crm == "exact" and self.exact else None
        obs, env_reward, terminated, truncated, info = self.env.step(action)
        s_next = self.state_of(obs, info)
        label = frozenset(self.labelling(u, s, action, s_next))
        reached, reward = self._delta(u, label)
        rm_terminal = reached in self.machine.terminal
        forwarded = False
        next_u = reached
        if rm_terminal:
            self.passed_terminal += 1
            if self.mode == "original":
                terminated = True
            else:
                sigma_plus = frozenset(self.labelling(reached, s, action, s_next))
                target = self.machine.forward(reached, sigma_plus)
                if target is None:
                    raise RewardMachineError(
                        f"δ_f of {reached!r} has no transition for {sorted(sigma_plus)}"
                    )
                next_u, forwarded = target, True
        info = dict(
            info,
            env_reward=env_reward,
            rm_state=u,
            rm_next_state=next_u,
            rm_reached=reached,
            label=label,
            forwarded=forwarded,
            rm_terminal=rm_terminal,
        )
        duration = float(info.get("duration", 1.0))
        next_env_obs = np.asarray(obs, dtype=np.float32)
        if self.crm is not None:
            assert env_obs is not None
            info["experiences"] = self._experiences(
                s, env_obs, action, s_next, next_env_obs, duration, snapshot, self._sampled(u)
            )
        self.u = next_u
        self._state, self._env_obs = s_next, next_env_obs
        self.trace.append(next_u)
        return self.observation_of(obs, next_u), reward, terminated, truncated, info

    def _experiences(
        self,
        s: Any,
        env_obs: NDArray[np.float32],
        action: int,
        s_next: Any,
        next_env_obs: NDArray[np.float32],
        duration: float,
        snapshot: object,
        states: list[int] | None = None,
    ) -> list[Experience]:
        """The experiences of the machine states ``states`` (indices; default all)."""
        result = []
        for i in range(len(self.machine_states)) if states is None else states:
            u = self.machine_states[i]
            obs_u, s_u, duration_u = next_env_obs, s_next, duration
            if self.crm == "exact":
                assert self.exact is not None
                obs_raw, s_u, replay_info = self.exact.counterfactual_step(snapshot, action, u)
                obs_u = np.asarray(obs_raw, dtype=np.float32)
                duration_u = float(replay_info.get("duration", duration))
            label = frozenset(self.labelling(u, s, action, s_u))
            reached, reward = self._delta(u, label)
            terminal = reached in self.machine.terminal
            next_mask = None
            if self.masks_recorded and not terminal:
                assert self.action_mask_of is not None
                next_mask = np.asarray(self.action_mask_of(reached, s_u), dtype=np.bool_)
            result.append(
                Experience(
                    env_obs,
                    i,
                    action,
                    reward,
                    obs_u,
                    -1 if terminal else self.machine_index[reached],
                    terminal,
                    duration_u,
                    next_mask,
                )
            )
        return result

    def _sampled(self, u: str) -> list[int] | None:
        """The machine states whose experiences a step records: all, or with
        ``crm_samples`` the real one first and others drawn without replacement."""
        k = len(self.machine_states)
        if not self.crm_samples or self.crm_samples >= k or u not in self.machine_index:
            return None
        real = self.machine_index[u]
        others = self._crm_rng.choice(k - 1, size=self.crm_samples - 1, replace=False)
        return [real, *(int(j) + int(j >= real) for j in others)]

    def real_experience(
        self,
        env_obs: NDArray[np.float32],
        action: int,
        reward: float,
        next_env_obs: NDArray[np.float32],
        info: dict[str, Any],
    ) -> Experience:
        """The experience of the real step (the one without CRM)."""
        terminal = bool(info["rm_terminal"])
        return Experience(
            env_obs,
            self.machine_index[info["rm_state"]],
            action,
            reward,
            next_env_obs,
            -1 if terminal else self.machine_index[info["rm_reached"]],
            terminal,
            float(info.get("duration", 1.0)),
        )

    @property
    def env_observation(self) -> NDArray[np.float32]:
        assert self._env_obs is not None
        return self._env_obs

    def meets_muller_condition(self, tail: float = 0.5) -> tuple[bool, frozenset[str]]:
        """Whether the states the agent visited in the last ``tail`` share of the run
        form a set in 𝓕 (the run's inf-set, estimated on a finite run)."""
        start = int(len(self.trace) * (1 - tail))
        inf = frozenset(self.trace[start:])
        return inf in self.machine.accepting, inf


def _encoding(
    states: Sequence[str], features: Mapping[str, Sequence[float]] | None
) -> NDArray[np.float32]:
    """The machine-state rows of the observation (see :class:`RewardMachineEnv`)."""
    if features is None:
        return np.vstack([np.eye(len(states)), np.zeros(len(states))]).astype(np.float32)
    missing = [u for u in states if u not in features]
    if missing:
        raise ValueError(f"state_features: no features for machine state {missing[0]!r}")
    rows = [np.asarray(features[u], dtype=np.float64) for u in states]
    width = {row.shape for row in rows}
    if len(width) != 1 or len(rows[0].shape) != 1 or not rows[0].size:
        raise ValueError(
            "state_features: every machine state needs a vector of the same non-zero length"
        )
    matrix = np.vstack(rows)
    if not np.isfinite(matrix).all():
        raise ValueError("state_features: features must be finite numbers")
    if len({row.tobytes() for row in matrix}) < len(states):
        # Two states the network cannot tell apart would share their Q-values.
        raise ValueError("state_features: two machine states have the same features")
    return np.vstack([matrix, np.zeros(matrix.shape[1])]).astype(np.float32)
