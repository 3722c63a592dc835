"""The reward machine of a cell, generated from its description (thesis 9.2, generalised).

One state per tuple of gripper contents plus ``Error``. Propositions per gripper g:
``empty(g)``, one ``filled_<content>(g)`` per content a gripper can hold, and
``finished(g)``; then ``error``. Out of each state: a self-loop when nothing changes
(0); for an empty gripper, a load that fills it with any content (the cell's load
reward: at the input for an unprocessed part, at a station otherwise); for a gripper
with a part still to process, an unload at a station (the unload reward); for a
gripper with a processed part, a delivery that empties it with ``finished(g)`` (the
delivery reward); the other grippers unchanged and not finished. ``error`` leads to
``Error`` (0), and so does every label no single action can produce (``else``). From
``Error``, δ_f forwards to the state that matches the grippers (0). F = {Error}; 𝓕
holds one set, every gripper state. For the thesis's cell this is exactly the shipped
``gantry`` machine; for one gripper the states are named as the running example's.

``load_order=True`` adds what the observation cannot show: for each stage of several
stations, the order in which its stations were last loaded (a permutation, least
recent first), so that the state says which of two working stations finishes first.
Each such station gets a proposition ``loaded(X)`` (an unload put a part into X); an
unload's transition splits into one per station it can load, each moving that
station to the end of its stage's order; the other transitions keep the order. δ_f
forwards to the matching grippers with the stages' own order (a label has no history).

This module joins the cell with :mod:`rewardmachines`; the simulator does not import it.
"""

from __future__ import annotations

import functools
import itertools

import sympy

from gantry.sim.config import CellConfig, ConfigError
from rewardmachines.machine import RewardMachine, Transition

#: A generated machine larger than this is refused (its states are contents^grippers).
MAX_MACHINE_STATES = 5_000
THESIS_NAME = "gantry cell, two grippers (thesis 9.2)"


class CellNaming:
    """The generated machine's names: states, propositions, and the gripper contents
    (and, with ``load_order``, the stages' load orders) each state stands for."""

    def __init__(self, config: CellConfig, load_order: bool = False) -> None:
        lay = config.layout
        self.config = config
        self.grippers = config.grippers
        #: With load_order: each stage of several stations, as (name, station indices).
        self.order_stages: list[tuple[str, tuple[int, ...]]] = (
            [
                (stage.name, tuple(lay.station_names.index(x) for x in stage.stations))
                for stage in lay.stages
                if len(stage.stations) > 1
            ]
            if load_order
            else []
        )
        #: Every combination of the stages' orders; the first is the stages' own order.
        self.orders: list[tuple[tuple[int, ...], ...]] = [
            tuple(combination)
            for combination in itertools.product(
                *(_orders(stations) for _, stations in self.order_stages)
            )
        ]
        self.kinds = tuple(
            "empty" if c == 0 else "filled_" + name.replace(" ", "_")
            for c, name in enumerate(lay.content_names)
        )
        self.texts = tuple(
            "empty" if c == 0 else f"filled ({name})" for c, name in enumerate(lay.content_names)
        )
        count = len(lay.contents) ** self.grippers * len(self.orders)
        if count > MAX_MACHINE_STATES:
            orders = f" x {len(self.orders):,} load orders" if len(self.orders) > 1 else ""
            raise ConfigError(
                f"the cell's reward machine would have {count:,} states "
                f"({len(lay.contents)} gripper contents ^ {self.grippers} grippers{orders}); "
                f"at most {MAX_MACHINE_STATES:,} are generated"
            )
        self.tuples = list(itertools.product(range(len(lay.contents)), repeat=self.grippers))
        #: machine state -> the gripper contents it stands for
        self.states: dict[str, tuple[int, ...]] = {}
        #: machine state -> the stages' load orders it stands for
        self.order_of: dict[str, tuple[tuple[int, ...], ...]] = {}
        for t in self.tuples:
            for order in self.orders:
                name = self.state_name(t, order)
                self.states[name], self.order_of[name] = t, order

    def gripper(self, g: int) -> str:
        return f"g{g + 1}"

    def proposition(self, kind: str, g: int) -> str:
        return kind if self.grippers == 1 else f"{kind}({self.gripper(g)})"

    def state_name(
        self, contents: tuple[int, ...], order: tuple[tuple[int, ...], ...] | None = None
    ) -> str:
        """The state of the grippers' ``contents`` and the stages' load ``order``
        (None: the stages' own order)."""
        texts = [self.texts[c] for c in contents]
        if self.grippers == 1:
            name = f"Loader {texts[0]}"
        elif len(set(texts)) == 1:
            name = " & ".join(f"G{g + 1}" for g in range(self.grippers)) + f": {texts[0]}"
        else:
            name = " & ".join(f"G{g + 1}: {t}" for g, t in enumerate(texts))
        if not self.order_stages:
            return name
        stations = self.config.layout.station_names
        order = order or self.orders[0]
        loaded = ", ".join(
            f"{stage} {'<'.join(stations[i] for i in o)}"
            for (stage, _), o in zip(self.order_stages, order, strict=True)
        )
        return f"{name}; loaded {loaded}"

    def loaded(self, station: int) -> str:
        """The proposition that an unload put a part into ``station``."""
        return f"loaded({self.config.layout.station_names[station]})"

    @property
    def ordered_stations(self) -> list[int]:
        """The stations whose loads the machine remembers, stage by stage."""
        return [i for _, stations in self.order_stages for i in stations]

    def after_load(
        self, order: tuple[tuple[int, ...], ...], station: int
    ) -> tuple[tuple[int, ...], ...]:
        """The stages' order after ``station`` was loaded: it moves to its stage's end."""
        return tuple(
            (*(i for i in o if i != station), station) if station in o else o for o in order
        )

    @property
    def propositions(self) -> list[str]:
        return (
            [
                self.proposition(kind, g)
                for g in range(self.grippers)
                for kind in (*self.kinds, "finished")
            ]
            + ["error"]
            + [self.loaded(i) for i in self.ordered_stations]
        )


