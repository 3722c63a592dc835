"""The generated machine that remembers each stage's load order (``load_order=True``)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from gantry.cli.machine import main as machine_main
from gantry.experiments.settings import RunSettings
from gantry.experiments.spec import RunSpec, SpecError
from gantry.experiments.sweep import SweepError, load_sweep
from gantry.experiments.training import eval_main, make_env, train_main
from gantry.rm import machine
from gantry.rm.labelling import GantryLabelling
from gantry.rm.machine import CellNaming, cell_machine, state_features
from gantry.sim.cell import S_EMPTY
from gantry.sim.cellfile import load_cell
from gantry.sim.env import GantryEnv
from rewardmachines import check, load

UNSEEN = Path(__file__).resolve().parents[1] / "benchmarks" / "cells" / "unseen"
FAST_THEN_SLOW = str(UNSEEN / "fast-then-slow.toml")


@pytest.mark.parametrize(
    ("cell", "states"),
    [("thesis", 3**2 * 2), ("flow-shop", 6**2 * 2), (FAST_THEN_SLOW, 4**2 * 6)],
    ids=["thesis", "flow-shop", "fast-then-slow"],
)
def test_the_machine_is_well_formed_and_reads_back(cell: str, states: int, tmp_path: Path) -> None:
    machine = cell_machine(load_cell(cell), load_order=True)
    assert len(machine.states) == states + 1  # and Error
    assert check(machine).well_formed
    path = tmp_path / "order.rm"
    assert machine_main([cell, "--load-order", "-o", str(path)]) == 0
    assert load(path) == machine


def test_a_cell_without_parallel_stations_keeps_its_machine() -> None:
    config = load_cell("flow-line")  # two stages of one station each
    assert cell_machine(config, load_order=True) == cell_machine(config)
    assert state_features(config, load_order=True) == state_features(config)


def test_features_extend_the_grippers_and_tell_the_states_apart() -> None:
    config = load_cell(FAST_THEN_SLOW)
    plain, ordered = state_features(config), state_features(config, load_order=True)
    naming, plain_naming = CellNaming(config, load_order=True), CellNaming(config)
    assert len({tuple(v) for v in ordered.values()}) == len(ordered)
    for name, values in ordered.items():
        grippers = plain_naming.state_name(naming.states[name])
        assert values[: len(plain[grippers])] == plain[grippers]
        assert len(values) == len(plain[grippers]) + 3  # three pairs of B, C, D


@pytest.mark.parametrize("cell", ["flow-shop", FAST_THEN_SLOW], ids=["flow-shop", "fast-then-slow"])
def test_the_machine_state_holds_the_real_load_order(cell: str) -> None:
    """Allowed random actions, 10,000 steps: the machine state reached by the labels
    stands for the grippers' contents and, per stage, the stations in the order of
    their last load as the station statuses show it (empty before, not after)."""
    config = load_cell(cell)
    env, rm = GantryEnv(config), cell_machine(config, load_order=True)
    labelling = GantryLabelling(config, load_order=True)
    naming = CellNaming(config, load_order=True)
    env.reset(seed=7)
    rng, u = random.Random(3), rm.initial
    order = [list(stations) for _, stations in naming.order_stages]
    loads = 0
    for _ in range(10_000):
        s = env.cell.state()
        before = list(env.cell.stations)
        action = rng.choice([a for a, ok in enumerate(env.cell.action_mask()) if ok])
        _, reward, _, truncated, info = env.step(action)
        for i, (was, now) in enumerate(zip(before, env.cell.stations, strict=True)):
            if was == S_EMPTY and now != S_EMPTY:
                for o in order:
                    if i in o:
                        o.remove(i)
                        o.append(i)
                        loads += 1
        u, r = rm.delta(u, labelling(u, s, action, info["state"])) or ("", 0.0)
        assert r == reward
        assert labelling.grippers_of(u) == tuple(env.cell.grippers)
        assert naming.order_of[u] == tuple(tuple(o) for o in order)
        if truncated:
            env.reset()
            u, order = rm.initial, [list(stations) for _, stations in naming.order_stages]
    assert loads > 40  # the orders did change, many times


def test_only_asked_for_and_never_too_large(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert RunSpec(preset="auto").load_order is False  # the option, not the preset
    monkeypatch.setattr(machine, "MAX_MACHINE_STATES", 50)  # 36 without, 72 with
    assert CellNaming(load_cell("flow-shop")).states
    argv = ["--cell", "flow-shop", "--preset", "auto", "--load-order", "--actions", "10"]
    with pytest.raises(SystemExit) as exit_info:
        train_main([*argv, "--out", str(tmp_path / "run")])
    assert exit_info.value.code == 2
    assert "72 states (6 gripper contents ^ 2 grippers x 2 load orders)" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_basic_has_no_machine_to_remember_with(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="basic approach has no reward machine"):
        make_env("basic", None, load_cell("flow-shop"), load_order=True)
    settings = {"approach": "basic", "preset": "auto", "dqn": {}, "load_order": True}
    with pytest.raises(SpecError, match="load_order: the basic approach"):
        RunSettings.from_json(settings)


@pytest.mark.slow
def test_a_run_with_the_load_order_trains_and_evaluates(tmp_path: Path) -> None:
    out = tmp_path / "run"
    argv = ["--cell", "flow-shop", "--preset", "auto", "--load-order", "--actions", "3000"]
    assert train_main([*argv, "--out", str(out)]) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["load_order"] is True
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.2"]) == 0
    assert json.loads((out / "evaluation.json").read_text())["paired"]["greedy"]


def test_a_sweep_names_the_points_that_remember(tmp_path: Path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text(
        'name = "orders"\n[train]\napproach = "adjusted"\npreset = "auto"\n'
        "[grid]\nseed = [0]\nload_order = [true, false]\n"
        "[evaluate]\nepisodes = 2\nhours = 0.05\n"
    )
    points = load_sweep(path).points
    assert [p.name for p in points] == [
        "approach-adjusted__preset-auto__load_order-yes__seed-0",
        "approach-adjusted__preset-auto__seed-0",  # named as before the option
    ]
    assert [p.spec.load_order for p in points] == [True, False]
    path.write_text(path.read_text().replace('"adjusted"', '"basic"'))
    with pytest.raises(SweepError, match="load_order: the basic approach has no"):
        load_sweep(path)
