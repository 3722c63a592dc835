"""Conversions between acceptance conditions of deterministic omega-automata.

Every conversion preserves the language; the tests check this on random automata.

- Büchi -> Rabin, Streett, parity, Muller (direct);
- parity -> Rabin chain, Streett chain; Rabin chain, Streett chain -> parity;
- any condition -> Muller (table of the realisable inf-sets that it accepts);
- Muller -> parity by the latest appearance record (LAR); hence any condition -> parity,
  Rabin or Streett.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from typing import TYPE_CHECKING

from automata._order import sort_key
from automata.acceptance import (
    Buchi,
    CoBuchi,
    Condition,
    Muller,
    Parity,
    Rabin,
    Streett,
)
from automata.errors import ConversionError

if TYPE_CHECKING:  # the automata come in; results are made as the same class
    from automata.omega import DeterministicOmegaAutomaton

State = Hashable
Symbol = Hashable


def buchi_to_rabin(condition: Buchi) -> Rabin:
    return Rabin([(frozenset(), condition.accepting)])


def buchi_to_streett(condition: Buchi, states: frozenset[State]) -> Streett:
    return Streett([(states, condition.accepting)])


def buchi_to_parity(condition: Buchi, states: frozenset[State]) -> Parity:
    return Parity({q: 0 if q in condition.accepting else 1 for q in states})


def parity_to_rabin(condition: Parity) -> Rabin:
    """A Rabin chain ``E1 ⊆ F1 ⊆ E2 ⊆ ...``: one pair per accepting priority ``p``,
    ``E`` the states that outrank ``p``, ``F`` those that outrank or equal it."""
    prio = condition.priority_map()
    good = sorted(
        {p for p in prio.values() if condition.accepts_priority(p)},
        reverse=condition.order == "max",
    )

    def outranks(r: int, p: int) -> bool:
        return r < p if condition.order == "min" else r > p

    return Rabin(
        (
            frozenset(q for q, r in prio.items() if outranks(r, p)),
            frozenset(q for q, r in prio.items() if outranks(r, p) or r == p),
        )
        for p in good
    )


def parity_to_streett(condition: Parity) -> Streett:
    """A Streett chain: the dual of the Rabin chain of the dual parity condition."""
    dual = condition.dual()
    assert isinstance(dual, Parity)
    rabin = parity_to_rabin(dual).dual()
    assert isinstance(rabin, Streett)
    return rabin


def rabin_chain_to_parity(condition: Rabin, states: frozenset[State]) -> Parity:
    """Priorities from a Rabin chain: the first set of ``E1, F1, E2, ...`` that holds a
    state decides its priority (E_i -> 2i-1, F_i -> 2i, none -> 2n+1; min even)."""
    if not condition.is_chain():
        raise ConversionError("the Rabin pairs do not form a chain E1 ⊆ F1 ⊆ E2 ⊆ ...")
    sets = [s for pair in condition.pairs for s in pair]
    priorities = {}
    for q in states:
        index = next((i for i, s in enumerate(sets) if q in s), len(sets))
        priorities[q] = index + 1
    return Parity(priorities, order="min", kind="even")


def streett_chain_to_parity(condition: Streett, states: frozenset[State]) -> Parity:
    if not condition.is_chain():
        raise ConversionError("the Streett pairs do not form a chain G1 ⊆ R1 ⊆ G2 ⊆ ...")
    rabin = condition.dual()
    assert isinstance(rabin, Rabin)
    dual = rabin_chain_to_parity(rabin, states).dual()
    assert isinstance(dual, Parity)
    return dual


def to_muller(automaton: DeterministicOmegaAutomaton) -> DeterministicOmegaAutomaton:
    """The same automaton with the Muller table of the realisable inf-sets it accepts."""
    condition = automaton.condition
    if isinstance(condition, Muller):
        return automaton
    table = [s for s in automaton.realizable_inf_sets() if condition.accepts(s)]
    return automaton.with_condition(Muller(table))


#: The latest appearance record is refused beyond this many states (``max_states``).
MAX_RECORD_STATES = 200_000


def to_rabin(
    automaton: DeterministicOmegaAutomaton, max_states: int = MAX_RECORD_STATES
) -> DeterministicOmegaAutomaton:
    condition = automaton.condition
    if isinstance(condition, Rabin):
        return automaton
    if isinstance(condition, Buchi):
        return automaton.with_condition(buchi_to_rabin(condition))
    if isinstance(condition, CoBuchi):
        return automaton.with_condition(Rabin([(condition.rejecting, automaton.states)]))
    parity = to_parity(automaton, max_states)
    assert isinstance(parity.condition, Parity)
    return parity.with_condition(parity_to_rabin(parity.condition))


def to_streett(
    automaton: DeterministicOmegaAutomaton, max_states: int = MAX_RECORD_STATES
) -> DeterministicOmegaAutomaton:
    condition = automaton.condition
    if isinstance(condition, Streett):
        return automaton
    if isinstance(condition, Buchi):
        return automaton.with_condition(buchi_to_streett(condition, automaton.states))
    if isinstance(condition, CoBuchi):
        return automaton.with_condition(Streett([(condition.rejecting, frozenset())]))
    parity = to_parity(automaton, max_states)
    assert isinstance(parity.condition, Parity)
    return parity.with_condition(parity_to_streett(parity.condition))


def to_parity(
    automaton: DeterministicOmegaAutomaton, max_states: int = MAX_RECORD_STATES
) -> DeterministicOmegaAutomaton:
    """Direct where a direct construction exists, else Muller -> parity by LAR (refused
    with its size beyond ``max_states`` states)."""
    condition = automaton.condition
    if isinstance(condition, Parity):
        return automaton
    if isinstance(condition, Buchi):
        return automaton.with_condition(buchi_to_parity(condition, automaton.states))
    if isinstance(condition, CoBuchi):
        return automaton.with_condition(
            Parity({q: 1 if q in condition.rejecting else 0 for q in automaton.states}, order="max")
        )
    if isinstance(condition, Rabin) and condition.is_chain():
        return automaton.with_condition(rabin_chain_to_parity(condition, automaton.states))
    if isinstance(condition, Streett) and condition.is_chain():
        return automaton.with_condition(streett_chain_to_parity(condition, automaton.states))
    if isinstance(condition, Muller):
        return muller_to_parity(automaton, max_states)
    return _lar(automaton, condition, max_states)


def muller_to_parity(
    automaton: DeterministicOmegaAutomaton, max_states: int = MAX_RECORD_STATES
) -> DeterministicOmegaAutomaton:
    """The latest appearance record construction (max-even parity).

    A state is ``(record, hit)``: the automaton's states ordered by latest visit, and
    the position the current state held before it moved to the front. The states in
    front of and at that position are the *hit set*; eventually the largest hit set
    seen infinitely often is exactly the inf-set, and its priority ``2 * hit`` (plus
    one if rejected) decides the run. For n reachable states it can have up to n!·n
    states: beyond ``max_states`` the construction stops with a ConversionError that
    names the limit and that size, before memory runs out.
    """
    if not isinstance(automaton.condition, Muller):
        raise ConversionError("muller_to_parity needs a Muller automaton")
    return _lar(automaton, automaton.condition, max_states)


def _lar(
    automaton: DeterministicOmegaAutomaton,
    condition: Condition,
    max_states: int = MAX_RECORD_STATES,
) -> DeterministicOmegaAutomaton:
    # The record holds only the reachable states, in a fixed order to begin with.
    reachable = sorted(automaton.reachable_states(), key=sort_key)
    reachable.remove(automaton.initial)
    start = ((automaton.initial, *reachable), 0)
    states: set[State] = {start}
    transitions: dict[State, dict[Symbol, State]] = {}
    priorities: dict[State, int] = {}
    stack: list[tuple[tuple[State, ...], int]] = [start]
    while stack:
        node = stack.pop()
        record, hit = node
        priorities[node] = 2 * hit + (0 if condition.accepts(record[: hit + 1]) else 1)
        row: dict[Symbol, State] = {}
        for a, target in automaton.transitions.get(record[0], {}).items():
            position = record.index(target)
            succ = ((target, *record[:position], *record[position + 1 :]), position)
            row[a] = succ
            if succ not in states:
                if len(states) >= max_states:
                    n = len(record)
                    raise ConversionError(
                        f"the latest appearance record of {n} reachable states grows past "
                        f"{max_states:,} states (it can reach {n}!·{n} = "
                        f"{math.factorial(n) * n:,}); pass max_states to raise the limit"
                    )
                states.add(succ)
                stack.append(succ)
        transitions[node] = row
    return type(automaton)(
        states=states,
        alphabet=automaton.alphabet,
        transitions=transitions,
        initial=start,
        condition=Parity(priorities, order="max", kind="even"),
    )
