"""Keep a sweep's finished points without their checkpoints and memories.

Run: ``python benchmarks/sweep_archive.py SWEEP_DIR ARCHIVE_DIR``. Copies the sweep's
record (sweep.json) and, for every point that was trained and evaluated, its small
files (point.json, settings.json, evaluation.json, memory_stats.json, selection.json,
and review_best.json where benchmarks/confirmation_check.py wrote one) into ARCHIVE_DIR,
which ``gantry-sweep --report`` reads as it reads the sweep folder. Copying ARCHIVE_DIR
back to a folder and running the sweep there (``gantry-sweep SWEEP.toml --out FOLDER``)
skips the archived points and runs the others: a long sweep can go on across machines
or sessions, its finished results kept in the repository (a point's checkpoint holds
its replay memory, about 100 MB).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

KEPT = (
    "point.json",
    "settings.json",
    "evaluation.json",
    "memory_stats.json",
    "selection.json",
    "review_best.json",  # benchmarks/confirmation_check.py
)


def archive(source: Path, target: Path) -> list[str]:
    """Copy the finished points of ``source`` into ``target``; their names."""
    record = source / "sweep.json"
    if not record.exists():
        raise SystemExit(f"{source}: no sweep.json (not a sweep folder)")
    held = target / "sweep.json"
    if held.exists() and json.loads(held.read_text()) != json.loads(record.read_text()):
        raise SystemExit(f"{target} holds another sweep's points: choose another folder")
    target.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(record, held)
    kept = []
    for point in json.loads(record.read_text())["points"]:
        folder = source / point["name"]
        status = folder / "point.json"
        if not status.exists() or not json.loads(status.read_text()).get("evaluated"):
            continue
        (target / point["name"]).mkdir(exist_ok=True)
        for name in KEPT:
            if (folder / name).exists():
                shutil.copyfile(folder / name, target / point["name"] / name)
        kept.append(point["name"])
    return kept


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("sweep", type=Path)
    parser.add_argument("archive", type=Path)
    args = parser.parse_args()
    kept = archive(args.sweep, args.archive)
    print(f"{len(kept)} finished points kept in {args.archive}", file=sys.stderr)
    for name in kept:
        print(name)


if __name__ == "__main__":
    main()
