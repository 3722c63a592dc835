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


@pytest.mark.slow
def test_the_confirmation_check_plays_the_reviews_choice(tmp_path: Path) -> None:
    """benchmarks/confirmation_check.py rebuilds the review's choice from the
    checkpoint: with one candidate that is the application model, so (told that the
    confirmation chose another) it must play as the run's own policy does."""
    import json

    from gantry.experiments.training import LearnedPolicy, train_main
    from gantry.sim.evaluation import Baseline, paired, play
    from rl.seeds import episode_seeds

    sweep = tmp_path / "sweep"
    out = sweep / "run"
    assert train_main(["--preset", "auto", "--actions", "2500", "--out", str(out)]) == 0
    selection = json.loads((out / "selection.json").read_text())
    assert len(selection["confirmation"]["candidates"]) == 1
    selection["confirmation"]["chosen"] = 1
    (out / "selection.json").write_text(json.dumps(selection))
    script = ROOT / "benchmarks" / "confirmation_check.py"
    subprocess.run([sys.executable, str(script), str(sweep), "--episodes", "3"], check=True)
    best = json.loads((out / "review_best.json").read_text())
    assert not best["same_as_kept"] and best["kept_episode"] == selection["kept_episode"]
    agent = LearnedPolicy(out)
    cell = agent.cell
    greedy = Baseline("greedy", cell)
    seeds = episode_seeds("validation", 3)
    played = [
        [play(policy, cell, seed, policy.make_env(cell)) for seed in seeds]
        for policy in (agent, greedy)
    ]
    assert best["paired_greedy"] == paired(*played).as_dict()


@pytest.mark.slow
def test_the_confirmation_table_is_the_archives() -> None:
    # flow-line seed 2 of the adjusted approach under extension_attempts=2 first
    roots = (DATA / "flow-line-seed-2", DATA / "confirm", DATA / "confirm-rest")
    rows = table_rows("confirmation_table.py", *roots)
    assert len(rows) == 9
    text = docs_text()
    for row in rows:
        assert row in text, row


@pytest.mark.slow
def test_the_more_seeds_tables_are_the_archives() -> None:
    roots = (
        DATA / "confirm-more-seeds",
        DATA / "confirm-thesis-ten-seeds",
        DATA / "flow-line-seed-2",
        DATA / "confirm",
        DATA / "confirm-rest",
    )
    rows = table_rows("more_seeds_table.py", *roots)
    assert len(rows) == 3 + 1 + 3  # three cells; the thesis's seeds: header, three rows
    text = docs_text()
    for row in rows:
        assert row in text, row
