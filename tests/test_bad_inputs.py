"""Every bad input of docs/reliability.md, in one table: exit code 2 and an error that
names the flag or file, never a traceback; and a second Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from gantry.cli.sim import main as sim_main
from gantry.experiments.compare import main as compare_main
from gantry.experiments.training import eval_main, train_main


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bad") / "run"
    assert train_main(["--episodes", "1", "--out", str(out)]) == 0
    return out


def _copy(run: Path, to: Path) -> Path:
    to.mkdir()
    for f in run.iterdir():
        if f.is_file():
            (to / f.name).write_bytes(f.read_bytes())
    return to


Case = Callable[[Path, Path], list[str]]  # (trained run, tmp_path) -> argv
TRAIN: list[tuple[str, Case, str]] = [
    ("--minutes 0", lambda r, t: ["--minutes", "0"], "--minutes must be a positive number"),
    ("--minutes nan", lambda r, t: ["--minutes", "nan"], "--minutes must be a positive number"),
    ("--episodes 0", lambda r, t: ["--episodes", "0"], "--episodes must be at least 1"),
    ("--episodes -3", lambda r, t: ["--episodes", "-3"], "--episodes must be at least 1"),
    ("--preset bogus", lambda r, t: ["--preset", "bogus"], "--preset 'bogus' is not one of"),
    (
        "basic with origRM1",
        lambda r, t: ["--approach", "basic", "--preset", "origRM1"],
        "is not one of the basic approach's",
    ),
    ("--seed -1", lambda r, t: ["--seed=-1"], "--seed must be non-negative"),
    (
        "--resume with run options",
        lambda r, t: ["--resume", "--approach", "basic", "--seed", "9", "--out", str(r)],
        "cannot change it",
    ),
    ("--out a file", lambda r, t: ["--out", str(r / "settings.json")], "is a file, not a folder"),
    (
        "--resume without a run",
        lambda r, t: ["--resume", "--out", str(t / "nothing")],
        "holds no run (no settings.json)",
    ),
    (
        "a run folder again",
        lambda r, t: ["--episodes", "1", "--out", str(r)],
        "holds a run already",
    ),
    ("--cell unknown", lambda r, t: ["--cell", "nosuch"], "no such cell file, and not a shipped"),
    (
        "--cell bad file",
        lambda r, t: ["--cell", str(_bad_cell(t))],
        "stations[0].processing.normal: unknown distribution",
    ),
    ("--set unknown", lambda r, t: ["--set", "lr=1"], "'lr' is not a field to set"),
    ("--set no value", lambda r, t: ["--set", "batch_size"], "is not FIELD=VALUE"),
    (
        "--set wrong type",
        lambda r, t: ["--set", 'learning_rate="fast"'],
        "learning_rate must be like 0.001",
    ),
    (
        "--resume with --set",
        lambda r, t: ["--resume", "--set", "batch_size=64", "--out", str(r)],
        "cannot change it",
    ),
    (
        "--resume with --cell",
        lambda r, t: ["--resume", "--cell", "flow-shop", "--out", str(r)],
        "cannot change it",
    ),
]


def _bad_cell(tmp: Path) -> Path:
    path = tmp / "bad.toml"
    path.write_text(
        "[rail]\npositions=['IN','A','OUT']\nride_times=[1,2]\n[gantry]\ngrippers=1\n"
        "load_times=[1]\nunload_times=[1]\n[[stations]]\nname='A'\nprocessing={normal=3}\n"
    )
    return path


@pytest.mark.parametrize(("name", "argv", "message"), TRAIN, ids=[c[0] for c in TRAIN])
def test_gantry_train(
    name: str,
    argv: Case,
    message: str,
    trained: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = argv(trained, tmp_path)
    if "--out" not in args:
        args += ["--out", str(tmp_path / "new")]
    before = sorted((p.name, p.stat().st_size) for p in trained.iterdir())
    with pytest.raises(SystemExit) as stopped:
        train_main(args)
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert sorted((p.name, p.stat().st_size) for p in trained.iterdir()) == before


def _damaged(what: str) -> Callable[[Path, Path], Path]:
    def make(run: Path, tmp: Path) -> Path:
        copy = _copy(run, tmp / "copy")
        if what == "checkpoint-empty":
            (copy / "checkpoint.pt").write_bytes(b"")
        elif what == "checkpoint-garbage":
            (copy / "checkpoint.pt").write_bytes(b"\x80\x04garbage")
        elif what == "checkpoint-truncated":
            data = (copy / "checkpoint.pt").read_bytes()
            (copy / "checkpoint.pt").write_bytes(data[: len(data) // 2])
        elif what == "settings-truncated":
            (copy / "settings.json").write_text('{"approach": "adj')
        elif what == "metrics-corrupt":
            (copy / "metrics.jsonl").write_text("{broken\n")
        elif what == "checkpoint-incomplete":
            import torch

            torch.save({"format": 2}, copy / "checkpoint.pt")
        elif what == "settings-foreign":
            settings = json.loads((copy / "settings.json").read_text())
            (copy / "settings.json").write_text(json.dumps({**settings, "approach": "clever"}))
        return copy

    return make


RESUME = [
    ("checkpoint-empty", "cannot resume: {run}/checkpoint.pt is empty (0 bytes)"),
    ("checkpoint-garbage", "checkpoint.pt is damaged or cut short (9 bytes)"),
    ("checkpoint-truncated", "checkpoint.pt is damaged or cut short ("),
    ("settings-truncated", "settings.json cannot be read"),
    ("metrics-corrupt", "line 1: not the record of episode 0"),
    ("checkpoint-incomplete", "checkpoint.pt is not a checkpoint of this run: KeyError"),
    ("settings-foreign", "approach: must be one of adjusted, original, basic, not 'clever'"),
]


@pytest.mark.parametrize(("what", "message"), RESUME, ids=[c[0] for c in RESUME])
def test_gantry_train_resume_of_a_damaged_run(
    what: str, message: str, trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    copy = _damaged(what)(trained, tmp_path)
    try:
        code = train_main(["--episodes", "2", "--resume", "--out", str(copy)])
    except SystemExit as stopped:
        code = int(stopped.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert message.format(run=copy) in err and "Traceback" not in err


EVAL: list[tuple[str, Callable[[Path, Path], list[str]], str]] = [
    ("--episodes 0", lambda r, t: [str(r), "--episodes", "0"], "--episodes must be at least 2"),
    ("--episodes -2", lambda r, t: [str(r), "--episodes", "-2"], "--episodes must be at least 2"),
    ("--hours 0", lambda r, t: [str(r), "--hours", "0"], "--hours must be a positive number"),
    ("--hours -1", lambda r, t: [str(r), "--hours", "-1"], "--hours must be a positive number"),
    ("no model", lambda r, t: [str(t)], "no application_model.pt"),
]


@pytest.mark.parametrize(("name", "argv", "message"), EVAL, ids=[c[0] for c in EVAL])
def test_gantry_eval(
    name: str,
    argv: Callable[[Path, Path], list[str]],
    message: str,
    trained: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    try:
        code = eval_main(argv(trained, tmp_path))
    except SystemExit as stopped:
        code = int(stopped.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("garbage-model", "application_model.pt is damaged or cut short"),
        ("foreign-model", "application_model.pt is not a model of this network"),
        ("no-settings", "settings.json cannot be read"),
    ],
)
def test_gantry_eval_of_a_damaged_run(
    damage: str, message: str, trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    copy = _copy(trained, tmp_path / "copy")
    if damage == "garbage-model":
        (copy / "application_model.pt").write_bytes(b"not a model")
    elif damage == "foreign-model":
        import torch

        torch.save({"0.weight": torch.zeros(3, 3)}, copy / "application_model.pt")
    else:
        (copy / "settings.json").unlink()
    assert eval_main([str(copy), "--episodes", "2", "--hours", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "cannot load the trained run" in err and message in err and "Traceback" not in err


COMPARE = [
    ("truncated last line", '{"episode": 0, "throughput": 1.0}\n{"epi', "2: not a JSON line"),
    ("empty", "", "no episodes"),
    ("binary", "\udcff", "not a text file"),
    ("no episode records", "[1, 2]\n", "not an episode record"),
]


@pytest.mark.parametrize(("name", "content", "message"), COMPARE, ids=[c[0] for c in COMPARE])
def test_gantry_compare(
    name: str, content: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.jsonl").write_bytes(content.encode("utf-8", "surrogateescape"))
    assert compare_main([str(run), "--out", str(tmp_path / "plots")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_gantry_compare_out_is_a_file(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    afile = tmp_path / "file"
    afile.write_text("")
    assert compare_main([str(trained), "--out", str(afile)]) == 2
    assert "--out" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--episodes", "0"], "--episodes must be at least 1"),
        (["--hours", "0"], "--hours"),
        (["--seed", "-1"], "--seed"),
        (["--policy", "bogus"], "bogus"),
        (["--cell", "nosuch"], "no such cell file"),
        (["--cell", "flow-shop", "--grippers", "1"], "--grippers is for the thesis's cell"),
        (["--bound-limit", "0"], "--bound-limit must be at least 1"),
    ],
)
def test_gantry_sim(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stopped:
        sim_main(argv)
    assert stopped.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
def test_the_bound_limit_holds_for_the_optimal_cycle_too(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import gantry.sim.bound

    monkeypatch.setattr(gantry.sim.bound, "_BOUNDS", {})  # as in a fresh process
    argv = ["--policy", "optimal-cycle", "--episodes", "1", "--bound-limit", "10"]
    assert sim_main(argv) == 2
    assert "more than 10 states" in capsys.readouterr().err
    argv[-1] = "100000"  # enough: the policy plays the bound found under this limit
    assert sim_main(argv) == 0
    out, err = capsys.readouterr()
    assert "policy optimal-cycle" in out
    # the search says how far it got (it takes a minute or more on larger cells)
    assert "throughput bound: 20,000 states expanded" in err
    assert "throughput bound: iteration 1\n" in err


@pytest.mark.slow
def test_rm_check_into_a_closed_pipe_ends_quietly() -> None:
    rm_check = Path(sys.executable).parent / "rm-check"
    result = subprocess.run(
        f"{rm_check} --json rewardmachines/machines/gantry_two_grippers.rm | head -1",
        shell=True,
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert result.stdout.strip() == "{" and "Traceback" not in result.stderr


@pytest.mark.slow
def test_a_second_ctrl_c_stops_at_once_and_keeps_the_checkpoint(tmp_path: Path) -> None:
    out = tmp_path / "run"
    train = Path(sys.executable).parent / "gantry-train"
    process = subprocess.Popen(
        [str(train), "--episodes", "1000", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    log = out / "metrics.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not log.exists() or not log.read_text()):
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    # 130 when the second press came during an episode; 0 when the first had already
    # stopped the run after its episode
    assert process.returncode in (0, 130), err
    assert "Traceback" not in err
    assert not list(out.glob("*.tmp"))
    if (out / "checkpoint.pt").exists():
        episodes = len(log.read_text().splitlines())
        assert train_main(["--episodes", str(episodes + 1), "--out", str(out), "--resume"]) == 0


@pytest.mark.slow
def test_ctrl_c_in_gantry_sim_is_one_line() -> None:
    sim = Path(sys.executable).parent / "gantry-sim"
    process = subprocess.Popen(
        [str(sim), "--episodes", "100000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(1.5)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert err.strip() == "interrupted" and "Traceback" not in err


def test_the_table_in_the_docs_names_these_tests() -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "reliability.md").read_text()
    assert "test_bad_inputs.py" in doc and "test_faults.py" in doc
    assert json.dumps  # the module is used above; keeps the import list honest
