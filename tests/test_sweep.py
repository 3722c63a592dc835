"""gantry-sweep: the sweep file, both backends giving the same results, resuming, a
failing point, refusing a second sweep in one folder, and the report."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from gantry.experiments.sweep import SweepError, confidence, load_sweep, main, report

#: every test here trains, runs subprocesses or sweeps: the slow loop (docs/testing.md)
pytestmark = pytest.mark.slow

TINY = """
name = "tiny"
[train]
approach = "adjusted"
preset = "fast"
episodes = 2
[grid]
seed = [0, 1]
[evaluate]
episodes = 2
hours = 0.05
"""


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def results(out: Path) -> dict[str, object]:
    """Each point's evaluation: every figure but the wall clock."""
    found = {}
    for folder in sorted(p for p in out.iterdir() if p.is_dir()):
        evaluation = json.loads((folder / "evaluation.json").read_text())
        metrics = [json.loads(line) for line in (folder / "metrics.jsonl").read_text().splitlines()]
        for row in metrics:
            row.pop("wall_seconds")
        found[folder.name] = (evaluation, metrics)
    return found


def test_points_are_expanded_named_and_checked(tmp_path: Path) -> None:
    sweep = load_sweep(
        write(
            tmp_path,
            TINY.replace("seed = [0, 1]", 'seed = [0, 1]\ncell = ["thesis", "flow-line"]')
            + '[[points]]\nname = "basic"\napproach = "basic"\npreset = "thesis"\n'
            + "[[points]]\nseed = 7\n[points.dqn]\nlearning_rate = 0.0003\n",
        )
    )
    names = [p.name for p in sweep.points]
    assert len(names) == 6 and "basic" in names
    assert "approach-adjusted__cell-flow-line__preset-fast__episodes-2__seed-1" in names
    last = sweep.points[-1]
    assert last.values["dqn"] == {"learning_rate": 0.0003} and last.values["seed"] == 7
    assert last.spec.dqn == {"learning_rate": 0.0003} and last.spec.seed == 7
    tiny = load_sweep(write(tmp_path, TINY, "tiny.toml"))
    assert tiny.fingerprint() == load_sweep(tmp_path / "tiny.toml").fingerprint()
    assert tiny.fingerprint() != sweep.fingerprint()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("episodes = 2", "episodes = 2\nminutes = 1.0"), "exactly one budget"),
        (("episodes = 2", ""), "exactly one budget"),
        (('preset = "fast"', 'preset = "quick"'), "preset 'quick' is not one of the adjusted"),
        (("episodes = 2", "episodes = 0"), "episodes must be at least 1, not 0"),
        (("episodes = 2", "minutes = -1.0"), "minutes must be a positive number"),
        (("seed = [0, 1]", "seed = [0, 0]"), "two points are the same"),
        (("seed = [0, 1]", "seed = []"), "grid.seed: must be a non-empty list"),
        (("seed = [0, 1]", "colour = [1]"), "colour: unknown key"),
        (("seed = [0, 1]", 'cell = ["nosuch"]'), "cell: nosuch: no such cell file"),
        (("episodes = 2\n[grid]", "episodes = 2\n[train.dqn]\nlr = 1\n[grid]"), "dqn.lr"),
        (("hours = 0.05", "hours = 0"), "evaluate.hours: must be a positive number"),
        (('name = "tiny"', "nmae = 1"), "nmae: unknown key"),
    ],
)
def test_bad_sweep_files_are_errors(
    tmp_path: Path, change: tuple[str, str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, TINY.replace(*change))
    with pytest.raises(SweepError, match=message):
        load_sweep(path)
    assert main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert message.split(":")[0] in capsys.readouterr().err


def test_local_and_ray_give_the_same_runs_and_a_rerun_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ray")
    path = write(tmp_path, TINY)
    assert main([str(path), "--out", str(tmp_path / "local"), "--workers", "2"]) == 0
    capsys.readouterr()
    # --workers limits Ray too: a local instance of that many CPUs
    assert main([str(path), "--out", str(tmp_path / "ray"), "--ray", "--workers", "1"]) == 0
    assert "points on Ray (auto), 1 at a time" in capsys.readouterr().out
    assert results(tmp_path / "local") == results(tmp_path / "ray")
    # a rerun skips what is done; a point interrupted after training is evaluated again,
    # one interrupted during training resumes from its checkpoint
    local = tmp_path / "local"
    point = next(p for p in sorted(local.iterdir()) if p.is_dir())
    before = results(local)
    (point / "evaluation.json").unlink()
    (point / "point.json").write_text("{}")
    assert main([str(path), "--out", str(local)]) == 0
    assert "== resuming" in (point / "sweep.log").read_text()
    assert results(local) == before
    runs = json.loads((local / "last_run.json").read_text())
    assert sorted(r["status"] for r in runs) == ["done", "skipped"]


def test_a_failing_point_is_reported_and_the_others_finish(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = TINY + '[[points]]\nname = "diverges"\n[points.dqn]\nlearning_rate = 1e30\n'
    path = write(tmp_path, text.replace("seed = [0, 1]", "seed = [0]"))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--workers", "2"]) == 1
    printed = capsys.readouterr().out
    assert (
        "diverges failed: gantry-train exited with 2" in printed and "Q-values diverged" in printed
    )
    assert "1 failed: diverges" in printed
    text_report, rows = report(out)
    assert len(rows) == 1 and rows[0]["seeds"] == 1
    assert "Not evaluated (failed or not run yet): diverges." in text_report
    # one seed: a mean, and no spread or interval pretending to be one of width 0
    (line,) = [row for row in text_report.splitlines() if "(one seed)" in row]
    assert line.count("(one seed)") == 4 and "[" not in line
    assert main(["--report", str(out)]) == 0
    table = list(csv.DictReader((out / "report.csv").open()))
    assert table and all(r["sd"] == r["ci_low"] == r["ci_high"] == "" for r in table)


def test_a_second_sweep_is_never_run_into_the_same_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "somebody_elses.txt").write_text("data")
    path = write(tmp_path, TINY)
    assert main([str(path), "--out", str(out)]) == 2
    assert "not empty and holds no sweep.json" in capsys.readouterr().err
    other = write(tmp_path, TINY.replace("seed = [0, 1]", "seed = [5]"), "other.toml")
    fresh = tmp_path / "fresh"
    (fresh).mkdir()
    (fresh / "sweep.json").write_text(json.dumps({"name": "tiny", "fingerprint": "x"}))
    assert main([str(other), "--out", str(fresh)]) == 2
    assert "holds another sweep" in capsys.readouterr().err
    assert (out / "somebody_elses.txt").read_text() == "data"


def test_confidence_interval_over_seeds() -> None:
    mean, sd, half = confidence([1.0, 2.0, 3.0])
    assert (mean, sd) == (2.0, 1.0) and half == pytest.approx(4.303 / 3**0.5)
    mean, sd, half = confidence([5.0])
    assert mean == 5.0 and math.isnan(sd) and math.isnan(half)


def test_ray_missing_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a)
    )
    with pytest.raises(SystemExit) as stopped:
        main([str(write(tmp_path, TINY)), "--out", str(tmp_path / "out"), "--ray"])
    assert stopped.value.code == 2
    assert "pip install 'omega-rm[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_archive_keeps_the_finished_points_for_the_report_and_a_rerun(
    tmp_path: Path,
) -> None:
    """benchmarks/sweep_archive.py keeps what the report needs (no checkpoints); a
    sweep run into a copy of it skips the kept points and runs the rest."""
    import shutil
    import subprocess
    import sys

    text = TINY + '[[points]]\nname = "diverges"\n[points.dqn]\nlearning_rate = 1e30\n'
    path = write(tmp_path, text.replace("seed = [0, 1]", "seed = [0]"))
    out, kept, again = tmp_path / "out", tmp_path / "kept", tmp_path / "again"
    assert main([str(path), "--out", str(out), "--workers", "2"]) == 1
    script = Path(__file__).parent.parent / "benchmarks" / "sweep_archive.py"
    done = subprocess.run(
        [sys.executable, str(script), str(out), str(kept)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    finished = [p.name for p in out.iterdir() if p.is_dir() and p.name != "diverges"]
    assert done.stdout.split() == finished
    assert not list(kept.rglob("*.pt")) and not (kept / "diverges").exists()
    assert report(kept)[0] == report(out)[0].replace(f"({out})", f"({kept})")
    shutil.copytree(kept, again)
    assert main([str(path), "--out", str(again), "--workers", "2"]) == 1
    runs = json.loads((again / "last_run.json").read_text())
    assert sorted(r["status"] for r in runs) == ["failed", "skipped"]


def test_a_stopped_sweep_keeps_its_running_point_unfinished_and_resumes_it(
    tmp_path: Path,
) -> None:
    """SIGTERM stops the running point after its episode with a checkpoint, starts no
    other, and never takes the stopped point for finished; the next run resumes it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    path = write(tmp_path, TINY.replace("episodes = 2\n[grid]", "episodes = 40\n[grid]"))
    out = tmp_path / "out"
    sweep = Path(sys.executable).parent / "gantry-sweep"
    process = subprocess.Popen(
        [str(sweep), str(path), "--out", str(out), "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    deadline = time.monotonic() + 180
    metrics: list[Path] = []
    while time.monotonic() < deadline and not any(
        len(m.read_text().splitlines()) >= 2 for m in metrics
    ):
        time.sleep(0.1)
        metrics = list(out.glob("*/metrics.jsonl"))
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=180)
    assert process.returncode == 130, stdout + stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stdout and "0 of 2 points evaluated, 1 stopped" in stdout
    (point,) = [p for p in out.iterdir() if p.is_dir()]  # the other was never started
    episodes = len((point / "metrics.jsonl").read_text().splitlines())
    assert 2 <= episodes < 40
    assert (point / "checkpoint.pt").exists() and not (point / "evaluation.json").exists()
    assert main([str(path), "--out", str(out)]) == 0
    assert "== resuming" in (point / "sweep.log").read_text()
    assert len((point / "metrics.jsonl").read_text().splitlines()) == 40
    runs = json.loads((out / "last_run.json").read_text())
    assert sorted(r["status"] for r in runs) == ["done", "done"]


def test_progress_counts_evaluated_failed_and_stopped_points_apart() -> None:
    from gantry.experiments.sweep import _progress

    def result(name: str, status: str, error: str | None = None) -> dict[str, object]:
        return {"name": name, "status": status, "error": error, "seconds": 60.0}

    finished = [result("a", "skipped"), result("b", "done")]
    assert _progress(finished, 6, 2, False, [60.0]) == (
        "[2/6 evaluated, 2 running, 2 waiting, about 2.0 min left] b done"
    )
    finished.append(result("c", "failed", "gantry-train exited with 2"))
    assert _progress(finished, 6, 2, False, [60.0, 60.0]) == (
        "[2/6 evaluated, 1 failed, 2 running, 1 waiting, about 2.0 min left] "
        "c failed: gantry-train exited with 2"
    )
    finished.append(result("d", "interrupted"))
    assert _progress(finished, 6, 2, True, [60.0, 60.0]) == (
        "[2/6 evaluated, 1 failed, 1 interrupted, stopping] d interrupted"
    )
    assert _progress([result("e", "done")], 1, 2, False, [5.0]) == "[1/1 evaluated] e done"


def test_an_interrupted_point_resumes_with_its_own_action_budget(tmp_path: Path) -> None:
    """The point's budget goes with the resume (a budget in minutes or actions was once
    dropped, and the resumed point trained until stopped)."""
    from gantry.experiments.sweep import run_point
    from gantry.experiments.training import train_main

    folder = tmp_path / "point"
    point = {"approach": "adjusted", "preset": "fast", "actions": 400, "seed": 0}
    assert train_main(["--preset", "fast", "--actions", "400", "--out", str(folder)]) == 0
    before = (folder / "metrics.jsonl").read_text()
    result = run_point(point, str(folder), {"episodes": 2, "hours": 0.05})
    assert result["status"] == "done", result
    assert "== resuming" in (folder / "sweep.log").read_text()
    assert (folder / "metrics.jsonl").read_text() == before  # its 400 actions were spent
    assert (folder / "evaluation.json").exists()


def test_an_auto_point_may_leave_its_budget_to_the_preset(tmp_path: Path) -> None:
    text = TINY.replace('preset = "fast"\nepisodes = 2', 'preset = "auto"')
    sweep = load_sweep(write(tmp_path, text))
    assert all("episodes" not in p.values and "actions" not in p.values for p in sweep.points)
    both = TINY.replace("episodes = 2\n[grid]", "episodes = 2\nactions = 5\n[grid]")
    with pytest.raises(SweepError, match="exactly one budget"):
        load_sweep(write(tmp_path, both, "both.toml"))


def test_an_auto_sweep_reports_its_agent_without_the_livelock_guard(tmp_path: Path) -> None:
    text = TINY.replace('preset = "fast"\nepisodes = 2', 'preset = "auto"\nactions = 300')
    path = write(tmp_path, text.replace("seed = [0, 1]", 'seed = [0]\ncell = ["flow-line"]'))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out)]) == 0
    text_report, rows = report(out)
    assert "without the livelock guard − greedy" in text_report
    assert "unguarded - greedy" in rows[0] and rows[0]["bound"] == pytest.approx(71.08, abs=0.01)
    assert "| 71.08 | " in text_report
    assert "without the livelock guard" not in report_of_fast(tmp_path)


def report_of_fast(tmp_path: Path) -> str:
    out = tmp_path / "fast"
    assert main([str(write(tmp_path, TINY.replace("seed = [0, 1]", "seed = [0]"), "f.toml")),
                 "--out", str(out)]) == 0  # fmt: skip
    return report(out)[0]
