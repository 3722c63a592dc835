"""Cells as descriptions: the shipped cell files, the thesis's cell as one of them, the
general simulator, greedy rule, generated machines and labelling, and the bound."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path

import pytest
from gymnasium.utils.env_checker import check_env

from gantry.cli.machine import main as machine_main
from gantry.rm.labelling import GantryLabelling
from gantry.rm.machine import MAX_MACHINE_STATES, cell_machine
from gantry.sim.bound import BoundUnavailable, throughput_bound
from gantry.sim.cell import E_WRONG_STAGE, OK, GantryCell
from gantry.sim.cellfile import CellFileError, dump_cell, load_cell, parse_cell, shipped_cells
from gantry.sim.config import CellConfig
from gantry.sim.env import GantryEnv, observation_labels
from gantry.sim.evaluation import cell_of
from gantry.sim.policies import make_policy
from rewardmachines import builtin, check, load
from rewardmachines.dsl import to_dsl
from tests.test_cell_golden import CASES, DATA, digest

CELLS = sorted(shipped_cells())
SMALL = [c for c in CELLS if c != "large"]


def test_the_shipped_cells() -> None:
    assert {"thesis", "running-example", "three-stations", "flow-shop", "large"} <= set(CELLS)


@pytest.mark.parametrize("name", CELLS)
def test_every_shipped_cell_loads_and_round_trips(name: str) -> None:
    config = load_cell(name)
    again = parse_cell(dump_cell(config))
    assert again.layout == config.layout and dump_cell(again) == dump_cell(config)


def test_thesis_file_is_the_default_cell() -> None:
    assert dump_cell(load_cell("thesis")) == dump_cell(CellConfig())
    assert dump_cell(load_cell("running-example")) == dump_cell(
        dataclasses.replace(CellConfig(grippers=1), name="running-example")
    )


@pytest.mark.slow
@pytest.mark.parametrize(("grippers", "policy_name", "seed"), CASES[::3])
def test_thesis_files_give_the_golden_trajectories(
    grippers: int, policy_name: str, seed: int
) -> None:
    import json

    config = load_cell("thesis" if grippers == 2 else "running-example")
    expected = json.loads(DATA.read_text())[f"{grippers}/{policy_name}/{seed}"]
    assert digest(grippers, policy_name, seed, config) == expected


@pytest.mark.parametrize("name", CELLS)
@pytest.mark.parametrize("include_grippers", [True, False])
def test_check_env_passes_on_every_cell(name: str, include_grippers: bool) -> None:
    env = GantryEnv(load_cell(name), include_grippers=include_grippers)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (len(observation_labels(env.config, include_grippers)),)
    assert env.action_space.n == len(env.config.positions) + 1 + 2 * env.config.grippers


@pytest.mark.parametrize("name", CELLS)
def test_greedy_never_errs_and_delivers(name: str) -> None:
    config = load_cell(name)
    env = GantryEnv(config)
    policy = make_policy("greedy", 0, config)
    env.reset(seed=3)
    errors, truncated = 0, False
    while not truncated:
        _, _, _, truncated, info = env.step(policy(cell_of(env)))
        errors += info["error"] is not None
    assert errors == 0 and cell_of(env).delivered >= 5


@pytest.mark.slow
@pytest.mark.parametrize("name", CELLS)
def test_generated_labelling_tracks_the_grippers_and_the_rewards(name: str) -> None:
    """Random actions (errors included; 100,000 on the thesis's cells, 3,000 elsewhere):
    from the true machine state the label leads to the state of the grippers after the
    step, with the cell's reward, and 'error' holds exactly when the cell reports one."""
    config = load_cell(name)
    env, labelling, rm = GantryEnv(config), GantryLabelling(config), cell_machine(config)
    env.reset(seed=5)
    rng, u = random.Random(2), rm.initial
    for _ in range(100_000 if name in ("thesis", "running-example") else 3_000):
        s = env.cell.state()
        action = rng.randrange(config.n_actions)
        if rng.random() < 0.5:  # half of the time an allowed action, to move parts along
            allowed = [a for a, ok in enumerate(env.cell.action_mask()) if ok]
            action = rng.choice(allowed)
        _, reward, _, truncated, info = env.step(action)
        label = labelling(u, s, action, info["state"])
        assert ("error" in label) == (info["error"] is not None)
        reached = rm.delta(u, label)
        assert reached is not None
        if reached[0] in rm.terminal:
            u = rm.step(u, label, labelling(reached[0], s, action, info["state"])).target
        else:
            assert reached[1] == reward
            u = reached[0]
        assert labelling.grippers_of(u) == tuple(env.cell.grippers)
        if truncated:
            env.reset()
            u = rm.initial


def test_generated_machine_of_the_thesis_cell_is_the_shipped_one() -> None:
    assert cell_machine(load_cell("thesis")) == builtin("gantry")
    assert to_dsl(cell_machine(CellConfig())) == to_dsl(builtin("gantry"))


def test_generated_machine_of_the_running_example_behaves_as_the_shipped_one() -> None:
    generated, shipped = cell_machine(load_cell("running-example")), builtin("running-example")
    assert generated.states == shipped.states
    assert generated.propositions == shipped.propositions
    valuations = list(shipped.valuation_space().all())
    assert len(valuations) == 8
    for u in shipped.states:
        for sigma in valuations:
            assert generated.next_state(u, sigma) == shipped.next_state(u, sigma)


@pytest.mark.parametrize("name", SMALL)
def test_generated_machines_are_well_formed(name: str, tmp_path: Path) -> None:
    path = tmp_path / f"{name}.rm"
    assert machine_main([name, "-o", str(path)]) == 0
    machine = load(path)
    assert machine == cell_machine(load_cell(name))
    assert check(machine).well_formed
    assert machine_main([name, "-o", str(path)]) == 2  # never silently overwritten


@pytest.mark.slow
def test_machine_sizes() -> None:
    sizes = {name: len(cell_machine(load_cell(name)).states) for name in CELLS}
    assert sizes == {
        "flow-line": 4 + 1,
        "flow-shop": 6**2 + 1,
        "large": 8**3 + 1,
        "running-example": 3 + 1,
        "thesis": 3**2 + 1,
        "three-stations": 3**2 + 1,
    }


def test_too_large_a_machine_is_refused_up_front() -> None:
    config = load_cell("large")
    more = dataclasses.replace(
        config,
        products=tuple(  # five products, a fifth of the arrivals each
            dataclasses.replace(p, share=0.2)
            for p in (
                *config.products,
                dataclasses.replace(config.products[0], name="beam"),
                dataclasses.replace(config.products[0], name="rail"),
                dataclasses.replace(config.products[0], name="bar"),
            )
        ),
    )
    with pytest.raises(ValueError, match=f"{20**3:,} states .* at most {MAX_MACHINE_STATES:,}"):
        cell_machine(more)


def test_flow_shop_routes_and_stage_errors() -> None:
    config = load_cell("flow-shop")
    lay = config.layout
    cell = GantryCell(config, seed=1)
    # a shaft after turning may only go to the milling station C
    shaft_turned = lay.content_names.index("shaft after turn")
    cell.set_grippers((shaft_turned, 0))
    cell.location = config.positions.index("A")
    unload1 = len(config.positions) + config.grippers
    assert cell.step(unload1).error == E_WRONG_STAGE
    cell.location = config.positions.index("C")
    assert cell.step(unload1).error == OK
    # arrivals follow the shares (60 % shafts)
    cell.reset(seed=2)
    types = [cell._product() for _ in range(20_000)]
    assert abs(types.count(0) / len(types) - 0.6) < 0.02


@pytest.mark.slow
def test_bound_of_the_thesis_cell_is_unchanged_and_limits_are_errors() -> None:
    bound = throughput_bound(CellConfig(failures=False))
    assert round(bound.parts_per_hour, 2) == 115.68 and bound.states == 46_691
    with pytest.raises(BoundUnavailable, match="more than 1,000 states"):
        throughput_bound(CellConfig(failures=False), max_states=1_000)
    with pytest.raises(BoundUnavailable, match="constant processing times"):
        throughput_bound(load_cell("large"))


BAD_CELLS = [
    ("grippers = 2\n", "<cell>: grippers: unknown key; allowed: arrivals, episode, failures"),
    ("name = 'x'\n", "<cell>: gantry: is required"),
    (
        "[rail]\npositions=['IN','A','OUT']\nride_times=[1,2]\ncolour='red'\n",
        "<cell>: rail.colour: unknown key; allowed: input, output, positions, ride_times",
    ),
    ("[rail]\npositions = [\n", "<cell>: not valid TOML"),
]
GOOD = (
    "[rail]\npositions=['IN','A','B','OUT']\nride_times=[1,2,3]\n"
    "[gantry]\ngrippers=2\nload_times=[1,1]\nunload_times=[1,1]\n"
)
BAD_CELLS += [
    (
        GOOD + "[[stations]]\nname='A'\nprocessing={constant=-1}\n",
        "stations[0].processing.constant",
    ),
    (GOOD + "[[stations]]\nname='A'\nprocessing={normal=1}\n", "allowed: constant, uniform"),
    (
        GOOD + "[[stations]]\nname='A'\nprocessing={constant=1}\n",
        "stations: positions ['B'] have no station",
    ),
    (
        GOOD.replace("grippers=2", "grippers=4")
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n",
        "gantry.load_times: needs one time per gripper (4)",
    ),
    (
        GOOD
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n"
        + "[[stations]]\nname='B'\nprocessing={uniform=[3,2]}\n",
        "stations[1].processing.uniform: needs low < high",
    ),
    (
        GOOD
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n"
        + "[[stations]]\nname='B'\nprocessing={constant=1}\n"
        + "[[stages]]\nname='one'\nstations=['A']\n[[stages]]\nname='two'\nstations=['B']\n"
        + "[[products]]\nname='p'\nroute=['two','one']\n",
        "products[0].route: must follow the stages' order",
    ),
    (
        GOOD
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n"
        + "[[stations]]\nname='B'\nprocessing={constant=1}\n"
        + "[[stages]]\nname='one'\nstations=['A', 'B']\n"
        + "[[products]]\nname='p'\nroute=['one']\nshare=0.7\n"
        + "[[products]]\nname='q'\nroute=['one']\nshare=0.9\n",
        "products: the shares must sum to 1, not 1.6 (0.7 + 0.9)",
    ),
    (
        GOOD
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n"
        + "[[stations]]\nname='B'\nprocessing={constant=1}\n"
        + "[episode]\nwait_rule='sometimes'\n",
        "episode.wait_rule: must be 'here', 'anywhere' or 'never'",
    ),
    (
        GOOD
        + "[[stations]]\nname='A'\nprocessing={constant=1}\n"
        + "[[stations]]\nname='B'\nprocessing={constant=1}\n"
        + "[rail.extra]\n",
        "rail.extra: unknown key",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD_CELLS)
def test_bad_cell_files_name_the_key(text: str, message: str) -> None:
    with pytest.raises(CellFileError) as caught:
        parse_cell(text)
    assert str(caught.value).startswith("<cell>: ") and message in str(caught.value)


def test_a_missing_cell_file_names_the_shipped_ones() -> None:
    with pytest.raises(CellFileError, match=r"no such cell file.*flow-shop"):
        load_cell("no/such.toml")


def test_gantry_sim_plays_a_cell_file(capsys: pytest.CaptureFixture[str]) -> None:
    from gantry.cli.sim import main as sim_main

    path = shipped_cells()["flow-line"]
    argv = ["--cell", str(path), "--episodes", "2", "--policy", "greedy"]
    assert sim_main([*argv, "--policy", "optimal-cycle", "--bound"]) == 0
    out = capsys.readouterr().out
    assert "throughput bound without failures: 71.08 parts/h" in out
    assert "capacity bound with failures: 81.26 parts/h (the least of gantry 81.26" in out
    assert "optimal-cycle against greedy, paired" in out


def test_gantry_sim_bound_of_a_cell_beyond_the_exact_bound(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from gantry.cli.sim import main as sim_main

    assert sim_main(["--cell", "large", "--episodes", "1", "--bound"]) == 0
    out = capsys.readouterr().out
    assert "capacity bound with failures: 76.90 parts/h" in out
    assert "exact throughput bound without failures: not computed (the bound needs constant" in out
