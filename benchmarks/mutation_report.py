"""The mutation score of each file mutmut mutated, from its ``mutants/*.meta`` files.

Run after ``make mutation`` (or ``mutmut run``): ``python benchmarks/mutation_report.py
[--survivors]``. Killed counts every mutant a test caught (a failure or a timeout);
the score is killed over the mutants that were checked.
"""

from __future__ import annotations

import argparse
import ast
import json
from collections import Counter
from pathlib import Path

KILLED = {1, 3, 36, 24, -24, 152, 255}  # a failing test, or a timeout
SURVIVED = {0}
NO_TESTS = {5, 33}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--survivors", action="store_true", help="list the surviving mutants")
    parser.add_argument(
        "--kinds",
        action="store_true",
        help="split each file's survivors into text (only strings changed: a message, a "
        "label, a key) and code",
    )
    parser.add_argument(
        "--diff",
        action="store_true",
        help="list the surviving mutants as a markdown table with the line each one changes",
    )
    parser.add_argument("--mutants", default="mutants", help="mutmut's working folder")
    parser.add_argument(
        "--rerun",
        metavar="DIR",
        help="the folder of a later `mutmut run NAMES` over the same code: its verdicts "
        "replace those of --mutants for the mutants it checked (tests only added in "
        "between, so a kill stays a kill)",
    )
    parser.add_argument(
        "--against",
        metavar="DIR",
        help="the folder of another run over the same code (other tests or settings): "
        "list the mutants both checked on which the two verdicts differ",
    )
    args = parser.parse_args()
    metas = sorted(Path(args.mutants).rglob("*.py.meta"))
    if not metas:
        raise SystemExit(f"no {args.mutants}/**/*.py.meta: run `make mutation` first")
    extra = " survived: text / code |" if args.kinds else ""
    print("| file | mutants | checked | killed | survived | no tests | score |" + extra)
    print("|---|---|---|---|---|---|---|" + ("---|" if args.kinds else ""))
    survivors: list[tuple[Path, str]] = []
    differing: list[tuple[str, str]] = []
    for meta in metas:
        codes = _codes(meta)
        if args.rerun:
            rerun = _codes(Path(args.rerun) / meta.relative_to(args.mutants))
            codes.update({k: c for k, c in rerun.items() if k in codes and c is not None})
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
        mine = [key for key, c in codes.items() if c in SURVIVED]
        split = ""
        if args.kinds:
            kinds = Counter(_kind(meta.with_suffix(""), key) for key in mine)
            split = f" {kinds['text']} / {kinds['code']} |"
        print(
            f"| {name} | {len(codes)} | {checked} | {counts['killed']} | {counts['survived']} "
            f"| {counts['no tests']} | {score} |{split}"
        )
        survivors += [(meta.with_suffix(""), key) for key in mine]
        if args.against:
            theirs = _codes(Path(args.against) / meta.relative_to(args.mutants))
            checked_codes = KILLED | SURVIVED
            for key, c in codes.items():
                t = theirs.get(key)
                if c in checked_codes and t in checked_codes and (c in KILLED) != (t in KILLED):
                    differing.append((key, "killed" if c in KILLED else "survived"))
    if args.against:
        print(f"\n{len(differing)} mutants checked by both with different verdicts:")
        for key, verdict in differing:
            print(f"{key}: {verdict} here, {'survived' if verdict == 'killed' else 'killed'} there")
    if args.survivors:
        print()
        for _, key in survivors:
            print(key)
    if args.diff:
        print("\n| mutant | original | mutant |\n|---|---|---|")
        for mutated_file, key in survivors:
            before, after = _change(mutated_file, key)
            print(f"| `{key.split('.', 1)[1]}` | `{before}` | `{after}` |")


def _codes(meta: Path) -> dict[str, int | None]:
    """Each mutant's exit code in a ``.py.meta`` file (none for a file that is not there)."""
    if not meta.exists():
        return {}
    codes: dict[str, int | None] = json.loads(meta.read_text())["exit_code_by_key"]
    return codes


_FUNCTIONS: dict[Path, dict[str, ast.AST]] = {}
_LINES: dict[Path, list[str]] = {}


def _change(mutated_file: Path, key: str) -> tuple[str, str]:
    """The first line the mutant changes, as it was and as it is (``|`` escaped)."""
    import difflib

    _kind(mutated_file, key)  # parses the file once
    if mutated_file not in _LINES:
        _LINES[mutated_file] = mutated_file.read_text(encoding="utf-8").splitlines()
    lines = _LINES[mutated_file]
    functions = _FUNCTIONS[mutated_file]
    name = key.rsplit(".", 1)[-1]
    original = functions.get(name.rsplit("__mutmut_", 1)[0] + "__mutmut_orig")
    mutant = functions.get(name)
    if not isinstance(original, ast.FunctionDef) or not isinstance(mutant, ast.FunctionDef):
        return "?", "?"
    old = lines[original.lineno - 1 : original.end_lineno]
    new = [
        line.replace(name, original.name) for line in lines[mutant.lineno - 1 : mutant.end_lineno]
    ]
    changes = list(difflib.ndiff(old, new))
    removed = [line.strip() for line in changes if line.startswith("- ")]
    added = [line.strip() for line in changes if line.startswith("+ ")]

    def cell(lines: list[str]) -> str:
        joined = " ".join(x[2:].strip() for x in lines) or "(removed)"
        return joined.replace("|", "\\|").replace("`", "'")[:150]

    return cell(removed), cell(added)


def _kind(mutated_file: Path, key: str) -> str:
    """ "text" when the mutant differs from the original only in string constants."""
    if mutated_file not in _FUNCTIONS:
        tree = ast.parse(mutated_file.read_text(encoding="utf-8"))
        _FUNCTIONS[mutated_file] = {
            node.name: node
            for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        }
    functions = _FUNCTIONS[mutated_file]
    name = key.rsplit(".", 1)[-1]
    original = functions.get(name.rsplit("__mutmut_", 1)[0] + "__mutmut_orig")
    mutant = functions.get(name)
    if original is None or mutant is None:
        return "code"
    return "text" if _shape(original) == _shape(mutant) else "code"


def _shape(node: ast.AST) -> str:
    class Blank(ast.NodeTransformer):
        # a string, an f-string, or None where a string stood: all text
        def visit_Constant(self, constant: ast.Constant) -> ast.AST:
            text = isinstance(constant.value, str) or constant.value is None
            return ast.Constant("") if text else constant

        def visit_JoinedStr(self, joined: ast.JoinedStr) -> ast.AST:
            return ast.Constant("")

        def visit_FunctionDef(self, function: ast.FunctionDef) -> ast.AST:
            function.name = ""
            self.generic_visit(function)
            return function

    import copy

    return ast.dump(Blank().visit(copy.deepcopy(node)))


if __name__ == "__main__":
    main()
