"""Mealy machines (output on transitions) and Moore machines (output on states)."""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping
from typing import TYPE_CHECKING, Any

from automata._base import (
    Model,
    collection,
    mapping,
    require_state,
    require_symbol,
    require_word,
)
from automata._order import text
from automata.errors import (
    IncompleteError,
    InvalidArgumentError,
    InvalidSymbolError,
    NondeterminismError,
)

if TYPE_CHECKING:
    pass

State = Hashable
Symbol = Hashable
Output = Hashable


class _Transducer(Model):
    """What Mealy and Moore machines share."""

    input_alphabet: frozenset[Symbol]
    output_alphabet: frozenset[Output]
    initial: State

    def _identity(self) -> tuple[object, ...]:
        return (
            self.states,
            self.input_alphabet,
            self.output_alphabet,
            self.initial,
            self.transitions,
        )

    def _hash_key(self) -> tuple[object, ...]:
        return (self.states, self.input_alphabet, self.initial)

    def _summary(self) -> str:
        return f"{len(self.states)} states, {len(self.input_alphabet)} inputs"

    def _inputs(self) -> frozenset[Symbol]:
        return self.input_alphabet

    def require_complete(self) -> None:
        """Raise :class:`IncompleteError` naming the first missing transition."""
        missing = self.missing_transitions()
        if missing:
            q, a = missing[0]
            raise IncompleteError(
                f"state {q!r} has no transition on {a!r} ({len(missing)} missing in all)"
            )


class Mealy(_Transducer):
    """``transitions[q][a] == (next_state, output)``."""

    def __init__(
        self,
        *,
        states: Iterable[State],
        input_alphabet: Iterable[Symbol],
        output_alphabet: Iterable[Output],
        transitions: Mapping[State, Mapping[Symbol, tuple[State, Output]]],
        initial: State,
    ) -> None:
        self.states: frozenset[State] = collection(states, "states")
        self.input_alphabet: frozenset[Symbol] = collection(input_alphabet, "input_alphabet")
        self.output_alphabet: frozenset[Output] = collection(output_alphabet, "output_alphabet")
        self.initial = initial
        require_state(self.states, initial, "initial state")
        table: dict[State, dict[Symbol, tuple[State, Output]]] = {}
        for q, row in mapping(transitions, "transitions").items():
            require_state(self.states, q, "transition source")
            for a, step in mapping(row, f"the transitions of {q!r}").items():
                if not isinstance(step, tuple) or len(step) != 2:
                    raise InvalidArgumentError(
                        f"transition {q!r} --{a!r}-->: expected (next state, output), got {step!r}"
                    )
                r, out = step
                require_symbol(self.input_alphabet, a, f"transition from {q!r}")
                require_state(self.states, r, f"transition {q!r} --{a!r}-->")
                if out not in self.output_alphabet:
                    raise InvalidSymbolError(
                        f"transition {q!r} --{a!r}-->: output {out!r} is not in the output alphabet"
                    )
            if row:
                table[q] = dict(row)
        self.transitions: Mapping[State, Mapping[Symbol, tuple[State, Output]]] = table
        self._freeze()

    @classmethod
    def from_transitions(
        cls,
        *,
        transitions: Iterable[tuple[State, Symbol, State, Output]],
        initial: State,
        states: Iterable[State] = (),
        input_alphabet: Iterable[Symbol] = (),
        output_alphabet: Iterable[Output] = (),
    ) -> Mealy:
        """Build from ``(source, symbol, target, output)`` rows; two rows for one
        ``(source, symbol)`` raise :class:`NondeterminismError`."""
        table: dict[State, dict[Symbol, tuple[State, Output]]] = {}
        all_states = set(states) | {initial}
        inputs, outputs = set(input_alphabet), set(output_alphabet)
        for q, a, r, out in transitions:
            row = table.setdefault(q, {})
            if a in row and row[a] != (r, out):
                raise NondeterminismError(
                    f"state {q!r} has two transitions on {a!r}: to {row[a][0]!r} / "
                    f"{row[a][1]!r} and to {r!r} / {out!r}"
                )
            row[a] = (r, out)
            all_states |= {q, r}
            inputs.add(a)
            outputs.add(out)
        return cls(
            states=all_states,
            input_alphabet=inputs,
            output_alphabet=outputs,
            transitions=table,
            initial=initial,
        )

    def _targets(self, value: Any) -> list[State]:
        return [value[0]]

    def _edge_text(self, symbol: Symbol, value: Any) -> str:
        return f"{text(symbol)} / {text(value[1])}"

    def step(self, state: State, symbol: Symbol) -> tuple[State, Output]:
        try:
            return self.transitions[state][symbol]
        except KeyError:
            raise IncompleteError(f"state {state!r} has no transition on {symbol!r}") from None

    def transduce(self, word: Iterable[Symbol]) -> tuple[Output, ...]:
        """One output per input symbol."""
        symbols = tuple(word)
        require_word(self.input_alphabet, symbols)
        q, outputs = self.initial, []
        for a in symbols:
            q, out = self.step(q, a)
            outputs.append(out)
        return tuple(outputs)


