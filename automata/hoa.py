"""Read and write the Hanoi Omega-Automata format (HOA v1).

Writing uses state-based acceptance and explicit labels; reading also takes
transition-based acceptance, implicit labels and state labels (see :func:`read_hoa`).

Alphabets: an alphabet of frozensets of proposition names that is the whole power set
2^AP is written with those propositions as HOA's ``AP``. Any other alphabet is encoded
in binary over propositions ``s0, s1, ...``, and the header ``omega-rm-alphabet:``
(lower case, so other tools ignore it) names the symbols in code order.

Conditions: Büchi, co-Büchi, Rabin, Streett and parity are written with their
``acc-name`` and canonical ``Acceptance`` formulas; Muller with one mark per state and
the header ``omega-rm-acceptance: Muller``; anything else as its Emerson-Lei formula.
Writing then reading gives back an equal automaton when states and symbols are strings
(or, for 2^AP alphabets, frozensets of strings).
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field

from automata._order import sort_key
from automata.acceptance import (
    FALSE,
    TRUE,
    And,
    Buchi,
    CoBuchi,
    Condition,
    EmersonLei,
    Fin,
    Formula,
    Inf,
    Muller,
    Or,
    Parity,
    Rabin,
    Streett,
)
from automata.errors import HOAError
from automata.omega import DeterministicOmegaAutomaton, NondeterministicOmegaAutomaton

State = Hashable
Symbol = Hashable
OmegaAutomaton = DeterministicOmegaAutomaton | NondeterministicOmegaAutomaton


# =========================================================================== writing


def write_hoa(
    automaton: OmegaAutomaton,
    *,
    name: str | None = None,
    propositions: Sequence[str] | None = None,
) -> str:
    """The automaton as HOA v1 text.

    With ``propositions``, every symbol must be a frozenset of them (a valuation) and
    they become HOA's ``AP``, even if the alphabet is only part of 2^AP (reading back
    then gives the whole 2^AP as the alphabet, with the other valuations going nowhere).
    """
    states = _ordered_states(automaton)
    index = {q: i for i, q in enumerate(states)}
    if propositions is not None:
        aps, encode, symbol_names = _valuation_encoding(automaton.alphabet, list(propositions))
    else:
        aps, encode, symbol_names = _alphabet_encoding(automaton.alphabet)
    acc_name, mark_formula, mark_sets, extra = _acceptance(automaton.condition, states)

    lines = ["HOA: v1"]
    if name is not None:
        lines.append(f"name: {_quote(name)}")
    lines.append(f"States: {len(states)}")
    starts = (
        [automaton.initial]
        if isinstance(automaton, DeterministicOmegaAutomaton)
        else sorted(automaton.initial, key=sort_key)
    )
    lines.extend(f"Start: {index[q]}" for q in starts)
    lines.append(f"AP: {len(aps)}" + "".join(f" {_quote(p)}" for p in aps))
    if symbol_names is not None:
        lines.append("omega-rm-alphabet:" + "".join(f" {_quote(s)}" for s in symbol_names))
    if acc_name is not None:
        lines.append(f"acc-name: {acc_name}")
    lines.extend(extra)
    lines.append(f"Acceptance: {len(mark_sets)} {mark_formula}")
    properties = ["state-acc", "explicit-labels", "trans-labels"]
    if isinstance(automaton, DeterministicOmegaAutomaton):
        properties.append("deterministic")
    lines.append("properties: " + " ".join(properties))
    lines.append("--BODY--")
    symbols = sorted(automaton.alphabet, key=sort_key)
    for q in states:
        marks = [str(i) for i, s in enumerate(mark_sets) if q in s]
        mark_text = " {" + " ".join(marks) + "}" if marks else ""
        lines.append(f"State: {index[q]} {_quote(str(q))}{mark_text}")
        for a in symbols:
            for r in _successors(automaton, q, a):
                lines.append(f"[{encode(a)}] {index[r]}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


def _successors(automaton: OmegaAutomaton, q: State, a: Symbol) -> list[State]:
    if isinstance(automaton, DeterministicOmegaAutomaton):
        r = automaton.step(q, a)
        return [] if r is None else [r]
    return sorted(automaton.transitions.get(q, {}).get(a, ()), key=sort_key)


def _ordered_states(automaton: OmegaAutomaton) -> list[State]:
    return sorted(automaton.states, key=sort_key)


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _is_powerset_alphabet(alphabet: frozenset[Symbol]) -> list[str] | None:
    if not all(isinstance(s, frozenset) and all(isinstance(p, str) for p in s) for s in alphabet):
        return None
    names: set[str] = set()
    for symbol in alphabet:
        assert isinstance(symbol, frozenset)
        names |= symbol
    aps = sorted(names)
    if len(alphabet) != 2 ** len(aps):
        return None
    return aps


def _valuation_encoding(
    alphabet: frozenset[Symbol], props: list[str]
) -> tuple[list[str], Callable[[Symbol], str], list[str] | None]:
    known = set(props)
    for symbol in alphabet:
        if not isinstance(symbol, frozenset) or not symbol <= known:
            raise HOAError(
                f"symbol {_symbol_text(symbol)} is not a set of the propositions given "
                f"({', '.join(props)})"
            )

    def encode_valuation(symbol: Symbol) -> str:
        assert isinstance(symbol, frozenset)
        return _cube([p in symbol for p in props])

    return props, encode_valuation, None


def _alphabet_encoding(
    alphabet: frozenset[Symbol],
) -> tuple[list[str], Callable[[Symbol], str], list[str] | None]:
    aps = _is_powerset_alphabet(alphabet)
    if aps is not None:
        return _valuation_encoding(alphabet, aps)
    symbols = sorted(alphabet, key=sort_key)
    width = math.ceil(math.log2(len(symbols))) if len(symbols) > 1 else 0
    code = {s: i for i, s in enumerate(symbols)}

    def encode_symbol(symbol: Symbol) -> str:
        return _cube([bool(code[symbol] >> bit & 1) for bit in range(width)])

    return [f"s{i}" for i in range(width)], encode_symbol, [_symbol_text(s) for s in symbols]


def _symbol_text(symbol: Symbol) -> str:
    """A symbol's name in the file; a set's members sorted, so that the text does not
    change with Python's hash seed."""
    if isinstance(symbol, frozenset | set):
        return "{" + ",".join(sorted(_symbol_text(x) for x in symbol)) + "}"
    return str(symbol)


