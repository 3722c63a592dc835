import json
from pathlib import Path

import pytest

from gantry.compare import exponential_smoothing, triangular
from gantry.compare import main as compare_main
from gantry.experiments import eval_main, train_main


@pytest.mark.parametrize("approach", ["adjusted", "basic"])
def test_train_eval_compare(
    tmp_path: Path, approach: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / approach
    assert train_main(["--approach", approach, "--episodes", "2", "--out", str(out)]) == 0
    assert (out / "application_model.pt").exists() and (out / "checkpoint.pt").exists()
    assert len((out / "metrics.jsonl").read_text().splitlines()) == 2
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.2"]) == 0
    results = json.loads((out / "evaluation.json").read_text())
    assert results["episodes"]["n"] == 2 and set(results["scenarios"]) == {
        "A fails",
        "B fails",
        "both fail",
    }
    assert compare_main([str(out), "--out", str(tmp_path / "plots")]) == 0
    plots = tmp_path / "plots"
    assert (plots / "throughput_vs_episodes.png").stat().st_size > 1000
    assert (plots / f"q_values_{approach}_initial.png").stat().st_size > 1000
    tables = (plots / f"memory_{approach}.md").read_text()
    assert "## end of training (episode 2)" in tables and "| location | part_available |" in tables


def test_resume_and_refusing_to_overwrite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    train_main(["--episodes", "1", "--out", str(out)])
    with pytest.raises(SystemExit):
        train_main(["--episodes", "1", "--out", str(out)])
    assert "holds a run already" in capsys.readouterr().err
    assert train_main(["--episodes", "2", "--out", str(out), "--resume"]) == 0
    assert len((out / "metrics.jsonl").read_text().splitlines()) == 2


def test_eval_without_a_model(tmp_path: Path) -> None:
    assert eval_main([str(tmp_path)]) == 2


def test_smoothing() -> None:
    values = [0.0] * 10 + [10.0] * 10
    smooth = exponential_smoothing(values, alpha=0.5)
    assert smooth[9] == 0.0 and 0 < smooth[10] < 10 and smooth[-1] > 9.9
    tri = triangular(values, window=4)
    assert len(tri) == len(values) and tri[0] == 0.0 and tri[-1] == 10.0


def test_original_approach_is_evaluated_on_the_continuing_cell(tmp_path: Path) -> None:
    out = tmp_path / "original"
    assert train_main(["--approach", "original", "--episodes", "2", "--out", str(out)]) == 0
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.2"]) == 0


def test_returns_count_actions_between_entries_into_a_machine_state() -> None:
    from gantry.experiments import _returns

    # period 6: e a b e e c; "e" is entered at 3 (from b) and 6 (from c), not at the self-loop
    trace = ["e", "a", "b", "e", "e", "c"] * 4
    assert _returns(trace, 6, "e") == {"return_state": "e", "returns": [3, 3]}
    assert _returns(["x", "y"] * 10, 2, "e") == {"return_state": "x", "returns": [2]}
