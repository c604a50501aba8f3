"""How the simulator tracks a goal: its record and its current uninterrupted run."""

from __future__ import annotations

from dataclasses import dataclass, field

from activeobs.robot.skills import SkillGoal, SkillState
from activeobs.world.motion import MotionPrimitive
from activeobs.world.pose import Pose2D


@dataclass
class Run:
    """One uninterrupted execution from `t0_s`: motion primitives, then a wait."""

    t0_s: float
    primitives: tuple[MotionPrimitive, ...]
    wait_s: float
    starts_s: list[float] = field(init=False)
    ends_s: list[float] = field(init=False)
    end_s: float = field(init=False)
    done: int = 0  # primitives completed

    def __post_init__(self) -> None:
        self.starts_s, self.ends_s = [], []
        t_s = self.t0_s
        for primitive in self.primitives:
            self.starts_s.append(t_s)
            t_s += primitive.duration_s
            self.ends_s.append(t_s)
        self.end_s = t_s + self.wait_s


@dataclass
class GoalRecord:
    """A goal the simulator accepted, and how far it has got."""

    goal_id: str
    goal: SkillGoal
    state: SkillState
    started_s: float
    distance_m: float = 0.0  # this goal's own motion, committed
    run: Run | None = None
    target: Pose2D | None = None  # navigation only
    object_found: bool = False  # pick only: the object was there when the pick began
    abort_at_s: float | None = None  # navigation only: an injected fault stops it here