def _cube(bits: Sequence[bool]) -> str:
    if not bits:
        return "t"
    return "&".join(str(i) if b else f"!{i}" for i, b in enumerate(bits))


def _parity_formula(order: str, kind: str, n: int) -> str:
    priorities = list(range(n)) if order == "min" else list(range(n - 1, -1, -1))
    good = 0 if kind == "even" else 1
    text = ""
    for p in reversed(priorities):
        is_good = p % 2 == good
        if not text:
            text = f"Inf({p})" if is_good else f"Fin({p})"
        else:
            text = f"Inf({p}) | ({text})" if is_good else f"Fin({p}) & ({text})"
    return text or "f"


def _acceptance(
    condition: Condition, states: list[State]
) -> tuple[str | None, str, list[frozenset[State]], list[str]]:
    """(acc-name, Acceptance formula over marks, the state set of each mark, extra headers)."""
    if isinstance(condition, Buchi):
        return "Buchi", "Inf(0)", [condition.accepting], []
    if isinstance(condition, CoBuchi):
        return "co-Buchi", "Fin(0)", [condition.rejecting], []
    if isinstance(condition, Rabin | Streett):
        n = len(condition.pairs)
        sets = [s for pair in condition.pairs for s in pair]
        if isinstance(condition, Rabin):
            text = " | ".join(f"(Fin({2 * i})&Inf({2 * i + 1}))" for i in range(n)) or "f"
            return f"Rabin {n}", text, sets, []
        text = " & ".join(f"(Fin({2 * i})|Inf({2 * i + 1}))" for i in range(n)) or "t"
        return f"Streett {n}", text, sets, []
    if isinstance(condition, Parity):
        prio = condition.priority_map()
        n = max(prio.values(), default=-1) + 1
        sets = [frozenset(q for q, p in prio.items() if p == i) for i in range(n)]
        return (
            f"parity {condition.order} {condition.kind} {n}",
            _parity_formula(condition.order, condition.kind, n),
            sets,
            [],
        )
    if isinstance(condition, Muller):
        mark = {q: i for i, q in enumerate(states)}
        disjuncts = []
        for s in sorted(condition.table, key=lambda t: sorted(mark[q] for q in t)):
            atoms = [f"Inf({mark[q]})" if q in s else f"Fin({mark[q]})" for q in states]
            disjuncts.append("(" + " & ".join(atoms) + ")")
        return (
            None,
            " | ".join(disjuncts) or "f",
            [frozenset({q}) for q in states],
            ["omega-rm-acceptance: Muller"],
        )
    formula = condition.formula(frozenset(states))
    sets = list(dict.fromkeys(formula.atoms()))
    return None, _print_formula(formula, {s: i for i, s in enumerate(sets)}), sets, []


