"""The simulator's true state, for evaluation and plots. Agents never get this object."""

from __future__ import annotations

from activeobs.sim.body import RobotBody, TrajectorySample
from activeobs.sim.objects import ObjectLedger
from activeobs.world.pose import Pose2D


class GroundTruth:
    """A live, read-only view of one run (until the simulator's next reset)."""

    def __init__(self, ledger: ObjectLedger, body: RobotBody) -> None:
        self._ledger = ledger
        self._body = body

    def object_places(self) -> dict[str, str | None]:
        """Object -> place; None for what the robot holds or has handed over."""
        return self._ledger.snapshot()

    def handed_to(self, obj: str) -> str | None:
        """The person `obj` was handed to, if it was."""
        return self._ledger.handed_to(obj)

    def held(self) -> tuple[str, ...]:
        """What the robot carries, in the order it picked them."""
        return self._ledger.held

    def robot_pose(self) -> Pose2D:
        return self._body.pose

    def trajectory(self) -> list[TrajectorySample]:
        """(t, x, y) at every corner of the motion so far and now; straight lines in between."""
        return self._body.trajectory_now()

    def odometry_m(self) -> float:
        return self._body.odometry_m
