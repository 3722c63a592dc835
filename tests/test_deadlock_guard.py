"""The deadlock guard: loads after which the cell is stuck for good are refused by the
guarded masks (env, labelling), the cell never gets stuck under them, and the greedy
rule's actions always pass them."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from gantry.rm.labelling import GantryLabelling
from gantry.rm.machine import CellNaming
from gantry.sim.cell import EMPTY, OK, S_FAILED, GantryCell, judge
from gantry.sim.cellfile import load_cell, shipped_cells
from gantry.sim.config import CellConfig
from gantry.sim.env import GantryEnv
from gantry.sim.policies import make_policy

UNSEEN = sorted(Path(__file__).parent.parent.glob("benchmarks/cells/unseen/*.toml"))
CELLS = [*sorted(shipped_cells()), *(str(p) for p in UNSEEN)]


def stuck(cell: GantryCell) -> bool:
    """Every gripper full, no unload possible at any position, no station failed (a
    repair would empty it): nothing can ever be loaded or unloaded again."""
    if EMPTY in cell.grippers or S_FAILED in cell.stations:
        return False
    lay = cell.layout
    n = len(cell.grippers)
    unloads = range(lay.n_moves + n, lay.n_moves + 2 * n)
    return not any(
        judge(a, p, cell.head, cell.stations, cell.grippers, "never", lay, cell.parts)[0] == OK
        for p in range(lay.n_moves)
        for a in unloads
    )


def play(config: CellConfig, guard: bool, steps: int, seed: int) -> tuple[int, GantryEnv]:
    """Random allowed actions; the step at which the cell got stuck (-1: never)."""
    env = GantryEnv(config, deadlock_guard=guard)
    rng = random.Random(seed)
    _, info = env.reset(seed=seed)
    for step in range(steps):
        allowed = [a for a, ok in enumerate(info["action_mask"]) if ok]
        assert allowed, "the mask allows no action"
        _, _, _, truncated, info = env.step(rng.choice(allowed))
        if stuck(env.cell):
            return step, env
        if truncated:
            _, info = env.reset()
    return -1, env


def test_a_load_that_leaves_every_gripper_stuck_is_refused() -> None:
    config = CellConfig()
    cell = GantryCell(config, seed=0)
    cell.queue = 1
    cell.grippers = [1, EMPTY]  # an unprocessed part held, both stations busy
    cell.stations = [1, 1]
    load2 = config.layout.n_moves + 1
    assert cell.action_mask()[load2] and not cell.action_mask(deadlock_guard=True)[load2]
    cell.stations = [S_FAILED, 1]  # A's repair empties it: not stuck
    assert cell.action_mask(deadlock_guard=True)[load2]
    cell.stations = [1, 1]
    cell.grippers = [2, EMPTY]  # a processed part can always go to OUT
    assert cell.action_mask(deadlock_guard=True)[load2]


@pytest.mark.slow
@pytest.mark.parametrize("name", CELLS)
def test_guarded_random_play_never_gets_stuck(name: str) -> None:
    config = load_cell(name)
    step, _ = play(config, guard=True, steps=20_000, seed=1)
    assert step == -1


def test_unguarded_random_play_does_get_stuck() -> None:
    """The property above could fail: without the guard random play deadlocks."""
    stuck_on = [name for name in CELLS if play(load_cell(name), False, 20_000, 1)[0] >= 0]
    assert stuck_on == CELLS


@pytest.mark.parametrize("name", CELLS)
def test_greedy_acts_within_the_guard_and_the_labelling_agrees(name: str) -> None:
    config = load_cell(name)
    env = GantryEnv(config, deadlock_guard=True)
    labelling = GantryLabelling(config, deadlock_guard=True)
    naming = CellNaming(config)
    greedy = make_policy("greedy", 0, config)
    _, info = env.reset(seed=4)
    for _ in range(3_000):
        u = naming.state_name(tuple(env.cell.grippers))
        assert labelling.action_mask(u, info["state"]) == [bool(x) for x in info["action_mask"]]
        action = greedy(env.cell)
        assert info["action_mask"][action], env.action_labels[action]
        _, _, _, truncated, info = env.step(action)
        if truncated:
            _, info = env.reset()