def _print_formula(formula: Formula, mark: dict[frozenset[State], int]) -> str:
    if isinstance(formula, Inf):
        return f"Inf({mark[formula.states]})"
    if isinstance(formula, Fin):
        return f"Fin({mark[formula.states]})"
    if isinstance(formula, And | Or):
        if not formula.args:
            return "t" if isinstance(formula, And) else "f"
        op = " & " if isinstance(formula, And) else " | "
        return op.join(f"({_print_formula(a, mark)})" for a in formula.args)
    raise TypeError(f"not an Emerson-Lei formula: {formula!r}")


# =========================================================================== reading

_TOKEN = re.compile(
    r'(?P<ws>\s+)|(?P<string>"(?:[^"\\]|\\.)*")'
    r"|(?P<marker>--BODY--|--END--|--ABORT--)|(?P<header>[A-Za-z_][A-Za-z0-9_-]*:)"
    r"|(?P<alias>@[A-Za-z0-9_-]+)|(?P<int>[0-9]+)|(?P<ident>[A-Za-z_][A-Za-z0-9_-]*)"
    r"|(?P<punct>[!&|()\[\]{}])",
    re.DOTALL,
)


@dataclass
class _Token:
    kind: str
    text: str
    line: int


def _tokenize(text: str) -> list[_Token]:
    tokens: list[_Token] = []
    pos, line = 0, 1
    while pos < len(text):
        if text.startswith("/*", pos):  # comments nest, as the format's tokens allow
            end = _comment_end(text, pos, line)
            line += text.count("\n", pos, end)
            pos = end
            continue
        match = _TOKEN.match(text, pos)
        if match is None:
            raise HOAError(f"unexpected character {text[pos]!r}", line=line)
        kind = match.lastgroup or ""
        if kind != "ws":
            tokens.append(_Token(kind, match.group(), line))
        line += match.group().count("\n")
        pos = match.end()
    return tokens


def _comment_end(text: str, start: int, line: int) -> int:
    """The end of the (possibly nested) comment that opens at ``start``."""
    depth, pos = 0, start
    while pos < len(text):
        if text.startswith("/*", pos):
            depth, pos = depth + 1, pos + 2
        elif text.startswith("*/", pos):
            depth, pos = depth - 1, pos + 2
            if depth == 0:
                return pos
        else:
            pos += 1
    raise HOAError("comment never closed (/* without */)", line=line)


def _unquote(token: _Token) -> str:
    return re.sub(r"\\(.)", r"\1", token.text[1:-1])


@dataclass
class _StateDecl:
    name: str | None
    label: list[_Token] | None
    marks: frozenset[int]
    line: int


@dataclass
class _Edge:
    source: int
    label: list[_Token] | None
    target: int
    marks: frozenset[int]
    line: int


@dataclass
class _Parsed:
    headers: list[tuple[str, list[_Token]]] = field(default_factory=list)
    header_lines: list[int] = field(default_factory=list)
    states: dict[int, _StateDecl] = field(default_factory=dict)
    edges: list[_Edge] = field(default_factory=list)


def read_hoa(text: str) -> OmegaAutomaton:
    """Parse HOA v1 text: one automaton, explicit, implicit or state labels, state- or
    transition-based acceptance.

    The result is a :class:`DeterministicOmegaAutomaton` when the automaton has one
    start state, no choice on any symbol and the ``deterministic`` property; otherwise
    a :class:`NondeterministicOmegaAutomaton`. States are the HOA state names when every
    state is named, else the state numbers. Acceptance marks on transitions (HOA's own
    semantics; a state's marks belong to its outgoing transitions) are kept on states
    when every state's outgoing transitions carry the same marks; otherwise each state
    ``q`` becomes pairs ``(q, marks)``, the marks of the transition it was entered by
    (``()`` for a start state), reachable pairs only, with the same language.
    """
    parsed, headers = _headers(text)
    n_states = _single_int(headers, "States", default=None)
    aps = _aps(headers)
    aliases = {values[0].text: values[1:] for values in headers.get("Alias", []) if values}
    alphabet, valuation_of = _alphabet(headers, aps)
    starts = _starts(headers)
    all_ids, label_of = _state_ids(parsed, n_states, starts)
    n_sets = _acceptance_sets(headers)
    edges = _labelled_edges(parsed, aliases, len(aps), valuation_of, n_sets)
    states, marks_of, transitions, initial = _automaton_states(
        parsed, edges, starts, all_ids, label_of
    )
    condition = _condition(headers, marks_of, states, n_sets)

    properties = {t.text for values in headers.get("properties", []) for t in values}
    deterministic = (
        "deterministic" in properties
        and len(initial) == 1
        and all(len(t) <= 1 for row in transitions.values() for t in row.values())
    )
    if deterministic:
        return DeterministicOmegaAutomaton(
            states=states,
            alphabet=alphabet,
            transitions={
                q: {a: next(iter(t)) for a, t in row.items()} for q, row in transitions.items()
            },
            initial=initial[0],
            condition=condition,
        )
    return NondeterministicOmegaAutomaton(
        states=states,
        alphabet=alphabet,
        transitions=transitions,
        initial=initial,
        condition=condition,
    )


