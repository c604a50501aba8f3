from __future__ import annotations

import math
from typing import Any

import pytest

from activeobs.agents.map_services import FloorPlanServices
from activeobs.scenario import Scenario
from activeobs.world import viewpoints as viewpoints_module
from activeobs.world.floorplan import FloorPlan, Place
from activeobs.world.paths import PathPlanner
from activeobs.world.pose import heading, wrap_angle
from activeobs.world.viewpoints import MAX_VIEWPOINTS, Viewpoints, coverage_viewpoints
from activeobs.world.visibility import CameraModel


@pytest.fixture(scope="module")
def viewpoints(
    library_plan: FloorPlan, library_camera: CameraModel, library_planner: PathPlanner
) -> Viewpoints:
    return Viewpoints(library_plan, library_camera, library_planner)


def test_every_place_has_usable_viewpoints(
    viewpoints: Viewpoints,
    library_plan: FloorPlan,
    library_camera: CameraModel,
    library_planner: PathPlanner,
) -> None:
    assert list(viewpoints) == list(library_plan.places)
    start = library_plan.start_pose.xy()
    for name, poses in viewpoints.items():
        place = library_plan.place(name)
        assert 3 <= len(poses) <= MAX_VIEWPOINTS, name
        for pose in poses:
            assert library_planner.is_free(pose.xy())
            assert library_camera.covers(pose, place, library_plan)
            target = heading(pose.xy(), place.look_at_xy)
            assert wrap_angle(pose.yaw_rad - target) == pytest.approx(0.0, abs=1e-9)
            library_planner.plan(start, pose.xy())  # reachable: raises otherwise


def test_viewpoints_are_sorted_and_deterministic(
    viewpoints: Viewpoints,
    library_plan: FloorPlan,
    library_camera: CameraModel,
    library_planner: PathPlanner,
) -> None:
    place = library_plan.place("shelf_2")
    again = coverage_viewpoints(library_plan, library_camera, library_planner, place)
    assert again == viewpoints["shelf_2"]
    distances = [math.dist(p.xy(), place.look_at_xy) for p in again]
    assert distances == pytest.approx(sorted(distances))


def test_a_camera_that_cannot_cover_gives_no_viewpoints(
    library_plan: FloorPlan, library_planner: PathPlanner
) -> None:
    # A 60 degree field of view needs ~0.8 m to span a 0.9 m row of slots; 0.5 m of range is short.
    short = CameraModel(fov_deg=60.0, range_m=0.5, max_view_angle_deg=60.0)
    place = library_plan.place("shelf_1")
    assert coverage_viewpoints(library_plan, short, library_planner, place) == ()


def test_the_map_services_compute_a_places_viewpoints_once_and_only_when_asked(
    library_scenario: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    # An agent that needs travel times alone (the scheduler, the launcher's travel watch)
    # never pays for viewpoints; the others pay once per place they look at.
    computed: list[str] = []
    real = viewpoints_module.coverage_viewpoints

    def counted(plan: FloorPlan, camera: CameraModel, planner: PathPlanner, place: Place) -> Any:
        computed.append(place.name)
        return real(plan, camera, planner, place)

    monkeypatch.setattr(viewpoints_module, "coverage_viewpoints", counted)
    services = FloorPlanServices.from_scenario(library_scenario)
    services.travel_s(services.access_pose("shelf_1"), services.access_pose("table_1"))
    assert computed == []
    first = services.viewpoints("shelf_2")
    assert services.viewpoints("shelf_2") == first
    assert services.with_scan_s(3.0).viewpoints("shelf_2") == first  # shares what was made
    assert computed == ["shelf_2"]
    plan = services.floorplan
    camera = CameraModel.from_scenario(library_scenario.camera)
    expected = real(
        plan, camera, PathPlanner(plan, library_scenario.robot.radius_m), plan.place("shelf_2")
    )
    assert first[-len(expected) :] == expected  # after the access pose, when that covers
    with pytest.raises(KeyError):
        services.viewpoints("no_such_place")
