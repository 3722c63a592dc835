"""Reward machines for continuing tasks: ``Acc = F ∪ 𝓕`` and the forwarding δ_f.

A reward machine reads one valuation of the propositions P per step. Out of a
non-terminal state, δ_u picks the transition whose guard holds and δ_r gives its reward;
entering a terminal state of F is reported as terminal, and δ_f forwards out of it on the
same step with reward 0 (thesis 8.3, Algorithm 4: the terminal state is passed, never
stayed in). Every method follows this one run: ``step``, ``run``, ``accepts``, the
Muller automaton and the checks. A finite word is accepted iff its last step enters F;
an infinite word iff the set of states its run is in infinitely often is in 𝓕
(thesis 8.2).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import sympy

from automata import (
    DFA,
    DeterministicOmegaAutomaton,
    Lasso,
    Mealy,
    Muller,
    NondeterminismError,
    write_hoa,
)
from automata.words import run_lasso
from rewardmachines.errors import AssumeViolation, RewardMachineError
from rewardmachines.formulas import (
    MAX_TRUTH_TABLE_PROPOSITIONS,
    TRUE,
    Guard,
    Valuation,
    ValuationSpace,
    holds,
    normalise,
    propositions_of,
    to_text,
)

if TYPE_CHECKING:
    import graphviz


@dataclass(frozen=True)
class Transition:
    """``source -> target`` when ``guard`` holds, paying ``reward``.

    ``forwarding`` marks a δ_f transition out of a terminal state (reward 0).
    ``otherwise`` marks a transition whose guard is "every valuation no other
    transition of the same kind out of ``source`` takes" (``else`` in the DSL); its
    ``guard`` holds that complement, computed by the machine.
    """

    source: str
    target: str
    guard: Guard = TRUE
    reward: float = 0.0
    forwarding: bool = False
    otherwise: bool = False

    def label(self) -> str:
        return "else" if self.otherwise else to_text(self.guard)


@dataclass(frozen=True)
class Step:
    """What one step of the machine did (Algorithm 4, lines 10-12 and 34-37)."""

    source: str
    valuation: Valuation
    target: str
    reward: float
    terminal: bool
    passed: str | None = None
    forwarded: bool = False

    @property
    def reached(self) -> str:
        """The state δ_u reached (the terminal state itself, when ``terminal``)."""
        return self.passed if self.passed is not None else self.target


@dataclass(frozen=True)
class Run:
    """The run on a finite word: the states the run is in (the initial state first), the
    rewards, and the terminal states passed with the steps that passed them."""

    states: tuple[str, ...]
    rewards: tuple[float, ...]
    passed: tuple[str, ...] = field(default=())
    passed_at: tuple[int, ...] = field(default=())

    @property
    def final(self) -> str:
        return self.states[-1]

    @property
    def ends_in_terminal(self) -> bool:
        """Whether the last step entered F (passed it, or stayed in it)."""
        return bool(self.passed_at) and self.passed_at[-1] == len(self.rewards)


class RewardMachine:
    """An immutable reward machine ``(U, 2^P, δ_u, δ_r, u0, Acc = F ∪ 𝓕)`` with δ_f.

    ``states`` and ``propositions`` keep their order (it fixes one-hot encodings and the
    printed form). ``accepting`` is the Muller table 𝓕; a machine without one is
    episodic. ``assume`` is an invariant every valuation satisfies; checks range only
    over valuations allowed by it.
    """

    def __init__(
        self,
        *,
        states: Sequence[str],
        propositions: Sequence[str],
        initial: str,
        transitions: Iterable[Transition],
        terminal: Iterable[str] = (),
        accepting: Iterable[Iterable[str]] = (),
        assume: Guard = TRUE,
        name: str | None = None,
    ) -> None:
        self.name = name
        self.states: tuple[str, ...] = tuple(states)
        self.propositions: tuple[str, ...] = tuple(propositions)
        _require_unique(self.states, "state")
        _require_unique(self.propositions, "proposition")
        self._state_set = frozenset(self.states)
        self.initial = self._state(initial, "initial state")
        self.terminal: frozenset[str] = frozenset(
            self._state(u, "terminal state") for u in terminal
        )
        table = []
        for i, accepting_set in enumerate(accepting):
            members = frozenset(self._state(u, f"accepting set {i + 1}") for u in accepting_set)
            if not members:
                raise RewardMachineError(f"accepting set {i + 1} is empty")
            table.append(members)
        self.accepting: frozenset[frozenset[str]] = frozenset(table)
        self.assume: Guard = self._guard(assume, "assume")
        self.transitions: tuple[Transition, ...] = self._complete_otherwise(
            [self._transition(t) for t in transitions]
        )
        # Valuations repeat a lot in RL: remember which transition each one takes.
        self._taken: dict[tuple[str, bool, Valuation], Transition | None] = {}
        self._outgoing: dict[str, list[Transition]] = {u: [] for u in self.states}
        for t in self.transitions:
            self._outgoing[t.source].append(t)

    # ------------------------------------------------------------------ validation
    def _state(self, state: str, where: str) -> str:
        if state not in self._state_set:
            raise RewardMachineError(f"{where}: unknown state {state!r}")
        return state

    def _guard(self, guard: object, where: str) -> Guard:
        try:
            formula = normalise(guard)
        except RewardMachineError as error:
            raise RewardMachineError(f"{where}: {error}") from None
        unknown = propositions_of(formula) - set(self.propositions)
        if unknown:
            raise RewardMachineError(f"{where}: unknown proposition {sorted(unknown)[0]!r}")
        return formula

    def _transition(self, t: Transition) -> Transition:
        where = f"transition {t.source!r} -> {t.target!r}"
        self._state(t.source, f"{where}: source")
        self._state(t.target, f"{where}: target")
        if t.forwarding and t.source not in self.terminal:
            raise RewardMachineError(
                f"{where}: a forwarding (δ_f) transition must leave a terminal state"
            )
        if not t.forwarding and t.source in self.terminal:
            raise RewardMachineError(
                f"{where}: terminal state {t.source!r} has no δ_u transitions "
                "(write a forwarding transition '~>' for δ_f)"
            )
        if not isinstance(t.reward, int | float) or isinstance(t.reward, bool):
            raise RewardMachineError(f"{where}: reward must be a number, not {t.reward!r}")
        if not math.isfinite(t.reward):
            raise RewardMachineError(f"{where}: reward must be finite, not {t.reward!r}")
        guard = TRUE if t.otherwise else self._guard(t.guard, where)
        return Transition(t.source, t.target, guard, float(t.reward), t.forwarding, t.otherwise)

    @staticmethod
    def _complete_otherwise(transitions: list[Transition]) -> tuple[Transition, ...]:
        result = []
        for t in transitions:
            if not t.otherwise:
                result.append(t)
                continue
            siblings = [
                s.guard
                for s in transitions
                if s.source == t.source and s.forwarding == t.forwarding and not s.otherwise
            ]
            others = [s for s in transitions if s.source == t.source and s.otherwise]
            if len([s for s in others if s.forwarding == t.forwarding]) > 1:
                raise RewardMachineError(f"state {t.source!r} has two 'else' transitions")
            complement = sympy.Not(sympy.Or(*siblings)) if siblings else TRUE
            result.append(Transition(t.source, t.target, complement, t.reward, t.forwarding, True))
        return tuple(result)

    # ------------------------------------------------------------------ identity
    def _key(self) -> tuple[object, ...]:
        return (
            self.name,
            self.states,
            self.propositions,
            self.initial,
            self.terminal,
            self.accepting,
            self.assume,
            frozenset(self.transitions),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RewardMachine):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return (
            f"RewardMachine{label}({len(self.states)} states, {len(self.propositions)} "
            f"propositions, {len(self.transitions)} transitions, {self.kind})"
        )

    def __setattr__(self, name: str, value: object) -> None:
        if "_outgoing" in self.__dict__:
            raise AttributeError("RewardMachine is immutable")
        object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ structure
    @property
    def kind(self) -> str:
        """``episodic`` (no 𝓕), ``continuing`` (𝓕 and δ_f) or ``continuing without δ_f``."""
        if not self.accepting:
            return "episodic"
        return "continuing" if self.forwarding_transitions() else "continuing without δ_f"

    @property
    def is_continuing(self) -> bool:
        return bool(self.accepting)

    @property
    def non_terminal(self) -> tuple[str, ...]:
        return tuple(u for u in self.states if u not in self.terminal)

    def outgoing(self, state: str) -> list[Transition]:
        return list(self._outgoing[self._state(state, "outgoing")])

    def delta_u_transitions(self) -> list[Transition]:
        return [t for t in self.transitions if not t.forwarding]

    def forwarding_transitions(self) -> list[Transition]:
        return [t for t in self.transitions if t.forwarding]

    def valuation_space(self) -> ValuationSpace:
        return ValuationSpace(self.propositions, self.assume)

    def valuation(self, true_propositions: Iterable[str]) -> Valuation:
        """The valuation in which exactly ``true_propositions`` hold (validated)."""
        result = frozenset(true_propositions)
        unknown = result - set(self.propositions)
        if unknown:
            raise RewardMachineError(f"unknown proposition {sorted(unknown)[0]!r} in a valuation")
        return result

    # ------------------------------------------------------------------ semantics
    def _take(self, state: str, valuation: Valuation, forwarding: bool) -> Transition | None:
        key = (state, forwarding, valuation)
        if key in self._taken:
            return self._taken[key]
        matching = [
            t
            for t in self._outgoing[state]
            if t.forwarding == forwarding and holds(t.guard, valuation)
        ]
        if len(matching) > 1:
            if not holds(self.assume, valuation):
                raise AssumeViolation(
                    f"state {state!r}: the valuation {format_valuation(valuation)} breaks the "
                    f"machine's assume ({to_text(self.assume)}), under which its guards are "
                    f"disjoint; {matching[0].label()!r} and {matching[1].label()!r} both hold"
                )
            raise NondeterminismError(
                f"state {state!r}: guards {matching[0].label()!r} and {matching[1].label()!r} "
                f"both hold for {format_valuation(valuation)}"
            )
        taken = self._taken[key] = matching[0] if matching else None
        return taken

    def delta(self, state: str, valuation: Iterable[str]) -> tuple[str, float] | None:
        """δ_u and δ_r out of a non-terminal state: ``(next, reward)``, or ``None`` when
        no guard holds (the run falls off the machine, which is *not* terminal)."""
        u = self._state(state, "delta")
        if u in self.terminal:
            raise RewardMachineError(f"δ_u is not defined on terminal state {u!r}; use forward()")
        t = self._take(u, self.valuation(valuation), forwarding=False)
        return None if t is None else (t.target, t.reward)

    def forward(self, state: str, valuation: Iterable[str]) -> str | None:
        """δ_f out of a terminal state, or ``None`` when it has no matching forwarding."""
        u = self._state(state, "forward")
        if u not in self.terminal:
            raise RewardMachineError(f"δ_f is only defined on terminal states, not {u!r}")
        t = self._take(u, self.valuation(valuation), forwarding=True)
        return None if t is None else t.target

    def step(
        self,
        state: str,
        valuation: Iterable[str],
        forward_valuation: Iterable[str] | None = None,
    ) -> Step:
        """One step of Algorithm 4 from a non-terminal state.

        δ_u reads ``valuation``; if it enters F, the step is terminal and δ_f forwards
        on ``forward_valuation`` (σ⁺, default ``valuation``), with the reward of the δ_u
        transition kept and the forwarding itself paying 0. Without a matching δ_f the
        step stays in the terminal state. Raises :class:`RewardMachineError` when no
        δ_u guard holds.
        """
        sigma = self.valuation(valuation)
        taken = self.delta(state, sigma)
        if taken is None:
            raise RewardMachineError(
                f"state {state!r} has no transition for {format_valuation(sigma)} "
                "(the machine is incomplete)"
            )
        target, reward = taken
        if target not in self.terminal:
            return Step(state, sigma, target, reward, terminal=False)
        sigma_plus = sigma if forward_valuation is None else self.valuation(forward_valuation)
        forwarded = self.forward(target, sigma_plus)
        if forwarded is None:
            return Step(state, sigma, target, reward, terminal=True, passed=target)
        return Step(state, sigma, forwarded, reward, terminal=True, passed=target, forwarded=True)

    def advance(self, state: str, valuation: Iterable[str]) -> Step | None:
        """One step of the run on a word (Algorithm 4, σ⁺ = σ): out of U \\ F, δ_u reads
        the letter and, where it enters F, δ_f forwards on the same letter, so that the
        terminal state is passed (``Step.passed``), never stayed in; only a terminal
        state without a matching δ_f keeps the run (``target`` is then that state). Out
        of a terminal state (the initial state, or one the run stays in), δ_f reads the
        letter, paying 0. ``None``: no transition matches, the run falls off."""
        sigma = self.valuation(valuation)
        if state in self.terminal:
            target = self.forward(state, sigma)
            return None if target is None else Step(state, sigma, target, 0.0, terminal=False)
        if self.delta(state, sigma) is None:
            return None
        return self.step(state, sigma)

    def next_state(self, state: str, valuation: Valuation) -> tuple[str, float] | None:
        """The state the run is in after one letter, and the step's reward (:meth:`advance`)."""
        taken = self.advance(state, valuation)
        return None if taken is None else (taken.target, taken.reward)

    def run(self, word: Iterable[Iterable[str]]) -> Run | None:
        """The run on a finite word (:meth:`advance` per letter), or ``None`` if it falls
        off. ``states`` are the states the run is in; ``passed`` the terminal states it
        passed or stayed in, at the steps ``passed_at`` (1 = the first letter)."""
        states, rewards, passed, passed_at = [self.initial], [], [], []
        for letter in word:
            taken = self.advance(states[-1], letter)
            if taken is None:
                return None
            states.append(taken.target)
            rewards.append(taken.reward)
            if taken.terminal:
                passed.append(taken.reached)
                passed_at.append(len(rewards))
        return Run(tuple(states), tuple(rewards), tuple(passed), tuple(passed_at))

    def lasso_run(self, word: Lasso) -> Lasso | None:
        """The run on an infinite word (a lasso of valuations) as a lasso of states (the
        state before each letter, as :meth:`automata.DeterministicOmegaAutomaton.run`
        gives it), or ``None`` when it falls off. Only the states the run visits need
        be deterministic."""

        def step(u: Hashable, letter: Hashable) -> Hashable | None:
            taken = self.next_state(str(u), self.valuation(cast(Iterable[str], letter)))
            return None if taken is None else taken[0]

        return run_lasso(self.initial, step, word)

    def inf_set(self, word: Lasso) -> frozenset[str] | None:
        run = self.lasso_run(word)
        return None if run is None else frozenset(str(u) for u in run.infinity_set())

    def accepts(self, word: Lasso | Iterable[Iterable[str]]) -> bool:
        """Thesis 8.2 on the run of Algorithm 4: a finite word iff its last step enters
        F; a lasso iff the inf-set of the states the run is in (terminal states are
        passed, so never in it) is in 𝓕."""
        if isinstance(word, Lasso):
            inf = self.inf_set(word)
            return inf is not None and inf in self.accepting
        run = self.run(word)
        return run is not None and run.ends_in_terminal

    # ------------------------------------------------------------------ conversions
    def to_muller_automaton(
        self, alphabet: Iterable[Valuation] | None = None
    ) -> DeterministicOmegaAutomaton:
        """The deterministic Muller automaton of the combined δ over 2^P (or over the
        given valuations): Muller table 𝓕; runs that fall off die."""
        letters = (
            frozenset(self.valuation(v) for v in alphabet)
            if alphabet is not None
            else frozenset(self.valuation_space().all())
        )
        table: dict[Hashable, dict[Hashable, Hashable]] = {}
        for u in self.states:
            row: dict[Hashable, Hashable] = {}
            for sigma in letters:
                taken = self.next_state(u, sigma)
                if taken is not None:
                    row[sigma] = taken[0]
            table[u] = row
        return DeterministicOmegaAutomaton(
            states=self.states,
            alphabet=letters,
            transitions=table,
            initial=self.initial,
            condition=Muller(self.accepting),
        )

    def to_dfa(self) -> DFA:
        """The finite-word view (over 2^P ∩ assume): accepting iff the last step entered
        F. A state ``(w, f)`` is "in w, just forwarded out of terminal state f"."""
        letters = frozenset(self.valuation_space().all())
        table: dict[Hashable, dict[Hashable, Hashable]] = {}
        final: set[Hashable] = set(self.terminal)
        todo: list[Hashable] = [self.initial]
        while todo:
            q = todo.pop()
            if q in table:
                continue
            u = q[0] if isinstance(q, tuple) else q
            row: dict[Hashable, Hashable] = {}
            for sigma in letters:
                taken = self.advance(str(u), sigma)
                if taken is None:
                    continue
                target: Hashable = taken.target
                if taken.forwarded:
                    target = (taken.target, taken.reached)
                    final.add(target)
                row[sigma] = target
                todo.append(target)
            table[q] = row
        return DFA(
            states=set(table),
            alphabet=letters,
            transitions=table,
            initial=self.initial,
            final=final & set(table),
        )

    def to_mealy(self) -> Mealy:
        """The Mealy machine of the combined δ with δ_r as output (over 2^P ∩ assume)."""
        rows = []
        for u in self.states:
            for sigma in self.valuation_space().all():
                taken = self.next_state(u, sigma)
                if taken is not None:
                    rows.append((u, sigma, taken[0], taken[1]))
        return Mealy.from_transitions(transitions=rows, initial=self.initial, states=self.states)

    def to_hoa(self) -> str:
        """HOA v1 text of :meth:`to_muller_automaton`, the propositions as HOA's AP;
        valuations outside ``assume`` have no edges."""
        if len(self.propositions) > MAX_TRUTH_TABLE_PROPOSITIONS:
            raise RewardMachineError(
                f"HOA export enumerates up to 2^{len(self.propositions)} valuations; at most "
                f"{MAX_TRUTH_TABLE_PROPOSITIONS} propositions are supported"
            )
        return write_hoa(self.to_muller_automaton(), name=self.name, propositions=self.propositions)

    def cross_product(self, mdp_states: Iterable[Hashable]) -> list[tuple[Hashable, str]]:
        """The states ``(s, u)`` of the product MDP (thesis 6.2), u non-terminal."""
        return [(s, u) for s in mdp_states for u in self.non_terminal]

    def product_step(
        self,
        labelling: Callable[[str, Hashable, Hashable, Hashable], Iterable[str]],
        state: tuple[Hashable, str],
        action: Hashable,
        next_env_state: Hashable,
    ) -> tuple[tuple[Hashable, str], float, bool]:
        """One step of the product MDP: ``((s', u'), reward, terminal)`` where
        σ = L(u, s, a, s') and σ⁺ = L(u_F, s, a, s') when F is entered."""
        s, u = state
        sigma = labelling(u, s, action, next_env_state)
        reached = self.delta(u, sigma)
        if reached is None:
            raise RewardMachineError(f"state {u!r} has no transition for {format_valuation(sigma)}")
        sigma_plus = (
            labelling(reached[0], s, action, next_env_state)
            if reached[0] in self.terminal
            else None
        )
        result = self.step(u, sigma, sigma_plus)
        return (next_env_state, result.target), result.reward, result.terminal

    # ------------------------------------------------------------------ pictures
    # (text: rewardmachines.parse, load and to_dsl, which import this module)
    def to_graphviz(self, *, full_labels: bool = False) -> graphviz.Digraph:
        from rewardmachines.render import to_graphviz

        return to_graphviz(self, full_labels=full_labels)

    def _repr_svg_(self) -> str | None:
        from rewardmachines.render import svg_or_none

        return svg_or_none(self)


def format_valuation(valuation: Iterable[str]) -> str:
    return "{" + ",".join(sorted(valuation)) + "}"


def _require_unique(names: Sequence[str], what: str) -> None:
    seen: set[str] = set()
    for name in names:
        if not isinstance(name, str) or not name:
            raise RewardMachineError(f"a {what} name must be a non-empty string, not {name!r}")
        if name in seen:
            raise RewardMachineError(f"{what} {name!r} is declared twice")
        seen.add(name)
