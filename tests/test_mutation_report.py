"""benchmarks/mutation_report.py: the per-file score from mutmut's meta files, and a
rerun's verdicts laid over a full run's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).parent.parent / "benchmarks" / "mutation_report.py"


def metas(folder: Path, codes: dict[str, int | None]) -> Path:
    meta = folder / "automata" / "x.py.meta"
    meta.parent.mkdir(parents=True)
    meta.write_text(json.dumps({"exit_code_by_key": codes}))
    return folder


def report(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, check=False
    )


def test_the_score_is_killed_over_checked(tmp_path: Path) -> None:
    full = metas(tmp_path / "full", {"x.a": 1, "x.b": 0, "x.c": 3, "x.d": None, "x.e": 33})
    done = report("--mutants", str(full), "--survivors")
    assert done.returncode == 0, done.stderr
    rows = done.stdout.splitlines()
    assert rows[2] == "| automata/x.py | 5 | 3 | 2 | 1 | 1 | 66.7 % |"
    assert rows[-1] == "x.b"


def test_a_rerun_replaces_only_the_verdicts_it_checked(tmp_path: Path) -> None:
    full = metas(tmp_path / "full", {"x.a": 1, "x.b": 0, "x.c": 0, "x.d": 0})
    # The rerun reset x.a and x.d (None) and checked x.b (now killed) and x.c again.
    rerun = metas(tmp_path / "rerun", {"x.a": None, "x.b": 1, "x.c": 0, "x.d": None})
    done = report("--mutants", str(full), "--rerun", str(rerun), "--survivors")
    assert done.returncode == 0, done.stderr
    rows = done.stdout.splitlines()
    assert rows[2] == "| automata/x.py | 4 | 4 | 2 | 2 | 0 | 50.0 % |"
    assert rows[-2:] == ["x.c", "x.d"]


def test_no_meta_files_is_a_clear_error(tmp_path: Path) -> None:
    done = report("--mutants", str(tmp_path))
    assert done.returncode == 1
    assert done.stderr.strip() == f"no {tmp_path}/**/*.py.meta: run `make mutation` first"


def test_against_lists_the_mutants_whose_verdicts_differ(tmp_path: Path) -> None:
    here = metas(tmp_path / "here", {"x.a": 1, "x.b": 0, "x.c": 0, "x.d": None, "x.e": 3})
    there = metas(tmp_path / "there", {"x.a": 0, "x.b": 1, "x.c": 0, "x.d": 0, "x.e": 1})
    done = report("--mutants", str(here), "--against", str(there))
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-3:] == [
        "2 mutants checked by both with different verdicts:",
        "x.a: killed here, survived there",
        "x.b: survived here, killed there",
    ]
