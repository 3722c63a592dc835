"""docs/results.md's tables of the approaches are what their scripts make of the
archived sweeps: a changed archive or a hand-edited figure shows here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "benchmarks" / "data"
LONGER = (
    "thesis-longer",
    "fast-then-slow-longer",
    "flow-shop-longer",
    "three-products-longer",
    "flow-line-longer",
)


def table_rows(script: str, *folders: Path) -> list[str]:
    """The data rows a benchmarks/ table script prints, minus signs as the docs write them."""
    result = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *map(str, folders)],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = [line for line in result.stdout.splitlines() if line.startswith("| ")]
    return [r.replace("-", "−") for r in rows if "---" not in r][1:]


def docs_text() -> str:
    return (ROOT / "docs" / "results.md").read_text(encoding="utf-8").replace("-", "−")


@pytest.mark.slow
def test_the_approaches_table_is_the_archives() -> None:
    rows = table_rows(
        "approaches_table.py", DATA / "any-cell-every-seed", DATA / "any-cell-approaches-every-seed"
    )
    assert len(rows) >= 9
    text = docs_text()
    # The docs' table of the three approaches leaves out the adjusted and basic columns.
    for row in rows[:9]:
        cells = row.split(" | ")
        short = " | ".join([cells[0], *cells[3:]])
        assert short in text, short


@pytest.mark.slow
def test_the_longer_budget_table_is_the_archives() -> None:
    folders = [DATA / name for name in LONGER if (DATA / name).is_dir()]
    assert folders, "no archived *-longer sweep"
    rows = table_rows(
        "longer_budget_table.py",
        DATA / "any-cell-every-seed",
        DATA / "any-cell-approaches-every-seed",
        *folders,
    )
    assert len(rows) == 2 * len(folders)
    text = docs_text()
    for row in rows:
        assert row in text, row


@pytest.mark.slow
def test_the_load_order_table_is_the_archives() -> None:
    rows = table_rows(
        "load_order_table.py",
        DATA / "any-cell-every-seed",
        DATA / "any-cell-approaches-every-seed",
        DATA / "load-order",
        DATA / "any-cell-load-order",
    )
    assert len(rows) == 9
    text = docs_text()
    for row in rows:
        assert row in text, row
