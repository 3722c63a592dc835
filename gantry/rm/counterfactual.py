"""Exact counterfactual steps of the gantry cell for the RL layer's exact CRM.

``GantryCounterfactuals`` satisfies ``rl.ExactCounterfactuals`` structurally (this
module imports nothing of ``rl``): from a snapshot taken before the real step, it
replays the same action with the grippers set to what a machine state stands for.
"""

from __future__ import annotations

from typing import Any

from gantry.rm.labelling import GantryLabelling
from gantry.sim.cell import Snapshot
from gantry.sim.env import GantryEnv, Observation


class GantryCounterfactuals:
    def __init__(self, env: GantryEnv, labelling: GantryLabelling) -> None:
        self.env = env
        self.labelling = labelling

    def snapshot(self) -> Snapshot:
        return self.env.snapshot()

    def counterfactual_step(
        self, snapshot: object, action: int, machine_state: str
    ) -> tuple[Observation, Any, dict[str, Any]]:
        grippers = self.labelling.grippers_of(machine_state)
        if grippers is None:
            raise ValueError(f"{machine_state!r} stands for no gripper contents")
        assert isinstance(snapshot, Snapshot)
        obs, _, info = self.env.replay(snapshot, action, grippers)
        return obs, info["state"], info
