"""The adjusted and the basic approach at three times the auto preset's budget, beside
the same seeds at the preset's own budget: docs/results.md's table "A longer budget".

Run: ``python benchmarks/longer_budget_table.py ADJUSTED_SWEEP APPROACHES_SWEEP LONGER...``
with the folders (or archives) of ``benchmarks/sweeps/any-cell.toml`` and
``any-cell-approaches.toml`` (the preset's budget) and of any ``*-longer.toml`` sweeps
(one cell each, both approaches, seeds 0 to 4). Every run is paired against greedy on
the same 100 validation episodes, so the difference of two approaches on a seed is the
difference of their paired means; the intervals are 95 % t intervals over the seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from approaches_table import SEEDS, difference_columns, evaluations, header, row


def longer_points(root: Path) -> tuple[str, dict[str, list[dict[str, Any]]]]:
    """The cell of a ``*-longer`` sweep folder and each approach's evaluations by seed."""
    runs: dict[str, list[dict[str, Any]]] = {}
    cell = ""
    for approach in ("adjusted", "basic"):
        found = []
        for seed in SEEDS:
            matches = sorted(root.glob(f"approach-{approach}__cell-*__seed-{seed}"))
            if len(matches) != 1 or not (matches[0] / "evaluation.json").exists():
                raise SystemExit(f"{root}: no evaluated {approach} point of seed {seed}")
            cell = matches[0].name.split("__cell-")[1].split("__")[0]
            found.append(json.loads((matches[0] / "evaluation.json").read_text()))
        runs[approach] = found
    return cell, runs


def table(adjusted: Path, approaches: Path, longer: list[Path]) -> str:
    lines = header(
        [
            "cell",
            "budget",
            "adjusted − greedy per seed",
            "basic − greedy per seed",
            "adjusted − basic per seed",
            "adjusted − basic, mean [95 %]",
            "10 h with failures: adjusted / basic / greedy",
        ]
    )
    for root in longer:
        cell, runs = longer_points(root)
        preset = {
            "adjusted": evaluations(adjusted, "adjusted", cell),
            "basic": evaluations(approaches, "basic", cell),
        }
        for budget, points in (("the preset's (5 E)", preset), ("three times (15 E)", runs)):
            columns = difference_columns(points["adjusted"], points["basic"])
            lines.append(row([cell, budget, *columns]))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("adjusted", type=Path)
    parser.add_argument("approaches", type=Path)
    parser.add_argument("longer", type=Path, nargs="+")
    args = parser.parse_args()
    print(table(args.adjusted, args.approaches, args.longer))


if __name__ == "__main__":
    main()
