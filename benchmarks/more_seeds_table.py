"""docs/results.md's tables of seeds 5 to 9 under ``--preset auto`` with its confirmation
("A second test of the kept model"): ``benchmarks/sweeps/confirm-more-seeds.toml`` on
its own (a second set of five seeds, chosen before it ran) and with seeds 0 to 4
(``confirm.toml``, ``confirm-rest.toml``), and the thesis's cell's ten seeds of the
adjusted approach (``confirm-thesis-ten-seeds.toml`` with ``confirm-rest.toml``).

Run: ``python benchmarks/more_seeds_table.py SWEEP [SWEEP ...]`` with the folders (or
archives) that hold the points; a point is looked up in each in turn. Every model is
paired against greedy on the same 100 validation episodes, so the difference of two on
a seed is the difference of their paired means; intervals are 95 % t intervals over
seeds.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

from approaches_table import CELLS, ahead, header, interval, long_run, row
from confirmation_table import point, spread

FIRST, MORE = range(5), range(5, 10)


def seeds(roots: list[Path], approach: str, cell: str, which: range) -> list[dict[str, Any]]:
    """The evaluations of ``approach`` on ``cell`` for the seeds ``which``; [] if one is
    missing."""
    found = []
    for seed in which:
        folder = point(roots, approach, cell, seed)
        if folder is None:
            return []
        found.append(json.loads((folder / "evaluation.json").read_text()))
    return found


def listed(values: list[float]) -> str:
    return ", ".join(f"{x:+.2f}" for x in values)


def approaches(roots: list[Path]) -> str:
    """Adjusted − basic on seeds 5 to 9 alone and on all ten, where both are run."""
    lines = header(
        [
            "cell",
            "adjusted − greedy, seeds 5 to 9",
            "basic − greedy, seeds 5 to 9",
            "adjusted − basic per seed, 5 to 9",
            "adjusted − basic, seeds 5 to 9 [95 %] (sd)",
            "adjusted − basic, seeds 0 to 9 [95 %] (sd)",
            "ahead of greedy, ten seeds: adjusted, basic",
            "10 h with failures, seeds 5 to 9: adjusted / basic / greedy",
        ]
    )
    for cell in CELLS:
        a, b = (seeds(roots, x, cell, MORE) for x in ("adjusted", "basic"))
        a0, b0 = (seeds(roots, x, cell, FIRST) for x in ("adjusted", "basic"))
        if not (a and b and a0 and b0):
            continue
        pa, pb = ahead(a), ahead(b)
        d = [x - y for x, y in zip(pa, pb, strict=True)]
        d10 = [x - y for x, y in zip(ahead(a0) + pa, ahead(b0) + pb, strict=True)]
        lines.append(
            row(
                [
                    cell,
                    listed(pa),
                    listed(pb),
                    listed(d),
                    f"{interval(d)} ({spread(d)})",
                    f"{interval(d10)} ({spread(d10)})",
                    f"{sum(x > 0 for x in ahead(a0) + pa)}, {sum(x > 0 for x in ahead(b0) + pb)}"
                    " of 10",
                    f"{long_run(a):.1f} / {long_run(b):.1f} / {long_run(a, 'greedy'):.1f}",
                ]
            )
        )
    return "\n".join(lines)


def optimal_cycle(runs: list[dict[str, Any]]) -> list[float]:
    """Agent − optimal cycle per run: the means of the same validation episodes."""
    return [
        float(e["episodes"]["agent"]["throughput_mean"])
        - float(e["episodes"]["optimal-cycle"]["throughput_mean"])
        for e in runs
    ]


def ten_seeds(roots: list[Path], cell: str = "thesis") -> str:
    """The adjusted approach's ten seeds on ``cell``, one column a seed."""
    runs = seeds(roots, "adjusted", cell, range(10))
    if not runs:
        return ""
    greedy, cycle = ahead(runs), optimal_cycle(runs)
    hours = [float(e["long_run"]["failures"]["agent"]["throughput"]) for e in runs]
    lines = header(["seed", *(str(s) for s in range(10)), "ten seeds [95 %]"])
    lines.append(row(["agent − greedy", *(f"{x:+.2f}" for x in greedy), interval(greedy)]))
    lines.append(row(["agent − optimal cycle", *(f"{x:+.2f}" for x in cycle), interval(cycle)]))
    lines.append(
        row(
            [
                "10 h with failures",
                *(f"{x:.1f}" for x in hours),
                f"{statistics.fmean(hours):.2f} (greedy {long_run(runs, 'greedy'):.2f})",
            ]
        )
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweeps", type=Path, nargs="+")
    roots = parser.parse_args().sweeps
    print(approaches(roots))
    thesis = ten_seeds(roots)
    if thesis:
        print("\n" + thesis)


if __name__ == "__main__":
    main()