class Moore(_Transducer):
    """``transitions[q][a]`` is the next state; ``outputs[q]`` the output of ``q``."""

    def __init__(
        self,
        *,
        states: Iterable[State],
        input_alphabet: Iterable[Symbol],
        output_alphabet: Iterable[Output],
        transitions: Mapping[State, Mapping[Symbol, State]],
        outputs: Mapping[State, Output],
        initial: State,
    ) -> None:
        self.states: frozenset[State] = collection(states, "states")
        self.input_alphabet: frozenset[Symbol] = collection(input_alphabet, "input_alphabet")
        self.output_alphabet: frozenset[Output] = collection(output_alphabet, "output_alphabet")
        self.initial = initial
        require_state(self.states, initial, "initial state")
        outputs = mapping(outputs, "outputs")
        for q in self.states:
            if q not in outputs:
                raise IncompleteError(f"state {q!r} has no output")
        for q, out in outputs.items():
            require_state(self.states, q, "output of")
            if out not in self.output_alphabet:
                raise InvalidSymbolError(
                    f"state {q!r}: output {out!r} is not in the output alphabet"
                )
        table: dict[State, dict[Symbol, State]] = {}
        for q, row in mapping(transitions, "transitions").items():
            require_state(self.states, q, "transition source")
            for a, r in mapping(row, f"the transitions of {q!r}").items():
                require_symbol(self.input_alphabet, a, f"transition from {q!r}")
                require_state(self.states, r, f"transition {q!r} --{a!r}-->")
            if row:
                table[q] = dict(row)
        self.transitions: Mapping[State, Mapping[Symbol, State]] = table
        self.outputs: Mapping[State, Output] = dict(outputs)
        self._freeze()

    def _identity(self) -> tuple[object, ...]:
        return (*super()._identity(), self.outputs)

    def _drawn_label(self, state: State) -> str:
        return f"{text(state)} / {text(self.outputs[state])}"

    def transduce(self, word: Iterable[Symbol]) -> tuple[Output, ...]:
        """The outputs of the states visited: ``len(word) + 1`` of them, the initial
        state's first."""
        symbols = tuple(word)
        require_word(self.input_alphabet, symbols)
        q = self.initial
        result = [self.outputs[q]]
        for a in symbols:
            try:
                q = self.transitions[q][a]
            except KeyError:
                raise IncompleteError(f"state {q!r} has no transition on {a!r}") from None
            result.append(self.outputs[q])
        return tuple(result)

    def to_mealy(self) -> Mealy:
        """The Mealy machine that outputs, on each transition, its target's output;
        ``to_mealy().transduce(w) == transduce(w)[1:]``."""
        return Mealy(
            states=self.states,
            input_alphabet=self.input_alphabet,
            output_alphabet=self.output_alphabet,
            transitions={
                q: {a: (r, self.outputs[r]) for a, r in row.items()}
                for q, row in self.transitions.items()
            },
            initial=self.initial,
        )
