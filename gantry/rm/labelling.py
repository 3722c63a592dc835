"""Labelling functions L(u, s, a, s') for the cells' generated reward machines.

The machine state ``u`` is read as the (possibly hypothetical) gripper contents, so the
label is right for counterfactual machine states too: a load with gripper g is valid
under u iff g is empty in u and a part can be picked up at the position in s, and so
on — the same rule (:func:`gantry.sim.cell.judge`) the simulator applies to its own
grippers. Out of a terminal state (Error), the label describes the real grippers in s'
(σ⁺ of Algorithm 4). This module imports :mod:`rewardmachines` (through
:mod:`gantry.rm.machine`); the simulator does not.
"""

from __future__ import annotations

from gantry.rm.machine import CellNaming
from gantry.sim.cell import EMPTY, OK, STATION_NAMES, CellState, judge, refuse_dead_ends
from gantry.sim.config import CellConfig

_STATION = {name: i for i, name in enumerate(STATION_NAMES)}


class GantryLabelling:
    """L(u, s, a, s') for the machine :func:`gantry.rm.machine.cell_machine` generates for
    ``config`` (the thesis's two-gripper machine, 9.2, for the default cell; the running
    example's, Table 11.1, for one gripper). ``deadlock_guard``: :meth:`action_mask`
    also refuses the loads after which the cell is stuck (:func:`gantry.sim.cell.dead_end`),
    as the env's mask does with the same flag. ``load_order``: the machine with the
    stages' load orders; an unload into one of their stations adds ``loaded(X)``."""

    def __init__(
        self,
        config: CellConfig | None = None,
        deadlock_guard: bool = False,
        load_order: bool = False,
    ) -> None:
        self.config = config or CellConfig()
        self.deadlock_guard = deadlock_guard
        self.layout = self.config.layout
        self.naming = CellNaming(self.config, load_order)
        #: machine state -> the gripper contents it stands for
        self.states: dict[str, tuple[int, ...]] = self.naming.states
        # A gripper combination's state with the stages' own order.
        self._by_contents = {t: self.naming.state_name(t) for t in self.naming.tuples}
        lay = self.layout
        #: position -> the proposition of loading the station there (remembered ones only)
        self._loaded = {
            lay.positions.index(lay.station_names[i]): self.naming.loaded(i)
            for i in self.naming.ordered_stations
        }
        self._content = {name: i for i, name in enumerate(lay.content_names)}
        self._content[""] = EMPTY
        self._position = {name: i for i, name in enumerate(lay.positions)}
        self._head = {p.name: lay.start_content[k] for k, p in enumerate(lay.products)}
        self._head[""] = EMPTY
        n = self.config.grippers
        self._kinds = [
            [self.naming.proposition(kind, g) for kind in self.naming.kinds] for g in range(n)
        ]
        self._finished = [self.naming.proposition("finished", g) for g in range(n)]
        self._masks: dict[tuple[object, ...], list[bool]] = {}
        self._last: (
            tuple[CellState, tuple[int, int, tuple[int, ...], tuple[int, ...] | None]] | None
        ) = None

    def grippers_of(self, u: str) -> tuple[int, ...] | None:
        """The gripper contents a machine state stands for (None: a terminal state)."""
        return self.states.get(u)

    def machine_state(self, grippers: tuple[int, ...] | list[int]) -> str:
        """The state of ``grippers`` (with the stages' own load order)."""
        return self._by_contents[tuple(grippers)]

    def __call__(self, u: str, s: CellState, action: int, s_next: CellState) -> frozenset[str]:
        grippers = self.grippers_of(u)
        content = self._content
        if grippers is None:  # σ⁺ out of a terminal state: the grippers really held
            return self._statuses(tuple(content[g] for g in s_next.grippers), finished=-1)
        location, head, stations, parts = self._indices(s)
        error, gripper, new = judge(
            action, location, head, stations, grippers, self.config.wait_rule, self.layout, parts
        )
        if error != OK:
            return self._statuses(grippers, finished=-1) | {"error"}
        after = list(grippers)
        finished = -1
        loaded = None
        if gripper >= 0:
            if new == EMPTY and self.layout.finished[grippers[gripper]]:
                finished = gripper
            elif new == EMPTY:
                loaded = self._loaded.get(location)
            after[gripper] = new
        label = self._statuses(tuple(after), finished)
        return label if loaded is None else label | {loaded}

    def action_mask(self, u: str, s: CellState) -> list[bool]:
        """The actions that are no error in ``s`` with the grippers machine state ``u``
        stands for (the env's ``action_mask`` for the real u; rl's ``action_mask_of``)."""
        grippers = self.grippers_of(u)
        if grippers is None:
            raise ValueError(f"{u!r} stands for no gripper contents")
        location, head, stations, parts = self._indices(s)
        key = (location, head, stations, parts, grippers)
        mask = self._masks.get(key)
        if mask is None:
            rule, lay = self.config.wait_rule, self.layout
            mask = [
                judge(a, location, head, stations, grippers, rule, lay, parts)[0] == OK
                for a in range(self.config.n_actions)
            ]
            if self.deadlock_guard:
                mask = refuse_dead_ends(mask, location, head, stations, grippers, lay, parts)
            self._masks[key] = mask
        return mask

    def _indices(self, s: CellState) -> tuple[int, int, tuple[int, ...], tuple[int, ...] | None]:
        """``s`` as judge's integers; kept for the last state, which counterfactual
        experiences label once per machine state."""
        if self._last is not None and self._last[0] is s:
            return self._last[1]
        content = self._content
        if len(self.layout.products) == 1:
            head = self.layout.start_content[0] if s.part_available else EMPTY
        else:
            head = self._head[s.next_part]
        parts = tuple(content[p] for p in s.station_parts) if s.station_parts else None
        indices = (
            self._position[s.location],
            head,
            tuple(_STATION[x] for x in s.stations),
            parts,
        )
        self._last = (s, indices)
        return indices

    def _statuses(self, grippers: tuple[int, ...], finished: int) -> frozenset[str]:
        label = {self._kinds[g][c] for g, c in enumerate(grippers)}
        if finished >= 0:
            label.add(self._finished[finished])
        return frozenset(label)
