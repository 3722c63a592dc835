import json
from pathlib import Path
from typing import Any

import pytest

from gantry.experiments.compare import exponential_smoothing, triangular
from gantry.experiments.compare import main as compare_main
from gantry.experiments.training import eval_main, train_main

#: every test here trains, runs subprocesses or sweeps: the slow loop (docs/testing.md)
pytestmark = pytest.mark.slow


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
    assert set(results["episodes"]) == {"agent", "greedy", "optimal-cycle", "thesis"}
    assert all(e["n"] == 2 for e in results["episodes"].values())
    assert set(results["paired"]) == {"greedy", "optimal-cycle"}
    assert set(results["scenarios"]) == {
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


@pytest.mark.parametrize(
    ("cell", "approach", "baselines"),
    [("flow-line", "adjusted", {"greedy", "optimal-cycle"}), ("large", "basic", {"greedy"})],
)
def test_train_eval_compare_on_another_cell(
    tmp_path: Path, cell: str, approach: str, baselines: set[str]
) -> None:
    """The run keeps its cell: evaluation, comparison and resume use it, not the default."""
    out = tmp_path / cell
    argv = ["--cell", cell, "--approach", approach, "--episodes", "1", "--out", str(out)]
    assert train_main(argv) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["cell"]["source"] == cell and "[[stations]]" in settings["cell"]["toml"]
    assert train_main(["--resume", "--episodes", "2", "--out", str(out)]) == 0
    assert len((out / "metrics.jsonl").read_text().splitlines()) == 2
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.1"]) == 0
    results = json.loads((out / "evaluation.json").read_text())
    assert results["cell"] == cell and set(results["baselines"]) == baselines
    assert set(results["episodes"]) == {"agent", *baselines}
    assert compare_main([str(out), "--out", str(tmp_path / "plots")]) == 0
    tables = (tmp_path / "plots" / f"memory_{cell.replace('-', '_')}.md").read_text()
    assert "## end of training (episode 2)" in tables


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
    from gantry.experiments.training import _returns

    # period 6: e a b e e c; "e" is entered at 3 (from b) and 6 (from c), not at the self-loop
    trace = ["e", "a", "b", "e", "e", "c"] * 4
    assert _returns(trace, 6, "e") == {"return_state": "e", "returns": [3, 3]}
    assert _returns(["x", "y"] * 10, 2, "e") == {"return_state": "x", "returns": [2]}


def test_tabular_learner_trains_evaluates_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "tabular"
    args = ["--learner", "tabular", "--episodes", "3", "--out", str(out)]
    assert train_main([*args[:-3], "2", "--out", str(out)]) == 0
    assert train_main(["--episodes", "3", "--out", str(out), "--resume"]) == 0
    whole = tmp_path / "whole"
    assert train_main([*args[:-1], str(whole)]) == 0

    def rows(run: Path) -> list[dict[str, object]]:
        lines = (run / "metrics.jsonl").read_text().splitlines()
        return [{k: v for k, v in json.loads(x).items() if k != "wall_seconds"} for x in lines]

    assert rows(out) == rows(whole)
    assert (out / "application_model.npz").exists()
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.1"]) == 0
    results = json.loads((out / "evaluation.json").read_text())
    assert results["learner"] == "tabular"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--preset", "bogus"], "--preset 'bogus' is not one of the adjusted approach's"),
        (["--approach", "basic", "--preset", "origRM1"], "not one of the basic approach's"),
        (["--minutes", "0"], "--minutes must be a positive number"),
        (["--minutes", "nan"], "--minutes must be a positive number"),
        (["--episodes", "0"], "--episodes must be at least 1"),
        (["--seed", "-1"], "--seed must be non-negative"),
        (["--learner", "tabular", "--double-dqn"], "--double-dqn is for --learner dqn"),
        (["--preset", "auto", "--learner", "tabular"], "--preset auto is for --learner dqn"),
        (["--actions", "0"], "--actions must be at least 1"),
        (["--actions", "5", "--episodes", "3"], "not allowed with argument"),
        (["--set", 'mask="bogus"'], "mask must be one of 'multiply', 'neg-inf', 'none'"),
        (["--set", 'machine_input="bits"'], "machine_input must be one of"),
        (["--approach", "basic", "--set", 'machine_input="features"'], "no machine state"),
        (["--approach", "basic", "--set", "act_mask=true"], "act_mask is for the reward-machine"),
        (["--set", "crm_samples=-2"], "crm_samples must be a non-negative integer"),
        (["--approach", "basic", "--load-order"], "--load-order: the basic approach has no"),
    ],
)
def test_train_refuses_bad_values(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        train_main([*argv, "--out", str(tmp_path / "run")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_fast_preset_selects_by_evaluation(tmp_path: Path) -> None:
    out = tmp_path / "fast"
    assert train_main(["--preset", "fast", "--episodes", "10", "--out", str(out)]) == 0
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    assert "review_throughput" in rows[-1] and "review_throughput" not in rows[0]
    settings = json.loads((out / "settings.json").read_text())
    assert settings["dqn"]["select"] == "evaluate" and settings["dqn"]["double_dqn"]


def test_a_run_folder_is_never_trained_into_anew(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.jsonl").write_text('{"episode": 0}\n')  # killed before its first checkpoint
    with pytest.raises(SystemExit):
        train_main(["--episodes", "1", "--out", str(out)])
    assert "it has no settings.json to resume" in capsys.readouterr().err
    assert (out / "metrics.jsonl").read_text() == '{"episode": 0}\n'
    afile = tmp_path / "file"
    afile.write_text("")
    with pytest.raises(SystemExit):
        train_main(["--episodes", "1", "--out", str(afile)])
    assert "is a file, not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("content", [b"", b"garbage", b"PK\x03\x04truncated"])
def test_eval_refuses_a_broken_model_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes
) -> None:
    out = tmp_path / "run"
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    (out / "application_model.pt").write_bytes(content)
    assert eval_main([str(out), "--episodes", "2"]) == 2
    assert "cannot load the trained run" in capsys.readouterr().err
    (out / "settings.json").unlink()
    assert eval_main([str(out), "--episodes", "2"]) == 2


def test_stale_temporary_checkpoints_are_removed(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.pt.abc123.tmp").write_bytes(b"half a checkpoint")
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    assert not list(out.glob("*.tmp"))


@pytest.mark.parametrize("content", [b"", b"garbage"])
def test_resume_refuses_a_broken_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes
) -> None:
    out = tmp_path / "run"
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    (out / "checkpoint.pt").write_bytes(content)
    assert train_main(["--episodes", "2", "--out", str(out), "--resume"]) == 2
    assert "cannot resume" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda text: "", "holds 0 episode records, but the checkpoint is at episode 2"),
        (lambda text: text.replace('"episode": 0', '"episode": 7'), "line 1: not the record"),
        (lambda text: "{garbage\n" + text.split("\n", 1)[1], "line 1: not the record"),
        (lambda text: text.split("\n", 1)[0] + "\n", "holds 1 episode records"),
    ],
)
def test_resume_checks_every_metrics_line_it_keeps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: Any, message: str
) -> None:
    out = tmp_path / "run"
    assert train_main(["--episodes", "2", "--out", str(out)]) == 0
    log = out / "metrics.jsonl"
    log.write_text(damage(log.read_text()))
    assert train_main(["--episodes", "3", "--out", str(out), "--resume"]) == 2
    assert message in capsys.readouterr().err
    log.unlink()
    assert train_main(["--episodes", "3", "--out", str(out), "--resume"]) == 2
    assert "metrics.jsonl is missing" in capsys.readouterr().err


