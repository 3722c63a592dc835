"""The office world (Toro Icarte et al., JAIR 2022): nine rooms of 3x3 cells on a 12x9
grid, with doors between some rooms, the corner rooms' marks a-d, coffee, the mail, the
office and six decorations.

The world knows nothing of tasks: its observation is the agent's cell ``(x, y)`` and
:func:`labelling` says which object lies under the agent. The tasks are reward
machines in ``rl/domains/machines/``; :data:`OFFICE_TASKS` names them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any

from rewardmachines import RewardMachine
from rl.domains.grid import GridWorld
from rl.domains.model import DeterministicModel, task_machine

Cell = tuple[int, int]

WIDTH, HEIGHT = 12, 9
START: Cell = (2, 1)
#: up, right, down, left (the order of the published world); "up" raises y
MOVES: tuple[Cell, ...] = ((0, 1), (1, 0), (0, -1), (-1, 0))
OBJECTS: dict[Cell, str] = {
    (1, 1): "a",
    (1, 7): "b",
    (10, 7): "c",
    (10, 1): "d",
    (7, 4): "mail",
    (8, 2): "coffee",
    (3, 6): "coffee",
    (4, 4): "office",
    **dict.fromkeys([(4, 1), (7, 1), (4, 7), (7, 7), (1, 4), (10, 4)], "decoration"),
}
#: Doors between rooms, as the pairs of cells they join.
DOORS: frozenset[frozenset[Cell]] = frozenset(
    [frozenset({(x, y), (x + 1, y)}) for y in (1, 7) for x in (2, 5, 8)]
    + [frozenset({(x, 5), (x, 6)}) for x in (1, 4, 7, 10)]
    + [frozenset({(x, 2), (x, 3)}) for x in (1, 10)]
)
PROPOSITIONS = ("a", "b", "c", "d", "coffee", "mail", "office", "decoration")

#: task name -> machine file (the four tasks of the paper, and a continuing patrol)
OFFICE_TASKS: dict[str, str] = {
    "coffee": "office_coffee.rm",
    "mail": "office_mail.rm",
    "coffee-mail": "office_coffee_mail.rm",
    "patrol": "office_patrol.rm",
    "patrol-forever": "office_patrol_forever.rm",
}


#: How stepping on a decoration ends a task: "ours" (the machine files: it enters
#: ``broke``, reward 0) or "published", the published code's rule (below).
RULES = ("ours", "published")


def office_machine(task: str, rule: str = "ours") -> RewardMachine:
    """The reward machine of an office task (see :data:`OFFICE_TASKS`), under ``rule``.

    ``"published"``: in the published reward-machine code a label that matches no edge
    sends the run to the terminal index -1, and the reward is looked up by target,
    ``delta_r[u][-1]``; so in a state with an edge into the goal (the task's last
    machine state) stepping on a decoration pays the goal's reward and ends the episode
    as a success. This machine does that openly: there, the decoration edge leads to the
    goal with its reward; elsewhere it still enters ``broke``.
    """
    machine = task_machine("office", OFFICE_TASKS, task)
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r}; choose from {', '.join(RULES)}")
    if rule == "ours":
        return machine
    goals = {
        t.source: t
        for t in machine.transitions
        if t.target in machine.terminal and t.target != "broke" and t.reward > 0
    }
    if not goals:
        raise ValueError(f"office task {task!r} has no goal edge for the published rule")
    transitions = [
        dataclasses.replace(t, target=goals[t.source].target, reward=goals[t.source].reward)
        if t.source in goals and t.target == "broke"
        else t
        for t in machine.transitions
    ]
    return RewardMachine(
        states=machine.states,
        propositions=machine.propositions,
        initial=machine.initial,
        transitions=transitions,
        terminal=machine.terminal,
        accepting=machine.accepting,
        assume=machine.assume,
        name=f"{machine.name} (the published code's decoration rule)",
    )


def move(cell: Cell, action: int) -> Cell:
    """The cell an action leads to: walls (room sides without a door, the grid's edge)
    keep the agent where it is."""
    dx, dy = MOVES[action]
    x, y = cell
    target = (x + dx, y + dy)
    if not (0 <= target[0] < WIDTH and 0 <= target[1] < HEIGHT):
        return cell
    same_room = (x // 3, y // 3) == (target[0] // 3, target[1] // 3)
    if same_room or frozenset({cell, target}) in DOORS:
        return target
    return cell


def cells() -> Iterator[Cell]:
    return ((x, y) for x in range(WIDTH) for y in range(HEIGHT))


def model() -> DeterministicModel:
    """The world as a deterministic model, for exact optima (rl.domains.model)."""
    return DeterministicModel(
        states=tuple(cells()),
        actions=4,
        step=move,  # type: ignore[arg-type]
        labels=_objects_at,
        start=START,
    )


def _objects_at(cell: object) -> set[str]:
    found = OBJECTS.get(cell)  # type: ignore[call-overload]
    return {found} if found else set()


def labelling(u: str, s: Any, action: int, s_next: Any) -> set[str]:
    """The object under the agent after the step (``s_next`` is the observation)."""
    return _objects_at((int(s_next[0]), int(s_next[1])))


class OfficeWorld(GridWorld):
    """The office world as an environment: observation ``(x, y)``; actions up, right,
    down, left; ``horizon`` steps make an episode (truncated)."""

    def __init__(self, horizon: int = 1000) -> None:
        super().__init__(START, move, max(WIDTH, HEIGHT) - 1, horizon)

    def render_text(self) -> str:
        """The map as text, top row first: objects by initial, ``A`` the agent."""
        marks = {"coffee": "C", "mail": "M", "office": "O", "decoration": "*"}
        rows = []
        for y in reversed(range(HEIGHT)):
            row = ""
            for x in range(WIDTH):
                found = OBJECTS.get((x, y))
                row += "A" if (x, y) == self.cell else marks.get(found or "", found or ".")
            rows.append(row)
        return "\n".join(rows)