def _orders(stations: tuple[int, ...]) -> list[tuple[int, ...]]:
    """The orders of ``stations``, theirs first."""
    return [stations, *(o for o in itertools.permutations(stations) if o != stations)]


class _Guards:
    """The sympy guards of a cell's machine: a gripper's status and its finished flag."""

    def __init__(self, config: CellConfig, load_order: bool = False) -> None:
        self.naming = CellNaming(config, load_order)
        self.symbol = {p: sympy.Symbol(p) for p in self.naming.propositions}
        self.error = self.symbol["error"]

    def status_is(self, g: int, content: int) -> sympy.Basic:
        return self.symbol[self.naming.proposition(self.naming.kinds[content], g)]

    def finished(self, g: int) -> sympy.Basic:
        return self.symbol[self.naming.proposition("finished", g)]

    def loaded(self, station: int) -> sympy.Basic:
        return self.symbol[self.naming.loaded(station)]


def cell_machine(config: CellConfig | None = None, load_order: bool = False) -> RewardMachine:
    """The reward machine of ``config``'s cell (see the module docstring)."""
    config = config or CellConfig()
    lay = config.layout
    guards = _Guards(config, load_order)
    naming, status_is = guards.naming, guards.status_is
    n = config.grippers
    transitions: list[Transition] = []
    for contents in naming.tuples:
        for order in naming.orders:
            transitions += _transitions_from(config, guards, contents, order)
    for contents in naming.tuples:
        transitions.append(
            Transition(
                "Error",
                naming.state_name(contents),
                sympy.And(*(status_is(g, c) for g, c in enumerate(contents))),
                0,
                forwarding=True,
            )
        )
    exactly_one = []
    for g in range(n):
        options = [status_is(g, c) for c in range(len(lay.contents))]
        exactly_one.append(sympy.Or(*options))
        exactly_one += [sympy.Not(sympy.And(a, b)) for a, b in itertools.combinations(options, 2)]
        exactly_one.append(sympy.Implies(guards.finished(g), status_is(g, 0)))
    # One action loads at most one station.
    loads = [guards.loaded(i) for i in naming.ordered_stations]
    exactly_one += [sympy.Not(sympy.And(a, b)) for a, b in itertools.combinations(loads, 2)]
    names = list(naming.states)
    if config.name == "thesis" and n == 2 and lay == CellConfig().layout and not load_order:
        title = THESIS_NAME
    else:
        memory = ", with the stages' load order" if naming.order_stages else ""
        title = (
            f"gantry cell {config.name!r}, {n} gripper{'s' if n > 1 else ''}{memory} (generated)"
        )
    return RewardMachine(
        name=title,
        states=[*names, "Error"],
        propositions=naming.propositions,
        initial=names[0],
        terminal={"Error"},
        accepting=[names],
        assume=sympy.And(*exactly_one),
        transitions=transitions,
    )