def test_resume_refuses_options_that_would_change_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    for extra in (["--approach", "basic"], ["--seed=9"], ["--double-dqn"]):
        with pytest.raises(SystemExit):
            train_main(["--episodes", "2", "--out", str(out), "--resume", *extra])
        assert "cannot change it" in capsys.readouterr().err
    (out / "settings.json").write_text("{trunc")
    with pytest.raises(SystemExit):
        train_main(["--episodes", "2", "--out", str(out), "--resume"])
    assert "settings.json cannot be read" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ('{"episode": 0, "throughput": 1.0}\n{"episode": 1, "thr', "2: not a JSON line"),
        ("", "no episodes"),
        ("\x00\x01", "not a JSON line"),
        ("[1, 2]\n", "not an episode record"),
    ],
)
def test_compare_refuses_broken_metrics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, message: str
) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.jsonl").write_text(content)
    assert compare_main([str(run), "--out", str(tmp_path / "plots")]) == 2
    assert message in capsys.readouterr().err


def test_compare_keeps_runs_that_share_a_name(tmp_path: Path) -> None:
    from gantry.experiments.compare import read_runs

    for seed in ("s1", "s2"):
        run = tmp_path / seed / "a1"
        run.mkdir(parents=True)
        (run / "metrics.jsonl").write_text(f'{{"episode": 0, "throughput": {len(seed)}}}\n')
    runs = read_runs([str(tmp_path / "s1" / "a1"), str(tmp_path / "s2" / "a1")])
    assert len(runs) == 2 and all(label.endswith("a1") for label in runs)


