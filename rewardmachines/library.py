"""The thesis's reward machines, shipped as DSL files, and the two-gripper machine's
derivation from the rules of the gantry cell (thesis 9.2, gantry-cell.md)."""

from __future__ import annotations

import itertools
from importlib import resources

import sympy

from rewardmachines.dsl import parse
from rewardmachines.machine import RewardMachine, Transition

#: Shipped machines: name -> file in ``rewardmachines/machines``.
BUILTIN = {
    "running-example-episodic": "running_example_episodic.rm",
    "running-example-continuing": "running_example_continuing.rm",
    "running-example": "running_example.rm",
    "gantry": "gantry_two_grippers.rm",
}

STATUSES = ("empty", "filled_unprocessed", "filled_processed")
_STATUS_TEXT = {
    "empty": "empty",
    "filled_unprocessed": "filled (unprocessed)",
    "filled_processed": "filled (processed)",
}
GRIPPERS = ("g1", "g2")


def builtin(name: str) -> RewardMachine:
    """One of the shipped machines (see :data:`BUILTIN`)."""
    if name not in BUILTIN:
        raise KeyError(f"no built-in machine {name!r}; choose from {', '.join(BUILTIN)}")
    return parse(builtin_text(name), path=f"<builtin {name}>")


def builtin_text(name: str) -> str:
    return resources.files("rewardmachines").joinpath("machines", BUILTIN[name]).read_text("utf-8")


def builtin_path(name: str) -> str:
    return str(resources.files("rewardmachines").joinpath("machines", BUILTIN[name]))


def gripper_state_name(status1: str, status2: str) -> str:
    """The thesis's state names (9.2.1), e.g. ``G1: empty & G2: filled (processed)``."""
    if status1 == status2:
        return f"G1 & G2: {_STATUS_TEXT[status1]}"
    return f"G1: {_STATUS_TEXT[status1]} & G2: {_STATUS_TEXT[status2]}"


def two_gripper_machine() -> RewardMachine:
    """The experiment's machine, derived from the cell's rules rather than Table 11.2.

    One state per pair of gripper statuses plus ``Error``. Out of each state: a
    self-loop when nothing changes (0); for an empty gripper, a load that fills it with
    an unprocessed or a processed part (+1); for a gripper with an unprocessed part, an
    unload at a station (+2); for a gripper with a processed part, a delivery at OUT
    that empties it with ``finished(g)`` (+5); the other gripper unchanged, and no
    ``finished`` elsewhere. ``error`` leads to ``Error`` (0), and so does every label no
    single action can produce (``else``). From ``Error``, δ_f forwards to the state that
    matches the grippers after the error (0). F = {Error}; 𝓕 holds one set, all nine
    gripper states.
    """
    p = {
        (kind, g): sympy.Symbol(f"{kind}({g})")
        for kind in (*STATUSES, "finished")
        for g in GRIPPERS
    }
    error = sympy.Symbol("error")

    def status_is(g: str, status: str) -> sympy.Basic:
        return p[(status, g)]

    def not_finished(g: str) -> sympy.Basic:
        return sympy.Not(p[("finished", g)])

    pairs = list(itertools.product(STATUSES, STATUSES))
    names = {pair: gripper_state_name(*pair) for pair in pairs}
    transitions: list[Transition] = []
    for s1, s2 in pairs:
        source = names[(s1, s2)]
        status = {"g1": s1, "g2": s2}
        transitions.append(
            Transition(
                source,
                source,
                sympy.And(
                    status_is("g1", s1),
                    status_is("g2", s2),
                    not_finished("g1"),
                    not_finished("g2"),
                    sympy.Not(error),
                ),
                0,
            )
        )
        for g, other in (("g1", "g2"), ("g2", "g1")):
            keep_other = [status_is(other, status[other]), not_finished(other), sympy.Not(error)]
            moves: list[tuple[str, list[sympy.Basic], int]] = []
            if status[g] == "empty":
                moves += [
                    (new, [status_is(g, new)], 1)
                    for new in ("filled_unprocessed", "filled_processed")
                ]
            elif status[g] == "filled_unprocessed":
                moves.append(("empty", [status_is(g, "empty"), not_finished(g)], 2))
            else:
                moves.append(("empty", [status_is(g, "empty"), p[("finished", g)]], 5))
            for new, condition, reward in moves:
                after = dict(status)
                after[g] = new
                target = names[(after["g1"], after["g2"])]
                transitions.append(
                    Transition(source, target, sympy.And(*condition, *keep_other), reward)
                )
        transitions.append(Transition(source, "Error", error, 0))
        transitions.append(Transition(source, "Error", otherwise=True))
    for s1, s2 in pairs:
        transitions.append(
            Transition(
                "Error",
                names[(s1, s2)],
                sympy.And(status_is("g1", s1), status_is("g2", s2)),
                0,
                forwarding=True,
            )
        )
    exactly_one = []
    for g in GRIPPERS:
        options = [status_is(g, s) for s in STATUSES]
        exactly_one.append(sympy.Or(*options))
        exactly_one += [sympy.Not(sympy.And(a, b)) for a, b in itertools.combinations(options, 2)]
        exactly_one.append(sympy.Implies(p[("finished", g)], status_is(g, "empty")))
    return RewardMachine(
        name="gantry cell, two grippers (thesis 9.2)",
        states=[names[pair] for pair in pairs] + ["Error"],
        propositions=[f"{kind}({g})" for g in GRIPPERS for kind in (*STATUSES, "finished")]
        + ["error"],
        initial=names[("empty", "empty")],
        terminal={"Error"},
        accepting=[[names[pair] for pair in pairs]],
        assume=sympy.And(*exactly_one),
        transitions=transitions,
    )
