"""``gantry-compare DIR ...``: the thesis's training figures from runs' metrics.jsonl.

Throughput against episodes, filled replay memories and observed actions (Fig.
9.20-9.22; exponential smoothing with alpha 0.005 as in the thesis's appendix, and a
250-episode triangular window), epsilon, and the episode duration (Fig. 9.15).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray


def exponential_smoothing(values: Sequence[float], alpha: float = 0.005) -> NDArray[np.float64]:
    out = np.empty(len(values))
    level = values[0] if values else 0.0
    for i, v in enumerate(values):
        level = alpha * v + (1 - alpha) * level
        out[i] = level
    return out


def triangular(values: Sequence[float], window: int = 250) -> NDArray[np.float64]:
    half = max(1, window // 2)
    weights = np.concatenate([np.arange(1, half + 1), np.arange(half - 1, 0, -1)]).astype(float)
    weights /= weights.sum()
    padded = np.pad(np.asarray(values, float), (len(weights) // 2, len(weights) // 2), mode="edge")
    return np.convolve(padded, weights, mode="valid")[: len(values)]


def read_runs(dirs: Sequence[str]) -> dict[str, list[dict[str, Any]]]:
    runs = {}
    for d in dirs:
        path = Path(d) / "metrics.jsonl"
        if not path.exists():
            raise FileNotFoundError(f"{d}: no metrics.jsonl")
        runs[Path(d).name] = [json.loads(line) for line in path.read_text().splitlines() if line]
    return runs


def plot(runs: dict[str, list[dict[str, Any]]], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for x_key, x_label, name in (
        ("episode", "episode", "throughput_vs_episodes.png"),
        ("memory_fills", "filled replay memories", "throughput_vs_memory_fills.png"),
        ("actions_total", "observed actions", "throughput_vs_actions.png"),
    ):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for run, rows in runs.items():
            x = [r[x_key] for r in rows]
            y = [r["throughput"] for r in rows]
            ax.plot(x, exponential_smoothing(y), label=f"{run} (exp. smoothing 0.005)")
            ax.plot(x, triangular(y), linestyle=":", label=f"{run} (triangular, 250)")
        ax.set_xlabel(x_label)
        ax.set_ylabel("throughput per hour")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        written.append(out / name)
    for key, label, name in (
        ("epsilon", "epsilon", "epsilon.png"),
        ("duration", "simulated episode duration (s)", "episode_duration.png"),
    ):
        fig, ax = plt.subplots(figsize=(8, 4))
        for run, rows in runs.items():
            ax.plot([r["episode"] for r in rows], [r[key] for r in rows], label=run)
        ax.set_xlabel("episode")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        written.append(out / name)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="gantry-compare", description=__doc__)
    parser.add_argument("dirs", nargs="+", help="run directories (with metrics.jsonl)")
    parser.add_argument("--out", default="out/compare")
    args = parser.parse_args(argv)
    try:
        runs = read_runs(args.dirs)
    except FileNotFoundError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for path in plot(runs, Path(args.out)):
        print(f"wrote {path}")
    return 0


def cli() -> None:
    sys.exit(main())
