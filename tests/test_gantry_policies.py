import dataclasses
import subprocess
import sys

import pytest

from gantry import CellConfig, GantryCell
from gantry.cli.sim import main, run_episode
from gantry.sim.bound import throughput_bound
from gantry.sim.policies import make_policy


@pytest.mark.parametrize("name", ["masked-random", "greedy", "thesis"])
@pytest.mark.parametrize("grippers", [1, 2])
def test_safe_policies_commit_no_errors(name: str, grippers: int) -> None:
    config = CellConfig(grippers=grippers)
    for seed in range(5):
        assert run_episode(config, name, seed).errors == 0


def test_random_policy_errs() -> None:
    assert run_episode(CellConfig(), "random", 0).errors > 0


def test_same_seed_same_statistics() -> None:
    assert run_episode(CellConfig(), "masked-random", 4) == run_episode(
        CellConfig(), "masked-random", 4
    )


def thesis_cycle_seconds(config: CellConfig) -> float:
    """The steady cycle of the scripted policy with parts always waiting at IN, by hand:
    21 actions, 3 parts (see docs/gantry.md)."""
    load1, load2 = config.load_times
    unload1, unload2 = config.unload_times
    ride = config.ride_time
    IN, A, B, OUT = 0, 1, 2, 3
    return (
        load1 + unload2 + ride(A, IN) + load2 + ride(IN, B) + unload2 + ride(B, OUT) + unload1
        + ride(OUT, IN) + load2 + ride(IN, A) + load1 + unload2 + ride(A, B) + load2
        + ride(B, OUT) + unload1 + unload2 + ride(OUT, IN) + load2 + ride(IN, A)
    )  # fmt: skip


def test_scripted_policy_matches_the_hand_computed_cycle() -> None:
    config = CellConfig(failures=False, episode_length=10 * 3600.0)
    cycle = thesis_cycle_seconds(config)
    assert cycle == pytest.approx(96.1)
    by_hand = 3 * 3600 / cycle  # 112.38 parts/h
    simulated = run_episode(config, "thesis", 0).throughput
    # Arrivals (mean 22.5 s) rarely leave IN empty: within 1 % of the hand figure.
    assert simulated == pytest.approx(by_hand, rel=0.01)
    assert simulated <= by_hand


def test_always_available_parts_give_the_hand_cycle_exactly() -> None:
    # Parts every 2 s on average: IN is never empty once the cycle runs.
    config = CellConfig(failures=False, interarrival_low=0.0, interarrival_high=4.0)
    cell = GantryCell(dataclasses.replace(config, episode_length=6 * 3600.0), seed=0)
    policy = make_policy("thesis")
    while cell.time < 3600:
        cell.step(policy(cell))
    start_time, start_delivered = cell.time, cell.delivered
    while not cell.step(policy(cell)).truncated:
        pass
    rate = (cell.delivered - start_delivered) * 3600 / (cell.time - start_time)
    assert rate == pytest.approx(3 * 3600 / thesis_cycle_seconds(config), rel=2e-3)


@pytest.mark.slow
def test_throughput_bound_is_exact_and_above_the_policies() -> None:
    bound = throughput_bound(CellConfig(failures=False))
    assert bound.parts_per_hour == pytest.approx(5 * 3600 / 155.6)
    assert bound.cycle_deliveries == 5
    assert bound.parts_per_hour >= 3 * 3600 / thesis_cycle_seconds(CellConfig())
    one = throughput_bound(CellConfig(grippers=1))
    assert one.parts_per_hour < bound.parts_per_hour


def test_gantry_sim_cli(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--policy", "greedy", "--episodes", "2", "--seed", "1", "--no-failures"]) == 0
    out = capsys.readouterr().out
    assert "policy greedy: 2 episode(s)" in out and "throughput per hour" in out
    assert "failures off" in out


def test_gantry_sim_rejects_bad_options() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "gantry.cli.sim_entry", "--episodes", "0"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "--episodes must be at least 1" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_baseline_is_one_registration(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """One entry in BASELINES: gantry-sim plays it, every evaluation plays it beside the
    agent and pairs the agent against it."""
    from gantry.cli.sim import main as sim_main
    from gantry.experiments.training import baselines_for
    from gantry.sim import policies

    def first_allowed(seed: int | None, config: CellConfig) -> policies.Policy:
        return lambda cell: cell.action_mask().index(True)

    spec = policies.BaselineSpec(first_allowed, evaluated=True, paired=True)
    monkeypatch.setitem(policies.BASELINES, "first-allowed", spec)
    assert "first-allowed" in policies.POLICIES
    assert "first-allowed" in baselines_for(CellConfig())
    assert policies.paired_baselines(["first-allowed", "thesis", "greedy"]) == (
        "greedy",
        "first-allowed",
    )
    assert sim_main(["--policy", "first-allowed", "--episodes", "1"]) == 0
    assert "policy first-allowed: 1 episode(s)" in capsys.readouterr().out