def _headers(text: str) -> tuple[_Parsed, dict[str, list[list[_Token]]]]:
    """The parsed text and its headers by name (checked: ``HOA: v1`` first, values
    where a header needs them)."""
    tokens = _tokenize(text)
    if not tokens:
        raise HOAError("empty input: expected 'HOA: v1'", line=1)
    parsed = _parse(tokens)
    if not parsed.headers:
        raise HOAError("expected 'HOA: v1' before --BODY--", line=tokens[0].line)
    headers: dict[str, list[list[_Token]]] = {}
    for (key, values), line in zip(parsed.headers, parsed.header_lines, strict=True):
        if not values and key in _NEEDS_VALUES:
            raise HOAError(_NEEDS_VALUES[key], line=line)
        headers.setdefault(key, []).append(values)
    first = parsed.headers[0]
    if first[0] != "HOA" or [t.text for t in first[1]] != ["v1"]:
        raise HOAError("the first header must be 'HOA: v1'", line=tokens[0].line)

    return parsed, headers


def _state_ids(
    parsed: _Parsed, n_states: int | None, starts: list[tuple[int, int]]
) -> tuple[list[int], dict[int, State]]:
    """Every state number (each checked against ``States:``) and the state each one
    becomes: its name where every state is named uniquely, else its number."""
    state_ids = sorted(
        set(parsed.states)
        | {e.source for e in parsed.edges}
        | {e.target for e in parsed.edges}
        | {q for q, _ in starts}
    )
    declared = n_states is not None
    if n_states is None:
        n_states = state_ids[-1] + 1 if state_ids else 0

    def out_of_range(q: int) -> str | None:
        if declared and q >= n_states:
            return f"state {q} is out of range (States: {n_states})"
        if not declared and q not in parsed.states:
            return f"state {q} is out of range (no States: header and no State: {q})"
        return None

    for e in parsed.edges:
        if (problem := out_of_range(e.target)) is not None:
            raise HOAError(problem, line=e.line)
    for q, decl in parsed.states.items():
        if (problem := out_of_range(q)) is not None:
            raise HOAError(problem, line=decl.line)
    for q, line in starts:
        if (problem := out_of_range(q)) is not None:
            raise HOAError("Start: " + problem, line=line)
    all_ids = list(range(n_states))
    names = [parsed.states[i].name if i in parsed.states else None for i in all_ids]
    if all(n is not None for n in names) and len(set(names)) == len(names):
        label_of: dict[int, State] = {i: names[i] for i in all_ids}
    else:
        label_of = {i: i for i in all_ids}

    return all_ids, label_of


_Table = dict[State, dict[Symbol, set[State]]]


def _automaton_states(
    parsed: _Parsed,
    edges: list[tuple[int, list[Symbol], int, frozenset[int]]],
    starts: list[tuple[int, int]],
    all_ids: list[int],
    label_of: dict[int, State],
) -> tuple[
    list[State], dict[State, frozenset[int]], dict[State, dict[Symbol, set[State]]], list[State]
]:
    """The states, their acceptance marks, the transitions and the start states:
    marks kept on states where each state's outgoing transitions agree, else states
    paired with the marks they were entered by (see :func:`read_hoa`)."""
    out_marks: dict[int, set[frozenset[int]]] = {}
    for source, _symbols, _target, marks in edges:
        out_marks.setdefault(source, set()).add(marks)
    state_based = all(len(m) == 1 for m in out_marks.values())

    states: list[State]
    marks_of: dict[State, frozenset[int]]
    transitions: dict[State, dict[Symbol, set[State]]]
    if state_based:
        states = [label_of[i] for i in all_ids]
        marks_of = {}
        for i in all_ids:
            own = out_marks.get(i)
            entry = parsed.states.get(i)
            marks_of[label_of[i]] = (
                next(iter(own)) if own else (entry.marks if entry is not None else frozenset())
            )
        transitions = {q: {} for q in states}
        for source, symbols, target, _marks in edges:
            row = transitions[label_of[source]]
            for symbol in symbols:
                row.setdefault(symbol, set()).add(label_of[target])
        initial = [label_of[q] for q, _ in starts]
    else:
        by_source: dict[int, list[tuple[list[Symbol], int, frozenset[int]]]] = {}
        for source, symbols, target, marks in edges:
            by_source.setdefault(source, []).append((symbols, target, marks))
        pair_of = {
            (i, m): (label_of[i], tuple(sorted(m)))
            for i, m in {(e[2], e[3]) for e in edges} | {(q, frozenset()) for q, _ in starts}
        }
        initial = [pair_of[(q, frozenset())] for q, _ in starts]
        transitions = {}
        todo = [(q, frozenset[int]()) for q, _ in starts]
        while todo:
            q, m = todo.pop()
            here = pair_of[(q, m)]
            if here in transitions:
                continue
            row = transitions[here] = {}
            for symbols, target, marks in by_source.get(q, []):
                there = pair_of[(target, marks)]
                for symbol in symbols:
                    row.setdefault(symbol, set()).add(there)
                if there not in transitions:
                    todo.append((target, marks))
        states = list(transitions)
        marks_of = {pair: frozenset(pair[1]) for pair in states}  # type: ignore[index]
    return states, marks_of, transitions, initial


