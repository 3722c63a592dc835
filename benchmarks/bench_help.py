"""How long each command takes to answer ``--help`` (the target: under 0.5 s), best of
five runs as a new process. Run: ``python benchmarks/bench_help.py``."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

# every console command the project declares
PYPROJECT = Path(__file__).parent.parent / "pyproject.toml"
COMMANDS = tuple(tomllib.loads(PYPROJECT.read_text())["project"]["scripts"])


def main() -> None:
    scripts = Path(sys.executable).parent
    for command in COMMANDS:
        path = scripts / command
        program = str(path) if path.exists() else shutil.which(command)
        if program is None:
            print(f"{command}: not installed")
            continue
        best = float("inf")
        for _ in range(5):
            start = time.perf_counter()
            subprocess.run([program, "--help"], check=True, stdout=subprocess.DEVNULL)
            best = min(best, time.perf_counter() - start)
        print(f"{command} --help: {best:.3f} s {'(over 0.5 s)' if best > 0.5 else ''}".rstrip())


if __name__ == "__main__":
    main()
