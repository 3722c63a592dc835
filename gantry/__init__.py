"""The gantry cell (thesis ch. 9): a discrete-event simulator and Gymnasium environments.

Importing the package registers ``gantry/Cell-v0`` (two grippers, the thesis's
experiment) and ``gantry/RunningExample-v0`` (one gripper, the running example).
"""

import gymnasium

from gantry.cell import CellState, GantryCell, Outcome, Snapshot, judge
from gantry.config import POSITIONS, CellConfig, ConfigError

__all__ = [
    "POSITIONS",
    "CellConfig",
    "CellState",
    "ConfigError",
    "GantryCell",
    "Outcome",
    "Snapshot",
    "judge",
]

for _id, _config in (
    ("gantry/Cell-v0", CellConfig()),
    ("gantry/RunningExample-v0", CellConfig(grippers=1)),
):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point="gantry.env:GantryEnv", kwargs={"config": _config})
