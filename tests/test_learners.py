"""A learner is one entry of gantry.experiments.learners.LEARNERS."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gantry.experiments import learners
from gantry.experiments.learners import LEARNERS, LearnerSpec, refused
from gantry.experiments.spec import RunSpec


def test_an_option_a_learner_refuses_names_the_learners_that_take_it() -> None:
    spec = RunSpec(double_dqn=True)
    assert refused("tabular", spec) == "--double-dqn is for --learner dqn"
    assert refused("dqn", spec) is None
    assert refused("tabular", RunSpec(preset="auto")) == "--preset auto is for --learner dqn"
    assert refused("tabular", RunSpec(preset="auto"), resume=True) is None


@pytest.mark.slow
def test_a_new_learner_is_one_registration(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from gantry.experiments.training import eval_main, train_main

    spec = LearnerSpec(
        help="the DQN with a short warm-up",
        learner="rl.dqn:DQNLearner",
        model_file="application_model.pt",
        loader="gantry.experiments.learners:load_network",
        preset_changes={"min_replay": 100},
    )
    monkeypatch.setitem(learners.LEARNERS, "short-dqn", spec)
    assert "short-dqn" in LEARNERS
    out = tmp_path / "run"
    assert train_main(["--learner", "short-dqn", "--episodes", "1", "--out", str(out)]) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["learner"] == "short-dqn" and settings["dqn"]["min_replay"] == 100
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.1"]) == 0
    assert json.loads((out / "evaluation.json").read_text())["learner"] == "short-dqn"


def test_each_learner_names_the_file_its_class_writes() -> None:
    from gantry.experiments.learners import learner_class

    for name, spec in LEARNERS.items():
        assert spec.model_file == learner_class(name).model_file, name
