"""The thesis's cell, step for step as it was before cells became descriptions: digests
of whole episodes (every action's outcome, the cell's state, the environment's
observation and mask, and the machine's labels under every machine state) for each
baseline policy, kept in tests/data/cell_golden.json. Rewrite them with
``python -m tests.test_cell_golden --write`` only after a deliberate change."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest

from gantry.rm.labelling import GantryLabelling
from gantry.sim.config import CellConfig
from gantry.sim.env import GantryEnv
from gantry.sim.evaluation import cell_of
from gantry.sim.policies import make_policy

DATA = Path(__file__).parent / "data" / "cell_golden.json"
POLICY_NAMES = ("random", "masked-random", "greedy", "thesis", "optimal-cycle")
CASES = [(g, name, seed) for g in (2, 1) for name in POLICY_NAMES for seed in (0, 1)]


def digest(grippers: int, policy_name: str, seed: int, config: CellConfig | None = None) -> str:
    config = config or CellConfig(grippers=grippers)
    env = GantryEnv(config, include_grippers=True)
    labelling = GantryLabelling(config)
    policy = make_policy(policy_name, seed, config)
    obs, info = env.reset(seed=seed)
    h = hashlib.sha256()
    h.update(obs.tobytes())
    truncated = False
    while not truncated:
        cell = cell_of(env)
        before = info["state"]
        action = policy(cell)
        obs, reward, _, truncated, info = env.step(action)
        after = info["state"]
        labels = [sorted(labelling(u, before, action, after)) for u in labelling.states]
        record = (
            action,
            reward,
            round(info["duration"], 9),
            info["error"],
            info["delivered"],
            info["failures"],
            info["repairs"],
            (after.time, after.location, after.part_available, after.queue_length),
            (after.grippers, after.stations, after.delivered),
            info["action_mask"].tolist(),
            labels,
        )
        h.update(repr(record).encode())
        h.update(obs.tobytes())
    return h.hexdigest()


@pytest.mark.slow
@pytest.mark.parametrize(("grippers", "policy_name", "seed"), CASES)
def test_thesis_cell_unchanged(grippers: int, policy_name: str, seed: int) -> None:
    expected = json.loads(DATA.read_text())[f"{grippers}/{policy_name}/{seed}"]
    assert digest(grippers, policy_name, seed) == expected


if __name__ == "__main__" and "--write" in sys.argv:
    DATA.write_text(
        json.dumps({f"{g}/{n}/{s}": digest(g, n, s) for g, n, s in CASES}, indent=1) + "\n"
    )
