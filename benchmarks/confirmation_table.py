"""docs/results.md's table of the confirmation ("A second test of the kept model"):
both approaches under ``--preset auto`` with its confirmation, and the same trainings
judged by the review's own choice, from the folders (or archives) of
``benchmarks/sweeps/confirm.toml`` and ``confirm-rest.toml`` after
``benchmarks/confirmation_check.py`` has run on them.

Run: ``python benchmarks/confirmation_table.py SWEEP [SWEEP ...]``. Every model is paired
against greedy on the same 100 validation episodes, so the difference of two on a seed
is the difference of their paired means; intervals are 95 % t intervals over seeds.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

from approaches_table import CELLS, SEEDS, ahead, header, interval, long_run, row

APPROACHES = ("adjusted", "basic")


def point(roots: list[Path], approach: str, cell: str, seed: int) -> Path | None:
    """The folder of a point in the first of ``roots`` that holds it evaluated."""
    name = f"approach-{approach}__cell-{cell}__preset-auto__seed-{seed}"
    for root in roots:
        if (root / name / "evaluation.json").exists():
            return root / name
    return None


def review_choice(folder: Path, evaluation: dict[str, Any]) -> float:
    """The review's own choice against greedy on validation (confirmation_check.py)."""
    path = folder / "review_best.json"
    if not path.exists():
        raise SystemExit(f"{path}: missing (run benchmarks/confirmation_check.py first)")
    best = json.loads(path.read_text())
    if best["same_as_kept"]:
        return float(evaluation["paired"]["greedy"]["mean_difference"])
    return float(best["paired_greedy"]["mean_difference"])


def runs(roots: list[Path], cell: str) -> dict[str, list[dict[str, Any]]] | None:
    """Each approach's five seeds on ``cell``: evaluation, review's choice, whether the
    confirmation changed it (None: a point is missing)."""
    found: dict[str, list[dict[str, Any]]] = {}
    for approach in APPROACHES:
        found[approach] = []
        for seed in SEEDS:
            folder = point(roots, approach, cell, seed)
            if folder is None:
                return None
            evaluation = json.loads((folder / "evaluation.json").read_text())
            selection = json.loads((folder / "selection.json").read_text())
            found[approach].append(
                {
                    **evaluation,
                    "review_choice": review_choice(folder, evaluation),
                    "changed": selection["confirmation"]["chosen"] != 0,
                }
            )
    return found


def spread(values: list[float]) -> str:
    return f"{statistics.stdev(values):.2f}"


def table(roots: list[Path]) -> str:
    lines = header(
        [
            "cell",
            "adjusted − greedy [95 %]",
            "basic − greedy [95 %]",
            "seeds ahead of greedy: adjusted, basic",
            "adjusted − basic per seed",
            "adjusted − basic [95 %] (sd)",
            "the review's choice: adjusted − basic [95 %] (sd)",
            "confirmed − review's choice, 10 runs [95 %] (changed)",
            "10 h with failures: adjusted / basic / greedy",
        ]
    )
    for cell in CELLS:
        found = runs(roots, cell)
        if found is None:
            continue
        a, b = found["adjusted"], found["basic"]
        pa, pb = ahead(a), ahead(b)
        d = [x - y for x, y in zip(pa, pb, strict=True)]
        ra = [r["review_choice"] for r in a]
        rb = [r["review_choice"] for r in b]
        rd = [x - y for x, y in zip(ra, rb, strict=True)]
        gain = [x - y for x, y in zip(pa + pb, ra + rb, strict=True)]
        changed = sum(r["changed"] for r in a + b)
        lines.append(
            row(
                [
                    cell,
                    interval(pa),
                    interval(pb),
                    f"{sum(x > 0 for x in pa)}, {sum(x > 0 for x in pb)} of 5",
                    ", ".join(f"{x:+.2f}" for x in d),
                    f"{interval(d)} ({spread(d)})",
                    f"{interval(rd)} ({spread(rd)})",
                    f"{interval(gain)} ({changed} of 10)",
                    f"{long_run(a):.1f} / {long_run(b):.1f} / {long_run(a, 'greedy'):.1f}",
                ]
            )
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweeps", type=Path, nargs="+")
    print(table(parser.parse_args().sweeps))


if __name__ == "__main__":
    main()