#: Headers that must have a value, and what to say when one has none.
_NEEDS_VALUES = {
    "States": "States: needs one number",
    "Start": "Start: needs a state number",
    "AP": "AP: needs a count",
    "Acceptance": "Acceptance: needs a count of sets",
}


def _starts(headers: dict[str, list[list[_Token]]]) -> list[tuple[int, int]]:
    starts: list[tuple[int, int]] = []
    for values in headers.get("Start", []):
        if len(values) != 1 or values[0].kind != "int":
            raise HOAError("Start: supports single states (no alternation)", line=values[0].line)
        starts.append((int(values[0].text), values[0].line))
    return starts


def _labelled_edges(
    parsed: _Parsed,
    aliases: dict[str, list[_Token]],
    n_aps: int,
    valuation_of: list[tuple[Symbol, tuple[bool, ...]]],
    n_sets: int,
) -> list[tuple[int, list[Symbol], int, frozenset[int]]]:
    """Each edge as (source, the symbols it reads, target, its marks with its state's)."""
    per_state: dict[int, list[_Edge]] = {}
    for e in parsed.edges:
        per_state.setdefault(e.source, []).append(e)
    for q, decl in parsed.states.items():
        for i in decl.marks:
            if i >= n_sets:
                raise HOAError(
                    f"state {q} has mark {i}, but Acceptance declares {n_sets} sets",
                    line=decl.line,
                )
    code_of = {bits: sum(b << j for j, b in enumerate(bits)) for _s, bits in valuation_of}
    result: list[tuple[int, list[Symbol], int, frozenset[int]]] = []
    for q, state_edges in per_state.items():
        decl = parsed.states[q]
        labelled = [e.label is not None for e in state_edges]
        if decl.label is not None and any(labelled):
            raise HOAError(
                f"state {q} has a label, so its edges must not have labels",
                line=next(e.line for e in state_edges if e.label is not None),
            )
        implicit = decl.label is None and not any(labelled)
        if decl.label is None and any(labelled) and not all(labelled):
            raise HOAError(
                f"state {q} mixes edges with and without labels",
                line=next(e.line for e in state_edges if e.label is None),
            )
        if implicit and len(state_edges) != 2**n_aps:
            raise HOAError(
                f"state {q} has {len(state_edges)} edges without labels; implicit labels "
                f"need exactly 2^{n_aps} = {2**n_aps}, one per valuation",
                line=state_edges[0].line,
            )
        state_label = (
            _LabelParser(decl.label, aliases, n_aps, decl.line) if decl.label is not None else None
        )
        for index, e in enumerate(state_edges):
            for i in e.marks:
                if i >= n_sets:
                    raise HOAError(
                        f"an edge has mark {i}, but Acceptance declares {n_sets} sets",
                        line=e.line,
                    )
            if implicit:
                symbols = [s for s, bits in valuation_of if code_of[bits] == index]
            else:
                expression = state_label or _LabelParser(e.label or [], aliases, n_aps, e.line)
                symbols = [s for s, bits in valuation_of if expression.holds(bits)]
            result.append((q, symbols, e.target, decl.marks | e.marks))
    return result


