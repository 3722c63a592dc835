"""What a sweep gains and costs (docs/results.md, "Sweeps"). A 4-point sweep (preset
fast, seeds 0-3, ``--episodes`` points, a short evaluation) run one point at a time
(``--workers 1``), on this machine's cores (the default backend) and on a local Ray
instance: wall-clock and speed-up. Then the overhead of each backend: wall-clock of 4
tiny points against the points' own time, per point. Run:
``python benchmarks/bench_sweep.py [--episodes 150]`` (about 6 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from gantry.experiments.sweep import main

SWEEP = """
name = "bench"
[train]
approach = "adjusted"
preset = "fast"
episodes = {episodes}
[grid]
seed = [0, 1, 2, 3]
[evaluate]
episodes = {evaluate}
hours = {hours}
"""


def timed(folder: Path, text: str, extra: list[str]) -> tuple[float, float]:
    """Wall-clock of the sweep and the sum of its points' own seconds."""
    path = folder / "sweep.toml"
    path.write_text(text)
    out = folder / "out"
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    assert main([str(path), "--out", str(out), *extra]) == 0
    wall = time.perf_counter() - start
    points = json.loads((out / "last_run.json").read_text())
    return wall, sum(p["seconds"] for p in points)


def main_() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=150)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    real = SWEEP.format(episodes=args.episodes, evaluate=10, hours=0.5)
    tiny = SWEEP.format(episodes=1, evaluate=2, hours=0.01)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        one, _ = timed(folder, real, ["--workers", "1"])
        local, _ = timed(folder, real, [])
        ray, _ = timed(folder, real, ["--ray"])
        print(f"4 points of {args.episodes} episodes: one at a time {one:.1f} s; "
              f"{cores} workers {local:.1f} s ({one / local:.2f}x); "
              f"Ray {ray:.1f} s ({one / ray:.2f}x)")  # fmt: skip
        for label, extra, workers in (
            ("one worker", ["--workers", "1"], 1),
            (f"{cores} workers", [], cores),
            ("Ray", ["--ray"], cores),
        ):
            wall, own = timed(folder, tiny, extra)
            per = (wall - own / workers) / 4
            print(f"overhead, {label}: {wall:.1f} s for 4 tiny points of {own:.1f} s in all: "
                  f"{per:.2f} s per point")  # fmt: skip


if __name__ == "__main__":
    main_()
