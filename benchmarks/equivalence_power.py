"""How often does "adjusted − basic, the 95 % t interval over 5 seeds not below −0.5"
hold, for a true difference and a seed-to-seed spread of the per-seed differences?
(docs/results.md, "A longer budget": the power of issue 31's last target.)

Run: ``python benchmarks/equivalence_power.py``. Per-seed differences are drawn as
normal with the given mean and sd (200,000 draws per row, seed 0); prints the chance
that one cell meets the target and that nine independent cells all do, for 5 seeds
and then, with no true difference, for more seeds.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

SEEDS = 5
CELLS = 9
FLOOR = -0.5
DRAWS = 200_000


def chance(true: float, sd: float, rng: np.random.Generator, seeds: int = SEEDS) -> float:
    """The share of draws of ``seeds`` per-seed differences whose interval's lower end
    is at least ``FLOOR``."""
    x = rng.normal(true, sd, (DRAWS, seeds))
    half = stats.t.ppf(0.975, seeds - 1) * x.std(axis=1, ddof=1) / np.sqrt(seeds)
    return float((x.mean(axis=1) - half >= FLOOR).mean())


def main() -> None:
    rng = np.random.default_rng(0)
    print("| true difference | sd of the per-seed differences | one cell | all nine cells |")
    print("|---|---|---|---|")
    for true in (0.0, 0.2, 0.3, 0.5):
        for sd in (0.31, 0.45, 0.6):
            p = chance(true, sd, rng)
            print(f"| {true:+.1f} | {sd:.2f} | {p:.2f} | {p**CELLS:.2f} |")
    print()
    print("| seeds | sd of the per-seed differences | one cell | all nine cells |")
    print("|---|---|---|---|")
    for sd in (0.31, 0.45, 0.6):
        for seeds in (10, 15, 20, 30):
            p = chance(0.0, sd, rng, seeds)
            print(f"| {seeds} | {sd:.2f} | {p:.2f} | {p**CELLS:.2f} |")


if __name__ == "__main__":
    main()
