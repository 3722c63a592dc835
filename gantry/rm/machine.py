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
    each state stands for."""

    def __init__(self, config: CellConfig) -> None:
        lay = config.layout
        self.config = config
        self.grippers = config.grippers
        self.kinds = tuple(
            "empty" if c == 0 else "filled_" + name.replace(" ", "_")
            for c, name in enumerate(lay.content_names)
        )
        self.texts = tuple(
            "empty" if c == 0 else f"filled ({name})" for c, name in enumerate(lay.content_names)
        )
        count = len(lay.contents) ** self.grippers
        if count > MAX_MACHINE_STATES:
            raise ConfigError(
                f"the cell's reward machine would have {count:,} states "
                f"({len(lay.contents)} gripper contents ^ {self.grippers} grippers); at most "
                f"{MAX_MACHINE_STATES:,} are generated"
            )
        self.tuples = list(itertools.product(range(len(lay.contents)), repeat=self.grippers))
        self.states = {self.state_name(t): t for t in self.tuples}

    def gripper(self, g: int) -> str:
        return f"g{g + 1}"

    def proposition(self, kind: str, g: int) -> str:
        return kind if self.grippers == 1 else f"{kind}({self.gripper(g)})"

    def state_name(self, contents: tuple[int, ...]) -> str:
        texts = [self.texts[c] for c in contents]
        if self.grippers == 1:
            return f"Loader {texts[0]}"
        if len(set(texts)) == 1:
            return " & ".join(f"G{g + 1}" for g in range(self.grippers)) + f": {texts[0]}"
        return " & ".join(f"G{g + 1}: {t}" for g, t in enumerate(texts))

    @property
    def propositions(self) -> list[str]:
        return [
            self.proposition(kind, g)
            for g in range(self.grippers)
            for kind in (*self.kinds, "finished")
        ] + ["error"]


class _Guards:
    """The sympy guards of a cell's machine: a gripper's status and its finished flag."""

    def __init__(self, config: CellConfig) -> None:
        self.naming = CellNaming(config)
        self.symbol = {p: sympy.Symbol(p) for p in self.naming.propositions}
        self.error = self.symbol["error"]

    def status_is(self, g: int, content: int) -> sympy.Basic:
        return self.symbol[self.naming.proposition(self.naming.kinds[content], g)]

    def finished(self, g: int) -> sympy.Basic:
        return self.symbol[self.naming.proposition("finished", g)]


def cell_machine(config: CellConfig | None = None) -> RewardMachine:
    """The reward machine of ``config``'s cell (see the module docstring)."""
    config = config or CellConfig()
    lay = config.layout
    guards = _Guards(config)
    naming, status_is = guards.naming, guards.status_is
    n = config.grippers
    transitions: list[Transition] = []
    for contents in naming.tuples:
        transitions += _transitions_from(config, guards, contents)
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
    names = list(naming.states)
    if config.name == "thesis" and n == 2 and lay == CellConfig().layout:
        title = THESIS_NAME
    else:
        title = f"gantry cell {config.name!r}, {n} gripper{'s' if n > 1 else ''} (generated)"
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
    config: CellConfig, guards: _Guards, contents: tuple[int, ...]
) -> list[Transition]:
    """The transitions out of the machine state of the grippers' ``contents``: the
    self-loop, one per load or unload a gripper can make, and the two into Error."""
    lay, naming, n = config.layout, guards.naming, config.grippers
    status_is, finished, error = guards.status_is, guards.finished, guards.error
    rewards = lay.rewards
    source = naming.state_name(contents)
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
    for g in range(n):
        keep_others = [
            term
            for o in range(n)
            if o != g
            for term in (status_is(o, contents[o]), sympy.Not(finished(o)))
        ]
        moves: list[tuple[int, list[sympy.Basic], float]] = []
        content = contents[g]
        if content == 0:
            for new in range(1, len(lay.contents)):
                done = lay.contents[new][1]
                reward = rewards.load_input if done == 0 else rewards.load_station
                moves.append((new, [status_is(g, new)], reward))
        elif not lay.finished[content]:
            moves.append((0, [status_is(g, 0), sympy.Not(finished(g))], rewards.unload_station))
        else:
            moves.append((0, [status_is(g, 0), finished(g)], rewards.deliver))
        for new, condition, reward in moves:
            after = list(contents)
            after[g] = new
            transitions.append(
                Transition(
                    source,
                    naming.state_name(tuple(after)),
                    sympy.And(*condition, *keep_others, sympy.Not(error)),
                    _number(reward),
                )
            )
    transitions.append(Transition(source, "Error", error, 0))
    transitions.append(Transition(source, "Error", otherwise=True))
    return transitions


def state_features(config: CellConfig) -> dict[str, list[float]]:
    """Each gripper state's network input: the one-hot content of each gripper, as the
    basic approach's observation holds it, so that a network generalises across the
    states a product machine has (``machine_input="features"``)."""
    naming = CellNaming(config)
    width = len(config.layout.contents)
    return {
        name: [float(c == k) for c in contents for k in range(width)]
        for name, contents in naming.states.items()
    }


@functools.cache
def machine_for(config: CellConfig) -> RewardMachine:
    """:func:`cell_machine`, built once per configuration (machines are immutable)."""
    return cell_machine(config)


def _number(value: float) -> float:
    return int(value) if float(value).is_integer() else value