def _transitions_from(
    config: CellConfig,
    guards: _Guards,
    contents: tuple[int, ...],
    order: tuple[tuple[int, ...], ...],
) -> list[Transition]:
    """The transitions out of the machine state of the grippers' ``contents`` and the
    stages' load ``order``: the self-loop, one per load or unload a gripper can make (an
    unload once per station whose order it changes), and the two into Error."""
    lay, naming, n = config.layout, guards.naming, config.grippers
    status_is, finished, error = guards.status_is, guards.finished, guards.error
    rewards = lay.rewards
    source = naming.state_name(contents, order)
    transitions = [
        Transition(
            source,
            source,
            sympy.And(
                *(status_is(g, c) for g, c in enumerate(contents)),
                *(sympy.Not(finished(g)) for g in range(n)),
                sympy.Not(error),
            ),
            0,
        )
    ]
    remembered = naming.ordered_stations
    for g in range(n):
        keep_others = [
            term
            for o in range(n)
            if o != g
            for term in (status_is(o, contents[o]), sympy.Not(finished(o)))
        ]
        moves: list[tuple[int, list[sympy.Basic], float, tuple[tuple[int, ...], ...]]] = []
        content = contents[g]
        if content == 0:
            for new in range(1, len(lay.contents)):
                done = lay.contents[new][1]
                reward = rewards.load_input if done == 0 else rewards.load_station
                moves.append((new, [status_is(g, new)], reward, order))
        elif not lay.finished[content]:
            unload = [status_is(g, 0), sympy.Not(finished(g))]
            if remembered:
                moves.append(
                    (
                        0,
                        [*unload, *(sympy.Not(guards.loaded(i)) for i in remembered)],
                        rewards.unload_station,
                        order,
                    )
                )
                moves += [
                    (
                        0,
                        [*unload, guards.loaded(i)],
                        rewards.unload_station,
                        naming.after_load(order, i),
                    )
                    for i in remembered
                ]
            else:
                moves.append((0, unload, rewards.unload_station, order))
        else:
            moves.append((0, [status_is(g, 0), finished(g)], rewards.deliver, order))
        for new, condition, reward, after_order in moves:
            after = list(contents)
            after[g] = new
            transitions.append(
                Transition(
                    source,
                    naming.state_name(tuple(after), after_order),
                    sympy.And(*condition, *keep_others, sympy.Not(error)),
                    _number(reward),
                )
            )
    transitions.append(Transition(source, "Error", error, 0))
    transitions.append(Transition(source, "Error", otherwise=True))
    return transitions


def state_features(config: CellConfig, load_order: bool = False) -> dict[str, list[float]]:
    """Each machine state's network input: the one-hot content of each gripper, as the
    basic approach's observation holds it, so that a network generalises across the
    states a product machine has (``machine_input="features"``); with ``load_order``,
    then one entry per pair of stations of a stage, 1 if the first was loaded less
    recently than the second."""
    naming = CellNaming(config, load_order)
    width = len(config.layout.contents)
    features = {}
    for name, contents in naming.states.items():
        values = [float(c == k) for c in contents for k in range(width)]
        for o in naming.order_of[name]:
            rank = {station: r for r, station in enumerate(o)}
            values += [float(rank[a] < rank[b]) for a, b in itertools.combinations(sorted(o), 2)]
        features[name] = values
    return features


@functools.cache
def machine_for(config: CellConfig, load_order: bool = False) -> RewardMachine:
    """:func:`cell_machine`, built once per configuration (machines are immutable)."""
    return cell_machine(config, load_order)


def _number(value: float) -> float:
    return int(value) if float(value).is_integer() else value