def _parse(tokens: list[_Token]) -> _Parsed:
    parsed = _Parsed()
    i = 0
    while i < len(tokens) and tokens[i].kind != "marker":
        head = tokens[i]
        if head.kind != "header":
            raise HOAError(f"expected a header name, got {head.text!r}", line=head.line)
        j = i + 1
        while j < len(tokens) and tokens[j].kind not in ("header", "marker"):
            j += 1
        parsed.headers.append((head.text[:-1], tokens[i + 1 : j]))
        parsed.header_lines.append(head.line)
        i = j
    if i >= len(tokens) or tokens[i].text != "--BODY--":
        raise HOAError("missing --BODY--", line=tokens[-1].line)
    i += 1
    current: int | None = None
    while i < len(tokens):
        tok = tokens[i]
        if tok.text == "--END--":
            return parsed
        if tok.text == "--ABORT--":
            raise HOAError("the automaton was aborted (--ABORT--)", line=tok.line)
        if tok.kind == "header" and tok.text == "State:":
            i += 1
            state_label = None
            if i < len(tokens) and tokens[i].text == "[":
                state_label, i = _label(tokens, i)
            if i >= len(tokens) or tokens[i].kind != "int":
                raise HOAError("State: needs a state number", line=tok.line)
            current = int(tokens[i].text)
            i += 1
            if current in parsed.states:
                raise HOAError(f"state {current} is defined twice", line=tok.line)
            name = None
            if i < len(tokens) and tokens[i].kind == "string":
                name = _unquote(tokens[i])
                i += 1
            marks, i = _marks(tokens, i)
            parsed.states[current] = _StateDecl(name, state_label, marks, tok.line)
            continue
        if tok.text == "[" or tok.kind == "int":
            if current is None:
                raise HOAError("an edge before the first State:", line=tok.line)
            label = None
            j = i
            if tok.text == "[":
                label, j = _label(tokens, i)
            if j >= len(tokens) or tokens[j].kind != "int":
                raise HOAError("an edge needs a target state number", line=tok.line)
            target = int(tokens[j].text)
            j += 1
            if j < len(tokens) and tokens[j].text == "&":
                raise HOAError("alternating automata are not supported", line=tokens[j].line)
            edge_marks, j = _marks(tokens, j)
            parsed.edges.append(_Edge(current, label, target, edge_marks, tok.line))
            i = j
            continue
        raise HOAError(f"unexpected {tok.text!r} in the body", line=tok.line)
    raise HOAError("missing --END--", line=tokens[-1].line)


def _label(tokens: list[_Token], i: int) -> tuple[list[_Token], int]:
    """The tokens of the ``[...]`` label at ``i``, and the position after it."""
    j = i + 1
    while j < len(tokens) and tokens[j].text != "]":
        j += 1
    if j >= len(tokens):
        raise HOAError("unterminated label '['", line=tokens[i].line)
    return tokens[i + 1 : j], j + 1


def _marks(tokens: list[_Token], i: int) -> tuple[frozenset[int], int]:
    if i < len(tokens) and tokens[i].text == "{":
        j = i + 1
        marks: set[int] = set()
        while j < len(tokens) and tokens[j].kind == "int":
            marks.add(int(tokens[j].text))
            j += 1
        if j >= len(tokens) or tokens[j].text != "}":
            raise HOAError("unterminated acceptance set '{'", line=tokens[i].line)
        return frozenset(marks), j + 1
    return frozenset(), i


def _single_int(
    headers: dict[str, list[list[_Token]]], key: str, default: int | None
) -> int | None:
    if key not in headers:
        return default
    values = headers[key][0]
    if len(values) != 1 or values[0].kind != "int":
        raise HOAError(f"{key}: needs one number", line=values[0].line)
    return int(values[0].text)


def _aps(headers: dict[str, list[list[_Token]]]) -> list[str]:
    if "AP" not in headers:
        return []
    values = headers["AP"][0]
    if values[0].kind != "int":
        raise HOAError("AP: needs a count", line=values[0].line)
    names = [_unquote(t) for t in values[1:] if t.kind == "string"]
    if len(names) != int(values[0].text) or len(names) != len(values) - 1:
        raise HOAError(f"AP: announces {values[0].text} propositions", line=values[0].line)
    return names


#: Reading enumerates the 2^AP valuations of the propositions.
MAX_HOA_PROPOSITIONS = 16


def _alphabet(
    headers: dict[str, list[list[_Token]]], aps: list[str]
) -> tuple[frozenset[Symbol], list[tuple[Symbol, tuple[bool, ...]]]]:
    if len(aps) > MAX_HOA_PROPOSITIONS:
        raise HOAError(
            f"AP: {len(aps)} atomic propositions; reading enumerates their 2^{len(aps)} "
            f"valuations, and at most {MAX_HOA_PROPOSITIONS} propositions are supported",
            line=headers["AP"][0][0].line,
        )
    valuations = list(itertools.product((False, True), repeat=len(aps)))
    if "omega-rm-alphabet" in headers:
        symbols = [_unquote(t) for t in headers["omega-rm-alphabet"][0]]
        width = len(aps)
        if len(symbols) > 2**width:
            raise HOAError(
                f"omega-rm-alphabet: {len(symbols)} symbols do not fit {width} propositions "
                f"({2**width} valuations)",
                line=headers["omega-rm-alphabet"][0][0].line,
            )
        coded: list[tuple[Symbol, tuple[bool, ...]]] = [
            (s, tuple(bool(code >> bit & 1) for bit in range(width)))
            for code, s in enumerate(symbols)
        ]
        return frozenset(symbols), coded
    pairs: list[tuple[Symbol, tuple[bool, ...]]] = [
        (frozenset(p for p, v in zip(aps, bits, strict=True) if v), bits) for bits in valuations
    ]
    return frozenset(s for s, _ in pairs), pairs


