"""A run's settings.json as typed data: written, read back equal, refused by key."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gantry.experiments.settings import RunSettings
from gantry.experiments.spec import SpecError
from gantry.experiments.training import train_main
from gantry.sim.cellfile import cell_settings
from rl.dqn import DQNConfig

settings_strategy = st.builds(
    RunSettings,
    approach=st.sampled_from(["adjusted", "original", "basic"]),
    preset=st.sampled_from(["thesis", "fast", "auto"]),
    crm=st.sampled_from(["thesis", "exact"]),
    dqn=st.builds(
        DQNConfig,
        episodes=st.integers(1, 10**9),
        actions=st.integers(0, 10**7),
        learning_rate=st.floats(1e-6, 1.0),
        seed=st.integers(0, 2**31),
        double_dqn=st.booleans(),
        crm_samples=st.integers(0, 50),
        select=st.sampled_from(["review", "evaluate"]),
    ),
    learner=st.sampled_from(["dqn", "tabular"]),
    minutes=st.none() | st.floats(0.1, 1e4),
    deadlock_guard=st.booleans(),
    load_order=st.booleans(),
    cell=st.none() | st.just(cell_settings("flow-line")[0]),
).filter(lambda s: not (s.load_order and s.approach == "basic"))


@given(settings_strategy)
def test_reading_inverts_writing(settings: RunSettings) -> None:
    text = json.dumps(settings.to_json())
    assert RunSettings.from_json(json.loads(text)) == settings


def test_a_run_folder_reads_back_as_it_was_trained(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["--cell", "flow-line", "--preset", "auto", "--episodes", "1", "--seed", "3"]
    assert train_main([*args, "--out", str(out)]) == 0
    settings = RunSettings.read(out)
    assert (settings.approach, settings.preset, settings.dqn.seed) == ("adjusted", "auto", 3)
    assert settings.deadlock_guard and settings.dqn.episodes == 1
    assert settings.where == str(out / "settings.json")  # where its messages point
    assert settings.cell_config().layout == cell_settings("flow-line")[1].layout
    assert json.loads((out / "settings.json").read_text()) == settings.to_json()


def test_older_settings_take_their_defaults() -> None:
    old = {"approach": "basic", "preset": "thesis", "crm": "thesis", "dqn": {"episodes": 5}}
    settings = RunSettings.from_json(old)
    assert settings.learner == "dqn" and not settings.deadlock_guard and settings.cell is None
    assert settings.dqn == DQNConfig(episodes=5)


GOOD: dict[str, Any] = {"approach": "adjusted", "preset": "thesis", "dqn": {}}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"approach": "clever"}, "approach: must be one of adjusted, original, basic"),
        ({"learner": "sarsa"}, "learner: must be one of dqn, tabular"),
        ({"dqn": {"learning_rat": 0.1}}, "dqn.learning_rat: not a DQNConfig field"),
        ({"dqn": {"select": "best"}}, "dqn: select must be one of"),
        ({"dqn": []}, "dqn: not a JSON object"),
        ({"minutes": "ten"}, "minutes: not a number"),
        ({"deadlock_guard": 1}, "deadlock_guard: not true or false"),
        ({"cell": "thesis"}, "cell: must hold the cell file's source and text"),
        ({"preset": None}, "preset: not a str"),
    ],
)
def test_bad_settings_name_their_key(change: dict[str, Any], message: str) -> None:
    with pytest.raises(SpecError, match=message):
        RunSettings.from_json({**GOOD, **change}, "run/settings.json")
    missing = dict(GOOD)
    del missing["dqn"]
    with pytest.raises(SpecError, match=r"settings\.json cannot be read: dqn: missing"):
        RunSettings.from_json(missing)


def test_an_unreadable_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match=r"settings\.json cannot be read"):
        RunSettings.read(tmp_path)
    (tmp_path / "settings.json").write_text('{"approach": ')
    with pytest.raises(SpecError, match="not JSON"):
        RunSettings.read(tmp_path)


def test_a_new_budget_changes_only_the_budget() -> None:
    settings = RunSettings.from_json(GOOD)
    longer = settings.with_budget(50, 0, 3.0)
    assert longer.dqn.episodes == 50 and longer.minutes == 3.0
    assert dataclasses.replace(longer.dqn, episodes=settings.dqn.episodes) == settings.dqn
