"""How long motion takes: turn in place, then drive straight, at constant speeds.

The same motion profile (`MotionModel.primitives`) is what the simulator executes, so an agent's
estimate of a drive equals the simulated duration whenever nothing interrupts it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from activeobs.scenario.schema import Robot
from activeobs.world.floorplan import FloorPlan
from activeobs.world.paths import Path, PathPlanner
from activeobs.world.pose import Pose2D, heading, wrap_angle

_MIN_TURN_RAD = 1e-12


@dataclass(frozen=True)
class MotionPrimitive:
    """A turn in place (`distance_m` == 0) or a straight drive at constant heading."""

    start: Pose2D
    end: Pose2D
    duration_s: float
    distance_m: float

    @property
    def is_turn(self) -> bool:
        return self.distance_m == 0.0

    def pose_at(self, elapsed_s: float) -> Pose2D:
        """The pose `elapsed_s` after this primitive started (clamped to its duration)."""
        if self.duration_s <= 0.0:
            return self.end
        f = min(max(elapsed_s / self.duration_s, 0.0), 1.0)
        if self.is_turn:
            turn_rad = wrap_angle(self.end.yaw_rad - self.start.yaw_rad)
            return Pose2D(
                self.start.x_m, self.start.y_m, wrap_angle(self.start.yaw_rad + f * turn_rad)
            )
        return Pose2D(
            self.start.x_m + f * (self.end.x_m - self.start.x_m),
            self.start.y_m + f * (self.end.y_m - self.start.y_m),
            self.start.yaw_rad,
        )

    def distance_at(self, elapsed_s: float) -> float:
        if self.duration_s <= 0.0:
            return self.distance_m
        return self.distance_m * min(max(elapsed_s / self.duration_s, 0.0), 1.0)


class MotionModel:
    """A differential drive that turns in place and drives straight, each at constant speed."""

    def __init__(self, linear_speed_mps: float, angular_speed_radps: float) -> None:
        if linear_speed_mps <= 0.0 or angular_speed_radps <= 0.0:
            raise ValueError("speeds must be positive")
        self.linear_speed_mps = linear_speed_mps
        self.angular_speed_radps = angular_speed_radps

    @classmethod
    def from_scenario(cls, robot: Robot) -> MotionModel:
        return cls(robot.linear_speed_mps, robot.angular_speed_radps)

    def turn(self, start: Pose2D, yaw_rad: float) -> MotionPrimitive | None:
        """Turning in place the short way to `yaw_rad`; None if already facing it."""
        turn_rad = abs(wrap_angle(yaw_rad - start.yaw_rad))
        if turn_rad <= _MIN_TURN_RAD:
            return None
        end = Pose2D(start.x_m, start.y_m, wrap_angle(yaw_rad))
        return MotionPrimitive(start, end, turn_rad / self.angular_speed_radps, 0.0)

    def primitives(
        self, start: Pose2D, path: Path, final_yaw_rad: float | None
    ) -> tuple[MotionPrimitive, ...]:
        """Turn towards each segment, drive it, and turn to `final_yaw_rad` at the end."""
        out: list[MotionPrimitive] = []
        pose = start
        for a, b in itertools.pairwise(path.waypoints):
            length_m = math.dist(a, b)
            if length_m <= 0.0:
                continue
            turn = self.turn(pose, heading(a, b))
            if turn is not None:
                out.append(turn)
                pose = turn.end
            end = Pose2D(b[0], b[1], pose.yaw_rad)
            out.append(MotionPrimitive(pose, end, length_m / self.linear_speed_mps, length_m))
            pose = end
        if final_yaw_rad is not None:
            turn = self.turn(pose, final_yaw_rad)
            if turn is not None:
                out.append(turn)
        return tuple(out)

    def travel_time_s(self, start: Pose2D, path: Path, final_yaw_rad: float | None) -> float:
        """The summed durations of `primitives(...)`, the same float, without building them:
        agents ask this for every detour they weigh."""
        durations: list[float] = []
        yaw_rad = start.yaw_rad
        for a, b in itertools.pairwise(path.waypoints):
            length_m = math.dist(a, b)
            if length_m <= 0.0:
                continue
            towards_rad = heading(a, b)
            turn_rad = abs(wrap_angle(towards_rad - yaw_rad))
            if turn_rad > _MIN_TURN_RAD:
                durations.append(turn_rad / self.angular_speed_radps)
                yaw_rad = wrap_angle(towards_rad)
            durations.append(length_m / self.linear_speed_mps)
        if final_yaw_rad is not None:
            turn_rad = abs(wrap_angle(final_yaw_rad - yaw_rad))
            if turn_rad > _MIN_TURN_RAD:
                durations.append(turn_rad / self.angular_speed_radps)
        return sum(durations)


class NavigationEstimator:
    """Travel-time estimates between poses and places, for agents costing plans and detours.

    Raises NoPathError (from the planner) when a goal cannot be reached.
    """

    def __init__(self, floorplan: FloorPlan, planner: PathPlanner, motion: MotionModel) -> None:
        self.floorplan = floorplan
        self.planner = planner
        self.motion = motion

    def path(self, start: Pose2D, goal: Pose2D) -> Path:
        return self.planner.plan(start.xy(), goal.xy())

    def estimate_s(self, start: Pose2D, goal: Pose2D) -> float:
        """Seconds to drive from `start` to `goal`, ending at the goal's yaw."""
        return self.motion.travel_time_s(start, self.path(start, goal), goal.yaw_rad)

    def to_place_s(self, start: Pose2D, place: str) -> float:
        """Seconds to drive from `start` to a place's access pose."""
        return self.estimate_s(start, self.floorplan.place(place).access_pose)

    def between_places_s(self, from_place: str, to_place: str) -> float:
        """Seconds from one place's access pose to another's."""
        return self.to_place_s(self.floorplan.place(from_place).access_pose, to_place)

    def travel_matrix_s(
        self, starts: Sequence[Pose2D], goals: Sequence[Pose2D]
    ) -> NDArray[np.float64]:
        """`estimate_s` for every start (rows) and goal (columns), inf where there is no path:
        one batched planner call (`PathPlanner.path_matrix`) instead of one `plan` per pair."""
        paths = self.planner.path_matrix([s.xy() for s in starts], [g.xy() for g in goals])
        matrix = np.full((len(starts), len(goals)), math.inf)
        for i, row in enumerate(paths):
            for j, path in enumerate(row):
                if path is not None:
                    matrix[i, j] = self.motion.travel_time_s(starts[i], path, goals[j].yaw_rad)
        return matrix
