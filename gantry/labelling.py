"""Labelling functions L(u, s, a, s') for the shipped gantry reward machines.

The machine state ``u`` is read as the (possibly hypothetical) gripper contents, so the
label is right for counterfactual machine states too: a load with gripper g is valid
under u iff g is empty in u and a part can be picked up at the position in s, and so
on — the same rule (:func:`gantry.cell.judge`) the simulator applies to its own
grippers. Out of a terminal state (Error), the label describes the real grippers in s'
(σ⁺ of Algorithm 4). This module imports :mod:`rewardmachines`; the simulator does not.
"""

from __future__ import annotations

from gantry.cell import (
    EMPTY,
    GRIPPER_NAMES,
    OK,
    PROCESSED,
    STATION_NAMES,
    UNPROCESSED,
    CellState,
    judge,
)
from gantry.config import POSITIONS, CellConfig
from rewardmachines.library import STATUSES, gripper_state_name

_CONTENT = {name: i for i, name in enumerate(GRIPPER_NAMES)}
_STATUS_OF_CONTENT = {
    EMPTY: "empty",
    UNPROCESSED: "filled_unprocessed",
    PROCESSED: "filled_processed",
}
_STATION = {name: i for i, name in enumerate(STATION_NAMES)}

RUNNING_EXAMPLE_STATES = {
    "Loader empty": (EMPTY,),
    "Loader filled (unprocessed)": (UNPROCESSED,),
    "Loader filled (processed)": (PROCESSED,),
}


_CONTENT_OF_STATUS = {status: c for c, status in _STATUS_OF_CONTENT.items()}
TWO_GRIPPER_STATES = {
    gripper_state_name(s1, s2): (_CONTENT_OF_STATUS[s1], _CONTENT_OF_STATUS[s2])
    for s1 in STATUSES
    for s2 in STATUSES
}


class GantryLabelling:
    """L(u, s, a, s') for the two-gripper machine (``grippers=2``, thesis 9.2) or the
    running example's machine (``grippers=1``, Table 11.1)."""

    def __init__(self, config: CellConfig | None = None) -> None:
        self.config = config or CellConfig()
        self.states = TWO_GRIPPER_STATES if self.config.grippers == 2 else RUNNING_EXAMPLE_STATES

    def grippers_of(self, u: str) -> tuple[int, ...] | None:
        """The gripper contents a machine state stands for (None: a terminal state)."""
        return self.states.get(u)

    def machine_state(self, grippers: tuple[int, ...] | list[int]) -> str:
        return next(u for u, g in self.states.items() if g == tuple(grippers))

    def __call__(self, u: str, s: CellState, action: int, s_next: CellState) -> frozenset[str]:
        grippers = self.grippers_of(u)
        if grippers is None:  # σ⁺ out of a terminal state: the grippers really held
            return self._statuses(tuple(_CONTENT[g] for g in s_next.grippers), finished=-1)
        error, gripper, content = judge(
            action,
            POSITIONS.index(s.location),
            s.part_available,
            (_STATION[s.stations[0]], _STATION[s.stations[1]]),
            grippers,
            self.config.wait_rule,
        )
        if error != OK:
            return self._statuses(grippers, finished=-1) | {"error"}
        after = list(grippers)
        finished = -1
        if gripper >= 0:
            if content == EMPTY and grippers[gripper] == PROCESSED:
                finished = gripper
            after[gripper] = content
        return self._statuses(tuple(after), finished)

    def _statuses(self, grippers: tuple[int, ...], finished: int) -> frozenset[str]:
        if self.config.grippers == 1:
            label = {_STATUS_OF_CONTENT[grippers[0]]}
            if finished == 0:
                label.add("finished")
            return frozenset(label)
        label = {f"{_STATUS_OF_CONTENT[c]}(g{i + 1})" for i, c in enumerate(grippers)}
        if finished >= 0:
            label.add(f"finished(g{finished + 1})")
        return frozenset(label)
