"""How long skills take: the goal's nominal time with the scenario's jitter, and the scenario's
attempt time for a pick of an object that is not there. Navigation takes its motion time."""

from __future__ import annotations

import statistics
from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.world.motion import MotionModel, NavigationEstimator

Runner = Callable[[WorldSim, SkillGoal], SkillResult]


def jittered(scenario: Scenario, make_variant: Callable[..., Scenario], j: float) -> Scenario:
    return make_variant(scenario, simulation={"jitter_fraction": j})


def test_durations_come_from_the_goals_nominal_time(sim: WorldSim, run: Runner) -> None:
    # Not the scenario's durations_s (scan 8, fetch 25, place 12): whatever the goal asks for.
    assert run(sim, ScanGoal(None, 3.5)).elapsed_s == 3.5
    assert run(sim, ScanGoal(None)).elapsed_s == 0.0  # the default nominal time
    run(sim, NavigateGoal(place="shelf_1"))
    picked = run(sim, PickGoal("book_1", "shelf_1", 17.0))
    assert picked.state is SkillState.SUCCEEDED
    assert picked.elapsed_s == pytest.approx(17.0)
    run(sim, NavigateGoal(place="table_1"))
    placed = run(sim, PlaceGoal("table_1", "book_1", nominal_s=4.0))
    assert placed.state is SkillState.SUCCEEDED
    assert placed.elapsed_s == pytest.approx(4.0)


@pytest.mark.parametrize("absent_s", [0.0, 7.5, 40.0])
def test_a_pick_of_an_absent_object_takes_the_attempt_time(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner, absent_s: float
) -> None:
    scenario = make_variant(library_scenario, simulation={"absent_attempt_s": absent_s})
    sim = WorldSim(scenario)
    run(sim, NavigateGoal(place="shelf_2"))  # book_2 was moved to shelf_3 at t = 0
    for nominal_s in (25.0, 3.0):  # whatever the goal expected
        result = run(sim, PickGoal("book_2", "shelf_2", nominal_s))
        assert result.state is SkillState.FAILED
        assert result.elapsed_s == pytest.approx(absent_s)
    # A present object takes the goal's time, not the attempt time.
    run(sim, NavigateGoal(place="shelf_3"))
    assert run(sim, PickGoal("book_2", "shelf_3", 25.0)).elapsed_s == pytest.approx(25.0)


def test_jitter_is_seeded_and_bounded(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(jittered(library_scenario, make_variant, 0.2))
    absent_s = library_scenario.simulation.absent_attempt_s

    def one_run(seed: int) -> tuple[float, float, float]:
        sim.reset(seed)
        scan = run(sim, ScanGoal(None, 8.0)).elapsed_s
        run(sim, NavigateGoal(place="shelf_2"))
        absent = run(sim, PickGoal("book_2", "shelf_2", 25.0)).elapsed_s
        run(sim, NavigateGoal(place="shelf_1"))
        present = run(sim, PickGoal("book_1", "shelf_1", 25.0)).elapsed_s
        return scan, absent, present

    runs = [one_run(seed) for seed in range(5)]
    for scan, absent, present in runs:
        assert 0.8 * 8.0 <= scan <= 1.2 * 8.0
        assert 0.8 * absent_s <= absent <= 1.2 * absent_s
        assert 0.8 * 25.0 <= present <= 1.2 * 25.0
    assert len(set(runs)) == 5
    assert one_run(3) == runs[3]


def test_jitter_is_uniform_around_the_nominal_time(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(jittered(library_scenario, make_variant, 0.1))
    factors = [run(sim, ScanGoal(None, 10.0)).elapsed_s / 10.0 for _ in range(400)]
    assert 0.9 - 1e-9 <= min(factors) < 0.91
    assert 1.09 < max(factors) <= 1.1 + 1e-9
    # Uniform on [0.9, 1.1]: mean 1, standard deviation 0.2 / sqrt(12), so the mean of 400 is
    # within 0.006 of 1 at four standard errors.
    assert statistics.fmean(factors) == pytest.approx(1.0, abs=0.006)


def test_navigation_is_not_jittered(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    # An agent's estimate of a drive equals the simulated drive, jitter or not.
    sim = WorldSim(jittered(library_scenario, make_variant, 0.3))
    estimator = NavigationEstimator(
        sim.floorplan, sim.planner, MotionModel.from_scenario(sim.scenario.robot)
    )
    expected_s = estimator.to_place_s(sim.pose(), "shelf_4")
    assert run(sim, NavigateGoal(place="shelf_4")).elapsed_s == pytest.approx(expected_s)


def test_jitter_does_not_change_what_the_movers_do(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    def mover_log(j: float) -> list[dict[str, object]]:
        scenario = jittered(library_scenario, make_variant, j)
        sim = WorldSim(make_variant(scenario, movers={"stochastic": {"rate_per_s": 0.05}}))
        for _ in range(20):
            run(sim, ScanGoal(None, 8.0))
        sim.advance(400.0)
        return [r for r in sim.event_log() if str(r["event"]).startswith("mover_")]

    steady = mover_log(0.0)
    assert len(steady) > 5
    assert mover_log(0.25) == steady
