from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from activeobs.robot.skills import NavigateGoal, ScanGoal, SkillGoal, SkillResult, SkillState
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.world.paths import PathPlanner
from activeobs.world.pose import Pose2D, heading
from activeobs.world.viewpoints import coverage_viewpoints
from activeobs.world.visibility import CameraModel

Runner = Callable[[WorldSim, SkillGoal], SkillResult]

SCAN_S = 8.0  # the library's durations_s, as its agents pass it

# Two books on shelf_2, one on shelf_5, no movers: every scan from a viewpoint of shelf_2 has two
# true sightings, and each covered place has at least one book that is not there.
BOOKS = [
    {"name": "book_1", "type": "book", "marker_id": 1, "at": "shelf_2"},
    {"name": "book_2", "type": "book", "marker_id": 2, "at": "shelf_2"},
    {"name": "book_3", "type": "book", "marker_id": 3, "at": "shelf_5"},
]


def noisy_sim(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], **camera: float
) -> WorldSim:
    scenario = make_variant(
        library_scenario,
        objects=BOOKS,
        movers={"events": []},
        knowledge={"prior": []},
        tasks=[],
        camera=camera,
    )
    return WorldSim(scenario)


def go_to_viewpoint(sim: WorldSim, run: Runner, place: str) -> Pose2D:
    camera = CameraModel.from_scenario(sim.scenario.camera)
    planner: PathPlanner = sim.planner
    pose = coverage_viewpoints(sim.floorplan, camera, planner, sim.floorplan.place(place))[0]
    assert run(sim, NavigateGoal(pose=pose)).state is SkillState.SUCCEEDED
    return pose


def binomial_bounds(n: int, p: float, sigmas: float = 4.0) -> tuple[float, float]:
    sd = math.sqrt(n * p * (1.0 - p))
    return n * p - sigmas * sd, n * p + sigmas * sd


def test_scan_sees_the_books_on_a_covered_place(sim: WorldSim, run: Runner) -> None:
    go_to_viewpoint(sim, run, "shelf_3")  # movers put book_2 there at t = 0
    result = run(sim, ScanGoal("shelf_3", SCAN_S))
    assert result.scan is not None
    assert "shelf_3" in result.scan.places_covered
    seen = {(s.object, s.place) for s in result.scan.sightings}
    assert ("book_2", "shelf_3") in seen
    assert all(sim.ground_truth.object_places()[b] == p for b, p in seen)  # no noise by default
    assert result.scan.t_s == result.t_s and result.scan.pose == result.pose


def test_scan_turns_towards_the_place_first(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="table_1"))
    start = sim.pose()
    look_at = sim.floorplan.place("shelf_6").look_at_xy
    turn_rad = abs(math.remainder(heading(start.xy(), look_at) - start.yaw_rad, 2 * math.pi))
    result = run(sim, ScanGoal("shelf_6", SCAN_S))
    speed = sim.scenario.robot.angular_speed_radps
    assert result.elapsed_s == pytest.approx(turn_rad / speed + SCAN_S)
    assert result.pose.yaw_rad == pytest.approx(heading(start.xy(), look_at))
    assert result.distance_m == 0.0
    current = run(sim, ScanGoal(None, SCAN_S))
    assert current.elapsed_s == SCAN_S
    assert current.pose == result.pose


def test_nothing_is_seen_facing_away(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(pose=Pose2D(1.2, 2.5, 0.0)))  # in front of shelf_1, looking east
    result = run(sim, ScanGoal(None, SCAN_S))
    assert result.scan is not None
    assert result.scan.sightings == () and result.scan.places_covered == ()


def test_miss_probability_holds_over_many_scans(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = noisy_sim(library_scenario, make_variant, miss_probability=0.3)
    go_to_viewpoint(sim, run, "shelf_2")
    scans = 400
    seen = 0
    for _ in range(scans):
        scan = run(sim, ScanGoal(None, SCAN_S)).scan
        assert scan is not None
        seen += sum(1 for s in scan.sightings if s.place == "shelf_2")
    trials = 2 * scans
    low, high = binomial_bounds(trials, 0.3)
    assert low <= trials - seen <= high


def test_false_positive_rate_holds_over_many_scans(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = noisy_sim(library_scenario, make_variant, false_positive_rate=0.2)
    go_to_viewpoint(sim, run, "shelf_2")
    truth = sim.ground_truth.object_places()
    covered, spurious = 0, 0
    for _ in range(400):
        scan = run(sim, ScanGoal(None, SCAN_S)).scan
        assert scan is not None
        covered += len(scan.places_covered)
        wrong = [s for s in scan.sightings if truth[s.object] != s.place]
        assert all(s.place in scan.places_covered for s in wrong)
        assert len({s.place for s in wrong}) == len(wrong)  # at most one per covered place
        spurious += len(wrong)
        # True sightings are never dropped when only false positives are configured.
        right = {s.object for s in scan.sightings if truth[s.object] == s.place}
        assert right == {"book_1", "book_2"}
    assert covered >= 400
    low, high = binomial_bounds(covered, 0.2)
    assert low <= spurious <= high


def test_noise_is_logged_with_the_scan(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = noisy_sim(library_scenario, make_variant, miss_probability=0.5)
    go_to_viewpoint(sim, run, "shelf_2")
    for _ in range(10):
        run(sim, ScanGoal(None, SCAN_S))
    records = [r for r in sim.event_log() if r["event"] == "scan"]
    assert len(records) == 10
    for record in records:
        books = {s["object"] for s in record["sightings"]} | {s["object"] for s in record["missed"]}
        assert books == {"book_1", "book_2"}
    assert any(record["missed"] for record in records)
