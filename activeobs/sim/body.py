"""The robot's true kinematic state: pose, distance driven, and the trajectory."""

from __future__ import annotations

from activeobs.world.pose import Pose2D

TrajectorySample = tuple[float, float, float]


class RobotBody:
    """Position is piecewise linear in time; `trajectory` holds its corners (t, x, y).

    `t_s` is the time `pose` refers to.

    `partial_m` is the distance of the motion in progress, committed when it ends or stops.
    """

    def __init__(self, pose: Pose2D, t_s: float = 0.0) -> None:
        self.pose = pose
        self.t_s = t_s
        self.committed_m = 0.0
        self.partial_m = 0.0
        self.trajectory: list[TrajectorySample] = [(t_s, pose.x_m, pose.y_m)]

    @property
    def odometry_m(self) -> float:
        return self.committed_m + self.partial_m

    def mark(self) -> None:
        """Record a trajectory corner at the current position (skipped if it did not move)."""
        if self._moved():
            self.trajectory.append((self.t_s, self.pose.x_m, self.pose.y_m))

    def _moved(self) -> bool:
        _, x, y = self.trajectory[-1]
        return (x, y) != (self.pose.x_m, self.pose.y_m)

    def trajectory_now(self) -> list[TrajectorySample]:
        """The corners so far plus the current position if the robot is between corners."""
        samples = list(self.trajectory)
        if self._moved():
            samples.append((self.t_s, self.pose.x_m, self.pose.y_m))
        return samples
