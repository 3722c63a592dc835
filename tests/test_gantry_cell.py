import dataclasses
import random
import statistics

import pytest

from gantry import CellConfig, ConfigError, GantryCell
from gantry.sim.cell import (
    E_LOAD_FULL,
    E_LOAD_NOTHING,
    E_MOVE_SELF,
    E_PROCESSED_ONTO_STATION,
    E_UNLOAD_AT_IN,
    E_UNLOAD_EMPTY,
    E_UNLOAD_FAILED,
    E_UNLOAD_OCCUPIED,
    E_UNPROCESSED_AT_OUT,
    E_WAIT,
    EMPTY,
    IN,
    OK,
    OUT,
    PROCESSED,
    S_COMPLETED,
    S_EMPTY,
    S_FAILED,
    S_IN_PROGRESS,
    UNPROCESSED,
    judge,
)

A, B = 1, 2
LOAD1, LOAD2, UNLOAD1, UNLOAD2, WAIT = 4, 5, 6, 7, 8


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("grippers", 4),
        ("processing_time", 0),
        ("mtbf", -1.0),
        ("interarrival_low", 50.0),
        ("wait_rule", "sometimes"),
        ("load_times", (5.8,)),
        ("segment_times", (1.0, 2.0)),
        ("repair_erlang_k", 0),
        ("episode_length", float("inf")),
    ],
)
def test_invalid_config_names_the_field(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=f"^{field}:"):
        CellConfig(**{field: value})  # type: ignore[arg-type]


def test_ride_times_add_up() -> None:
    config = CellConfig()
    assert config.ride_time(IN, B) == pytest.approx(4.725)
    assert config.ride_time(IN, OUT) == pytest.approx(6.25)
    assert config.ride_time(OUT, A) == pytest.approx(4.3)


@pytest.mark.parametrize(
    ("action", "location", "available", "stations", "grippers", "expected"),
    [
        (IN, IN, False, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), E_MOVE_SELF),
        (LOAD1, IN, False, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), E_LOAD_NOTHING),
        (LOAD1, IN, True, (S_EMPTY, S_EMPTY), (UNPROCESSED, EMPTY), E_LOAD_FULL),
        (LOAD2, A, True, (S_IN_PROGRESS, S_EMPTY), (EMPTY, EMPTY), E_LOAD_NOTHING),
        (LOAD2, A, True, (S_FAILED, S_EMPTY), (EMPTY, EMPTY), E_LOAD_NOTHING),
        (LOAD2, OUT, True, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), E_LOAD_NOTHING),
        (UNLOAD1, A, True, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), E_UNLOAD_EMPTY),
        (UNLOAD1, IN, True, (S_EMPTY, S_EMPTY), (UNPROCESSED, EMPTY), E_UNLOAD_AT_IN),
        (UNLOAD1, A, True, (S_COMPLETED, S_EMPTY), (UNPROCESSED, EMPTY), E_UNLOAD_OCCUPIED),
        (UNLOAD1, B, True, (S_EMPTY, S_FAILED), (UNPROCESSED, EMPTY), E_UNLOAD_FAILED),
        (UNLOAD2, OUT, True, (S_EMPTY, S_EMPTY), (EMPTY, UNPROCESSED), E_UNPROCESSED_AT_OUT),
        (UNLOAD2, B, True, (S_EMPTY, S_EMPTY), (EMPTY, PROCESSED), E_PROCESSED_ONTO_STATION),
        (WAIT, IN, True, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), E_WAIT),
        (WAIT, IN, False, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), OK),
        (LOAD1, B, False, (S_EMPTY, S_COMPLETED), (EMPTY, EMPTY), OK),
        (UNLOAD2, OUT, False, (S_EMPTY, S_EMPTY), (EMPTY, PROCESSED), OK),
    ],
)
def test_error_rules(
    action: int,
    location: int,
    available: bool,
    stations: tuple[int, int],
    grippers: tuple[int, int],
    expected: int,
) -> None:
    assert judge(action, location, available, stations, grippers)[0] == expected


def test_wait_rules() -> None:
    # Nothing to do here (at IN, no part), but a finished part waits at A.
    args = (WAIT, IN, False, (S_COMPLETED, S_EMPTY), (EMPTY, EMPTY))
    assert judge(*args, wait_rule="here")[0] == OK
    assert judge(*args, wait_rule="anywhere")[0] == E_WAIT
    assert judge(WAIT, IN, True, (S_EMPTY, S_EMPTY), (EMPTY, EMPTY), wait_rule="never")[0] == OK


