"""Hypothesis strategies for random reward machines and valuations."""

from __future__ import annotations

import sympy
from hypothesis import strategies as st

from rewardmachines import RewardMachine, Transition

PROPS = ["a", "b", "c(x)"]
STATE_NAMES = ["s0", "Loader empty", 'odd "quoted" \\ name', "G1 & G2: filled (processed)", "true"]


def guards(props: list[str]) -> st.SearchStrategy[sympy.Basic]:
    atoms = st.sampled_from([sympy.Symbol(p) for p in props] + [sympy.true, sympy.false])
    return st.recursive(
        atoms,
        lambda inner: st.one_of(
            inner.map(sympy.Not),
            st.tuples(inner, inner).map(lambda x: sympy.And(*x)),
            st.tuples(inner, inner).map(lambda x: sympy.Or(*x)),
            st.tuples(inner, inner).map(lambda x: sympy.Implies(*x)),
            st.tuples(inner, inner).map(lambda x: sympy.Equivalent(*x)),
        ),
        max_leaves=6,
    )


rewards = st.one_of(st.integers(-5, 5), st.sampled_from([0.5, -1.25, 1e-3]))


@st.composite
def machines(draw: st.DrawFn) -> RewardMachine:
    n = draw(st.integers(1, 4))
    states = STATE_NAMES[:n]
    props = PROPS[: draw(st.integers(1, 3))]
    terminal = (
        draw(st.frozensets(st.sampled_from(states), max_size=n - 1)) if n > 1 else frozenset()
    )
    non_terminal = [u for u in states if u not in terminal]
    transitions = []
    for u in states:
        forwarding = u in terminal
        targets = non_terminal if forwarding else states
        for _ in range(draw(st.integers(0, 3))):
            transitions.append(
                Transition(
                    u,
                    draw(st.sampled_from(targets)),
                    draw(guards(props)),
                    0 if forwarding else draw(rewards),
                    forwarding=forwarding,
                )
            )
        if draw(st.booleans()):
            transitions.append(
                Transition(u, draw(st.sampled_from(targets)), forwarding=forwarding, otherwise=True)
            )
    accepting = draw(st.lists(st.frozensets(st.sampled_from(non_terminal), min_size=1), max_size=2))
    assume = draw(st.one_of(st.just(sympy.true), guards(props)))
    return RewardMachine(
        name=draw(st.one_of(st.none(), st.sampled_from(["m", 'a "named" machine']))),
        states=states,
        propositions=props,
        initial=draw(st.sampled_from(non_terminal)),
        terminal=terminal,
        accepting=accepting,
        assume=assume,
        transitions=transitions,
    )


def valuations(props: list[str] = PROPS) -> st.SearchStrategy[frozenset[str]]:
    return st.frozensets(st.sampled_from(props))