class _LabelParser:
    """Evaluates a label expression over proposition indices and aliases."""

    def __init__(
        self, tokens: list[_Token], aliases: dict[str, list[_Token]], n_aps: int, line: int
    ):
        self.tokens, self.aliases, self.n_aps, self.line = tokens, aliases, n_aps, line
        self._cache: dict[tuple[bool, ...], bool] = {}
        self._expanding: set[str] = set()

    def holds(self, bits: tuple[bool, ...]) -> bool:
        if bits not in self._cache:
            try:
                value, rest = self._or(self.tokens, bits, 0)
            except RecursionError:
                raise HOAError("a label is nested too deeply", line=self.line) from None
            if rest != len(self.tokens):
                raise HOAError(f"unexpected {self.tokens[rest].text!r} in a label", line=self.line)
            self._cache[bits] = value
        return self._cache[bits]

    def _or(self, toks: list[_Token], bits: tuple[bool, ...], i: int) -> tuple[bool, int]:
        value, i = self._and(toks, bits, i)
        while i < len(toks) and toks[i].text == "|":
            right, i = self._and(toks, bits, i + 1)
            value = value or right
        return value, i

    def _and(self, toks: list[_Token], bits: tuple[bool, ...], i: int) -> tuple[bool, int]:
        value, i = self._not(toks, bits, i)
        while i < len(toks) and toks[i].text == "&":
            right, i = self._not(toks, bits, i + 1)
            value = value and right
        return value, i

    def _not(self, toks: list[_Token], bits: tuple[bool, ...], i: int) -> tuple[bool, int]:
        if i >= len(toks):
            raise HOAError("a label ends too early", line=self.line)
        tok = toks[i]
        if tok.text == "!":
            value, i = self._not(toks, bits, i + 1)
            return not value, i
        if tok.text == "(":
            value, i = self._or(toks, bits, i + 1)
            if i >= len(toks) or toks[i].text != ")":
                raise HOAError("missing ')' in a label", line=self.line)
            return value, i + 1
        if tok.text in ("t", "f"):
            return tok.text == "t", i + 1
        if tok.kind == "int":
            index = int(tok.text)
            if index >= self.n_aps:
                raise HOAError(
                    f"proposition {index} is out of range (AP: {self.n_aps})", line=self.line
                )
            return bits[index], i + 1
        if tok.kind == "alias":
            if tok.text not in self.aliases:
                raise HOAError(f"unknown alias {tok.text}", line=self.line)
            if tok.text in self._expanding:
                raise HOAError(f"alias {tok.text} is defined through itself", line=self.line)
            self._expanding.add(tok.text)
            try:
                value, _ = self._or(self.aliases[tok.text], bits, 0)
            finally:
                self._expanding.discard(tok.text)
            return value, i + 1
        raise HOAError(f"unexpected {tok.text!r} in a label", line=self.line)


def _acceptance_sets(headers: dict[str, list[list[_Token]]]) -> int:
    if "Acceptance" not in headers:
        raise HOAError("missing Acceptance: header")
    values = headers["Acceptance"][0]
    if values[0].kind != "int":
        raise HOAError("Acceptance: needs a count of sets", line=values[0].line)
    return int(values[0].text)


def _condition(
    headers: dict[str, list[list[_Token]]],
    marks_of: dict[State, frozenset[int]],
    states: list[State],
    n_sets: int,
) -> Condition:
    count, *formula_tokens = headers["Acceptance"][0]
    if not formula_tokens:
        raise HOAError("Acceptance: needs a formula after the count of sets", line=count.line)
    sets = [frozenset(q for q, m in marks_of.items() if i in m) for i in range(n_sets)]
    expression = _AcceptanceParser(formula_tokens, sets, frozenset(states)).parse()
    acc_name = [t.text for t in headers.get("acc-name", [[]])[0]]
    shape = _shape(formula_tokens, n_sets)
    named = _named_condition(acc_name, shape, sets, frozenset(states))
    if named is not None:
        return named
    if [t.text for t in headers.get("omega-rm-acceptance", [[]])[0]] == ["Muller"]:
        table = []
        for _fin, infs in expression.dnf():
            table.append(frozenset().union(*infs))
        return Muller(table)
    return EmersonLei(expression)


def _shape(tokens: list[_Token], n_sets: int) -> Formula:
    """An Acceptance formula over the set numbers themselves: two formulas that differ
    only in spaces and redundant parentheses have the same shape."""
    return _AcceptanceParser(
        tokens, [frozenset({i}) for i in range(n_sets)], frozenset(range(n_sets))
    ).parse()


