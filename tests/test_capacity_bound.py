"""The capacity bound (gantry.sim.bound.capacity_bound): never below what any policy
delivers, in every episode where it holds exactly and over long runs where it holds in
the mean, and never below the exact graph bound where that one is computable."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gantry.sim.bound import BoundUnavailable, capacity_bound, gantry_seconds, throughput_bound
from gantry.sim.cell import EMPTY, GantryCell
from gantry.sim.cellfile import load_cell, shipped_cells
from gantry.sim.config import CellConfig, Distribution, Failure, Product, Stage, Station
from gantry.sim.policies import make_policy


@st.composite
def cells(draw: st.DrawFn, products: int = 2, failures: bool = False) -> CellConfig:
    """A random cell: 1 to 4 stations in 1 to 3 stages anywhere on the rail, 1 to 3
    grippers, 1 to ``products`` products with routes through the stages, constant
    processing (uniform with ``failures``, which then strike every station)."""
    m = draw(st.integers(1, 4))
    names = [f"S{i}" for i in range(m)]
    positions = draw(st.permutations(["IN", "OUT", *names]))
    time = st.floats(0.5, 6.0).map(lambda t: round(t, 2))
    grippers = draw(st.integers(1, 3))
    stations = []
    for name in names:
        p = draw(st.integers(2, 80))
        processing = (
            Distribution.uniform(p, p + draw(st.integers(1, 30)))
            if failures
            else Distribution.constant(float(p))
        )
        failure = (
            Failure(
                Distribution.exponential(draw(st.integers(100, 900))), Distribution.erlang(2, 30)
            )
            if failures
            else None
        )
        stations.append(Station(name, processing, failure))
    cuts = sorted(draw(st.sets(st.integers(1, m - 1), max_size=2))) if m > 1 else []
    bounds = [0, *cuts, m]
    stages = tuple(
        Stage(f"stage{k}", tuple(names[bounds[k] : bounds[k + 1]])) for k in range(len(bounds) - 1)
    )
    stage_names = [s.name for s in stages]
    kinds = []
    for k in range(draw(st.integers(1, products))):
        route = [s for s in stage_names if draw(st.booleans())] or [stage_names[0]]
        kinds.append(Product(f"p{k}", tuple(route), 1.0))
    shares = tuple(dataclasses.replace(p, share=1.0 / len(kinds)) for p in kinds)
    return CellConfig(
        grippers=grippers,
        positions=tuple(positions),
        segment_times=tuple(draw(time) for _ in range(m + 1)),
        load_times=tuple(draw(time) * 2 for _ in range(grippers)),
        unload_times=tuple(draw(time) * 2 for _ in range(grippers)),
        stations=tuple(stations),
        stages=stages,
        products=shares,
        arrival=Distribution.uniform(0.0, draw(st.floats(2.0, 60.0))),
        failures=failures,
        episode_length=3600.0,
    )


def delivered_per_product(config: CellConfig, policy: str, seed: int) -> tuple[list[int], float]:
    """One episode: the parts of each product delivered, and the seconds it took."""
    cell = GantryCell(config, seed=seed)
    act = make_policy(policy, seed, config)
    lay, counts = config.layout, [0] * len(config.layout.products)
    while cell.time < config.episode_length:
        held = list(cell.grippers)
        outcome = cell.step(act(cell))
        if outcome.delivered:
            (gripper,) = [g for g, c in enumerate(cell.grippers) if c == EMPTY and held[g] != EMPTY]
            counts[lay.contents[held[gripper]][0]] += 1
    return counts, cell.time


FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(cells(), st.sampled_from(["greedy", "masked-random"]), st.integers(0, 10**6))
def test_no_episode_delivers_more_than_the_gantry_and_the_stations_allow(
    config: CellConfig, policy: str, seed: int
) -> None:
    counts, seconds = delivered_per_product(config, policy, seed)
    lay = config.layout
    span = sum(config.segment_times)
    assert gantry_seconds(config, counts) <= seconds + span + 1e-6
    load, unload = min(config.load_times), min(config.unload_times)
    for k, stage in enumerate(lay.stage_names):
        through = sum(c for c, p in zip(counts, lay.products, strict=True) if stage in p.route)
        room = sum(
            seconds / (unload + s.processing.mean + load) + 1
            for i, s in enumerate(lay.stations)
            if lay.station_stage[i] == k
        )
        assert through <= room


@pytest.mark.slow
@FAST
@given(cells(products=1))
def test_the_capacity_bound_is_never_below_the_exact_bound(config: CellConfig) -> None:
    try:
        exact = throughput_bound(config, max_states=20_000).parts_per_hour
    except BoundUnavailable:
        return
    bound = capacity_bound(config, failures=False)
    assert min(bound.gantry, *bound.stages.values()) >= exact - 1e-9


@pytest.mark.slow
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cells(failures=True), st.integers(0, 10**6))
def test_long_runs_with_failures_stay_below_the_bound(config: CellConfig, seed: int) -> None:
    long = dataclasses.replace(config, episode_length=10 * 3600.0)
    counts, seconds = delivered_per_product(long, "greedy", seed)
    # the mean's bound; 10 hours of failures and arrivals leave a little noise
    assert sum(counts) * 3600.0 / seconds <= capacity_bound(long).parts_per_hour * 1.05 + 1


@pytest.mark.slow
def test_the_thesis_cell_bound_and_its_parts() -> None:
    bound = capacity_bound(CellConfig())
    # handling 2 (5.8 + 4.8) s; rides: every segment twice per two parts (6.25 s)
    assert bound.gantry == pytest.approx(3600 / (21.2 + 6.25))
    assert bound.binding == "gantry" and bound.failures
    assert bound.arrivals == pytest.approx(3600 / 22.5)
    cycle = 20.0 + 5.8 + 4.8
    without = capacity_bound(CellConfig(), failures=False).stages["process"]
    assert without == pytest.approx(2 * 3600 / cycle)
    assert bound.stages["process"] == pytest.approx(2 * 3600 / (cycle + 20.0 * 30 / 570))
    assert bound.parts_per_hour >= throughput_bound(CellConfig()).parts_per_hour


@pytest.mark.parametrize("name", sorted(shipped_cells()))
def test_every_shipped_cell_gets_a_bound_at_once(name: str) -> None:
    bound = capacity_bound(load_cell(name))
    assert 0 < bound.parts_per_hour < math.inf and bound.binding