def test_sigterm_stops_training_with_a_checkpoint(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    program = (
        "import sys; from gantry.experiments.training import train_main; "
        f"sys.exit(train_main(['--episodes', '100000', '--out', {str(out)!r}]))"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", program], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    metrics = out / "metrics.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
        not metrics.exists() or len(metrics.read_text().splitlines()) < 2
    ):
        time.sleep(0.1)
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr  # stopped before its budget: not finished
    assert "stopping after this episode" in stdout and "Traceback" not in stderr
    assert "keeps its checkpoint; gantry-train --resume --out" in stderr
    episodes = len(metrics.read_text().splitlines())
    assert (out / "checkpoint.pt").exists() and episodes >= 2
    assert train_main(["--episodes", str(episodes + 1), "--out", str(out), "--resume"]) == 0
    assert len(metrics.read_text().splitlines()) == episodes + 1


def test_compare_figures_of_a_one_episode_run_have_titles_and_a_visible_axis(
    tmp_path: Path,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    import gantry.experiments.compare as compare

    out = tmp_path / "one"
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    figures: list[Figure] = []
    real_savefig = Figure.savefig

    def keep(self: Figure, *args: Any, **kwargs: Any) -> None:
        figures.append(self)
        real_savefig(self, *args, **kwargs)

    Figure.savefig = keep  # type: ignore[method-assign]
    try:
        compare.plot(compare.read_runs([str(out)]), tmp_path / "plots")
    finally:
        Figure.savefig = real_savefig  # type: ignore[method-assign]
    throughput = [f for f in figures if "throughput against" in f.axes[0].get_title()]
    assert len(throughput) == 3
    for figure in throughput:
        ax = figure.axes[0]
        low, high = ax.get_xlim()
        assert high - low >= 2  # not collapsed onto the single episode
        lines = ax.get_lines()
        assert len({line.get_color() for line in lines}) == 1  # one colour for the run


def test_a_wall_clock_budget_is_the_runs_total_across_resumes(tmp_path: Path) -> None:
    """--minutes counts the whole run, as --episodes does: a resumed run trains only
    for what its earlier episodes left (their wall_seconds in metrics.jsonl)."""
    from gantry.experiments.training import spent_seconds

    out = tmp_path / "run"
    assert train_main(["--episodes", "3", "--out", str(out)]) == 0
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert spent_seconds(out, 2) == pytest.approx(sum(r["wall_seconds"] for r in records[:2]))
    assert spent_seconds(out, 0) == 0.0 and spent_seconds(tmp_path / "none", 5) == 0.0
    budget = spent_seconds(out, 3) / 60 / 2  # half of what was spent: nothing is left
    assert train_main(["--resume", "--minutes", str(budget), "--out", str(out)]) == 0
    assert len((out / "metrics.jsonl").read_text().splitlines()) == 3


def _fake_run(folder: Path, seed: int, level: float, learning_rate: float = 0.001) -> str:
    folder.mkdir(parents=True)
    settings = {"approach": "adjusted", "preset": "auto", "cell": None}
    settings["dqn"] = {"seed": seed, "learning_rate": learning_rate}
    (folder / "settings.json").write_text(json.dumps(settings))
    keys = {"memory_fills": 0, "epsilon": 0.1, "duration": 1200.0, "wall_seconds": 0.5}
    rows = [
        {"episode": i, "actions_total": 100 * i, "throughput": level if i else 0.0, **keys}
        for i in range(300)
    ]
    (folder / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return str(folder)


def test_compare_draws_the_mean_and_band_over_seeds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import numpy as np

    from gantry.experiments.compare import band, groups, read_runs, run_settings, smoothing_alpha

    dirs = [
        _fake_run(tmp_path / "a0", 0, 100.0),
        _fake_run(tmp_path / "a1", 1, 104.0),
        _fake_run(tmp_path / "b0", 0, 50.0, learning_rate=0.01),  # another configuration
    ]
    runs = read_runs(dirs)
    found = groups(runs, {Path(d).name: run_settings(Path(d)) for d in dirs})
    assert found == {"adjusted auto (learning_rate=0.001)": ["a0", "a1"]}
    mean, half = band([np.array([100.0, 100.0]), np.array([104.0, 108.0])])
    assert mean.tolist() == [102.0, 104.0]
    assert np.allclose(half, [12.706 * 2.0, 12.706 * 4.0])  # t(1) · sd / √2
    out = tmp_path / "plots"
    assert compare_main([*dirs, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (out / "seeds_throughput_vs_episodes.png").exists()
    assert (out / "seeds_throughput_vs_wall_clock.png").exists()
    assert "note: no Q-value figure for a0: its metrics hold no probe states" in printed
    # the smoothing follows a short run: 300 episodes at 100 after a first one at 0
    assert smoothing_alpha(8700) == 0.005 and smoothing_alpha(300) == pytest.approx(1 / 30)
    from gantry.experiments.compare import exponential_smoothing

    steps = [0.0] + [100.0] * 299
    assert exponential_smoothing(steps, smoothing_alpha(300))[-1] > 99
    assert exponential_smoothing(steps, 0.005)[-1] < 78  # the thesis's alpha lags here
