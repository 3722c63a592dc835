"""The gantry cell (thesis ch. 9): a discrete-event simulator and Gymnasium environments.

Importing the package registers ``gantry/Cell-v0`` (two grippers, the thesis's
experiment) and ``gantry/RunningExample-v0`` (one gripper, the running example); any
other cell is ``gymnasium.make("gantry/Cell-v0", config=load_cell("flow-shop"))``.
"""

import gymnasium

from gantry.errors import GantryError
from gantry.sim.cell import CellState, GantryCell, Outcome, Snapshot, judge
from gantry.sim.cellfile import CellFileError, dump_cell, load_cell, shipped_cells
from gantry.sim.config import (
    POSITIONS,
    CellConfig,
    ConfigError,
    Distribution,
    Failure,
    Product,
    Rewards,
    Stage,
    Station,
)

__all__ = [
    "POSITIONS",
    "CellConfig",
    "CellFileError",
    "CellState",
    "ConfigError",
    "Distribution",
    "Failure",
    "GantryCell",
    "GantryError",
    "Outcome",
    "Product",
    "Rewards",
    "Snapshot",
    "Stage",
    "Station",
    "dump_cell",
    "judge",
    "load_cell",
    "shipped_cells",
]

for _id, _config in (
    ("gantry/Cell-v0", CellConfig()),
    ("gantry/RunningExample-v0", CellConfig(grippers=1)),
):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id, entry_point="gantry.sim.env:GantryEnv", kwargs={"config": _config}
        )
