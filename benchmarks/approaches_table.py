"""The three approaches on the same seeds: docs/results.md's tables of adjusted − basic
and of the original approach, from two sweep folders (or their archives).

Run: ``python benchmarks/approaches_table.py ADJUSTED_SWEEP APPROACHES_SWEEP`` with the
folders of ``benchmarks/sweeps/any-cell.toml`` (the adjusted approach) and
``benchmarks/sweeps/any-cell-approaches.toml`` (basic everywhere, original on three
cells). Every approach is paired against greedy on the same validation episodes, so the
difference of two approaches on a seed is the difference of their paired means; the
intervals are 95 % t intervals over the seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path
from typing import Any

from scipy import stats

CELLS = (
    "thesis",
    "running-example",
    "three-stations",
    "flow-line",
    "flow-shop",
    "large",
    "serial-one-gripper",
    "fast-then-slow",
    "three-products",
)
SEEDS = range(5)


def evaluation(root: Path, approach: str, cell: str, seed: int) -> dict[str, Any]:
    path = root / f"approach-{approach}__cell-{cell}__preset-auto__seed-{seed}" / "evaluation.json"
    if not path.exists():
        raise SystemExit(f"{path}: missing (the sweep has not finished that point)")
    result: dict[str, Any] = json.loads(path.read_text())
    return result


def evaluations(root: Path, approach: str, cell: str) -> list[dict[str, Any]]:
    """The evaluations of ``approach`` on ``cell`` in the sweep ``root``, seed by seed."""
    return [evaluation(root, approach, cell, s) for s in SEEDS]


def interval(values: list[float]) -> str:
    mean = statistics.fmean(values)
    half = stats.t.ppf(0.975, len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))
    return f"{mean:+.2f} [{mean - half:+.2f}, {mean + half:+.2f}]"


def ahead(runs: list[dict[str, Any]]) -> list[float]:
    return [float(e["paired"]["greedy"]["mean_difference"]) for e in runs]


def long_run(runs: list[dict[str, Any]], who: str = "agent") -> float:
    return statistics.fmean(e["long_run"]["failures"][who]["throughput"] for e in runs)


def row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def header(names: list[str]) -> list[str]:
    """A table's header row and its rule."""
    return [row(names), row(["---"] * len(names))]


def difference_columns(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> list[str]:
    """Adjusted runs ``a`` and basic runs ``b`` of the same seeds: each against greedy per
    seed, their differences per seed and over seeds, their 10-hour runs with failures."""
    pa, pb = ahead(a), ahead(b)
    d = [x - y for x, y in zip(pa, pb, strict=True)]
    return [
        ", ".join(f"{x:+.2f}" for x in pa),
        ", ".join(f"{x:+.2f}" for x in pb),
        ", ".join(f"{x:+.2f}" for x in d),
        interval(d),
        f"{long_run(a):.1f} / {long_run(b):.1f} / {long_run(a, 'greedy'):.1f}",
    ]


def tables(adjusted: Path, approaches: Path) -> str:
    lines = header(
        [
            "cell",
            "adjusted − greedy",
            "basic − greedy",
            "adjusted − basic per seed",
            "adjusted − basic, mean [95 %]",
            "10 h with failures: adjusted / basic / greedy (means)",
        ]
    )
    for cell in CELLS:
        a = evaluations(adjusted, "adjusted", cell)
        b = evaluations(approaches, "basic", cell)
        lines.append(row([cell, *difference_columns(a, b)]))
    lines += [
        "",
        *header(
            [
                "cell",
                "original − greedy per seed",
                "original − greedy [95 %]",
                "adjusted − greedy [95 %]",
                "basic − greedy [95 %]",
                "adjusted − original [95 %]",
                "basic − original [95 %]",
                "10 h with failures: original / adjusted / basic / greedy",
            ]
        ),
    ]
    for cell in ("thesis", "flow-shop", "large"):
        o = evaluations(approaches, "original", cell)
        a = evaluations(adjusted, "adjusted", cell)
        b = evaluations(approaches, "basic", cell)
        po, pa, pb = ahead(o), ahead(a), ahead(b)
        lines.append(
            row(
                [
                    cell,
                    ", ".join(f"{x:+.2f}" for x in po),
                    interval(po),
                    interval(pa),
                    interval(pb),
                    interval([x - y for x, y in zip(pa, po, strict=True)]),
                    interval([x - y for x, y in zip(pb, po, strict=True)]),
                    f"{long_run(o):.1f} / {long_run(a):.1f} / {long_run(b):.1f} / "
                    f"{long_run(o, 'greedy'):.1f}",
                ]
            )
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("adjusted", type=Path)
    parser.add_argument("approaches", type=Path)
    args = parser.parse_args()
    print(tables(args.adjusted, args.approaches))


if __name__ == "__main__":
    main()
