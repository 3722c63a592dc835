"""One evaluation path: the same episodes for every policy, paired comparisons, disjoint
seed streams, the optimal-cycle baseline."""

import dataclasses
from typing import Any

import gymnasium as gym
import pytest

from gantry import CellConfig
from gantry.cli.sim import main as sim_main
from gantry.experiments.training import make_env
from gantry.sim.bound import throughput_bound
from gantry.sim.evaluation import Baseline, EpisodeResult, paired, play, play_all
from rl.seeds import STREAMS, episode_seed, episode_seeds, stream_of


def test_seed_streams_are_disjoint_and_stable() -> None:
    seen: dict[int, str] = {}
    for stream in STREAMS:
        for run_seed in (0, 1, 2):
            for seed in episode_seeds(stream, 2000, run_seed):
                assert stream_of(seed) == stream
                assert seen.setdefault(seed, stream) == stream
    # Streams other than training do not depend on the run seed; training does.
    assert episode_seeds("validation", 5, 0) == episode_seeds("validation", 5, 7)
    assert episode_seeds("training", 5, 0) != episode_seeds("training", 5, 1)
    assert episode_seed("training", 3, 0) == episode_seed("training", 3, 0)
    with pytest.raises(ValueError, match="unknown seed stream"):
        episode_seed("test", 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="non-negative"):
        episode_seed("training", 0, -1)


class WrappedGreedy(Baseline):
    """Greedy acting on the reward-machine wrapper a learned model uses."""

    def make_env(self, config: CellConfig) -> gym.Env[Any, int]:
        return make_env("adjusted", None, config)


def test_a_policy_sees_the_same_episode_whatever_wraps_the_cell() -> None:
    config = CellConfig()
    seeds = episode_seeds("validation", 3)
    plain = play_all(Baseline("greedy"), config, seeds)
    wrapped = play_all(WrappedGreedy("greedy"), config, seeds)
    assert plain == wrapped
    assert len({r.throughput for r in plain}) == 3  # three different episodes


def test_throughput_divides_by_the_time_the_episode_took() -> None:
    result = play(Baseline("greedy"), CellConfig(), episode_seed("validation", 0))
    assert result.seconds >= 1200.0
    assert result.throughput == pytest.approx(result.delivered * 3600 / result.seconds)


def results(seeds: list[int], values: list[float]) -> list[EpisodeResult]:
    return [EpisodeResult(s, v, 0, 1200.0, 0, 0, 0) for s, v in zip(seeds, values, strict=True)]


def test_paired_differences_and_their_standard_error() -> None:
    a = results([1, 2, 3, 4], [10.0, 12.0, 11.0, 9.0])
    b = results([1, 2, 3, 4], [9.0, 12.0, 10.0, 10.0])
    p = paired(a, b)
    assert p.mean_difference == pytest.approx(0.25)
    # differences 1, 0, 1, -1: sample sd 0.9574, / sqrt 4
    assert p.standard_error == pytest.approx(0.9574271 / 2)
    assert (p.wins, p.ties, p.losses) == (2, 1, 1)
    with pytest.raises(ValueError, match="same episodes"):
        paired(a, results([1, 2, 3, 5], [0.0] * 4))


@pytest.mark.slow
def test_optimal_cycle_reaches_the_bound_when_parts_always_wait() -> None:
    config = CellConfig(
        failures=False, interarrival_low=0.0, interarrival_high=4.0, episode_length=3 * 3600.0
    )
    result = play(Baseline("optimal-cycle", config), config, episode_seed("long-run", 0))
    bound = throughput_bound(config).parts_per_hour
    assert result.errors == 0
    assert bound * 0.995 <= result.throughput <= bound


@pytest.mark.slow
@pytest.mark.parametrize("failures", [True, False])
def test_optimal_cycle_beats_greedy_and_never_errs(failures: bool) -> None:
    config = dataclasses.replace(CellConfig(failures=failures), episode_length=4 * 3600.0)
    seed = episode_seed("long-run", 5)
    optimal = play(Baseline("optimal-cycle", config), config, seed)
    greedy = play(Baseline("greedy", config), config, seed)
    assert optimal.errors == 0
    assert optimal.throughput > greedy.throughput


def test_gantry_sim_compares_policies_on_the_same_episodes(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["--policy", "greedy", "--policy", "optimal-cycle", "--episodes", "3"]
    assert sim_main(argv) == 0
    out = capsys.readouterr().out
    assert "the first 3 validation episodes" in out
    assert "optimal-cycle against greedy, paired:" in out and "wins/ties/losses" in out
