"""Fault injection: SIGKILL a short training at random moments (during an episode,
during a checkpoint write, before the first checkpoint), resume it, and check that it
ends as the uninterrupted run with the same seed does."""

from __future__ import annotations

import dataclasses
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gantry.experiments.settings import RunSettings
from gantry.experiments.training import run_training, train_main
from rl.checkpoint import load
from rl.dqn import DQNConfig

#: every test here trains, runs subprocesses or sweeps: the slow loop (docs/testing.md)
pytestmark = pytest.mark.slow

CONFIG = DQNConfig(
    approach="basic",
    episodes=6,
    memory_size=2000,
    min_replay=300,
    batch_size=32,
    checkpoint_every=2,
    checkpoint_min_seconds=0.0,
    target_update_episodes=2,
    seed=5,
)
SETTINGS = {
    "approach": "basic",
    "preset": "thesis",
    "crm": "thesis",
    "learner": "dqn",
    "dqn": dataclasses.asdict(CONFIG),
}
TRIALS = 20

# The child trains the run; in "save" mode its n-th checkpoint write stops between the
# temporary file and the rename (a marker file says so) until it is killed.
CHILD = """
import json, os, sys, time
from pathlib import Path
out, mode, n = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
settings = json.loads(sys.argv[4])
if mode == "save":
    real, calls = os.replace, [0]
    def replace(src, dst):
        if str(dst).endswith("checkpoint.pt"):
            calls[0] += 1
            if calls[0] == n:
                (out / "in-save").write_text("")
                time.sleep(600)
        real(src, dst)
    os.replace = replace
from gantry.experiments.settings import RunSettings
from gantry.experiments.training import run_training
out.mkdir()
(out / "settings.json").write_text(json.dumps(settings))
run_training(out, RunSettings.from_json(settings), every=0)
"""


def _records(out: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    for row in rows:
        row.pop("wall_seconds", None)
    return rows


def _model(out: Path) -> dict[str, np.ndarray]:
    return {k: v.numpy() for k, v in load(out / "application_model.pt").items()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("faults") / "whole"
    out.mkdir()
    (out / "settings.json").write_text(json.dumps(SETTINGS))
    assert run_training(out, RunSettings.from_json(SETTINGS), every=0) == 0
    return out


def _wait(condition: Any, process: subprocess.Popen[str], limit: float = 120.0) -> None:
    deadline = time.monotonic() + limit
    while not condition() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)


@pytest.mark.parametrize("trial", range(TRIALS))
def test_a_killed_run_resumes_to_the_uninterrupted_one(
    trial: int, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = random.Random(trial)
    mode = ("episode", "save", "before-checkpoint")[trial % 3]
    out = tmp_path / "run"
    log = out / "metrics.jsonl"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    process = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(out), mode, str(rng.randint(1, 2)), json.dumps(SETTINGS)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )

    def lines() -> int:
        return len(log.read_text().splitlines()) if log.exists() else 0

    if mode == "save":
        _wait(lambda: (out / "in-save").exists(), process)
    elif mode == "before-checkpoint":
        _wait(lambda: lines() >= 1, process)
    else:
        target = rng.randint(1, CONFIG.episodes - 1)
        _wait(lambda: lines() >= target, process)
        time.sleep(rng.uniform(0.0, 0.3))  # somewhere inside the next episode
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=60)
    assert process.returncode == -signal.SIGKILL, process.stderr.read() if process.stderr else ""

    logged = lines()
    kept = load(out / "checkpoint.pt")["episode"] if (out / "checkpoint.pt").exists() else 0
    assert logged - kept <= CONFIG.checkpoint_every  # at most one interval of work lost
    assert train_main(["--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert _records(out) == _records(reference)
    ours, theirs = _model(out), _model(reference)
    assert ours.keys() == theirs.keys()
    assert all(np.array_equal(ours[k], theirs[k]) for k in ours)
    assert not list(out.glob("*.tmp"))
