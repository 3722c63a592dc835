"""The mutation score of each file mutmut mutated, from its ``mutants/*.meta`` files.

Run after ``make mutation`` (or ``mutmut run``): ``python benchmarks/mutation_report.py
[--survivors]``. Killed counts every mutant a test caught (a failure or a timeout);
the score is killed over the mutants that were checked.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

KILLED = {1, 3, 36, 24, -24, 152, 255}  # a failing test, or a timeout
SURVIVED = {0}
NO_TESTS = {5, 33}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--survivors", action="store_true", help="list the surviving mutants")
    parser.add_argument("--mutants", default="mutants", help="mutmut's working folder")
    args = parser.parse_args()
    metas = sorted(Path(args.mutants).rglob("*.py.meta"))
    if not metas:
        raise SystemExit(f"no {args.mutants}/**/*.py.meta: run `make mutation` first")
    print("| file | mutants | checked | killed | survived | no tests | score |")
    print("|---|---|---|---|---|---|---|")
    survivors: list[str] = []
    for meta in metas:
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        counts = Counter(
            "killed"
            if c in KILLED
            else "survived"
            if c in SURVIVED
            else "no tests"
            if c in NO_TESTS
            else "unchecked"
            if c is None
            else "other"
            for c in codes.values()
        )
        checked = counts["killed"] + counts["survived"]
        score = f"{100 * counts['killed'] / checked:.1f} %" if checked else "—"
        name = str(meta.relative_to(args.mutants)).removesuffix(".meta")
        print(
            f"| {name} | {len(codes)} | {checked} | {counts['killed']} | {counts['survived']} "
            f"| {counts['no tests']} | {score} |"
        )
        survivors += [key for key, c in codes.items() if c in SURVIVED]
    if args.survivors:
        print()
        for key in survivors:
            print(key)


if __name__ == "__main__":
    main()
