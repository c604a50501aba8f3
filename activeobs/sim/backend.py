"""What a simulated backend offers on top of `RobotSkills`: virtual time and ground truth."""

from __future__ import annotations

from typing import Protocol

from activeobs.robot.skills import RobotSkills, SkillEvent
from activeobs.sim.ground_truth import GroundTruth
from activeobs.world.floorplan import FloorPlan


class SimBackend(RobotSkills, Protocol):
    """A `RobotSkills` backend that a runtime steps through virtual time."""

    @property
    def now_s(self) -> float: ...

    @property
    def floorplan(self) -> FloorPlan: ...

    @property
    def ground_truth(self) -> GroundTruth: ...

    def reset(self, seed: int | None = None) -> None: ...

    def advance(self, until_s: float) -> list[SkillEvent]: ...

    def step(self, dt_s: float) -> list[SkillEvent]: ...

    def next_event_s(self) -> float | None: ...

    def robot_busy(self) -> bool: ...

    def event_log_jsonl(self) -> str: ...
