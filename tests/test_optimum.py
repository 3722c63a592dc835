"""The full-information optimum (gantry.sim.optimum): the solver against an independent
linear program on small cells, the thesis's cell without failures against the exact
bound, the policy in the real simulator against the model's gain, and its errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.optimize
import scipy.sparse

from gantry.sim import optimum
from gantry.sim.bound import BoundUnavailable, relaxed_bound
from gantry.sim.cell import S_FAILED, S_IN_PROGRESS, GantryCell
from gantry.sim.cellfile import parse_cell
from gantry.sim.config import CellConfig, Distribution
from gantry.sim.evaluation import Baseline, play
from gantry.sim.policies import make_policy

SMALL = """
name = "small"
failures = {failures}

[rail]
positions = ["IN", "A", "OUT"]
ride_times = [{first}, {ride}]
input = "IN"
output = "OUT"

[gantry]
grippers = {grippers}
load_times = {load}
unload_times = {unload}

[[stations]]
name = "A"
processing = {{ constant = {processing} }}
failures = {{ time_to_failure = {{ exponential = {mtbf} }}, repair = {{ erlang = [{k}, 4.0] }} }}

[[stages]]
name = "s1"
stations = ["A"]

[[products]]
name = "part"
route = ["s1"]
"""


def small_text(
    failures: bool = True,
    grippers: int = 1,
    processing: float = 3.0,
    mtbf: float = 15.0,
    k: int = 2,
    ride: float = 1.0,
    first: float = 1.0,
) -> str:
    """A cell file of one station between the conveyors (small enough to solve by LP)."""
    times = "[1.0]" if grippers == 1 else "[1.0, 2.0]"
    return SMALL.format(
        failures=str(failures).lower(),
        grippers=grippers,
        load=times,
        unload=times,
        processing=processing,
        mtbf=mtbf,
        k=k,
        ride=ride,
        first=first,
    )


def small(**fields: Any) -> CellConfig:
    return parse_cell(small_text(**fields))


@pytest.fixture(autouse=True)
def _fresh_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OMEGA_RM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(optimum, "_SOLVED", {})


def linear_program_gain(config: CellConfig, event_step: float = 1.0) -> float:
    """The optimal gain by the linear program over state-action frequencies (an
    independent method: no values, no policy iteration), deliveries per hour."""
    model = optimum._Model(config, event_step, config.failures)
    m = optimum._build(model, 100_000, None)
    n, c = len(m.states), len(m.action)
    owner = np.repeat(np.arange(n), np.diff(m.first))
    out = scipy.sparse.csr_matrix((np.ones(c), (owner, np.arange(c))), shape=(n, c))
    flow = out - m.p.T.tocsr()
    a_eq = scipy.sparse.vstack([flow, scipy.sparse.csr_matrix(m.seconds)])
    b_eq = np.zeros(n + 1)
    b_eq[-1] = 1.0
    result = scipy.optimize.linprog(-m.reward, A_eq=a_eq, b_eq=b_eq, bounds=(0, None))
    assert result.status == 0, result.message
    return float(-result.fun * 3600)


@pytest.mark.parametrize(
    "config",
    [
        small(),
        small(grippers=2),
        small(mtbf=6.0, k=1),
        small(processing=5.0, ride=2.0, k=3),
        small(failures=False, grippers=2),
        small(first=0.1, ride=0.2),  # the ride IN-OUT, 0.1 + 0.2, is no float on the grid
    ],
    ids=[
        "one-gripper",
        "two-grippers",
        "exponential-repair",
        "erlang-3",
        "no-failures",
        "rides-summed",
    ],
)
def test_the_gain_is_the_linear_programs(config: CellConfig) -> None:
    found = optimum.full_information_optimum(config, tolerance=1e-6, cache=False)
    exact = linear_program_gain(config)
    assert found.lower - 1e-6 <= exact <= found.upper + 1e-6
    assert found.upper - found.lower <= 1e-3


def test_failures_cost_throughput() -> None:
    with_failures = optimum.full_information_optimum(small(), cache=False)
    without = optimum.full_information_optimum(small(), failures=False, cache=False)
    assert with_failures.upper < without.lower
    assert with_failures.failures and not without.failures


def test_without_failures_it_is_the_exact_bound() -> None:
    config = small(failures=False, grippers=2)
    found = optimum.full_information_optimum(config, tolerance=1e-6, cache=False)
    assert found.lower - 1e-6 <= relaxed_bound(config).parts_per_hour <= found.upper + 1e-6


@pytest.mark.slow
def test_the_thesis_cell_without_failures_reproduces_the_certified_bound() -> None:
    found = optimum.full_information_optimum(CellConfig(failures=False))
    assert found.lower <= relaxed_bound(CellConfig()).parts_per_hour <= found.upper
    assert abs(found.parts_per_hour - 115.68) < 0.05


def test_the_policy_in_the_simulator_gains_what_the_model_says() -> None:
    # parts always waiting, as the model assumes: one arrives every second
    config = dataclasses.replace(
        small(grippers=2), arrival=Distribution.constant(1.0), episode_length=10 * 3600.0
    )
    found = optimum.full_information_optimum(config)
    played = [play(Baseline("full-information", config, s), config, s) for s in range(4)]
    mean = float(np.mean([e.throughput for e in played]))
    assert sum(e.failures for e in played) > 100
    assert abs(mean - found.parts_per_hour) < 0.01 * found.parts_per_hour
    greedy = [play(Baseline("greedy", config, s), config, s).throughput for s in range(4)]
    assert float(np.mean(greedy)) <= found.upper + 0.5


def test_it_is_cached_on_disk_and_a_broken_file_is_solved_again(tmp_path: Path) -> None:
    config = small()
    first = optimum.full_information_optimum(config)
    files = list((tmp_path / "cache").glob("optimum-*.npz"))
    assert len(files) == 1
    optimum._SOLVED.clear()
    again = optimum.full_information_optimum(config)
    assert again.parts_per_hour == first.parts_per_hour
    assert again.index == first.index
    np.testing.assert_array_equal(again.values, first.values)
    files[0].write_bytes(b"not a numpy file")
    optimum._SOLVED.clear()
    rebuilt = optimum.full_information_optimum(config)
    assert rebuilt.parts_per_hour == pytest.approx(first.parts_per_hour)
    assert not list((tmp_path / "cache").glob("*.tmp"))


def test_the_fields_it_does_not_read_share_one_solution() -> None:
    config = small()
    first = optimum.full_information_optimum(config, cache=False)
    other = dataclasses.replace(config, episode_length=7200.0, name="renamed")
    assert optimum.full_information_optimum(other, cache=False) is first


def test_what_it_cannot_solve_is_refused_with_the_reason() -> None:
    lay = parse_cell(small_text().replace("{ constant = 3.0 }", "{ uniform = [2.0, 4.0] }"))
    with pytest.raises(BoundUnavailable, match="station A has random processing times"):
        optimum.full_information_optimum(lay)
    with pytest.raises(BoundUnavailable, match="more than 10 states"):
        optimum.full_information_optimum(small(), max_states=10)
    with pytest.raises(BoundUnavailable, match="event step"):
        optimum.full_information_optimum(small(), event_step=0.0)


def test_the_cell_tells_what_the_observation_hides() -> None:
    cell = GantryCell(CellConfig(), seed=1)
    assert cell.hidden(0) == 0.0
    cell.step(1)  # move A
    cell.stations[0] = S_IN_PROGRESS
    cell._done_at[0] = cell.time + 7.5
    assert cell.hidden(0) == pytest.approx(7.5)
    cell.fail_station(1, repair_after=30.0)
    assert cell.stations[1] == S_FAILED
    cell.step(0)  # move IN
    assert cell.hidden(1) == pytest.approx(cell.config.ride_time(1, 0))


def test_gantry_sim_prints_the_optimum(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from gantry.cli.sim import main

    path = tmp_path / "small.toml"
    path.write_text(small_text(grippers=2))
    assert (
        main(["--cell", str(path), "--optimum", "--policy", "full-information", "--episodes", "2"])
        == 0
    )
    out = capsys.readouterr().out
    assert "full-information optimum with failures:" in out
    assert "full-information optimum without failures:" in out
    assert "policy full-information: 2 episode(s)" in out
    assert main(["--cell", "large", "--optimum"]) == 2
    assert "no full-information optimum for the cell 'large'" in capsys.readouterr().err


def test_the_policy_is_a_registered_baseline() -> None:
    policy = make_policy("full-information", 0, small())
    cell = GantryCell(small(), seed=0)
    assert 0 <= policy(cell) < small().n_actions


@pytest.mark.slow
def test_gantry_eval_plays_it_beside_the_agent(tmp_path: Path) -> None:
    import json

    from gantry.experiments.training import eval_main, train_main

    path = tmp_path / "small.toml"
    path.write_text(small_text(grippers=2))
    out = tmp_path / "run"
    assert train_main(["--cell", str(path), "--episodes", "1", "--out", str(out)]) == 0
    assert eval_main([str(out), "--episodes", "2", "--hours", "0.1", "--full-information"]) == 0
    results = json.loads((out / "evaluation.json").read_text())
    assert "full-information" in results["episodes"] and "full-information" in results["paired"]
    bound = results["bound"]
    assert bound["best"] == min(
        bound["full_information"],
        bound["capacity"]["parts_per_hour"],
        bound["exact_without_failures"],
    )
    expected = optimum.full_information_optimum(parse_cell(path.read_text())).upper
    assert bound["full_information"] == pytest.approx(expected)
