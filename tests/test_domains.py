"""The office world: its walls and doors, its task machines, their exact optima and
the Gymnasium contract."""

from __future__ import annotations

import pytest
from gymnasium.utils.env_checker import check_env

from rewardmachines import check
from rl.domains import office
from rl.domains.model import epsilon_greedy_reward_per_step, greedy_steps, optimal_q
from rl.wrapper import RewardMachineEnv


def test_walls_and_doors() -> None:
    up, right, down, left = range(4)
    assert office.move((2, 1), right) == (3, 1)  # a door between the lower rooms
    assert office.move((2, 2), right) == (2, 2)  # a wall beside it
    assert office.move((1, 2), up) == (1, 3)  # the door up from the lower left room
    assert office.move((4, 2), up) == (4, 2)  # no door up from the lower middle room
    assert office.move((4, 5), up) == (4, 6)
    assert office.move((0, 0), left) == (0, 0) and office.move((11, 8), up) == (11, 8)
    # every move is undone by the opposite one, or blocked both ways
    for cell in office.cells():
        for action, back in ((up, down), (right, left)):
            target = office.move(cell, action)
            assert target == cell or office.move(target, back) == cell


@pytest.mark.parametrize(
    ("task", "steps"), [("coffee", 15), ("mail", 29), ("coffee-mail", 29), ("patrol", 30)]
)
def test_shortest_safe_routes(task: str, steps: int) -> None:
    """The greedy policy of value iteration takes the shortest route that steps on no
    decoration (counted by hand on the map)."""
    machine = office.office_machine(task)
    assert greedy_steps(office.model(), machine, optimal_q(office.model(), machine, 0.9)) == steps


@pytest.mark.parametrize("task", office.OFFICE_TASKS)
def test_task_machines_are_well_formed(task: str) -> None:
    report = check(office.office_machine(task))
    assert report.well_formed, report.failures()


def test_patrol_forever_is_continuing_with_forwarding() -> None:
    machine = office.office_machine("patrol-forever")
    assert machine.is_continuing and machine.forwarding_transitions()


def test_exploration_lowers_the_optimal_reward_per_step() -> None:
    machine = office.office_machine("coffee")
    q = optimal_q(office.model(), machine, 0.9)
    greedy = epsilon_greedy_reward_per_step(
        office.model(), machine, q, epsilon=0.0, episodes=5, horizon=1000, seed=0
    )
    assert greedy == pytest.approx(1 / 15)
    noisy = epsilon_greedy_reward_per_step(
        office.model(), machine, q, epsilon=0.1, episodes=300, horizon=1000, seed=0
    )
    assert 0.03 < noisy < greedy


def test_unknown_task_and_bad_horizon() -> None:
    with pytest.raises(ValueError, match="unknown office task 'tea'"):
        office.office_machine("tea")
    with pytest.raises(ValueError, match="horizon"):
        office.OfficeWorld(horizon=0)


def test_gymnasium_contract_and_labelling() -> None:
    world = office.OfficeWorld(horizon=20)
    check_env(world, skip_render_check=True)
    env = RewardMachineEnv(
        world, office.office_machine("patrol-forever"), office.labelling, mode="adjusted"
    )
    env.reset(seed=0)
    _, _, _, _, info = env.step(3)  # left from (2, 1) onto a
    assert info["label"] == frozenset({"a"}) and info["rm_next_state"] == "seek_b"


def test_craft_maps_and_tasks() -> None:
    from rl.domains import craft

    for k in range(11):
        world = craft.craft_map(k)
        assert (world.height, world.width) == (41, 41)
        assert set(world.objects.values()) <= set(craft.OBJECTS.values())
    with pytest.raises(ValueError, match="unknown craft map 11"):
        craft.craft_map(11)
    with pytest.raises(ValueError, match="exactly one agent"):
        craft.CraftMap("XXX\nX X\nXXX")
    with pytest.raises(ValueError, match="line 2, column 2: unknown '%'"):
        craft.CraftMap("XXX\nX%A\nXXX")
    for task in craft.CRAFT_TASKS:
        assert check(craft.craft_machine(task)).well_formed


