"""What agents may know of the static map: poses of places, viewpoints, travel times.

The map is the robot's own (it navigates with it); it says nothing about where objects are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Protocol

from activeobs.scenario.schema import Scenario
from activeobs.world.floorplan import FloorPlan
from activeobs.world.motion import MotionModel, NavigationEstimator
from activeobs.world.paths import NoPathError, PathPlanner
from activeobs.world.pose import Pose2D, heading, wrap_angle
from activeobs.world.viewpoints import Viewpoints
from activeobs.world.visibility import CameraModel


class PlacePoses(Protocol):
    """Where places are, and nothing more: what an agent that acts at places needs of the map
    (a `FloorPlan` is one, without the path planner a `MapServices` builds)."""

    def access_pose(self, place: str) -> Pose2D: ...


class MapServices(PlacePoses, Protocol):
    @property
    def max_speed_mps(self) -> float:
        """The robot's top speed: distance over it bounds any travel time from below."""
        ...

    def travel_s(self, start: Pose2D, goal: Pose2D) -> float:
        """Estimated driving time including turns; inf when there is no path."""
        ...

    def lower_bound_s(self, start: Pose2D, goal: Pose2D) -> float:
        """A cheap bound that never exceeds `travel_s` (straight line at full speed)."""
        ...

    def viewpoints(self, place: str) -> tuple[Pose2D, ...]:
        """Poses from which one scan covers the whole place."""
        ...

    def scan_work_s(self, pose: Pose2D, place: str) -> float:
        """Turning toward the place from `pose` plus the scan itself."""
        ...


class FloorPlanServices:
    """`MapServices` over the world package: path planner, motion model, coverage viewpoints.

    Read-only after construction apart from caches (the planner's paths, each place's viewpoints
    once first asked for: the same values whenever computed), so agents in one process may share
    an instance; an agent in another process builds its own from the scenario.
    """

    def __init__(
        self,
        floorplan: FloorPlan,
        estimator: NavigationEstimator,
        viewpoints: Mapping[str, tuple[Pose2D, ...]],
        *,
        scan_s: float,
    ) -> None:
        self._floorplan = floorplan
        self._estimator = estimator
        self._viewpoints = viewpoints
        self._scan_s = scan_s
        self._speed_mps = estimator.motion.linear_speed_mps
        self._turn_radps = estimator.motion.angular_speed_radps

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, *, scan_s: float = 0.0, planner: PathPlanner | None = None
    ) -> FloorPlanServices:
        """`planner`: a path planner of this scenario's map and robot radius to share."""
        floorplan = FloorPlan.from_scenario(scenario)
        if planner is None:
            planner = PathPlanner(floorplan, scenario.robot.radius_m)
        motion = MotionModel.from_scenario(scenario.robot)
        camera = CameraModel.from_scenario(scenario.camera)
        # Where the robot stands to pick up is the best viewpoint when it covers the place: a
        # verify right before a pick-up then leaves the robot where the pick-up needs it.
        viewpoints = Viewpoints(floorplan, camera, planner, access_first=True)
        return cls(
            floorplan,
            NavigationEstimator(floorplan, planner, motion),
            viewpoints,
            scan_s=scan_s,
        )

    def with_scan_s(self, scan_s: float) -> FloorPlanServices:
        """The same map with another scan duration (viewpoints are not recomputed)."""
        return FloorPlanServices(self._floorplan, self._estimator, self._viewpoints, scan_s=scan_s)

    @property
    def max_speed_mps(self) -> float:
        return self._speed_mps

    @property
    def floorplan(self) -> FloorPlan:
        return self._floorplan

    def travel_s(self, start: Pose2D, goal: Pose2D) -> float:
        try:
            return self._estimator.estimate_s(start, goal)
        except NoPathError:
            return math.inf

    def lower_bound_s(self, start: Pose2D, goal: Pose2D) -> float:
        return start.distance_to(goal) / self._speed_mps

    def access_pose(self, place: str) -> Pose2D:
        return self._floorplan.access_pose(place)

    def viewpoints(self, place: str) -> tuple[Pose2D, ...]:
        return self._viewpoints[place]

    def scan_work_s(self, pose: Pose2D, place: str) -> float:
        look = self._floorplan.place(place).look_at_xy
        turn = abs(wrap_angle(heading(pose.xy(), look) - pose.yaw_rad))
        return turn / self._turn_radps + self._scan_s

    def place_travel_s(
        self, pairs: Sequence[tuple[str, str]], here: Pose2D, *, here_name: str = "here"
    ) -> list[float]:
        """Between named places (or `here_name`: the robot's pose), for the task planner's
        costs, all at once."""

        def pose(name: str) -> Pose2D:
            return here if name == here_name else self.access_pose(name)

        return [self.travel_s(pose(a), pose(b)) for a, b in pairs]
