"""Poses from which the camera covers a whole place, for verify and search observations.

Candidates lie on a polar grid around the place's look-at point (in front of a face surface
within the maximum viewing angle; all around a top surface). A candidate is kept if the robot
can stand there, can reach it from the start pose, and sees every marker slot while facing the
look-at point. Both tests run on all candidates of a place at once.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

import numpy as np

from activeobs.scenario.schema import Surface
from activeobs.world.floorplan import FloorPlan, Place
from activeobs.world.paths import PathPlanner
from activeobs.world.pose import Pose2D, heading
from activeobs.world.visibility import CameraModel

MAX_VIEWPOINTS = 20
_RADII = 10
_FACE_BEARINGS = 9
_TOP_BEARINGS = 16
_MIN_RADIUS_M = 0.3


def _candidates(place: Place, camera: CameraModel) -> Iterator[Pose2D]:
    cx, cy = place.look_at_xy
    normal_rad = math.atan2(place.normal_xy[1], place.normal_xy[0])
    if place.surface is Surface.TOP:
        offsets = np.linspace(-math.pi, math.pi, _TOP_BEARINGS, endpoint=False)
    else:
        # Stay a little inside the viewing-angle limit: the corner slots see the robot at a
        # wider angle than the face centre does.
        limit_rad = math.radians(camera.max_view_angle_deg) * 0.9
        offsets = np.linspace(-limit_rad, limit_rad, _FACE_BEARINGS)
    for radius_m in np.linspace(_MIN_RADIUS_M, camera.range_m, _RADII):
        for offset_rad in offsets:
            bearing = normal_rad + float(offset_rad)
            x = cx + float(radius_m) * math.cos(bearing)
            y = cy + float(radius_m) * math.sin(bearing)
            yield Pose2D(x, y, heading((x, y), (cx, cy)))


def _sort_key(pose: Pose2D, place: Place) -> tuple[float, float, float]:
    return (
        round(math.dist(pose.xy(), place.look_at_xy), 9),
        round(pose.x_m, 9),
        round(pose.y_m, 9),
    )


def coverage_viewpoints(
    floorplan: FloorPlan,
    camera: CameraModel,
    planner: PathPlanner,
    place: Place,
    *,
    max_count: int = MAX_VIEWPOINTS,
) -> tuple[Pose2D, ...]:
    """Reachable, collision-free poses facing `place` that cover all its marker slots.

    Sorted by distance to the look-at point, then x, then y. When more than `max_count` qualify,
    an evenly spread subset of that order is kept, so near and far options both remain.
    """
    start_region = planner.region_of(floorplan.start_pose.xy())
    if start_region is None:
        return ()
    candidates = list(_candidates(place, camera))
    # Reachable from the start (one free region), then covering: both vectorised.
    regions = planner.regions_of([p.xy() for p in candidates])
    reachable = [
        p for p, region in zip(candidates, regions.tolist(), strict=True) if region == start_region
    ]
    covering = camera.covers_many(reachable, place, floorplan)
    found = [p for p, ok in zip(reachable, covering.tolist(), strict=True) if ok]
    found.sort(key=lambda p: _sort_key(p, place))
    if len(found) > max_count:
        keep = np.unique(np.linspace(0, len(found) - 1, max_count).round().astype(int))
        found = [found[int(i)] for i in keep]
    return tuple(found)


class Viewpoints(Mapping[str, tuple[Pose2D, ...]]):
    """Coverage viewpoints of every place, each place's computed once, on first use (an agent
    that only needs travel times never pays for them). Place order as in the floor plan.

    With `access_first`, a place's access pose comes first when it covers the place."""

    def __init__(
        self,
        floorplan: FloorPlan,
        camera: CameraModel,
        planner: PathPlanner,
        *,
        access_first: bool = False,
    ) -> None:
        self._floorplan = floorplan
        self._camera = camera
        self._planner = planner
        self._access_first = access_first
        self._by_place: dict[str, tuple[Pose2D, ...]] = {}

    def __getitem__(self, place: str) -> tuple[Pose2D, ...]:
        found = self._by_place.get(place)
        if found is None:
            plan, camera = self._floorplan, self._camera
            spot = plan.places[place]  # KeyError for a place the map lacks
            found = coverage_viewpoints(plan, camera, self._planner, spot)
            if self._access_first and camera.covers(spot.access_pose, spot, plan):
                found = (spot.access_pose, *found)
            self._by_place[place] = found
        return found

    def __iter__(self) -> Iterator[str]:
        return iter(self._floorplan.places)

    def __len__(self) -> int:
        return len(self._floorplan.places)