def test_craft_world_moves_and_labels() -> None:
    from rl.domains import craft

    world = craft.CraftMap("XXXXX\nXA aX\nX  bX\nXXXXX")
    up, right, down, left = range(4)
    assert world.start == (1, 1)
    assert world.move((1, 1), up) == (1, 1) and world.move((1, 1), right) == (1, 2)
    assert world.move((1, 1), down) == (2, 1) and world.move((1, 1), left) == (1, 1)
    assert world.labels((1, 3)) == {"wood"} and world.labels((2, 3)) == {"toolshed"}
    machine = craft.craft_machine("plank")  # wood, then the toolshed
    assert greedy_steps(world.model(), machine, optimal_q(world.model(), machine, 0.9)) == 3
    env = craft.CraftWorld(0, horizon=10)
    check_env(env, skip_render_check=True)


def test_office_map_as_text() -> None:
    rows = office.OfficeWorld().render_text().splitlines()
    assert len(rows) == office.HEIGHT and all(len(r) == office.WIDTH for r in rows)
    assert rows[office.HEIGHT - 1 - 1][2] == "A" and rows[office.HEIGHT - 1 - 4][4] == "O"


def test_a_one_hot_cell_names_the_same_cell_and_labels() -> None:
    import numpy as np

    from rl.domains.grid import OneHotCell, cell_of

    world = OneHotCell(office.OfficeWorld(horizon=5))
    obs, info = world.reset(seed=0)
    assert world.observation_space.contains(obs) and obs.sum() == 1.0
    assert int(np.argmax(obs)) == info["cell"][0] * 12 + info["cell"][1]
    env = RewardMachineEnv(
        world, office.office_machine("coffee"), office.labelling, state_of=cell_of, mode="original"
    )
    env.reset(seed=0)
    for action in (1, 1):  # right, right: onto the decoration at (4, 1)
        _, _, terminated, _, info = env.step(action)
    assert info["label"] == frozenset({"decoration"}) and terminated


def _shortest_success(machine: object) -> int | None:
    """Steps of the shortest route from the start that ends with a positive reward."""
    from collections import deque

    from rewardmachines import RewardMachine

    assert isinstance(machine, RewardMachine)
    start = (office.START, machine.initial)
    seen, queue = {start: 0}, deque([start])
    while queue:
        cell, u = queue.popleft()
        for action in range(4):
            nxt = office.move(cell, action)
            v, reward = machine.delta(u, frozenset(office.labelling(u, cell, action, nxt)))
            if v in machine.terminal:
                if reward > 0:
                    return seen[(cell, u)] + 1
                continue
            if (nxt, v) not in seen:
                seen[(nxt, v)] = seen[(cell, u)] + 1
                queue.append((nxt, v))
    return None


@pytest.mark.parametrize(
    ("task", "ours", "published"),
    [("coffee", 15, 11), ("mail", 29, 23), ("coffee-mail", 29, 23), ("patrol", 30, 25)],
)
def test_the_published_decoration_rule_shortens_the_successful_routes(
    task: str, ours: int, published: int
) -> None:
    assert _shortest_success(office.office_machine(task)) == ours
    machine = office.office_machine(task, "published")
    assert _shortest_success(machine) == published
    assert check(machine).well_formed
    # only the last machine state pays for a decoration; earlier ones still break
    paying = {t.source for t in machine.transitions if "decoration" in t.label() and t.reward}
    assert len(paying) == 1 and all(
        t.target == "broke"
        for t in machine.transitions
        if "decoration" in t.label() and t.source not in paying
    )


def test_an_unknown_office_rule_is_an_error() -> None:
    with pytest.raises(ValueError, match="unknown rule 'spot'; choose from ours, published"):
        office.office_machine("coffee", "spot")


def test_the_published_rule_gives_the_published_normalisation() -> None:
    # the published constant for the coffee task is 0.0729 per step (epsilon 0.1)
    model, machine = office.model(), office.office_machine("coffee", "published")
    q = optimal_q(model, machine, 0.9, tolerance=1e-6)
    value = epsilon_greedy_reward_per_step(
        model, machine, q, epsilon=0.1, episodes=4000, horizon=1000, seed=7
    )
    assert abs(value - 0.0729) < 0.002
