"""The adjusted approach with the machine that remembers the load order, against the
basic approach and against the adjusted approach without it, on the same seeds:
docs/results.md's table "A machine that remembers the load order".

Run: ``python benchmarks/load_order_table.py ADJUSTED_SWEEP APPROACHES_SWEEP LOAD_ORDER...``
with the folders (or archives) of ``benchmarks/sweeps/any-cell.toml`` and
``any-cell-approaches.toml`` and of the ``load_order = true`` sweeps
(``load-order.toml``, ``any-cell-load-order.toml``). A cell without a stage of several
stations keeps its machine, so its row is the adjusted approach's own runs (marked
"same machine"). Every run is paired against greedy on the same 100 validation
episodes; the intervals are 95 % t intervals over seeds 0 to 4.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from approaches_table import (
    CELLS,
    SEEDS,
    ahead,
    difference_columns,
    evaluations,
    header,
    interval,
    row,
)

from gantry.rm.machine import CellNaming
from gantry.sim.cellfile import load_cell

UNSEEN = Path(__file__).resolve().parent / "cells" / "unseen"


def remembers(cell: str) -> bool:
    """Whether ``cell``'s machine changes with the load order."""
    path = UNSEEN / f"{cell}.toml"
    config = load_cell(str(path) if path.exists() else cell)
    return bool(CellNaming(config, load_order=True).order_stages)


def ordered(folders: list[Path], cell: str, seed: int) -> dict[str, Any] | None:
    name = f"approach-adjusted__cell-{cell}__preset-auto__load_order-yes__seed-{seed}"
    for folder in folders:
        path = folder / name / "evaluation.json"
        if path.exists():
            result: dict[str, Any] = json.loads(path.read_text())
            return result
    return None


def differences(a: list[float], b: list[float]) -> list[float]:
    return [x - y for x, y in zip(a, b, strict=True)]


def tables(adjusted: Path, approaches: Path, folders: list[Path]) -> str:
    lines = header(
        [
            "cell",
            "with the load order − greedy per seed",
            "basic − greedy per seed",
            "with − basic per seed",
            "with − basic, mean [95 %]",
            "with − without, mean [95 %]",
            "10 h with failures: with / basic / greedy",
        ]
    )
    for cell in CELLS:
        plain = evaluations(adjusted, "adjusted", cell)
        basic = evaluations(approaches, "basic", cell)
        if remembers(cell):
            found = [ordered(folders, cell, s) for s in SEEDS]
            if any(f is None for f in found):
                raise SystemExit(f"{cell}: the load-order sweeps lack some of seeds 0 to 4")
            runs = [f for f in found if f is not None]
            name = cell
        else:
            runs, name = plain, f"{cell} (same machine)"
        columns = difference_columns(runs, basic)
        gain = interval(differences(ahead(runs), ahead(plain)))
        lines.append(row([name, *columns[:4], gain, columns[4]]))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("adjusted", type=Path)
    parser.add_argument("approaches", type=Path)
    parser.add_argument("load_order", type=Path, nargs="+")
    args = parser.parse_args()
    print(tables(args.adjusted, args.approaches, args.load_order))


if __name__ == "__main__":
    main()
