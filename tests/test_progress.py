"""Progress bars on a terminal, periodic lines elsewhere; TensorBoard as an extra."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from gantry.experiments import training as experiments
from gantry.experiments.training import train_main
from gantry.sim.progress import Progress


def test_a_terminal_gets_a_bar_with_rate_and_eta() -> None:
    stream = io.StringIO()
    progress = Progress(4, unit="episode", description="run", every=1, stream=stream, terminal=True)
    for _ in range(4):
        progress.update(postfix={"throughput": "100.0/h"})
    progress.close()
    text = stream.getvalue()
    assert "4/4" in text and "episode/s" in text and "throughput=100.0/h" in text


def test_hours_and_seconds_are_shown_to_one_decimal() -> None:
    stream = io.StringIO()
    progress = Progress(18.0, unit="h", description="eval", every=1, stream=stream, terminal=True)
    for _ in range(3):
        progress.update(0.21462367999993148)
    progress.close()
    text = stream.getvalue()
    assert "0.6/18.0 h" in text and "0.64387" not in text and "h/s" in text


def test_elsewhere_lines_come_every_n_units(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(10, unit="episode", description="run", every=3, terminal=False)
    for i in range(7):
        progress.update(line=lambda i=i: f"line {i}", last=i == 6)  # type: ignore[misc]
    progress.close()
    assert capsys.readouterr().out.split() == ["line", "2", "line", "5", "line", "6"]


def test_every_zero_is_silent(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(3, unit="episode", description="run", every=0, terminal=True)
    progress.update(line=lambda: "never")
    progress.close()
    assert capsys.readouterr() == ("", "")


def test_tensorboard_without_the_extra_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(experiments, "tensorboard_missing", lambda: "needs omega-rm[tensorboard]")
    with pytest.raises(SystemExit):
        train_main(["--episodes", "1", "--tensorboard", "--out", str(tmp_path / "run")])
    assert "needs omega-rm[tensorboard]" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_tensorboard_logs_every_episode_and_a_resume_drops_what_it_repeats(
    tmp_path: Path,
) -> None:
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = tmp_path / "run"
    assert train_main(["--episodes", "2", "--tensorboard", "--out", str(out)]) == 0
    assert train_main(["--episodes", "3", "--tensorboard", "--out", str(out), "--resume"]) == 0
    board = EventAccumulator(str(out / "tensorboard"))
    board.Reload()
    steps = [event.step for event in board.Scalars("train/throughput")]
    assert sorted(set(steps)) == [0, 1, 2]
    assert len((out / "metrics.jsonl").read_text().splitlines()) == 3