def _is(shape: Formula, text: str, n_sets: int) -> bool:
    """Whether ``shape`` is the canonical formula ``text`` (as HOA names it)."""
    return shape == _shape(_tokenize(text), n_sets)


def _named_condition(
    acc_name: list[str], shape: Formula, sets: list[frozenset[State]], states: frozenset[State]
) -> Condition | None:
    """The named condition, if the Acceptance formula is the name's canonical one (as
    tools write it: spaces and parentheses around single atoms do not matter)."""
    if not acc_name:
        return None
    kind, params = acc_name[0], acc_name[1:]
    n_sets = len(sets)
    if kind == "Buchi" and n_sets >= 1 and _is(shape, "Inf(0)", n_sets):
        return Buchi(sets[0])
    if kind == "co-Buchi" and n_sets >= 1 and _is(shape, "Fin(0)", n_sets):
        return CoBuchi(sets[0])
    if kind in ("Rabin", "Streett") and len(params) == 1 and params[0].isdigit():
        n = int(params[0])
        if 2 * n > n_sets:
            return None  # acc-name promises more sets than Acceptance declares
        pairs = [(sets[2 * i], sets[2 * i + 1]) for i in range(n)]
        if kind == "Rabin":
            expected = "|".join(f"(Fin({2 * i})&Inf({2 * i + 1}))" for i in range(n)) or "f"
            return Rabin(pairs) if _is(shape, expected, n_sets) else None
        expected = "&".join(f"(Fin({2 * i})|Inf({2 * i + 1}))" for i in range(n)) or "t"
        return Streett(pairs) if _is(shape, expected, n_sets) else None
    if kind == "parity" and len(params) == 3 and params[2].isdigit():
        order, parity, n = params[0], params[1], int(params[2])
        if order not in ("min", "max") or parity not in ("even", "odd") or n > n_sets:
            return None
        if not _is(shape, _parity_formula(order, parity, n), n_sets):
            return None
        priorities: dict[State, int] = {}
        for q in states:
            own = [i for i, s in enumerate(sets) if q in s]
            if len(own) != 1:
                return None
            priorities[q] = own[0]
        return Parity(priorities, order=order, kind=parity)  # type: ignore[arg-type]
    return None


class _AcceptanceParser:
    def __init__(
        self, tokens: list[_Token], sets: list[frozenset[State]], states: frozenset[State]
    ):
        self.tokens, self.sets, self.states, self.i = tokens, sets, states, 0

    def parse(self) -> Formula:
        formula = self._or()
        if self.i != len(self.tokens):
            tok = self.tokens[self.i]
            raise HOAError(f"unexpected {tok.text!r} in Acceptance", line=tok.line)
        return formula

    def _peek(self) -> str | None:
        return self.tokens[self.i].text if self.i < len(self.tokens) else None

    def _or(self) -> Formula:
        args = [self._and()]
        while self._peek() == "|":
            self.i += 1
            args.append(self._and())
        return args[0] if len(args) == 1 else Or(tuple(args))

    def _and(self) -> Formula:
        args = [self._atom()]
        while self._peek() == "&":
            self.i += 1
            args.append(self._atom())
        return args[0] if len(args) == 1 else And(tuple(args))

    def _atom(self) -> Formula:
        if self.i >= len(self.tokens):
            # never empty: a header without a formula is refused before it is parsed
            raise HOAError("Acceptance ends too early", line=self.tokens[-1].line)
        tok = self.tokens[self.i]
        self.i += 1
        if tok.text == "t":
            return TRUE
        if tok.text == "f":
            return FALSE
        if tok.text == "(":
            inner = self._or()
            if self._peek() != ")":
                raise HOAError("missing ')' in Acceptance", line=tok.line)
            self.i += 1
            return inner
        if tok.text in ("Inf", "Fin"):
            parts = [t.text for t in self.tokens[self.i : self.i + 4]]
            negated = len(parts) > 1 and parts[1] == "!"
            expected = 4 if negated else 3
            chunk = self.tokens[self.i : self.i + expected]
            if (
                len(chunk) != expected
                or chunk[0].text != "("
                or chunk[-1].text != ")"
                or chunk[-2].kind != "int"
            ):
                raise HOAError(f"malformed {tok.text}(...)", line=tok.line)
            index = int(chunk[-2].text)
            if index >= len(self.sets):
                raise HOAError(f"acceptance set {index} is not declared", line=tok.line)
            self.i += expected
            members = self.states - self.sets[index] if negated else self.sets[index]
            return Inf(members) if tok.text == "Inf" else Fin(members)
        raise HOAError(f"unexpected {tok.text!r} in Acceptance", line=tok.line)
