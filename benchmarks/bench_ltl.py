"""LTL to automata (automata.ltl): states of the generalised Büchi automaton and of the
deterministic parity automaton, and the time, for specification patterns (Dwyer et
al.'s, global scope) and two scalable families. Run: python benchmarks/bench_ltl.py"""

from __future__ import annotations

import time

from automata import ConversionError
from automata.ltl import to_buchi, to_parity

FORMULAS = {
    "absence: G !p": "G !p",
    "existence: F p": "F p",
    "universality: G p": "G p",
    "precedence: !p W s": "!p W s",
    "response: G (p -> F s)": "G (p -> F s)",
    "response chain: G (p -> F (s & F t))": "G (p -> F (s & F t))",
    "bounded existence (2): !p W (p W (!p W (p W G !p)))": "!p W (p W (!p W (p W G !p)))",
    "until: p U (q U r)": "p U (q U r)",
    "stability: F G p": "F G p",
    "recurrence and safety: G F (a & F (b & F (c & F d))) & G !n": (
        "G F (a & F (b & F (c & F d))) & G !n"
    ),
    **{
        f"gf-and({n}): " + " & ".join(f"G F p{i}" for i in range(n)): (
            " & ".join(f"G F p{i}" for i in range(n))
        )
        for n in (1, 2, 3, 4)
    },
    **{f"u-right({n})": " U ".join(f"p{i}" for i in range(n + 1)) for n in (2, 3)},
}


def main() -> None:
    print("| formula | atoms | Büchi states | parity states | seconds |")
    print("|---|---|---|---|---|")
    for name, text in FORMULAS.items():
        start = time.perf_counter()
        buchi = to_buchi(text)
        try:
            parity: str = str(len(to_parity(text).states))
        except ConversionError as error:
            parity = f"refused ({error})"
        seconds = time.perf_counter() - start
        atoms = len({a for letter in buchi.alphabet for a in letter})  # type: ignore[union-attr]
        print(f"| `{name}` | {atoms} | {len(buchi.states)} | {parity} | {seconds:.3f} |")


if __name__ == "__main__":
    main()