def test_error_changes_only_the_clock() -> None:
    cell = GantryCell(CellConfig(), seed=1)
    before = cell.state()
    outcome = cell.step(IN)  # a move to the current position
    after = cell.state()
    assert outcome.error == E_MOVE_SELF and outcome.duration == pytest.approx(1.0)
    assert (after.location, after.grippers, after.stations) == (
        before.location,
        before.grippers,
        before.stations,
    )


def test_a_part_through_the_cell() -> None:
    cell = GantryCell(CellConfig(failures=False), seed=0)
    first = cell.step(WAIT)  # nothing here: wait for the first part
    assert first.error == OK and cell.queue == 1
    assert cell.step(LOAD2).reward == 1.0
    assert cell.step(A).duration == pytest.approx(1.95)
    outcome = cell.step(UNLOAD2)
    assert outcome.reward == 2.0 and cell.stations[0] == S_IN_PROGRESS
    start = cell.time
    while cell.stations[0] != S_COMPLETED:
        assert cell.step(WAIT).error == OK  # waits end at arrivals or at completion
    assert cell.time == pytest.approx(start + 20.0)
    assert cell.step(LOAD1).reward == 1.0 and cell.grippers[0] == PROCESSED
    cell.step(OUT)
    deliver = cell.step(UNLOAD1)
    assert deliver.reward == 5.0 and deliver.delivered and cell.delivered == 1


def test_same_seed_same_trajectory() -> None:
    def trajectory(seed: int) -> list[tuple[float, float, int]]:
        cell, rng = GantryCell(CellConfig(), seed=seed), random.Random(5)
        return [tuple(cell.step(rng.randrange(9))[:3]) for _ in range(3000)]  # type: ignore[misc]

    assert trajectory(7) == trajectory(7)
    assert trajectory(7) != trajectory(8)


def test_snapshot_and_restore_replay_exactly() -> None:
    cell, rng = GantryCell(CellConfig(), seed=3), random.Random(1)
    for _ in range(500):
        cell.step(rng.randrange(9))
    snap = cell.snapshot()
    actions = [rng.randrange(9) for _ in range(300)]
    first = [cell.step(a) for a in actions]
    cell.restore(snap)
    assert [cell.step(a) for a in actions] == first


def test_counterfactual_grippers_from_a_snapshot() -> None:
    cell = GantryCell(CellConfig(failures=False), seed=0)
    cell.step(WAIT)
    snap = cell.snapshot()
    cell.set_grippers((UNPROCESSED, EMPTY))
    assert cell.step(LOAD1).error == E_LOAD_FULL
    cell.restore(snap)
    assert cell.step(LOAD1).error == OK


def test_truncation_at_the_episode_length() -> None:
    cell, steps = GantryCell(CellConfig(episode_length=300.0), seed=0), 0
    while not cell.step(WAIT).truncated:
        steps += 1
    assert cell.time >= 300.0 and steps > 0


def test_interarrival_and_repair_distributions() -> None:
    cell = GantryCell(CellConfig(), seed=11)
    arrivals = [cell._interarrival() for _ in range(20000)]
    repairs = [cell._repair_time(0) for _ in range(20000)]
    assert statistics.fmean(arrivals) == pytest.approx(22.5, abs=0.3)
    assert min(arrivals) >= 5.0 and max(arrivals) < 40.0
    assert statistics.fmean(repairs) == pytest.approx(30.0, abs=0.8)
    # Erlang(2): variance mean^2 / 2
    assert statistics.pvariance(repairs) == pytest.approx(450.0, rel=0.1)


def test_availability_of_a_busy_station() -> None:
    """Kept busy, a station works about mtbf / (mtbf + mttr) = 95 % of the time it is
    not being loaded or unloaded (failures count working time only)."""
    config = CellConfig(episode_length=10**9)
    cell = GantryCell(config, seed=2)
    cell.location = A
    down = working = 0.0
    while cell.time < 400_000:
        if cell.stations[0] == S_EMPTY:
            cell.grippers = [UNPROCESSED, EMPTY]
            cell.step(UNLOAD1)
        elif cell.stations[0] == S_COMPLETED:
            cell.grippers = [EMPTY, EMPTY]
            cell.step(LOAD1)
        else:
            start, failed = cell.time, cell.stations[0] == S_FAILED
            cell.step(WAIT)
            if failed:
                down += cell.time - start
            else:
                working += cell.time - start
    assert working / (working + down) == pytest.approx(0.95, abs=0.01)


def test_failures_off() -> None:
    config = dataclasses.replace(CellConfig(), failures=False)
    cell, rng = GantryCell(config, seed=0), random.Random(0)
    for _ in range(20000):
        cell.step(rng.randrange(9))
    assert cell.failure_count == 0
